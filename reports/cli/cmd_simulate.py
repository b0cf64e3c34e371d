"""``hybrid simulate MODEL``: one run, as an event table, JSON or a figure.

Exit status 0 for any completed run (whatever its status), 1 when the run ended with
status ``error``, 2 for unusable input.
"""
from __future__ import annotations

from hybrid.engines import ENGINES
from hybrid.grid import apply_assignments, evaluate_value
from hybrid.policies import parse_policy
from hybrid.simulation import simulate
from hybrid.trace import Trace

from .common import (UsageError, add_init_argument, add_model_argument,
                     load, print_json, write_atomic)


def add_arguments(parser) -> None:
    add_model_argument(parser)
    add_init_argument(parser)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="parameter value, an expression of the parameters (repeatable)")
    parser.add_argument("--input", action="append", default=[],
                        metavar="NAME=VALUE|random:SEED[:PERIOD]",
                        help="the value an input (an uncontrolled variable) holds in the "
                             "run: a number in its range, or one drawn uniformly from the "
                             "range with the seed; with PERIOD a new level is drawn every "
                             "PERIOD seconds (a piecewise-constant signal) (repeatable; "
                             "default: the model's value)")
    parser.add_argument("--engine", choices=sorted(ENGINES), default="exact")
    parser.add_argument("--policy", default="urgent", metavar="urgent|latest|random:SEED",
                        help="when the run takes a may-transition (an edge that is not "
                             "urgent, SpaceEx's default): at the first instant its guard "
                             "holds (urgent, the default), as late as the invariant allows "
                             "(latest), or at an instant drawn from the seed (random:SEED)")
    parser.add_argument("--t-end", type=float, default=100.0, metavar="T",
                        help="horizon (default 100)")
    parser.add_argument("--max-events", type=int, default=10_000, metavar="N")
    parser.add_argument("--initial", action="append", default=[], metavar="VAR=VALUE",
                        help="initial value of a state variable (repeatable)")
    parser.add_argument("--mode", help="initial mode (default: the model's)")
    parser.add_argument("--json", action="store_true", help="print the trace as JSON")
    parser.add_argument("--plot", metavar="FILE", help="draw the trajectories (.svg or .png)")
    parser.add_argument("--vars", metavar="NAME,...",
                        help="variables to draw with --plot (default: all), e.g. the paper's "
                        "Fig. 12: v_slv,x_slv,omega_syn,omega_gr,omega_slv")


def plot_format(path: str | None) -> str | None:
    """The figure format of ``--plot FILE`` (checked before any work is done)."""
    if path is None:
        return None
    from reports.figures import format_of
    try:
        return format_of(path)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def initial_values(H, texts, values) -> dict[str, float]:
    out = {}
    for text in texts:
        name, sep, rhs = text.partition("=")
        name = name.strip()
        if not sep or not rhs.strip():
            raise UsageError(f"--initial {text!r}: expected VAR=VALUE")
        H.variable(name)
        out[name] = float(evaluate_value(H, rhs.strip(), values, what=f"initial {name}"))
    return out


def input_options(H, texts) -> tuple[dict[str, float], list]:
    """``--input NAME=VALUE|random:SEED|random:SEED:PERIOD``: the constant value of each
    input named, and the piecewise-constant signals (:mod:`hybrid.signals`)."""
    import math
    from hybrid.signals import parse_signal
    values, signals = {}, []
    for text in texts:
        name, sep, rhs = (part.strip() for part in text.partition("="))
        if not sep or not rhs:
            raise UsageError(f"--input {text!r}: expected NAME=VALUE or NAME=random:SEED")
        p = H.parameter(name)
        if not p.is_input:
            inputs = ", ".join(q.name for q in H.parameters if q.is_input) or "none"
            raise UsageError(f"--input {name}: {name!r} is a parameter, not an input (inputs: "
                             f"{inputs}); set parameters with --set")
        lo, hi = p.input_range
        if rhs.count(":") == 2:
            signals.append(parse_signal(name, rhs, p.input_range))
        elif rhs.startswith("random:"):
            seed = rhs.removeprefix("random:")
            if not seed.isdigit():
                raise UsageError(f"--input {text!r}: the seed must be a whole number")
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise UsageError(f"--input {name}: its range [{lo:g}, {hi:g}] is unbounded; "
                                 "give a value")
            import numpy as np
            values[name] = float(np.random.default_rng([int(seed)]).uniform(lo, hi))
        else:
            try:
                value = float(rhs)
            except ValueError:
                raise UsageError(f"--input {text!r}: expected a number or "
                                 "random:SEED") from None
            if not lo <= value <= hi:
                raise UsageError(f"--input {name}={rhs}: outside the input's range "
                                 f"[{lo:g}, {hi:g}]")
            values[name] = value
    names = [s.name for s in signals]
    if len(set(names)) < len(names):
        raise UsageError("--input: one signal per input")
    return values, signals


def format_trace(trace: Trace) -> str:
    """The event table, mode sequence and metrics as text."""
    lines = [f"{trace.model}: {trace.status} at t = {trace.t_end:.9g} ({trace.engine} engine)",
             f"  {trace.message}"]
    if trace.numeric_modes and trace.engine != "numeric":
        lines.append(f"  integrated numerically: {', '.join(trace.numeric_modes)}")
    if trace.inputs:
        names = sorted({name for _, name, _ in trace.inputs})
        lines.append(f"  input signals: {', '.join(names)} changed level "
                     f"{len(trace.inputs)} times")
    if trace.policy:
        lines.append(f"  the model leaves choices open (may-transitions or nondeterministic "
                     f"resets): {trace.choices} made in {len(trace.events)} events, by the "
                     f"policy {trace.policy}")
    lines.append("")
    if trace.events:
        w_edge = max(4, *(len(e.edge) for e in trace.events))
        w_move = max(10, *(len(e.source) + len(e.target) + 4 for e in trace.events))
        lines.append(f"  {'#':>4}  {'t':>16}  {'edge':<{w_edge}}  {'transition':<{w_move}}"
                     "  impulse")
        for i, e in enumerate(trace.events, 1):
            move = f"{e.source} -> {e.target}"
            imp = "" if e.impulse is None else f"{e.impulse:.6g}"
            lines.append(f"  {i:>4}  {e.t:>16.10g}  {e.edge:<{w_edge}}  {move:<{w_move}}  {imp}")
    else:
        lines.append("  no events")
    lines.append("")
    lines.append("modes: " + " -> ".join(
        m if trace.labels.get(m, m) == m else f"{m} ({trace.labels[m]})" for m in trace.modes))
    if trace.metrics:
        lines.append("metrics:")
        width = max(len(k) for k in trace.metrics)
        for name, value in trace.metrics.items():
            text = f"{value:.9g}" if isinstance(value, float) else str(value)
            lines.append(f"  {name:<{width}}  {text}")
    return "\n".join(lines)


def run(args) -> int:
    fmt = plot_format(args.plot)
    policy = parse_policy(args.policy)
    H = load(args.model, init=args.init, cfg=args.cfg)
    variables = None
    if args.vars:
        variables = [v.strip() for v in args.vars.split(",") if v.strip()]
        for name in variables:
            H.variable(name)  # unknown name: ModelError naming the known ones (exit 2)
    values = apply_assignments(H, args.set)
    constants, signals = input_options(H, args.input)
    values.update(constants)
    initial = initial_values(H, args.initial, values)
    for s in signals:
        values.pop(s.name, None)
    trace = simulate(H, parameters=values, t_end=args.t_end, engine=args.engine,
                     max_events=args.max_events, initial=initial or None, mode=args.mode,
                     policy=policy, signals=signals)
    if fmt is not None:
        from reports.figures import figure_bytes, plot_trace
        write_atomic(args.plot, figure_bytes(plot_trace(trace, variables=variables), fmt))
    if args.json:
        print_json(trace.to_json())
    else:
        print(format_trace(trace))
    return 1 if trace.status == "error" else 0
