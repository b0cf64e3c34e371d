"""``render_report``: run every analysis of a model and write its report into a directory.

One call runs, in order, the well-formedness checks (:func:`verify.check.check`), the
reachable mode sequences (:func:`verify.reach.reach`), the default simulation, the
model's declared analyses (one sweep over the union of their grids: a point two analyses
share is simulated once) and the cross-validation (:func:`verify.crosscheck.crosscheck`,
fed the sweep's runs), then writes

* ``index.html``: one self-contained page (:mod:`reports.html`);
* ``report.md`` and the figures as SVG files in ``figures/`` (:mod:`reports.report_md`);
* ``report.json``: every result, byte-identical across runs (:mod:`reports.report_json`);
* ``sweep.jsonl``: the raw sweep results, one JSON line per run, in run order.

Everything is written into a temporary directory beside ``out_dir`` that replaces it at
the end, so a failed or interrupted run leaves no partial report (and an earlier report
in ``out_dir`` untouched). The checks and the reachability analysis run in worker
processes beside the sweep when ``workers`` allows it.

Example
-------
>>> import tempfile, pathlib
>>> out = pathlib.Path(tempfile.mkdtemp()) / "ball"
>>> result = render_report("water_tank", out, progress=False, workers=1)
>>> sorted(p.name for p in out.iterdir())
['figures', 'index.html', 'report.json', 'report.md', 'sweep.jsonl']
>>> result.summary["default_run"]["status"]
'zeno'
"""
from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing
import os
import shutil
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sympy as sp

from hybrid.automaton import Analysis, HybridAutomaton
from hybrid.errors import HybridError, OptionError
from hybrid.grid import grid_from_mapping
from hybrid.registry import load_model
from hybrid.simulate import check_run_options, simulate
from hybrid.sweep import sweep
from hybrid.trace import Trace
from verify.check import DEFAULT_TIMEOUT, check

from .analysis_figures import case_metric, coverage_counts

__all__ = ["render_report", "collect", "ReportOptions", "ReportData", "AnalysisRuns",
           "ReportResult", "FILES"]

log = logging.getLogger(__name__)

FILES = ("index.html", "report.md", "report.json", "sweep.jsonl", "figures")
"""What a report directory holds."""

_MODELS: dict[str, HybridAutomaton] = {}


@dataclass(frozen=True)
class ReportOptions:
    """How the report's analyses run (all keyword-only in :func:`render_report`)."""

    engine: str = "exact"
    timeout: float = DEFAULT_TIMEOUT
    depth: int | None = None
    loops: int | None = None
    t_end: float = 100.0
    max_events: int = 10_000
    graph_engine: str = "auto"
    variables: tuple[str, ...] | None = None
    """The variables the trajectory figure draws (default: all)."""

    def to_dict(self) -> dict[str, Any]:
        return {"engine": self.engine, "check_timeout": self.timeout, "reach_depth": self.depth,
                "reach_loops": self.loops, "t_end": self.t_end,
                "max_events": self.max_events,
                "trajectory_variables": None if self.variables is None else list(self.variables)}


@dataclass(frozen=True)
class AnalysisRuns:
    """A declared analysis and the indices of its runs in the report's sweep."""

    analysis: Analysis
    indices: tuple[int, ...]
    case: str


@dataclass(frozen=True)
class ReportData:
    """Everything a report shows, as computed by :func:`collect`.

    The checks, reachability and cross-check results are their ``to_dict()`` documents
    (``None`` with a reason in ``unavailable`` when that part of the toolkit is missing).
    """

    model: HybridAutomaton
    options: ReportOptions
    checks: dict[str, Any]
    reach: dict[str, Any] | None
    crosscheck: dict[str, Any] | None
    default_run: Trace
    runs: tuple[dict[str, Any], ...] = field(repr=False)
    analyses: tuple[AnalysisRuns, ...]
    coverage: dict[str, Any]
    unavailable: dict[str, str]
    timings: dict[str, float]

    def analysis_rows(self, item: AnalysisRuns) -> list[dict[str, Any]]:
        """The sweep lines of one analysis, in its grid order."""
        return [self.runs[i] for i in item.indices]


@dataclass(frozen=True)
class ReportResult:
    """What :func:`render_report` wrote: the directory, its files, the summary, timings."""

    out_dir: str
    files: tuple[str, ...]
    summary: dict[str, Any]
    timings: dict[str, float]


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


# -- worker tasks ---------------------------------------------------------------------------
def _task_model(reference: str) -> HybridAutomaton:
    H = _MODELS.get(reference)
    if H is None:
        H = _MODELS[reference] = load_model(reference)
    return H


def _timed(fn, *args) -> tuple[Any, float]:
    start = time.perf_counter()
    return fn(*args), time.perf_counter() - start


def _check_task(model: str | HybridAutomaton, timeout: float) -> dict[str, Any]:
    H = _task_model(model) if isinstance(model, str) else model
    return check(H, timeout=timeout).to_dict()


def _reach_task(model: str | HybridAutomaton, options: ReportOptions,
                free: tuple) -> dict[str, Any]:
    from verify.reach import reach
    H = _task_model(model) if isinstance(model, str) else model
    kwargs = {k: v for k, v in (("depth", options.depth), ("loops", options.loops))
              if v is not None}
    return reach(H, free=free or None, **kwargs).to_dict()


class _Inline(Executor):
    """Runs a task at once in this process (``workers=1``, or a model without reference)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller by result()
            future.set_exception(exc)
        return future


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
    try:
        from verify.bmc import FreeParameter
    except ImportError:
        return ()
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
def _pool(workers: int | None) -> Executor:
    n = workers or os.cpu_count() or 1
    if n <= 1:
        return _Inline()
    method = "fork" if threading.active_count() == 1 else "spawn"
    return ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context(method))


def _missing(part: str, exc: ImportError) -> str:
    return (f"verify.{part} is not available in this installation ({exc}); "
            f"the {part} section is empty")


def collect(model: HybridAutomaton | str, *, options: ReportOptions | None = None,
            workers: int | None = None, progress: bool | None = None) -> ReportData:
    """Run every analysis of the report and return the results (nothing is written).

    Parameters
    ----------
    model : HybridAutomaton or str
        The automaton, or its reference (``NAME[:VARIANT]``, a file): with a reference,
        the reachability analysis and the sweep run in worker processes while the checks
        run in this one.
    options : ReportOptions, optional
    workers : int, optional
        Worker processes (default: the CPU count; 1 runs everything in this process).
    progress : bool, optional
        Step counter on stderr (default: when stderr is a terminal).
    """
    options = options or ReportOptions()
    reference = model if isinstance(model, str) else None
    H = _task_model(model) if reference else model
    _check_options(H, options, workers)
    enabled = sys.stderr.isatty() if progress is None else bool(progress)
    steps = _Steps(["default run", "analyses", "checks", "reachability", "cross-check"],
                   enabled)
    unavailable: dict[str, str] = {}
    with steps.step("default run"):  # compiles the model before worker processes fork
        trace = simulate(H, engine=options.engine, t_end=options.t_end,
                         max_events=options.max_events)
    points, analyses, _ = _analysis_points(H)
    parallel = reference is not None and (workers or os.cpu_count() or 1) > 1
    with contextlib.ExitStack() as stack:
        pool = stack.enter_context(_pool(workers)) if parallel else _Inline()
        reach_f = pool.submit(_timed, _reach_task, reference or H, options,
                              _free_parameters(H))
        steps.say("analyses", f" ... {len(points)} runs" + (" in worker processes"
                                                             if parallel else ""))
        sweep_f = _background(_timed, _sweep, model, points, options,
                              pool if parallel else None, workers)
        with steps.step("checks"):
            checks = check(H, timeout=options.timeout).to_dict()
        rows, seconds = sweep_f.result()
        steps.done("analyses", seconds, _statuses(rows))
        reach = _result(reach_f, "reach", unavailable, steps)
    with steps.step("cross-check"):
        cross = _crosscheck(H, rows, reach, options, unavailable)
    items = tuple(AnalysisRuns(a, idx, case_metric([rows[i] for i in idx], a.metrics))
                  for a, idx in analyses)
    sources = {"default run": [trace.to_json()]}
    sources.update({it.analysis.name: [rows[i] for i in it.indices] for it in items})
    return ReportData(H, options, checks, reach, cross, trace, tuple(rows), items,
                      coverage_counts(H, sources), unavailable, dict(steps.timings))


def _background(fn, *args) -> Future:
    """``fn(*args)`` in a thread (the sweep's driver, which mostly waits on workers)."""
    future: Future = Future()

    def run() -> None:
        try:
            future.set_result(fn(*args))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller by result()
            future.set_exception(exc)
    threading.Thread(target=run, name="report-sweep", daemon=True).start()
    return future


def _statuses(rows: Sequence[Mapping[str, Any]]) -> str:
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    return f" ({len(rows)} runs: " + ", ".join(f"{n} {s}" for s, n in counts.items()) + ")" \
        if rows else " (no declared analyses)"


def _result(future: Future, part: str, unavailable: dict, steps: _Steps) -> dict | None:
    try:
        value, seconds = future.result()
    except ImportError as exc:
        unavailable[part] = _missing(part, exc)
        steps.done("reachability", 0.0, " (not available)")
        return None
    steps.done("reachability", seconds)
    return value


def _check_options(H: HybridAutomaton, options: ReportOptions, workers: Any) -> None:
    check_run_options(t_end=options.t_end, max_events=options.max_events,
                      engine=options.engine)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise OptionError(f"workers must be an integer >= 1, got {workers!r}")
    if not (isinstance(options.timeout, (int, float)) and math.isfinite(options.timeout)
            and options.timeout > 0):
        raise OptionError(f"the check time-out must be a positive number of seconds, "
                          f"got {options.timeout!r}")
    for name in ("depth", "loops"):
        value = getattr(options, name)
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                                  or value < 0):
            raise OptionError(f"reach {name} must be an integer >= 0, got {value!r}")
    for name in options.variables or ():
        H.variable(name)  # raises, naming the known variables
    from .graph_layout import ENGINES
    if options.graph_engine not in ENGINES:
        raise OptionError(f"unknown graph layout engine {options.graph_engine!r} "
                          f"(known: {', '.join(ENGINES)})")


def _sweep(model, points, options, pool, workers) -> list[dict]:
    if not points:
        return []
    result = sweep(model, points, executor=pool, workers=workers, engine=options.engine,
                   t_end=options.t_end, max_events=options.max_events, progress=False)
    return list(result.runs)


def _crosscheck(H, rows, reach, options, unavailable) -> dict | None:
    try:
        from verify.crosscheck import crosscheck
    except ImportError as exc:
        unavailable["crosscheck"] = _missing("crosscheck", exc)
        return None
    return crosscheck(H, runs=rows, reach=reach, engine=options.engine).to_dict()


# -- writing --------------------------------------------------------------------------------
def _prepare(out_dir: Path) -> Path:
    """A fresh temporary directory beside ``out_dir`` (checked to be replaceable)."""
    parent = out_dir.parent
    if not parent.is_dir():
        raise OptionError(f"{out_dir}: directory {parent} does not exist")
    if out_dir.exists():
        if not out_dir.is_dir():
            raise OptionError(f"{out_dir}: exists and is not a directory")
        foreign = [p.name for p in out_dir.iterdir() if p.name not in FILES]
        if foreign:
            raise OptionError(f"{out_dir}: not empty and not a report directory (holds "
                              f"{', '.join(sorted(foreign)[:3])}); choose another directory")
    tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{out_dir.name}.", suffix=".tmp"))
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)  # mkdtemp's 0700 would hide the report from others
    return tmp


def _swap(tmp: Path, out_dir: Path) -> None:
    old = None
    if out_dir.exists():
        old = out_dir.with_name(f".{out_dir.name}.{os.getpid()}.old")
        os.replace(out_dir, old)
    os.replace(tmp, out_dir)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def report_figures(data: ReportData) -> dict[str, tuple[str, str]]:
    """The report's figures: name -> (caption, SVG text), in the order the pages show them.

    ``mode_graph`` (arrows no run took dashed), ``trajectory`` (the default run, Fig. 12),
    ``analysis-NAME`` for each declared analysis (Figs. 14 and 15) and ``coverage``.
    """
    from .analysis_figures import plot_analysis, plot_coverage
    from .figures import figure_bytes, plot_trace
    from .graph_layout import mode_graph_svg
    H = data.model

    def svg(fig) -> str:
        return figure_bytes(fig, "svg").decode("utf-8")

    taken = {e for e, cell in data.coverage["edges"].items() if any(cell.values())}
    unused = {e.id: "unused" for e in H.edges if e.id not in taken}
    out = {"mode_graph": (f"Mode graph of {H.name}: edges labelled by id, self-loops above "
                          "their mode; dashed: no simulated run took it",
                          mode_graph_svg(H, edge_classes=unused,
                                         engine=data.options.graph_engine))}
    tr = data.default_run
    out["trajectory"] = (f"Default run ({tr.engine} engine): every state variable, the modes "
                         "shaded and labelled, events dotted",
                         svg(plot_trace(tr, variables=data.options.variables,
                                        points_per_segment=60)))
    for item in data.analyses:
        a = item.analysis
        fig = plot_analysis(data.analysis_rows(item), x=a.x, metrics=a.metrics, group=a.group,
                            case=item.case, title=a.title)
        out[f"analysis-{a.name}"] = (f"{a.title}: {a.description}" if a.description
                                     else a.title, svg(fig))
    out["coverage"] = ("Coverage: runs of each source that entered each mode and took each "
                       "edge", svg(plot_coverage(data.coverage)))
    return out


def write_files(data: ReportData, directory: Path) -> tuple[str, ...]:
    """Write every file of the report of ``data`` into ``directory``; their names."""
    from . import html, report_json, report_md
    figures = report_figures(data)
    document = report_json.document(data)
    (directory / "report.json").write_text(report_json.dumps(document), encoding="utf-8")
    with open(directory / "sweep.jsonl", "w", encoding="utf-8") as fh:
        fh.writelines(report_json.line(row) for row in data.runs)
    report_md.write(data, document, figures, directory)
    (directory / "index.html").write_text(html.render(data, document, figures),
                                          encoding="utf-8")
    return tuple(sorted(p.name for p in directory.iterdir()))


def render_report(model: HybridAutomaton | str, out_dir: str | os.PathLike, *,
                  workers: int | None = None, progress: bool | None = None,
                  engine: str = "exact", timeout: float = DEFAULT_TIMEOUT,
                  depth: int | None = None, loops: int | None = None,
                  t_end: float = 100.0, max_events: int = 10_000,
                  graph_engine: str = "auto",
                  variables: Sequence[str] | None = None) -> ReportResult:
    """Run the checks, reachability, default run, analyses and cross-check; write the report.

    Parameters
    ----------
    model : HybridAutomaton or str
        The automaton or its reference (``NAME[:VARIANT]``, a file path).
    out_dir : path
        The report directory: created, or replaced when it holds an earlier report.
    workers : int, optional
        Worker processes (default: the CPU count; 1 runs in this process).
    progress : bool, optional
        Step counter on stderr; by default only when stderr is a terminal.
    engine : {"exact", "numeric"}
        Simulation engine of the default run and the sweeps.
    timeout : float
        Seconds per solver query of the checks.
    depth, loops : int, optional
        Bounds of the reachable sequences (default: :func:`verify.reach.reach`'s).
    t_end, max_events :
        Horizon and event budget of every simulation.
    graph_engine : {"auto", "dot", "layered"}
        Layout of the mode graph (:func:`reports.graph_layout.layout_modes`).
    variables : sequence of str, optional
        The variables of the trajectory figure (default: all; the paper's Fig. 12 draws
        ``v_slv, x_slv, omega_syn, omega_gr, omega_slv``).

    Returns
    -------
    ReportResult

    Raises
    ------
    ModelError, ModelNotFound
        An unusable model reference.
    OptionError
        Bad options, or an ``out_dir`` that is not a directory of an earlier report.
    """
    options = ReportOptions(engine=engine, timeout=timeout, depth=depth, loops=loops,
                            t_end=t_end, max_events=max_events, graph_engine=graph_engine,
                            variables=None if variables is None else tuple(variables))
    out_dir = Path(out_dir)
    _prepare(out_dir).rmdir()  # the destination is usable: fail before any work
    begin = time.perf_counter()
    data = collect(model, options=options, workers=workers, progress=progress)
    tmp = _prepare(out_dir)
    try:
        start = time.perf_counter()
        files = write_files(data, tmp)
        data.timings["rendering"] = time.perf_counter() - start
        _swap(tmp, out_dir)
        data.timings["total"] = time.perf_counter() - begin
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    from .report_json import canonical, summary
    return ReportResult(str(out_dir), files, canonical(summary(data)), dict(data.timings))
