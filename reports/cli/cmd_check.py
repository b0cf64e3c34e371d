"""``hybrid check MODEL``: the formal well-formedness checks, grouped by check.

Exit status 0 when no finding is an error, 1 when one is, 2 when the input is unusable
(unknown model, bad file, bad option). A model the core refuses to build for structural
problems is reported as ``structure`` errors (exit 1).
"""
from __future__ import annotations

import math

from hybrid.errors import StructureError
from verify.check import DEFAULT_TIMEOUT, check, report_structure_error
from verify.checks import CHECKS
from verify.findings import SEVERITIES, CheckReport, Finding

from .common import UsageError, add_init_argument, add_model_argument, load, print_json

__all__ = ["add_arguments", "run", "format_report"]


def add_arguments(parser) -> None:
    add_model_argument(parser)
    add_init_argument(parser)
    parser.add_argument("--json", action="store_true", help="print JSON (keys ok, findings)")
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, metavar="S",
                        help="budget per solver query, in seconds counted as z3 resource "
                             f"units (docs/checks.md; default {DEFAULT_TIMEOUT:g})")
    parser.add_argument("--verbose", action="store_true",
                        help="list every finding with its witness (no summaries)")
    parser.add_argument("--check", action="append", dest="checks", metavar="NAME",
                        help=f"run only this check (repeatable): {', '.join(CHECKS)}")


def _value(v) -> str:
    exact = str(v.p) if v.q == 1 else f"{v.p}/{v.q}"
    return exact if len(exact) <= 14 else f"{float(v):.6g}"


def _state(values) -> str:
    return ", ".join(f"{k} = {_value(v)}" for k, v in values.items())


def _finding_lines(f: Finding) -> list[str]:
    place = [f"mode {f.mode}"] if f.mode else []
    if f.edges:
        place.append(f"edge{'s' if len(f.edges) > 1 else ''} {', '.join(f.edges)}")
    lines = [f"  {f.severity.upper():<8} {f.kind}" + (f"  [{'; '.join(place)}]" if place else ""),
             f"           {f.message}"]
    w = f.witness
    if w is not None:
        approx = " (approximate)" if not w.exact else ""
        lines.append(f"           witness{approx}: {_state(w.state)}")
        if w.post is not None:
            lines.append(f"           after:   {_state(w.post)}")
    return lines


def _reason(f: Finding) -> str | None:
    """What findings that can be summarised together share (None: list it alone)."""
    if f.kind == "unknown":
        return f.message.split(": ")[-1]
    if f.kind == "unsupported":
        return f.message.split(" uses ")[-1].split(", which")[0] + " is not supported"
    return f.kind if f.severity == "info" else None


def _summary_lines(group: list[Finding]) -> list[str]:
    """Many findings of one kind and reason, on a few lines (all of them with --verbose)."""
    f = group[0]
    reason = _reason(f)
    places = [f"{g.mode}:{'/'.join(g.edges)}" if g.mode else "/".join(g.edges) for g in group]
    return [f"  {f.severity.upper():<8} {f.kind} x{len(group)}  ({reason})",
            f"           {', '.join(places)}",
            "           (each one in full with --verbose or --json)"]


def _check_lines(found: tuple[Finding, ...], verbose: bool) -> list[str]:
    """Findings in order; unknowns sharing a reason, and infos of one kind, summarised."""
    groups: dict[tuple, list[Finding]] = {}
    for f in found:
        reason = _reason(f)
        key = (f.severity, f.kind, reason) if reason is not None else (id(f),)
        groups.setdefault(key, []).append(f)
    lines = []
    for group in groups.values():
        if len(group) > 3 and not verbose:
            lines += _summary_lines(group)
        else:
            for f in group:
                lines += _finding_lines(f)
    return lines


def _count(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 or word == 'info' else 's'}"


def format_report(report: CheckReport, *, verbose: bool = False) -> str:
    """The readable listing: a summary line, then the findings grouped by check.

    Infos of one kind, and unknowns with one reason, are summarised when there are more
    than three of them, unless ``verbose``.
    """
    name = report.model + (f":{report.variant}" if report.variant else "")
    counts = ", ".join(_count(sum(1 for f in report.findings if f.severity == s), s)
                       for s in SEVERITIES)
    lines = [f"hybrid check {name}: {'ok' if report.ok else 'ERRORS'} ({counts}; "
             f"{len(report.checks)} checks, {report.queries} solver queries)"]
    for c in report.checks:
        found = report.by_check(c)
        if not found:
            lines.append(f"{c}: ok")
            continue
        lines.append(f"{c}: " + ", ".join(
            _count(n, s) for s in SEVERITIES if (n := sum(1 for f in found if f.severity == s))))
        lines += _check_lines(found, verbose)
    return "\n".join(lines)


def run(args) -> int:
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise UsageError(f"--timeout must be a positive number of seconds, got {args.timeout:g}")
    for name in args.checks or ():
        if name not in CHECKS:
            raise UsageError(f"unknown check {name!r} (checks: {', '.join(CHECKS)})")
    try:
        H = load(args.model, init=args.init, cfg=args.cfg)
    except StructureError as exc:
        report = report_structure_error(exc)
    else:
        report = check(H, timeout=args.timeout, checks=args.checks)
    if args.json:
        print_json(report.to_dict())
    else:
        print(format_report(report, verbose=args.verbose))
    return 0 if report.ok else 1
