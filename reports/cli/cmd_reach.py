"""``hybrid reach MODEL``: the mode sequences to the terminal modes and their z3 verdicts.

Prints a summary (graph paths, feasible, infeasible, unknown, time), every feasible
sequence with its witness, the prefixes proved impossible and the reasons of the unknown
ones; ``--json`` prints :meth:`verify.reach.ReachResult.to_dict`. Exit status 0 when the
analysis completed, 2 for unusable input.
"""
from __future__ import annotations

import math
import time
from collections import Counter

from hybrid.grid import apply_assignments
from hybrid.printing import pretty
from verify.bmc import DEFAULT_PROOF_DEPTH, DEFAULT_SAMPLES, DEFAULT_SELF_LOOPS, DEFAULT_TIMEOUT
from verify.reach import (DEFAULT_DEPTH, DEFAULT_LOOPS, DEFAULT_WITNESS_GRID, ReachResult,
                          parse_free, reach)

from .common import UsageError, add_init_argument, add_model_argument, load, print_json

__all__ = ["add_arguments", "run", "format_result", "add_reach_arguments",
           "reach_options"]


def add_reach_arguments(parser) -> None:
    """The bounds and solver options shared by ``reach`` and ``crosscheck``."""
    parser.add_argument("--depth", type=int, default=DEFAULT_DEPTH, metavar="K",
                        help=f"most transitions in a path (default {DEFAULT_DEPTH})")
    parser.add_argument("--loops", type=int, default=DEFAULT_LOOPS, metavar="L",
                        help=f"most re-entries of one mode in a path (default {DEFAULT_LOOPS})")
    parser.add_argument("--self-loops", type=int, default=DEFAULT_SELF_LOOPS, metavar="N",
                        help="most self-loop firings per mode visit in a witness "
                             f"(default {DEFAULT_SELF_LOOPS})")
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, metavar="S",
                        help="budget per solver query, in seconds counted as z3 resource "
                             f"units (docs/checks.md; default {DEFAULT_TIMEOUT:g})")
    parser.add_argument("--samples", type=int, default=DEFAULT_SAMPLES, metavar="N",
                        help="interior urgency samples per dwell (default "
                             f"{DEFAULT_SAMPLES})")
    parser.add_argument("--proof-depth", type=int, default=DEFAULT_PROOF_DEPTH, metavar="N",
                        help="longest prefix refuted from the initial set (default "
                             f"{DEFAULT_PROOF_DEPTH})")
    parser.add_argument("--witness-grid", type=int, default=DEFAULT_WITNESS_GRID,
                        metavar="N", help="witness runs start at N values per free "
                        f"parameter and the defaults (default {DEFAULT_WITNESS_GRID})")


def reach_options(args) -> dict:
    """Keyword options of :func:`verify.reach.reach` from the parsed arguments."""
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise UsageError(f"--timeout must be a positive number of seconds, got {args.timeout:g}")
    for name in ("depth", "loops", "self_loops", "samples", "proof_depth", "witness_grid"):
        if getattr(args, name) < 0:
            raise UsageError(f"--{name.replace('_', '-')} must be at least 0")
    return {"depth": args.depth, "loops": args.loops, "self_loops": args.self_loops,
            "timeout": args.timeout, "samples": args.samples, "proof_depth": args.proof_depth,
            "witness_grid": args.witness_grid}


def add_arguments(parser) -> None:
    add_model_argument(parser)
    add_init_argument(parser)
    parser.add_argument("--free", action="append", default=[], metavar="NAME=LO:HI",
                        help="widen a parameter to an interval; bounds may be expressions "
                             "of the parameters, e.g. dtheta0=-pi/N:pi/N (repeatable)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="parameter value (repeatable)")
    add_reach_arguments(parser)
    parser.add_argument("--target", action="append", default=[], metavar="MODE",
                        help="a mode where paths end (repeatable; default: the terminal "
                             "modes)")
    parser.add_argument("--json", action="store_true", help="print JSON (key sequences)")


def _jump_line(j) -> str:
    return f"      {float(j.t):>14.9g}  {j.edge:<8} {j.source} -> {j.target}"


def format_result(result: ReachResult, *, seconds: float | None = None) -> str:
    """The readable listing of a reachability result."""
    c = result.counts
    name = result.model + (f":{result.variant}" if result.variant else "")
    took = f" in {seconds:.1f} s" if seconds is not None else ""
    s = result.settings
    lines = [f"hybrid reach {name}: {c['graph']} graph paths (depth {s['depth']}, loops "
             f"{s['loops']}): {c['feasible']} feasible, {c['infeasible']} infeasible, "
             f"{c['unknown']} unknown{took} ({result.queries} solver queries)"]
    if not c["graph"]:
        lines.append(f"no path of at most {s['depth']} transitions leads from the initial mode "
                     f"to {', '.join(s.get('targets', [])) or 'a terminal mode'} (self-loops "
                     "do not make a path)")
    if s["free"]:
        lines.append("free: " + ", ".join(f"{k} in [{lo:.6g}, {hi:.6g}]"
                                           for k, (lo, hi) in s["free"].items()))
    for seq in result.sequences:
        if seq.status != "feasible":
            continue
        w = seq.witness
        lines.append(f"FEASIBLE  {' -> '.join(seq.modes)}")
        params = ", ".join(f"{k} = {float(v):.9g}" for k, v in w.parameters.items())
        lines.append(f"    witness{' (' + params + ')' if params else ''}: "
                     f"{len(w.jumps)} jumps")
        lines += [_jump_line(j) for j in w.jumps]
    refuted = result.refuted()
    lines.append(f"refuted prefixes ({len(refuted)}): no run takes them from the initial set")
    lines += [f"    {' '.join(p)}" for p in refuted[:20]]
    if len(refuted) > 20:
        lines.append(f"    ... {len(refuted) - 20} more (--json lists them)")
    reasons = Counter(q.reason for q in result.sequences if q.status == "unknown")
    if reasons:
        lines.append("unknown:")
        lines += [f"    {n:>6}  {r}" for r, n in reasons.most_common()]
    lines.append("encoding (approximations):")
    lines += [f"    - {a}" for a in result.approximations]
    return "\n".join(lines)


def _targets(H, names: list[str]) -> tuple[str, ...] | None:
    """The modes paths end in: ``--target`` (known modes), else the terminal modes; a
    model without either is refused, saying so (never zero paths and exit 0)."""
    for name in names:
        H.mode(name)  # raises naming the known modes
    if names:
        return tuple(dict.fromkeys(names))
    if any(m.terminal for m in H.modes):
        return None
    spec = ""
    if H.specification:
        regions = "; ".join(f"{pretty(r.condition)} in {r.mode or 'any mode'}"
                            for r in H.specification.forbidden[:3])
        more = len(H.specification.forbidden) - 3
        spec = (f"; its forbidden set ({regions}{f'; {more} more' if more > 0 else ''}) "
                "is a set of states, not a target of reach")
    raise UsageError(f"model '{H.name}' has no terminal mode, so no mode sequence ends: name "
                     f"the modes to reach with --target MODE{spec}")


def run(args) -> int:
    H = load(args.model, init=args.init, cfg=args.cfg)
    options = reach_options(args)
    values = apply_assignments(H, args.set)
    if args.set:
        H = H.with_parameters({k: v for k, v in values.items()
                               if v != H.parameter_values[k]})
    free = parse_free(H, args.free, values)
    targets = _targets(H, args.target)
    start = time.perf_counter()
    result = reach(H, free=free, targets=targets, **options)
    seconds = time.perf_counter() - start
    if args.json:
        print_json(result.to_dict())
    else:
        print(format_result(result, seconds=seconds))
    return 0
