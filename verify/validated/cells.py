"""Validated runs cell by cell, journaled: a long proof that survives being stopped.

:func:`verify.validated.validated_runs` with ``cells`` cuts the initial box into a grid
(``cells`` pieces along each free parameter) and explores every cell on its own, with
``max_boxes`` boxes per cell. Each finished cell becomes one JSON line of ``journal``,
flushed at once; with ``resume`` the cells already decided in the journal are read back
instead of run again (cells left undecided run again, with a larger ``max_boxes`` say), so a
proof of many CPU hours can be stopped (or killed) and continued, on this machine or on a
Dask cluster (``executor``). The result is the same
:class:`verify.validated.ValidatedRuns` as without cells: the union of the cells' boxes.

A journal line holds the cell's index and box, a ``key`` naming the model (structure and
parameter values), the initial box and the options (a journal of another proof is
refused), the distinct runs of its boxes, and each box with the runs it takes::

    {"index": 7, "key": "...", "cell": [[100.0, 103.125], [-0.065, -0.063]],
     "boxes_run": 31, "seconds": 4.2, "runs": [[["g1", "g2", ...], "terminal"], ...],
     "boxes": [[[[100.0, 101.5625], [-0.065, -0.063]], [0], true, false, ""], ...]}

Example
-------
>>> import tempfile, os
>>> from hybrid.registry import load_model
>>> from verify.validated import validated_runs
>>> H = load_model("water_tank")
>>> path = os.path.join(tempfile.mkdtemp(), "proof.jsonl")
>>> r = validated_runs(H, free={"w": (0.6, 0.7)}, t_end=4.0, cells=4, journal=path)
>>> again = validated_runs(H, free={"w": (0.6, 0.7)}, t_end=4.0, cells=4, journal=path,
...                        resume=True)
>>> r.complete, again.settings["cells_resumed"], again.never_fired == r.never_fired
(True, 4, True)
"""
from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import logging
import os
import random
import sys
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

from hybrid.options import check_integer
from hybrid.automaton import HybridAutomaton
from hybrid.errors import OptionError
from hybrid.journal import Journal, read_journal
from hybrid.jobs import model_reference, progress_bar, run_unordered

from .explore import explore, explore_job
from .options import ProofOptions
from .results import BoxRun, CellProgress

__all__ = ["run_cells", "cell_boxes", "check_journal", "journal_key", "journal_summary",
           "DEFAULT_CELLS"]

log = logging.getLogger(__name__)

JOURNAL_KIND = "proof"
"""The journal kind of a cell-by-cell proof (:mod:`hybrid.journal`)."""

DEFAULT_CELLS = 64
"""Cells along each free parameter when a journal is asked for without a count."""


def cell_boxes(bounds: Mapping[str, tuple[float, float]], cells: int) -> list[list]:
    """The grid of ``cells`` equal pieces along each parameter, in row-major order.

    >>> cell_boxes({"a": (0.0, 1.0), "b": (0.0, 2.0)}, 2)[1]
    [(0.0, 0.5), (1.0, 2.0)]
    """
    axes = []
    for lo, hi in bounds.values():
        step = (hi - lo) / cells
        edges = [lo + k * step for k in range(cells)] + [hi]
        axes.append([(edges[k], edges[k + 1]) for k in range(cells)] if hi > lo
                    else [(lo, hi)])
    return [list(c) for c in itertools.product(*axes)]


def journal_key(H: HybridAutomaton, bounds, cells: int, options: ProofOptions) -> str:
    """A digest of everything a cell's result depends on: a journal line written under
    another key belongs to another proof."""
    text = repr((H.structure_key(), sorted(H.parameter_values.items()),
                 sorted(bounds.items()), cells,
                 sorted((k, sorted(v) if isinstance(v, frozenset) else v)
                        for k, v in options.key().items())))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _line(index: int, key: str, cell, boxes: Sequence[BoxRun], count: int,
          seconds: float) -> str:
    runs: dict[tuple, int] = {}
    rows = []
    for b in boxes:
        ids = [runs.setdefault(r, len(runs)) for r in b.runs]
        rows.append([[list(v) for v in b.box.values()], ids, b.decided, b.branched, b.reason])
    return json.dumps({"index": index, "key": key, "cell": [list(c) for c in cell],
                       "boxes_run": count, "seconds": round(seconds, 3),
                       "runs": [[list(e), s] for e, s in runs],
                       "boxes": rows}, separators=(",", ":"))


def _boxes(row: Mapping[str, Any], names: Sequence[str]) -> list[BoxRun]:
    runs = [(tuple(e), s) for e, s in row["runs"]]
    return [BoxRun(dict(zip(names, (tuple(v) for v in box))), tuple(runs[i] for i in ids),
                   decided, branched, reason)
            for box, ids, decided, branched, reason in row["boxes"]]


def _settings(H: HybridAutomaton, bounds, cells: int, options: ProofOptions,
              key: str) -> dict[str, Any]:
    """The journal header's settings: readable ones first, the digest of all last."""
    return {"model": H.name, "variant": H.variant,
            "parameters": dict(sorted(H.parameter_values.items())),
            "bounds": {k: list(v) for k, v in bounds.items()}, "cells": cells,
            "options": {k: sorted(v) if isinstance(v, frozenset) else v
                        for k, v in sorted(options.key().items())},
            "key": key}


def _open_journal(path: Path, H: HybridAutomaton, bounds, cells: int,
                  options: ProofOptions, resume: bool, force: bool) -> Journal:
    key = journal_key(H, bounds, cells, options)
    return Journal.open(path, kind=JOURNAL_KIND, resume=resume, force=force,
                        settings=_settings(H, bounds, cells, options, key),
                        protect=[H.source] if H.source else [],
                        legacy=lambda rows: all(r.get("key") == key for r in rows))


def _read(path: Path, key: str, cells: list,
          records: Sequence[Mapping[str, Any]]) -> dict[int, Mapping[str, Any]]:
    done: dict[int, Mapping[str, Any]] = {}
    for row in records:
        i = row.get("index")
        if not isinstance(i, int):
            raise OptionError(f"{path}: a line without a cell index; not a proof journal")
        if row.get("key") != key or not 0 <= i < len(cells) or \
                [tuple(c) for c in row.get("cell", ())] != [tuple(c) for c in cells[i]]:
            raise OptionError(f"{path}: cell {i} belongs to another proof (other model, "
                              "initial set, cells or options); use another journal")
        if all(b[2] for b in row["boxes"]) or i not in done:
            done[i] = row       # a later complete line of a cell supersedes an undecided one
    # cells left undecided are run again (with more boxes, or a better engine)
    return {i: row for i, row in done.items() if all(b[2] for b in row["boxes"])}


def run_cells(H: HybridAutomaton, bounds: Mapping[str, tuple[float, float]], cells: int,
              options: ProofOptions, *, journal=None, resume: bool = False,
              force: bool = False, workers: int | None = None,
              executor: Executor | None = None, progress=None
              ) -> tuple[list[BoxRun], int, CellProgress]:
    """Explore every cell (in parallel, journaled); the boxes, the boxes run and how the
    cells went. Called by :func:`verify.validated.validated_runs`."""
    check_integer("cells", cells, minimum=1)
    if resume and journal is None:
        raise OptionError("resume needs a journal")
    grid = cell_boxes(bounds, cells)
    key = journal_key(H, bounds, cells, options)
    path = _journal_path(journal) if journal is not None else None
    book = _open_journal(path, H, bounds, cells, options, resume, force) \
        if path is not None else None
    with book if book is not None else contextlib.nullcontext():
        done = _read(path, key, grid, book.records) if book is not None else {}
        if book is not None:
            book.start()
        boxes, count, seconds = _run(H, bounds, options, grid, key, book, done, workers,
                                     executor, progress)
    return boxes, count, CellProgress(cells, len(grid), len(done),
                                      str(path) if path is not None else None, seconds)


def _run(H, bounds, options: ProofOptions, grid, key, book, done, workers, executor,
         progress) -> tuple[list[BoxRun], int, float]:
    # in a fixed shuffled order, so that the cells done so far are a fair sample of the
    # set and the progress bar's rate predicts the rest
    todo = [i for i in range(len(grid)) if i not in done]
    random.Random(0).shuffle(todo)
    names = list(bounds)
    rows: dict[int, list[BoxRun]] = {i: _boxes(r, names) for i, r in done.items()}
    count = sum(int(r["boxes_run"]) for r in done.values())
    seconds = sum(float(r["seconds"]) for r in done.values())
    parallel = executor is not None or (workers or 1) > 1
    reference = model_reference(H) if parallel else None
    if parallel and reference is None:
        log.info("model '%s' has no reference for worker processes: one process", H.name)
    with (contextlib.nullcontext(None) if callable(progress) else
          progress_bar(len(grid), len(done), progress, f"{H.name} cells", "cell")) as bar:
        def collect(i: int, boxes: list[BoxRun], n: int, took: float) -> None:
            nonlocal count, seconds
            rows[i], count, seconds = boxes, count + n, seconds + took
            if book is not None:
                book.append([_line(i, key, grid[i], boxes, n, took)])
            if bar is not None:
                bar.update(1)
            if callable(progress):
                progress(len(rows), len(grid) - len(rows))

        if reference is None:
            for i in todo:
                start = time.perf_counter()
                boxes, n = explore(H, dict(bounds), grid[i], options)
                collect(i, boxes, n, time.perf_counter() - start)
        else:
            _distribute(H, reference, dict(bounds), grid, todo, options, executor,
                        workers or os.cpu_count() or 1, collect)
    return [b for i in sorted(rows) for b in rows[i]], count, seconds


def _journal_path(journal) -> Path:
    path = Path(journal)
    if not path.parent.exists():
        raise OptionError(f"{path}: its directory does not exist")
    return path


def check_journal(H: HybridAutomaton, free: Mapping[str, tuple[float, float]], *,
                  journal, options: ProofOptions, resume: bool = False, force: bool = False,
                  cells: int | None = None) -> int:
    """The cells of ``journal`` a proof with these options would read back (with
    ``resume``): raises :class:`hybrid.errors.OptionError` at once for a journal that
    cannot be this proof's (in no directory, existing without ``resume`` or ``force``,
    locked by another run, of other content or of another proof), before a caller spends
    time on anything else; the file is not changed. 0 when nothing would be read."""
    path = _journal_path(journal)
    bounds = {n: (float(lo), float(hi)) for n, (lo, hi) in free.items()}
    cells = DEFAULT_CELLS if cells is None else cells
    grid = cell_boxes(bounds, cells)
    with _open_journal(path, H, bounds, cells, options, resume, force) as book:
        return len(_read(path, journal_key(H, bounds, cells, options), grid, book.records))


def _timed_job(reference, values, bounds, cell, options: ProofOptions):
    start = time.perf_counter()
    boxes, n = explore_job(reference, values, bounds, cell, options, options.max_boxes)
    return boxes, n, time.perf_counter() - start


def _distribute(H, reference, bounds, grid, todo, options: ProofOptions, executor, n_workers,
                collect) -> None:
    values = dict(H.parameter_values)
    calls = ((i, _timed_job, (reference, values, bounds, grid[i], options)) for i in todo)
    run_unordered(calls, lambda i, result: collect(i, *result), executor=executor,
                  workers=n_workers, window=2 * n_workers)


def journal_summary(path: str | os.PathLike) -> dict[str, Any]:
    """What a journal holds so far: cells decided and undecided, boxes, CPU seconds, the
    edges the decided cells fire, the commonest reasons a box stayed undecided.

    >>> import tempfile
    >>> from hybrid.registry import load_model
    >>> from verify.validated import validated_runs
    >>> path = os.path.join(tempfile.mkdtemp(), "p.jsonl")
    >>> _ = validated_runs(load_model("water_tank"), free={"w": (0.6, 0.7)}, t_end=4.0,
    ...                    cells=2, journal=path)
    >>> s = journal_summary(path)
    >>> s["cells"], s["decided"], s["fired"]
    (2, 2, ['to_tank2'])
    """
    latest: dict[int, Mapping[str, Any]] = {}
    for row in read_journal(path, kind=JOURNAL_KIND)[1]:
        i = row.get("index")
        if not isinstance(i, int) or not isinstance(row.get("boxes"), list):
            raise OptionError(f"{path}: a line that is not a cell of a proof")
        if i not in latest or all(b[2] for b in row["boxes"]):
            latest[i] = row
    decided = [r for r in latest.values() if all(b[2] for b in r["boxes"])]
    reasons: dict[str, int] = {}
    for r in latest.values():
        for b in r["boxes"]:
            if not b[2]:
                why = b[4].split(" near ")[0]
                reasons[why] = reasons.get(why, 0) + 1
    fired = sorted({e for r in decided for edges, _ in r["runs"] for e in edges})
    return {"cells": len(latest), "decided": len(decided),
            "undecided": len(latest) - len(decided),
            "boxes_run": sum(int(r["boxes_run"]) for r in latest.values()),
            "seconds": round(sum(float(r["seconds"]) for r in latest.values()), 1),
            "fired": fired,
            "reasons": sorted(reasons.items(), key=lambda kv: -kv[1])[:5]}


if __name__ == "__main__":  # python -m verify.validated.cells JOURNAL: its summary as JSON
    if len(sys.argv) != 2:
        sys.exit("usage: python -m verify.validated.cells JOURNAL")
    try:
        print(json.dumps(journal_summary(sys.argv[1]), indent=1))
    except (OSError, OptionError) as exc:
        print(f"python -m verify.validated.cells: {exc}", file=sys.stderr)
        sys.exit(2)
