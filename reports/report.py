"""``render_report``: run every analysis of a model and write its report into a directory.

One call runs the default simulation, the well-formedness checks
(:func:`verify.check.check`), the model's declared analyses (one sweep over the union of
their grids: a point two analyses share is simulated once) and the cross-validation
(:func:`verify.crosscheck.crosscheck` over the largest analysis grid, which computes the
reachable mode sequences, :func:`verify.reach.reach`, seeded with one run of every
simulated sequence, replays their witnesses and compares the engines), then writes

* ``index.html``: one self-contained page (:mod:`reports.html`);
* ``report.md`` and the figures as SVG files in ``figures/`` (:mod:`reports.report_md`);
* ``report.json``: every result, byte-identical across runs (:mod:`reports.report_json`);
* ``sweep.jsonl``: the raw results of the analyses' sweep, one JSON line per run.

Everything is written into a temporary directory beside ``out_dir`` that replaces it at
the end, so a failed or interrupted run leaves no partial report (and an earlier report
in ``out_dir`` untouched). The checks and the analyses' sweep run in a forked process
while the cross-check runs in this one with its own worker pool.

Example
-------
>>> import tempfile, pathlib
>>> out = pathlib.Path(tempfile.mkdtemp()) / "ball"
>>> result = render_report("water_tank", out, progress=False, workers=1)
>>> sorted(p.name for p in out.iterdir())
['.hybrid-report', 'figures', 'index.html', 'report.json', 'report.md', 'sweep.jsonl']
>>> result.summary["default_run"]["status"]
'zeno'
"""
from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import pickle
import shutil
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sympy as sp

from hybrid.options import check_integer, check_seconds
from hybrid.automaton import Analysis, HybridAutomaton
from hybrid.errors import OptionError
from hybrid.grid import grid_from_mapping
from hybrid.io import current_umask
from hybrid.jobs import worker_model
from hybrid.simulation import check_run_options, simulate
from hybrid.sweeps import sweep
from hybrid.trace import Trace
from verify.check import DEFAULT_TIMEOUT, check

from .analysis_figures import case_metric, coverage_counts

__all__ = ["render_report", "collect", "write_files", "report_figures", "ReportOptions",
           "ReportData", "AnalysisRuns", "ReportResult", "FILES", "MARKER", "DEFAULT_COMPARE"]

log = logging.getLogger(__name__)

FILES = ("index.html", "report.md", "report.json", "sweep.jsonl", "figures")
"""What a report directory holds."""

DEFAULT_COMPARE = 100
"""Runs of the cross-check's sweep that the second engine reruns, evenly spread."""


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
    compare: int | None = DEFAULT_COMPARE
    """Runs of the cross-check that the second engine reruns (``None``: all)."""

    def to_dict(self) -> dict[str, Any]:
        return {"engine": self.engine, "check_timeout": self.timeout, "reach_depth": self.depth,
                "reach_loops": self.loops, "t_end": self.t_end,
                "max_events": self.max_events,
                "trajectory_variables": None if self.variables is None else list(self.variables),
                "engines_compared": self.compare}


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
    figures: dict[str, tuple[str, str]] | None = field(default=None, repr=False)
    """:func:`report_figures` of this data, when already drawn."""
    failed: tuple[str, ...] = ()
    """Parts that raised an error (their reason in ``unavailable``), as opposed to parts
    missing from the installation."""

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


# -- the second process: checks and the analyses' sweep ------------------------------------
def _task_model(reference: str) -> HybridAutomaton:
    return worker_model(reference)


def _side_work(H: HybridAutomaton, trace: Trace, points: list[dict], analyses: list,
               options: ReportOptions) -> dict[str, Any]:
    """What does not depend on the cross-check: the checks, the analyses' sweep, the
    coverage and every figure (in this process). Returns them with their times."""
    start = time.perf_counter()
    checks = check(H, timeout=options.timeout).to_dict()
    middle = time.perf_counter()
    rows = []
    if points:
        rows = list(sweep(H, points, workers=1, engine=options.engine, t_end=options.t_end,
                          max_events=options.max_events, progress=False).runs)
    end = time.perf_counter()
    items = tuple(AnalysisRuns(a, idx, case_metric([rows[i] for i in idx], a.metrics))
                  for a, idx in analyses)
    sources = {"default run": [trace.to_json()]}
    sources.update({it.analysis.name: [rows[i] for i in it.indices] for it in items})
    partial = ReportData(H, options, checks, None, None, trace, tuple(rows), items,
                         coverage_counts(H, sources), {}, {})
    figures = report_figures(partial)
    return {"checks": checks, "rows": rows, "cases": [it.case for it in items],
            "coverage": partial.coverage,
            "figures": figures, "times": {"checks": middle - start, "analyses": end - middle,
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
    try:
        from verify.initial_set import FreeParameter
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
def _missing(part: str, exc: ImportError) -> str:
    return (f"verify.{part} is not available in this installation ({exc}); "
            f"the {part} section is empty")


def _can_fork(workers: int | None) -> bool:
    return ((workers or os.cpu_count() or 1) > 1 and threading.active_count() == 1
            and "fork" in multiprocessing.get_all_start_methods())


def collect(model: HybridAutomaton | str, *, options: ReportOptions | None = None,
            workers: int | None = None, progress: bool | None = None) -> ReportData:
    """Run every analysis of the report and return the results (nothing is written).

    The cross-check (its sweep, the reachability analysis seeded with one run of every
    simulated sequence, the witness replays, the engine comparison) runs in this process
    with ``workers`` worker processes for its sweep, while a forked process runs the
    checks and the analyses' sweep.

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
    H = _task_model(model) if isinstance(model, str) else model
    _check_options(H, options, workers)
    enabled = sys.stderr.isatty() if progress is None else bool(progress)
    steps = _Steps(["default run", "cross-check", "checks", "analyses"], enabled)
    unavailable: dict[str, str] = {}
    with steps.step("default run"):  # compiles the model before any process forks
        trace = simulate(H, engine=options.engine, t_end=options.t_end,
                         max_events=options.max_events)
    points, analyses, _ = _analysis_points(H)
    fork = _can_fork(workers)
    side = _Side((H, trace, points, analyses, options), fork)
    if fork:
        steps.say("checks", f" ... and the analyses' {len(points)} runs and the figures, in "
                            "a second process")
    with steps.step("cross-check", " (its sweep, reachability, witness replays, engines)"):
        reach, cross, failed = _verify(H, options, workers, unavailable)
    got = side.result()
    steps.done("checks", got["times"]["checks"])
    steps.done("analyses", got["times"]["analyses"], _statuses(got["rows"]))
    steps.timings["figures"] = got["times"]["figures"]
    items = tuple(AnalysisRuns(a, idx, case) for (a, idx), case in zip(analyses, got["cases"]))
    return ReportData(H, options, got["checks"], reach, cross, trace, tuple(got["rows"]),
                      items, got["coverage"], unavailable, dict(steps.timings), got["figures"],
                      failed)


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


def _verify(H, options, workers, unavailable) -> tuple[dict | None, dict | None, tuple]:
    """``(reach, crosscheck, failed)``: the documents (``None`` for a part missing from
    ``verify`` or one that failed, with the reason in ``unavailable``) and what failed.

    An error inside the verification does not stop the report: it is the report's
    finding (verdict ``fail``), with the error's text in the section (and a warning in
    the log, the traceback at debug level).
    """
    try:
        return (*_verify_parts(H, options, workers, unavailable), ())
    except Exception as exc:  # noqa: BLE001 - reported (verdict fail, text, log), not hidden
        text = f"{type(exc).__name__}: {exc}"
        text = text if len(text) <= 400 else text[:399] + "…"
        log.warning("the cross-check of model '%s' failed: %s", H.name, text)
        log.debug("the cross-check's traceback", exc_info=True)
        unavailable["crosscheck"] = unavailable["reach"] = \
            f"the cross-check and reachability analysis failed: {text}"
        return None, None, ("crosscheck",)


def _verify_parts(H, options, workers, unavailable) -> tuple[dict | None, dict | None]:
    try:
        from verify.crosscheck import crosscheck
    except ImportError as exc:
        unavailable["crosscheck"] = _missing("crosscheck", exc)
        return _reach_alone(H, options, unavailable), None
    grid = _cross_grid(H)
    if grid is None:
        unavailable["crosscheck"] = (f"model '{H.name}' has no parameter to sweep; the "
                                     "cross-check needs a grid")
        return _reach_alone(H, options, unavailable), None
    other = "numeric" if options.engine == "exact" else "exact"

    def run(n: int | None):
        return crosscheck(H, grid=grid, engines=(options.engine, other),
                          compare=options.compare, workers=n, progress=False,
                          t_end=options.t_end, reach_options=_reach_options(options))
    try:
        result = run(workers)
    except OptionError as exc:  # a model worker processes cannot load (a .py file's)
        if workers == 1:
            raise
        log.info("cross-check in one process: %s", exc)
        result = run(1)
    return result.reach.to_dict(), result.to_dict()


def _reach_alone(H, options, unavailable) -> dict | None:
    try:
        from verify.reach import reach
    except ImportError as exc:
        unavailable["reach"] = _missing("reach", exc)
        return None
    return reach(H, free=_free_parameters(H) or None, **_reach_options(options)).to_dict()


def _check_options(H: HybridAutomaton, options: ReportOptions, workers: Any) -> None:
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


# -- writing --------------------------------------------------------------------------------
MARKER = ".hybrid-report"
"""The file that marks a directory as a report directory (``hybrid report`` replaces only
an empty directory or one with this file)."""

_MARKER_TEXT = ("This directory was written by `hybrid report` (hybrid-verify); the next "
                "report written here replaces it as a whole.\n")


def _destination(out_dir: Path) -> Path:
    """The report directory as an absolute path, checked to be replaceable.

    ``.`` and symbolic links are resolved (the report goes where they point). A directory
    that exists must be empty or marked by :data:`MARKER`: a user's own files are never
    replaced.
    """
    if not str(out_dir) or out_dir.name in ("", ".", "..") or out_dir.is_symlink():
        out_dir = out_dir.resolve()
    else:
        out_dir = out_dir.absolute()
    parent = out_dir.parent
    if not parent.is_dir():
        raise OptionError(f"{out_dir}: directory {parent} does not exist")
    if out_dir.exists():
        if not out_dir.is_dir():
            raise OptionError(f"{out_dir}: exists and is not a directory")
        entries = sorted(p.name for p in out_dir.iterdir())
        if entries and MARKER not in entries:
            raise OptionError(f"{out_dir}: not empty and not a report directory (holds "
                              f"{', '.join(entries[:3])}{', ...' if len(entries) > 3 else ''}"
                              "); choose an empty or new directory")
    cwd = Path.cwd().resolve()
    if out_dir != cwd and out_dir in cwd.parents:
        raise OptionError(f"{out_dir}: the current directory is inside it; run the report "
                          "from elsewhere or choose another directory")
    return out_dir


def _prepare(out_dir: Path) -> Path:
    """A fresh temporary directory beside ``out_dir`` (or inside it, when it is the
    current directory, which cannot be replaced as a whole)."""
    where = out_dir if out_dir == Path.cwd().resolve() else out_dir.parent
    tmp = Path(tempfile.mkdtemp(dir=where, prefix=f".{out_dir.name}.", suffix=".tmp"))
    tmp.chmod(0o777 & ~current_umask())  # mkdtemp's 0700 would hide the report from others
    (tmp / MARKER).write_text(_MARKER_TEXT, encoding="utf-8")
    return tmp


def _swap(tmp: Path, out_dir: Path) -> None:
    """Put the new report in place of ``out_dir``: one rename of the whole directory, or,
    for the current directory, one rename per entry (the old entries removed first)."""
    if tmp.parent == out_dir:
        trash = Path(tempfile.mkdtemp(dir=out_dir, prefix=".old.", suffix=".tmp"))
        for entry in out_dir.iterdir():
            if entry.name in (*FILES, MARKER):
                os.replace(entry, trash / entry.name)
        for entry in tmp.iterdir():
            os.replace(entry, out_dir / entry.name)
        tmp.rmdir()
        shutil.rmtree(trash, ignore_errors=True)
        return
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
    figures = data.figures if data.figures is not None else report_figures(data)
    document = report_json.document(data)
    (directory / "report.json").write_text(report_json.dumps(document), encoding="utf-8")
    with open(directory / "sweep.jsonl", "w", encoding="utf-8") as fh:
        fh.writelines(report_json.line(row) for row in data.runs)
    report_md.write(data, document, figures, directory)
    (directory / "index.html").write_text(html.render(data, document, figures),
                                          encoding="utf-8")
    return tuple(sorted(p.name for p in directory.iterdir() if p.name != MARKER))


def render_report(model: HybridAutomaton | str, out_dir: str | os.PathLike, *,
                  workers: int | None = None, progress: bool | None = None,
                  engine: str = "exact", timeout: float = DEFAULT_TIMEOUT,
                  depth: int | None = None, loops: int | None = None,
                  t_end: float = 100.0, max_events: int = 10_000,
                  graph_engine: str = "auto", variables: Sequence[str] | None = None,
                  compare: int | None = DEFAULT_COMPARE) -> ReportResult:
    """Run the checks, reachability, default run, analyses and cross-check; write the report.

    Parameters
    ----------
    model : HybridAutomaton or str
        The automaton or its reference (``NAME[:VARIANT]``, a file path).
    out_dir : path
        The report directory: created, or replaced when it is empty or holds an earlier
        report (marked by :data:`MARKER`); a directory with other files is refused.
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
    compare : int or None
        Runs of the cross-check that the second engine reruns, evenly spread (``None``:
        all of them).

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
                            variables=None if variables is None else tuple(variables),
                            compare=compare)
    out_dir = _destination(Path(out_dir))  # the destination is usable: fail before any work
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
