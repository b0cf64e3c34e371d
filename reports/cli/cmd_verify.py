"""``hybrid verify MODEL``: can a run from the initial set reach the forbidden set?

Builds flowpipes from the initial set (``--init NAME=LO:HI``, else the model's or the
.cfg's initial set) and decides the forbidden set (``--forbidden EXPR``, else the model's
or the .cfg's): ``safe`` (a proof), ``unsafe`` (a run from the initial set that enters it,
replayed by both engines) or ``unknown``. Prints the verdict, the bounds of the reach set
and, for ``unsafe``, the run; ``--json`` prints
:meth:`verify.reachsets.SafetyResult.to_json`; ``--plot FILE --vars X,Y`` draws the 2-D
projection of the flowpipe with simulated runs over it. Exit status 0 safe, 1 unsafe,
2 unusable input, 3 unknown.
"""
from __future__ import annotations

import math

from hybrid.grid import apply_assignments, evaluate_value

from .common import UsageError, add_model_argument, load, print_json

__all__ = ["add_arguments", "run", "format_result", "parse_init", "EXIT_STATUS"]

EXIT_STATUS = {"safe": 0, "unsafe": 1, "unknown": 3}
"""The exit status of each verdict (2 is unusable input)."""


def add_arguments(parser) -> None:
    from verify.reachsets.verdict import (DEFAULT_FALSIFY, DEFAULT_HORIZON,
                                          DEFAULT_MAX_SETS)
    add_model_argument(parser)
    parser.add_argument("--cfg", metavar="FILE", default=None,
                        help="configuration of a SpaceEx .xml model (its initially and "
                             "forbidden; default: the .cfg beside the model)")
    parser.add_argument("--init", action="append", default=[], metavar="NAME=LO:HI",
                        help="an interval (or NAME=VALUE) of a state variable or a "
                             "parameter; bounds may be expressions of the parameters "
                             "(repeatable; replaces the model's initial set)")
    parser.add_argument("--forbidden", metavar="EXPR", default=None,
                        help="the forbidden set over the variables, the parameters, t and "
                             "loc(), e.g. \"loc() == free & t >= 0.2 | I >= 20\" "
                             "(default: the model's)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="parameter value (repeatable)")
    parser.add_argument("--horizon", type=float, default=None, metavar="T",
                        help=f"how far in time the flowpipes go (default {DEFAULT_HORIZON:g})")
    parser.add_argument("--max-jumps", type=int, default=400, metavar="N",
                        help="most transitions of a run (default 400)")
    parser.add_argument("--semantics", choices=("urgent", "may"), default=None,
                        help="urgent: an edge fires as soon as its guard holds (the "
                             "simulator's reading); may: whenever its guard holds (SpaceEx's "
                             "reading; Taylor steps, zonotope jump sets first; a proof holds "
                             "for urgent too). Default: may when the model has may-transitions, "
                             "else urgent")
    parser.add_argument("--max-sets", type=int, default=DEFAULT_MAX_SETS, metavar="N",
                        help="boxes of the initial set that may get a flowpipe of their own "
                             f"when refining (default {DEFAULT_MAX_SETS})")
    parser.add_argument("--falsify", type=int, default=DEFAULT_FALSIFY, metavar="N",
                        help="initial points simulated when safety is not proved (default "
                             f"{DEFAULT_FALSIFY})")
    parser.add_argument("--workers", type=int, default=1, metavar="N",
                        help="processes that simulate the falsification's initial points "
                             "(default 1; the answer does not depend on it)")
    parser.add_argument("--constant-inputs", action="store_true",
                        help="hold each of the model's inputs constant along a run "
                             "(default: an input may change at any instant within its "
                             "range, SpaceEx's reading)")
    parser.add_argument("--json", action="store_true", help="print JSON (key verdict)")
    parser.add_argument("--plot", metavar="FILE", default=None,
                        help="draw the flowpipe's 2-D projection (.png or .svg)")
    parser.add_argument("--vars", metavar="X,Y", default=None,
                        help="the two variables of --plot (t may be one of them)")


def parse_init(H, texts, values) -> dict[str, tuple[float, float]]:
    """``NAME=LO:HI`` or ``NAME=VALUE`` texts -> name -> (low, high).

    >>> from hybrid.registry import load_model
    >>> H = load_model("gearbox")
    >>> parse_init(H, ["px=-0.0168:-0.0166", "Fs=70"], H.parameter_values)
    {'px': (-0.0168, -0.0166), 'Fs': (70.0, 70.0)}
    """
    out: dict[str, tuple[float, float]] = {}
    known = {v.name for v in H.variables} | {p.name for p in H.parameters}
    for text in texts:
        name, sep, rest = text.partition("=")
        name = name.strip()
        parts = rest.split(":")
        if not sep or not name or len(parts) not in (1, 2):
            raise UsageError(f"--init {text!r}: expected NAME=LO:HI or NAME=VALUE")
        if name not in known:
            raise UsageError(f"--init {text!r}: no variable or parameter {name!r} in model "
                             f"'{H.name}' (variables: {', '.join(v.name for v in H.variables)})")
        if name in out:
            raise UsageError(f"--init {text!r}: {name!r} is given twice")
        bounds = [float(evaluate_value(H, p.strip(), values, what=f"bound of {name}"))
                  for p in parts]
        lo, hi = bounds[0], bounds[-1]
        if lo > hi:
            raise UsageError(f"--init {text!r}: the low bound is above the high one")
        out[name] = (lo, hi)
    return out


def format_result(result, H=None) -> str:
    """The readable verdict."""
    lines = [f"hybrid verify {result.model}: {result.verdict.upper()} in "
             f"{result.seconds:.2f} s ({result.boxes} box(es), {len(result.pipe)} segments, "
             f"{result.pipe.pieces} sets)"]
    if result.undecided:
        limits = "; the flowpipe is not complete (some runs could not be followed)"
    elif result.up_to:
        limits = (f"; runs reach the limit of {' and '.join(result.up_to)}: the proof is up "
                  "to there")
    else:
        limits = "; every run ends in a terminal mode"
    lines.append(f"horizon {result.horizon:g}, at most {result.max_jumps} jumps, "
                 f"{result.semantics} transitions{limits}")
    inputs = sorted({n for s in result.starts for n in s.varying})
    if inputs:
        lines.append(f"inputs that may change at any instant within their range: "
                     f"{', '.join(inputs)}")
    lines.append("forbidden: " + " | ".join(
        f"{'loc() == ' + r.mode + ' & ' if r.mode else ''}{r.condition}"
        for r in result.regions))
    if len(result.pipe):
        lines.append("bounds of the reach set:")
        lines += [f"    {name:<10} [{lo:.9g}, {hi:.9g}]"
                  for name, (lo, hi) in result.bounds().items()]
        for mode, info in result.pipe.mode_bounds().items():
            lo, hi = info["t"]
            lines.append(f"  in {mode}: t in [{lo:.9g}, {hi:.9g}]")
    ce = result.counterexample
    if ce:
        hit = ce["hit"]
        lines.append(f"counterexample: from {ce['mode']} with "
                     + ", ".join(f"{k} = {v:.9g}" for k, v in ce["initial"].items())
                     + (" (" + ", ".join(f"{k} = {v:.9g}" for k, v in ce["parameters"].items())
                        + ")" if ce["parameters"] else ""))
        lines += [f"    {e['t']:>14.9g}  {e['edge']}: {e['source']} -> {e['target']}"
                  for e in ce["events"]]
        lines.append(f"    enters the forbidden set at t = {hit['t']:.9g} in {hit['mode']} "
                     f"(replayed: " + ", ".join(
                         f"{k} at t = {v['t']:.9g}" for k, v in ce["replays"].items()) + ")")
    if result.verdict == "unknown":
        for m in result.meets[:5]:
            lo, hi = m["t"]
            lines.append(f"    meets {m['region']['condition']} in {m['mode']} at t in "
                         f"[{lo:.6g}, {hi:.6g}]")
        lines += [f"    undecided: {r}" for r in result.undecided[:5]]
    lines += [f"tried: {t}" for t in result.tried]
    return "\n".join(lines)


def run(args) -> int:
    from verify.reachsets import parse_forbidden, verify_safety
    H = load(args.model, cfg=args.cfg) if args.cfg else load(args.model)
    values = apply_assignments(H, args.set)
    if args.set:
        H = H.with_parameters({k: v for k, v in values.items()
                               if v != H.parameter_values[k]})
    init = parse_init(H, args.init, values) or None
    forbidden = None
    if args.forbidden is not None:
        names = dict(H.names)
        if "t" not in names:
            import sympy as sp
            names["t"] = sp.Symbol("t", real=True)
        forbidden = parse_forbidden(args.forbidden, names, [m.id for m in H.modes])
    if args.horizon is not None and not (math.isfinite(args.horizon) and args.horizon > 0):
        raise UsageError(f"--horizon must be a positive number, got {args.horizon:g}")
    plot_vars = _plot_vars(H, args)
    result = verify_safety(H, init=init, forbidden=forbidden, horizon=args.horizon,
                           max_jumps=args.max_jumps, semantics=args.semantics,
                           max_sets=args.max_sets, falsify=args.falsify,
                           constant_inputs=args.constant_inputs, workers=args.workers)
    if args.plot:
        from reports.reachset_figures import flowpipe_figure
        flowpipe_figure(H, result, plot_vars, args.plot)
    if args.json:
        print_json(result.to_json())
    else:
        print(format_result(result))
    return EXIT_STATUS[result.verdict]


def _plot_vars(H, args) -> tuple[str, str] | None:
    if args.plot is None:
        if args.vars is not None:
            raise UsageError("--vars needs --plot FILE")
        return None
    if not args.plot.lower().endswith((".png", ".svg")):
        raise UsageError(f"--plot {args.plot!r}: the file must end in .png or .svg")
    names = [v.name for v in H.variables]
    if args.vars is None:
        return (names[0], names[1]) if len(names) > 1 else ("t", names[0])
    parts = [p.strip() for p in args.vars.split(",")]
    if len(parts) != 2:
        raise UsageError(f"--vars {args.vars!r}: expected X,Y")
    for p in parts:
        if p not in names and p != "t":
            raise UsageError(f"--vars: no variable {p!r} in model '{H.name}' "
                             f"(variables: {', '.join(names)})")
    return parts[0], parts[1]
