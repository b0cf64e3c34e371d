"""The analyses of a report: everything :func:`reports.report.render_report` shows.

:func:`collect` runs the default simulation, the well-formedness checks
(:func:`verify.check.check`), the model's declared analyses (one sweep over the union of
their grids: a point two analyses share is simulated once) and the cross-validation
(:func:`verify.crosscheck.crosscheck` over the largest analysis grid, which computes the
reachable mode sequences, :func:`verify.reach.reach`, seeded with one run of every
simulated sequence, replays their witnesses and compares the engines), and returns them
as one :class:`reports.data.ReportData`; nothing is written. The checks, the analyses'
sweep and the figures run in a forked process while the cross-check runs in this one
with its own worker pool.

Example
-------
>>> data = collect("water_tank", workers=1, progress=False)
>>> data.default_run.status, sorted(data.timings)[:2]
('zeno', ['analyses', 'checks'])
"""
from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import pickle
import sys
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import sympy as sp

from hybrid.automaton import HybridAutomaton
from hybrid.errors import OptionError
from hybrid.grid import grid_from_mapping
from hybrid.jobs import worker_model
from hybrid.options import check_integer, check_seconds
from hybrid.simulation import check_run_options, simulate
from hybrid.sweeps import sweep
from hybrid.trace import Trace
from verify.check import check
from verify.crosscheck import crosscheck
from verify.initial_set import FreeParameter
from verify.reach import reach

from .analysis_figures import case_metric, coverage_counts
from .data import AnalysisRuns, ReportData, ReportOptions
from .report_figures import report_figures

__all__ = ["collect", "check_options"]

log = logging.getLogger(__name__)


# -- progress -----------------------------------------------------------------------------
class _Steps:
    """A step counter on stderr (``[2/5] checks: 10.2 s``), silent when disabled."""

    def __init__(self, names: Sequence[str], enabled: bool):
        self.names, self.enabled = list(names), enabled
        self.timings: dict[str, float] = {}

    def say(self, name: str, text: str) -> None:
        if self.enabled:
            k = self.names.index(name) + 1
            sys.stderr.write(f"[{k}/{len(self.names)}] {name}{text}\n")
            sys.stderr.flush()

    @contextlib.contextmanager
    def step(self, name: str, note: str = "") -> Iterator[None]:
        self.say(name, f" ...{note}")
        start = time.perf_counter()
        yield
        self.done(name, time.perf_counter() - start)

    def done(self, name: str, seconds: float, note: str = "") -> None:
        self.timings[name] = seconds
        self.say(name, f": {seconds:.1f} s{note}")


# -- the second process: checks and the analyses' sweep ------------------------------------
def _analyses_sweep(H: HybridAutomaton, points: list[dict], options: ReportOptions,
                    workers: int | None) -> list[dict]:
    """The analyses' runs, one per point (the cross-check reuses those of its grid)."""
    if not points:
        return []

    def run(n: int | None) -> list[dict]:
        return list(sweep(H, points, workers=n, engine=options.engine, t_end=options.t_end,
                          max_events=options.max_events, progress=False).runs)
    try:
        return run(workers)
    except OptionError as exc:  # a model worker processes cannot load (a .py file's)
        if workers == 1:
            raise
        log.info("analyses in one process: %s", exc)
        return run(1)


def _side_work(H: HybridAutomaton, trace: Trace, rows: list[dict], analyses: list,
               options: ReportOptions, safety=None) -> dict[str, Any]:
    """What does not depend on the cross-check: the checks, the coverage and every figure
    (in this process). Returns them with their times."""
    start = time.perf_counter()
    checks = check(H, timeout=options.timeout).to_dict()
    end = time.perf_counter()
    items = tuple(AnalysisRuns(a, idx, case_metric([rows[i] for i in idx], a.metrics))
                  for a, idx in analyses)
    sources = {"default run": [trace.to_json()]}
    sources.update({it.analysis.name: [rows[i] for i in it.indices] for it in items})
    partial = ReportData(H, options, checks, None, None, trace, tuple(rows), items,
                         coverage_counts(H, sources), {}, {}, safety=safety)
    figures = report_figures(partial)
    return {"checks": checks, "rows": rows, "cases": [it.case for it in items],
            "coverage": partial.coverage,
            "figures": figures, "times": {"checks": end - start,
                                          "figures": time.perf_counter() - end}}


def _portable(exc: BaseException) -> BaseException:
    """``exc`` if it survives pickling, else a RuntimeError with its text."""
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:  # noqa: BLE001 - any pickling failure
        return RuntimeError(f"{type(exc).__name__}: {exc}")


class _Side:
    """:func:`_side_work` in a forked process beside the cross-check, or later in this one.

    The fork inherits the loaded and compiled model, so nothing but the results crosses
    the pipe; the parent has no thread, so the cross-check's own worker pool can fork too.
    """

    def __init__(self, args: tuple, fork: bool):
        self.args, self.proc = args, None
        if fork:
            ctx = multiprocessing.get_context("fork")
            self.conn, child = ctx.Pipe(duplex=False)
            self.proc = ctx.Process(target=self._child, args=(child,), daemon=True,
                                    name="hybrid-report-checks")
            self.proc.start()
            child.close()

    def _child(self, conn) -> None:
        try:
            conn.send(("ok", _side_work(*self.args)))
        except BaseException as exc:  # noqa: BLE001 - handed to the parent
            conn.send(("error", _portable(exc)))
        finally:
            conn.close()

    def result(self):
        if self.proc is None:
            return _side_work(*self.args)
        try:
            kind, value = self.conn.recv()
        except EOFError:
            raise RuntimeError("the process running the checks and the analyses died "
                               f"(exit code {self.proc.exitcode})") from None
        finally:
            self.proc.join()
        if kind == "error":
            raise value
        return value


# -- the analyses' sweep ------------------------------------------------------------------
def _analysis_points(H: HybridAutomaton) -> tuple[list[dict], list[AnalysisRuns], list[str]]:
    """The union of the declared analyses' grid points (each once) and who uses which."""
    names = list(dict.fromkeys(n for a in H.analyses for n in a.grid))
    defaults = H.parameter_values
    points: list[dict] = []
    where: dict[tuple, int] = {}
    analyses = []
    for a in H.analyses:
        indices = []
        for point in grid_from_mapping(H, a.grid):
            full = {n: point.get(n, defaults[n]) for n in names}
            key = tuple(float(full[n]) for n in names)
            if key not in where:
                where[key] = len(points)
                points.append(full)
            indices.append(where[key])
        analyses.append((a, tuple(indices)))
    return points, analyses, names


def _free_parameters(H: HybridAutomaton) -> tuple:
    """The analyses' swept ranges as free parameters of the reachability analysis."""
    ranges: dict[str, list[float]] = {}
    for a in H.analyses:
        for axis in grid_from_mapping(H, a.grid).axes:
            lo, hi = min(axis.values), max(axis.values)
            if lo < hi:
                r = ranges.setdefault(axis.name, [lo, hi])
                r[0], r[1] = min(r[0], lo), max(r[1], hi)
    return tuple(FreeParameter(name, sp.Rational(repr(float(lo))), sp.Rational(repr(float(hi))))
                 for name, (lo, hi) in ranges.items())


# -- collecting -----------------------------------------------------------------------------
def _can_fork(workers: int | None) -> bool:
    return ((workers or os.cpu_count() or 1) > 1 and threading.active_count() == 1
            and "fork" in multiprocessing.get_all_start_methods())


def collect(model: HybridAutomaton | str, *, options: ReportOptions | None = None,
            workers: int | None = None, progress: bool | None = None) -> ReportData:
    """Run every analysis of the report and return the results (nothing is written).

    The analyses' sweep runs first (``workers`` worker processes); then the cross-check
    (on the analyses' runs of its grid: the reachability analysis seeded with one run of
    every simulated sequence, the witness replays, the engine comparison) runs in this
    process while a forked process runs the checks and draws the figures.

    Parameters
    ----------
    model : HybridAutomaton or str
        The automaton, or its reference (``NAME[:VARIANT]``, a file).
    options : ReportOptions, optional
    workers : int, optional
        Worker processes (default: the CPU count; 1 runs everything in this process).
    progress : bool, optional
        Step counter on stderr (default: when stderr is a terminal).
    """
    options = options or ReportOptions()
    H = worker_model(model) if isinstance(model, str) else model
    check_options(H, options, workers)
    enabled = sys.stderr.isatty() if progress is None else bool(progress)
    names = ["default run", "analyses"] + (["reachable set"] if H.specification else []) \
        + ["cross-check", "checks"]
    steps = _Steps(names, enabled)
    unavailable: dict[str, str] = {}
    with steps.step("default run"):  # compiles the model before any process forks
        trace = simulate(H, engine=options.engine, t_end=options.t_end,
                         max_events=options.max_events)
    points, analyses, _ = _analysis_points(H)
    start = time.perf_counter()
    rows = _analyses_sweep(H, points, options, workers)
    steps.done("analyses", time.perf_counter() - start, _statuses(rows))
    safety, failed_sets = None, ()
    if H.specification:
        with steps.step("reachable set", " (flowpipes from the initial set: hybrid verify)"):
            safety, failed_sets = _reachable_set(H, options, unavailable)
    fork = _can_fork(workers)
    side = _Side((H, trace, rows, analyses, options, safety), fork)
    if fork:
        steps.say("checks", " ... and the figures, in a second process")
    with steps.step("cross-check", " (reachability, witness replays, engines; the "
                                   "analyses' runs of its grid)"):
        reach, cross, failed = _verify(H, options, workers, unavailable,
                                       _cross_runs(H, rows, analyses))
    got = side.result()
    steps.done("checks", got["times"]["checks"])
    steps.timings["figures"] = got["times"]["figures"]
    items = tuple(AnalysisRuns(a, idx, case) for (a, idx), case in zip(analyses, got["cases"]))
    return ReportData(H, options, got["checks"], reach, cross, trace, tuple(got["rows"]),
                      items, got["coverage"], unavailable, dict(steps.timings), got["figures"],
                      failed + failed_sets, safety)


def _reachable_set(H: HybridAutomaton, options: ReportOptions, unavailable: dict):
    """``(SafetyResult or None, failed parts)``: the specification decided as ``hybrid
    verify`` does; an error is the report's finding, not the end of the report."""
    from verify.reachsets import verify_safety
    try:
        return verify_safety(H), ()
    except Exception as exc:  # noqa: BLE001 - reported (verdict fail, text, log), not hidden
        text = f"{type(exc).__name__}: {exc}"
        log.warning("the reachable set of model '%s' failed: %s", H.name, text)
        unavailable["reachsets"] = f"the reachable-set analysis failed: {text}"
        return None, ("reachable-set analysis",)


def _statuses(rows: Sequence[Mapping[str, Any]]) -> str:
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    return f" ({len(rows)} runs: " + ", ".join(f"{n} {s}" for s, n in counts.items()) + ")" \
        if rows else " (no declared analyses)"


def _cross_grid(H: HybridAutomaton) -> list[str] | None:
    """The cross-check's grid: the largest declared analysis's, else the first parameter
    at its value (one run), ``None`` for a model without parameters."""
    if H.analyses:
        best = max(H.analyses, key=lambda a: len(grid_from_mapping(H, a.grid)))
        return [f"{k}={v}" for k, v in best.grid.items()]
    if H.parameters:
        p = H.parameters[0]
        return [f"{p.name}={p.value!r}:{p.value!r}:1"]
    return None


def _reach_options(options: ReportOptions) -> dict[str, Any]:
    return {k: v for k, v in (("depth", options.depth), ("loops", options.loops))
            if v is not None}


def _cross_runs(H: HybridAutomaton, rows: list[dict], analyses: list) -> list[dict] | None:
    """The analyses' runs of the cross-check's grid (the largest analysis's), in its order."""
    if not H.analyses:
        return None
    sizes = [len(grid_from_mapping(H, a.grid)) for a in H.analyses]
    return [rows[i] for i in analyses[sizes.index(max(sizes))][1]]


def _verify(H, options, workers, unavailable, runs=None
            ) -> tuple[dict | None, dict | None, tuple]:
    """``(reach, crosscheck, failed)``: the documents (``None`` for a part that failed, or
    that does not apply, with the reason in ``unavailable``) and what failed.

    An error inside the verification does not stop the report: it is the report's
    finding (verdict ``fail``), with the error's text in the section (and a warning in
    the log, the traceback at debug level).
    """
    try:
        return (*_verify_parts(H, options, workers, unavailable, runs), ())
    except Exception as exc:  # noqa: BLE001 - reported (verdict fail, text, log), not hidden
        text = f"{type(exc).__name__}: {exc}"
        text = text if len(text) <= 400 else text[:399] + "…"
        log.warning("the cross-check of model '%s' failed: %s", H.name, text)
        log.debug("the cross-check's traceback", exc_info=True)
        unavailable["crosscheck"] = unavailable["reach"] = \
            f"the cross-check and reachability analysis failed: {text}"
        return None, None, ("crosscheck",)


def _verify_parts(H, options, workers, unavailable, runs=None
                  ) -> tuple[dict | None, dict | None]:
    grid = _cross_grid(H)
    if grid is None:
        unavailable["crosscheck"] = (f"model '{H.name}' has no parameter to sweep; the "
                                     "cross-check needs a grid")
        return _reach_alone(H, options, unavailable), None
    other = "numeric" if options.engine == "exact" else "exact"

    def run(n: int | None):
        return crosscheck(H, grid=grid, engines=(options.engine, other),
                          compare=options.compare, workers=n, progress=False,
                          t_end=options.t_end, max_events=options.max_events,
                          reach_options=_reach_options(options), runs=runs)
    try:
        result = run(workers)
    except OptionError as exc:  # a model worker processes cannot load (a .py file's)
        if workers == 1:
            raise
        log.info("cross-check in one process: %s", exc)
        result = run(1)
    return result.reach.to_dict(), result.to_dict()


def _reach_alone(H, options, unavailable) -> dict | None:
    return reach(H, free=_free_parameters(H) or None, **_reach_options(options)).to_dict()


def check_options(H: HybridAutomaton, options: ReportOptions, workers: Any) -> None:
    check_run_options(t_end=options.t_end, max_events=options.max_events,
                      engine=options.engine)
    if workers is not None:
        check_integer("workers", workers, minimum=1)
    check_seconds("timeout", options.timeout, what="the check time-out")
    for name in ("depth", "loops", "compare"):
        value = getattr(options, name)
        if value is not None:
            check_integer(name, value)
    for name in options.variables or ():
        H.variable(name)  # raises, naming the known variables
    from .graph_layout import ENGINES
    if options.graph_engine not in ENGINES:
        raise OptionError(f"unknown graph layout engine {options.graph_engine!r} "
                          f"(known: {', '.join(ENGINES)})")
