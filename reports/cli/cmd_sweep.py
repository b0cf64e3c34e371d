"""``hybrid sweep MODEL --grid NAME=START:STOP:COUNT ...``: many runs, streamed to JSONL.

``--sample NAME=uniform:LO:HI|normal:MU:SIGMA ... --runs N [--seed S]`` draws the points
instead (a Monte-Carlo study, :mod:`hybrid.sampling`); ``--fields metrics`` writes only the
point, status and metrics of each run (``hybrid summary FILE`` gives the distributions).
With ``--out FILE`` each run is appended to FILE as it completes and a summary is
printed, and nothing is kept in memory unless ``--plot`` draws from the runs; without it
the JSON lines are printed in run order.
``--resume`` skips the runs already in FILE. Work runs on a local process pool
(``--workers N``) or a Dask cluster (``--dask ADDRESS``, or ``--dask local`` for a
LocalCluster on this machine).
"""
from __future__ import annotations

import contextlib
import sys
import time

from hybrid.grid import apply_assignments, parse_grid
from hybrid.sweeps import ENGINES, dask_executor, sweep

from .cmd_simulate import plot_format
from .common import UsageError, add_init_argument, add_model_argument, load, write_atomic


def add_arguments(parser) -> None:
    add_model_argument(parser)
    add_init_argument(parser)
    parser.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                        help="a swept parameter; bounds may be expressions of the parameters "
                             "(repeatable: the grid is the product, first axis slowest)")
    parser.add_argument("--sample", action="append", default=[],
                        metavar="NAME=uniform:LO:HI|normal:MU:SIGMA",
                        help="a Monte-Carlo parameter instead of a grid (repeatable; bounds "
                             "may be expressions of the parameters); needs --runs")
    parser.add_argument("--runs", type=int, metavar="N", help="number of --sample runs")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="seed of the --sample draws (run i uses default_rng([S, i]); "
                             "default 0)")
    parser.add_argument("--fields", choices=("all", "metrics"), default="all",
                        help="what each line holds: the whole trace (default) or only the "
                             "point, status and metrics (a million runs stay a few hundred MB)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="parameter value common to all runs (repeatable)")
    parser.add_argument("--out", metavar="FILE.jsonl", help="stream one JSON line per run here")
    parser.add_argument("--resume", action="store_true",
                        help="continue the journal --out: skip the runs already in it (it "
                             "must be this sweep's: same model, parameters, engine, horizon "
                             "and points)")
    parser.add_argument("--force", action="store_true",
                        help="overwrite an existing --out file (refused otherwise)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes (default: CPU count; 1 = in this process)")
    parser.add_argument("--dask", metavar="ADDRESS|local",
                        help="run on a Dask cluster (scheduler address, or 'local')")
    parser.add_argument("--engine", choices=ENGINES, default="exact",
                        help="exact: batches of runs as arrays (default); exact-scalar: the "
                             "same engine one run at a time (same lines); numeric: solve_ivp")
    parser.add_argument("--t-end", type=float, default=100.0, metavar="T")
    parser.add_argument("--max-events", type=int, default=10_000, metavar="N")
    parser.add_argument("--plot", metavar="FILE", help="draw --metric against the first "
                        "grid axis (.svg or .png)")
    parser.add_argument("--metric", metavar="NAME", help="metric to plot (default: the "
                        "model's first)")
    parser.add_argument("--x", metavar="NAME", help="parameter on the plot's horizontal axis "
                        "(default: the first grid axis)")
    parser.add_argument("--batch-size", type=int, metavar="N", help="runs per task")
    progress = parser.add_mutually_exclusive_group()
    progress.add_argument("--progress", dest="progress", action="store_true", default=None,
                          help="show a progress bar (default: on a terminal)")
    progress.add_argument("--no-progress", dest="progress", action="store_false")


def _points(args, H, values):
    if args.grid and args.sample:
        raise UsageError("give --grid or --sample, not both")
    if args.sample:
        if args.runs is None:
            raise UsageError("--sample needs --runs N")
        from hybrid.sampling import parse_samples
        return parse_samples(H, args.sample, runs=args.runs, seed=args.seed, values=values)
    if args.runs is not None:
        raise UsageError("--runs counts --sample runs; a --grid has its own count")
    if not args.grid:
        raise UsageError("give --grid NAME=START:STOP:COUNT or --sample NAME=...")
    return parse_grid(H, args.grid, values)


def _check(args, H, grid) -> tuple[str | None, str | None, str | None]:
    fmt = plot_format(args.plot)
    if args.resume and not args.out:
        raise UsageError("--resume needs --out FILE")
    if args.resume and args.force:
        raise UsageError("--resume continues the --out file and --force overwrites it: "
                         "give one of them")
    if args.workers is not None and args.workers < 1:
        raise UsageError("--workers must be at least 1")
    if args.batch_size is not None and args.batch_size < 1:
        raise UsageError("--batch-size must be at least 1")
    metric = args.metric
    if metric is None and fmt is not None:
        if not H.metrics:
            raise UsageError(f"model '{H.name}' declares no metric to plot")
        metric = next(iter(H.metrics))
    if metric is not None and metric not in H.metrics:
        raise UsageError(f"unknown metric {metric!r} (known: {', '.join(H.metrics) or 'none'})")
    x = args.x or grid.names[0]
    if x not in grid.names:
        raise UsageError(f"--x {x!r} is not a swept parameter (swept: {', '.join(grid.names)})")
    if fmt is not None and args.fields == "metrics" and args.out:
        raise UsageError("--plot draws from the runs in memory; with --fields metrics draw "
                         "from the file: hybrid summary FILE --plot ...")
    return fmt, metric, x


def run(args) -> int:
    H = load(args.model, init=args.init, cfg=args.cfg)
    values = apply_assignments(H, args.set)
    grid = _points(args, H, values)
    fmt, metric, x = _check(args, H, grid)
    base = {k: v for k, v in values.items() if k not in grid.names}
    start = time.perf_counter()
    with (dask_executor(args.dask, workers=args.workers or 2) if args.dask
          else contextlib.nullcontext(None)) as executor:
        model = args.model if args.init is None and args.cfg is None else H
        result = sweep(model, grid, base=base, out=args.out, resume=args.resume,
                       executor=executor, workers=args.workers, engine=args.engine,
                       t_end=args.t_end, max_events=args.max_events, progress=args.progress,
                       batch_size=args.batch_size, force=args.force,
                       fields=args.fields, keep=not args.out or fmt is not None)
    elapsed = time.perf_counter() - start
    if fmt is not None:
        from reports.figures import figure_bytes, plot_sweep
        write_atomic(args.plot, figure_bytes(plot_sweep(result, x=x, metric=metric), fmt))
    statuses = ", ".join(f"{n} {s}" for s, n in result.statuses().items())
    counted = "" if result.runs or not result.resumed else \
        " (statuses of the runs computed now)"
    if not statuses:
        statuses, counted = "nothing left to compute", ""
    summary = (f"{len(result)} runs ({result.computed} computed, {result.resumed} resumed) "
               f"in {elapsed:.2f} s: {statuses}{counted}")
    if args.out:
        print(f"{summary}; results in {args.out}")
    else:
        import json
        for row in result.runs:
            sys.stdout.write(json.dumps(row, ensure_ascii=False, allow_nan=False,
                                        separators=(",", ":")) + "\n")
        print(summary, file=sys.stderr)
    return 0
