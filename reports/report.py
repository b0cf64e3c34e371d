"""``render_report``: run every analysis of a model and write its report into a directory.

One call runs the analyses (:func:`reports.pipeline.collect`: the default simulation, the
checks, the declared analyses, reachability and the cross-check) and writes

* ``index.html``: one self-contained page (:mod:`reports.html`);
* ``report.md`` and the figures as SVG files in ``figures/`` (:mod:`reports.report_md`);
* ``report.json``: every result, byte-identical across runs (:mod:`reports.report_json`);
* ``sweep.jsonl``: the raw results of the analyses' sweep, one JSON line per run;
* ``reach-sequences.jsonl``: every enumerated mode sequence with its verdict, one JSON line
  each (``report.json`` keeps the feasible ones, the refuted prefixes and the counts).

Everything is written into a temporary directory beside ``out_dir`` that replaces it at
the end, so a failed or interrupted run leaves no partial report (and an earlier report
in ``out_dir`` untouched); a directory that holds anything but an earlier report is
refused.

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

import os
import shutil
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from hybrid.automaton import HybridAutomaton
from hybrid.errors import OptionError
from hybrid.io import current_umask
from verify.check import DEFAULT_TIMEOUT

from . import html, report_json, report_md
from .data import DEFAULT_COMPARE, ReportData, ReportOptions, ReportResult
from .pipeline import collect
from .report_figures import report_figures

__all__ = ["render_report", "write_files", "FILES", "MARKER"]

FILES = ("index.html", "report.md", "report.json", "sweep.jsonl", "reach-sequences.jsonl",
         "figures")
"""What a report directory holds."""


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


def write_files(data: ReportData, directory: Path) -> tuple[str, ...]:
    """Write every file of the report of ``data`` into ``directory``; their names."""
    figures = data.figures if data.figures is not None else report_figures(data)
    document = report_json.document(data)
    slim, sequences = report_json.split_sequences(document)
    (directory / "report.json").write_text(report_json.dumps(slim), encoding="utf-8")
    if sequences:
        with open(directory / report_json.SEQUENCES_FILE, "w", encoding="utf-8") as fh:
            fh.writelines(report_json.line(report_json.canonical(q)) for q in sequences)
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
    return ReportResult(str(out_dir), files,
                        report_json.canonical(report_json.summary(data)), dict(data.timings))
