"""``hybrid crosscheck MODEL --grid ...``: simulation and symbolic analysis checked together.

Without ``--grid`` the model's first declared analysis gives the grid. Exit status 0 when
there is no contradiction and no engine disagreement, 1 when there is one, 2 for unusable
input. ``--json`` prints :meth:`verify.crosscheck.CrosscheckResult.to_dict`.
"""
from __future__ import annotations

import contextlib
import time

from hybrid.grid import apply_assignments, grid_from_mapping, parse_grid
from hybrid.sweeps import dask_executor
from verify.crosscheck import DENSE_SAMPLES, CrosscheckResult, crosscheck
from verify.validated import DEFAULT_MAX_BOXES, CellOptions, ProofOptions
from verify.validated.cells import DEFAULT_CELLS

from .cmd_reach import add_reach_arguments, reach_options
from .common import UsageError, add_init_argument, add_model_argument, load, print_json

__all__ = ["add_arguments", "run", "format_result"]


def add_arguments(parser) -> None:
    add_model_argument(parser)
    add_init_argument(parser)
    parser.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                        help="a swept parameter (repeatable; default: the model's first "
                             "declared analysis)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="parameter value common to all runs (repeatable)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes (default: CPU count; 1 = in this process)")
    parser.add_argument("--compare", type=int, metavar="N",
                        help="runs the numeric engine reruns, evenly spread (default: all)")
    parser.add_argument("--dense", type=int, default=DENSE_SAMPLES, metavar="N",
                        help=f"invariant samples per dwell (default {DENSE_SAMPLES})")
    parser.add_argument("--t-end", type=float, default=100.0, metavar="T")
    add_reach_arguments(parser)
    parser.add_argument("--prove", action="store_true",
                        help="also run validated runs over the grid's box: proofs that the "
                             "edges no box fires are unreachable from the initial set")
    parser.add_argument("--max-boxes", type=int, default=DEFAULT_MAX_BOXES, metavar="N",
                        help=f"most boxes of the validated runs (default {DEFAULT_MAX_BOXES})")
    parser.add_argument("--prove-until", action="append", default=[], metavar="MODE",
                        help="with --prove: stop the validated runs where they first enter "
                             "MODE (repeatable); the edges no box fires are then proved "
                             "not to fire before it, not unreachable")
    parser.add_argument("--journal", metavar="FILE",
                        help="with --prove: explore the initial set cell by cell and write "
                             "one JSON line per finished cell to FILE (see --resume)")
    parser.add_argument("--cells", type=int, metavar="N",
                        help=f"with --journal: cells along each free parameter (default "
                             f"{DEFAULT_CELLS}); --max-boxes is then per cell")
    parser.add_argument("--resume", action="store_true",
                        help="with --journal: keep the cells already in FILE, run the rest")
    parser.add_argument("--force", action="store_true",
                        help="with --journal: overwrite an existing FILE (refused otherwise)")
    parser.add_argument("--dask", metavar="ADDRESS|local",
                        help="with --journal: run the cells on a Dask cluster (scheduler "
                             "address, or 'local')")
    parser.add_argument("--json", action="store_true", help="print JSON")
    progress = parser.add_mutually_exclusive_group()
    progress.add_argument("--progress", dest="progress", action="store_true", default=None,
                          help="show progress bars (default: on a terminal)")
    progress.add_argument("--no-progress", dest="progress", action="store_false")


def _grid(H, args, values):
    if args.grid:
        return parse_grid(H, args.grid, values)
    if not H.analyses:
        raise UsageError(f"model '{H.name}' declares no analysis: give --grid "
                         "NAME=START:STOP:COUNT")
    return grid_from_mapping(H, H.analyses[0].grid, values)


def format_result(r: CrosscheckResult, *, seconds: float | None = None) -> str:
    """The readable summary of a cross-check."""
    name = r.model + (f":{r.variant}" if r.variant else "")
    took = f" in {seconds:.1f} s" if seconds is not None else ""
    statuses = ", ".join(f"{n} {s}" for s, n in r.statuses.items())
    lines = [f"hybrid crosscheck {name}: {'ok' if r.ok else 'FAILED'} ({r.runs} runs{took}: "
             f"{statuses})",
             f"contradictions: {len(r.contradictions)}"]
    for c in r.contradictions[:10]:
        lines.append(f"    {c['kind']}: run {c['run']} {c['point']}: {c['message']}")
    lines.append(f"engine disagreements: {len(r.engine_disagreements)} of "
                 f"{r.engines_compared} runs compared")
    for d in r.engine_disagreements[:10]:
        lines.append(f"    run {d['run']} {d['point']}: {d['reason']}")
    counts = r.reach.counts
    lines.append(f"reach: {counts['graph']} graph paths, {counts['feasible']} feasible, "
                 f"{counts['infeasible']} infeasible, {counts['unknown']} unknown")
    lines.append(f"simulated sequences: {len(r.simulated_sequences)} "
                 f"({r.beyond_bounds} runs beyond the reach bounds)")
    for s in r.simulated_sequences:
        lines.append(f"    {s['runs']:>6} runs  {s['status']:<10} {' -> '.join(s['modes'])}")
    lines.append(f"witnesses replayed: {len(r.confirmed_witnesses)} confirmed, "
                 f"{len(r.feasible_not_simulated)} not followed by the simulator")
    for w in r.feasible_not_simulated:
        lines.append(f"    {' '.join(w['edges'])}: {w['reason']}")
    v = r.validated
    if r.settings.get("prove_skipped"):
        lines.append(r.settings["prove_skipped"])
    if v is not None:
        until = v.stop_at
        cells = (f" in {v.cells.total} cells ({v.cells.resumed} read from "
                 f"{v.cells.journal})") if v.cells is not None else ""
        lines.append(f"validated runs: {len(v.boxes)} boxes{cells}, "
                     f"{'complete' if v.complete else 'incomplete'} "
                     f"({100 * (1 - v.volume(decided=False)):.2f}% of the initial set decided), "
                     f"{len(v.fired)} edges can fire, {len(v.never_fired)} proved "
                     + (f"not to fire before {' or '.join(until)}" if until else
                        "unreachable"))
    p = r.coverage.percent()
    lines.append(f"coverage: modes {p['modes']}%, edges {p['edges']}%, conditions "
                 f"{p['conditions']}%, decisions {p['decisions']}%")
    for e in r.coverage.unexercised:
        x = r.coverage.explanations.get(e, {})
        lines.append(f"    {e:<10} {x.get('kind', '')}: {x.get('message', '')}")
    return "\n".join(lines)


def run(args) -> int:
    if args.workers is not None and args.workers < 1:
        raise UsageError("--workers must be at least 1")
    if args.compare is not None and args.compare < 0:
        raise UsageError("--compare must be at least 0")
    if args.dense < 0:
        raise UsageError("--dense must be at least 0")
    if args.max_boxes < 1:
        raise UsageError("--max-boxes must be at least 1")
    if args.prove_until and not args.prove:
        raise UsageError("--prove-until needs --prove")
    if args.journal is not None and not args.prove:
        raise UsageError("--journal needs --prove")
    for flag, value in (("--cells", args.cells), ("--resume", args.resume or None),
                        ("--force", args.force or None), ("--dask", args.dask)):
        if value is not None and args.journal is None:
            raise UsageError(f"{flag} needs --journal")
    if args.cells is not None and args.cells < 1:
        raise UsageError("--cells must be at least 1")
    options = reach_options(args)
    H = load(args.model, init=args.init, cfg=args.cfg)
    for mode_id in args.prove_until:
        if mode_id not in {m.id for m in H.modes}:
            raise UsageError(f"--prove-until: no mode '{mode_id}' in model '{H.name}'")
    values = apply_assignments(H, args.set)
    grid = _grid(H, args, values)
    base = {k: v for k, v in values.items()
            if k not in grid.names and v != H.parameter_values[k]}
    start = time.perf_counter()
    with (dask_executor(args.dask, workers=args.workers or 2) if args.dask
          else contextlib.nullcontext(None)) as executor:
        proof = ProofOptions(t_end=args.t_end, max_boxes=args.max_boxes,
                             stop_at=args.prove_until) if args.prove else False
        cells = CellOptions(args.cells, args.journal, args.resume, args.force) \
            if args.journal is not None else None
        result = crosscheck(H, grid=grid, base=base, compare=args.compare,
                            workers=args.workers, progress=args.progress, dense=args.dense,
                            t_end=args.t_end, reach_options=options, prove=proof,
                            cells=cells, executor=executor)
    seconds = time.perf_counter() - start
    if args.json:
        print_json(result.to_dict())
    else:
        print(format_result(result, seconds=seconds))
    return 0 if result.ok else 1
