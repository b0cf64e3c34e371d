"""``hybrid report MODEL -o DIR``: the main job, every analysis of a model in one report.

Runs the checks, the reachable mode sequences, the default simulation, the model's
declared analyses and the cross-validation, and writes ``DIR/index.html``,
``DIR/report.md`` (figures in ``DIR/figures``), ``DIR/report.json`` and
``DIR/sweep.jsonl``. DIR is written as a whole at the end: a failed run leaves nothing
(and an earlier report in DIR untouched). A step counter shows on a terminal.

Exit status 0 when the report is written (whatever its verdict), 2 for unusable input.
"""
from __future__ import annotations

import math

from hybrid.engines import ENGINES
from reports.graph_layout import ENGINES as LAYOUTS
from reports.data import DEFAULT_COMPARE
from reports.report import render_report
from verify.check import DEFAULT_TIMEOUT

from .common import UsageError, add_init_argument, add_model_argument, load, print_json

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    add_model_argument(parser)
    add_init_argument(parser)
    parser.add_argument("-o", "--out", required=True, metavar="DIR",
                        help="report directory (created, or replaced if it holds a report)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes (default: CPU count; 1 = in this process)")
    parser.add_argument("--json", action="store_true",
                        help="print the summary and the files written as JSON")
    parser.add_argument("--engine", choices=sorted(ENGINES), default="exact")
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, metavar="S",
                        help="budget per solver query of the checks, in seconds counted "
                             f"as z3 resource units (default {DEFAULT_TIMEOUT:g})")
    parser.add_argument("--depth", type=int, metavar="K", help="reach: at most K transitions")
    parser.add_argument("--loops", type=int, metavar="L", help="reach: cycle repeats per mode")
    parser.add_argument("--t-end", type=float, default=100.0, metavar="T",
                        help="horizon of every simulation (default 100)")
    parser.add_argument("--max-events", type=int, default=10_000, metavar="N")
    parser.add_argument("--layout", choices=LAYOUTS, default="auto",
                        help="mode-graph layout: Graphviz dot when installed (auto), or the "
                             "built-in layered layout")
    parser.add_argument("--compare", default=str(DEFAULT_COMPARE), metavar="N|all",
                        help="runs of the cross-check the second engine reruns, evenly "
                             f"spread (default {DEFAULT_COMPARE}; 'all' for every run)")
    parser.add_argument("--vars", metavar="NAME,...",
                        help="variables of the trajectory figure (default: all), e.g. the "
                             "paper's Fig. 12: v_slv,x_slv,omega_syn,omega_gr,omega_slv")
    progress = parser.add_mutually_exclusive_group()
    progress.add_argument("--progress", dest="progress", action="store_true", default=None,
                          help="show the step counter (default: on a terminal)")
    progress.add_argument("--no-progress", dest="progress", action="store_false")


def _check(args) -> None:
    if args.workers is not None and args.workers < 1:
        raise UsageError("--workers must be at least 1")
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        raise UsageError(f"--timeout must be a positive number of seconds, got {args.timeout:g}")
    for name in ("depth", "loops"):
        value = getattr(args, name)
        if value is not None and value < 0:
            raise UsageError(f"--{name.replace('_', '-')} must be at least 0")
    if args.max_events < 1:
        raise UsageError("--max-events must be at least 1")
    if not (math.isfinite(args.t_end) and args.t_end >= 0):
        raise UsageError(f"--t-end must be a finite number >= 0, got {args.t_end:g}")


def _compare(text: str) -> int | None:
    if text.strip().lower() == "all":
        return None
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise UsageError(f"--compare must be a number of runs >= 0 or 'all', got {text!r}")
    return value


def run(args) -> int:
    _check(args)
    compare = _compare(args.compare)
    variables = None
    if args.vars is not None:
        variables = [v.strip() for v in args.vars.split(",") if v.strip()]
        if not variables:
            raise UsageError("--vars needs at least one variable name")
    model = args.model if args.init is None and args.cfg is None else \
        load(args.model, init=args.init, cfg=args.cfg)
    result = render_report(model, args.out, workers=args.workers, progress=args.progress,
                           engine=args.engine, timeout=args.timeout, depth=args.depth,
                           loops=args.loops, t_end=args.t_end, max_events=args.max_events,
                           graph_engine=args.layout, variables=variables, compare=compare)
    if args.json:
        print_json({"out": result.out_dir, "files": list(result.files),
                    "summary": result.summary})
    else:
        s = result.summary
        total = result.timings["total"]
        print(f"hybrid report {args.model}: {s['verdict']} "
              f"({'; '.join(s['reasons']) or 'no findings'}); "
              f"written to {result.out_dir}/index.html in {total:.1f} s")
    return 0
