"""``sweep()``: many simulations over a grid or samples of parameters, streamed to JSONL.

Each run becomes one JSON line ``{"index": i, "point": {...swept values...}, <trace JSON>}``
(the trace keys of :meth:`hybrid.trace.Trace.to_json`, ``parameters`` holding every
parameter of the run). Lines are appended and flushed as batches of runs complete, by the
calling process only; the text of a line depends only on the run, so a run gives the same
bytes whichever process computed it.

The output file is a journal (:mod:`hybrid.journal`): its first line is a header
``{"journal": "sweep", "version": 1, "settings": {...}}`` that pins the model's structure,
every parameter value, the engine, the horizon, the event budget, the tolerances and the
points; it is locked while the sweep writes it. With ``resume=True`` the runs already in
the file are skipped and a truncated last line (the sweep was killed mid-write) is cut off
first: a sweep killed at any moment and resumed ends with every run exactly once and the
same lines as an uninterrupted sweep (in completion order; sort by ``index`` to compare).
A file of other settings, of other content, the model's own file or a file another sweep
is writing is refused, and left untouched.

Work runs on any :class:`concurrent.futures.Executor`: in the calling process for
``workers=1``, a local process pool by default, or a Dask cluster
(:func:`dask_executor`). Workers receive the model as its reference (``NAME[:VARIANT]``
or file path) and compile it once per process; runs are batched per task so that task
overhead does not dominate.

Example
-------
>>> from hybrid.registry import load_model
>>> from hybrid.grid import parse_grid
>>> H = load_model("bouncing_ball")
>>> result = sweep(H, parse_grid(H, ["e=0.5:0.7:3"]), workers=1)
>>> [(r["index"], r["point"]["e"], r["status"]) for r in result.runs]
[(0, 0.5, 'zeno'), (1, 0.6, 'zeno'), (2, 0.7, 'zeno')]
"""
from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import itertools
import json
import logging
import os
import pickle
from collections.abc import Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .automaton import HybridAutomaton
from .batch import simulate_batch
from .compiled import compile_automaton, compile_key
from .engines import Tolerances
from .errors import HybridError, OptionError
from .grid import Grid
from .jobs import model_reference, progress_bar, run_unordered, worker_model
from .journal import Journal, read_journal
from .sampling import Samples
from .simulation import check_run_options, parameter_vector, simulate
from .trace import json_value

__all__ = ["sweep", "SweepResult", "dask_executor", "read_results", "ENGINES", "BATCH_CAP",
           "SAMPLE_CHECK_STRIDE"]

log = logging.getLogger(__name__)

BATCH_CAP = 1000
"""Largest default number of runs per task with the batch exact engine (larger batches
share numpy's call overhead among more runs; the progress bar moves per batch)."""

SAMPLE_CHECK_STRIDE = 61
"""Resuming a Monte-Carlo sweep draws again and compares the point of every run whose index
is a multiple of this (drawing one costs about 50 µs, all of a million runs 50 s); every
line's index is checked, and the header pins the seed, the distributions and the count."""

JOURNAL_KIND = "sweep"
"""The journal kind of a sweep's output file (:mod:`hybrid.journal`)."""


ENGINES = ("exact", "exact-scalar", "numeric")
"""The engines of a sweep: ``exact`` advances each batch of runs together as arrays
(:func:`hybrid.batch.simulate_batch`), ``exact-scalar`` one run after the other with the
same engine (the lines are the same), ``numeric`` with ``solve_ivp``."""

FIELDS = ("all", "metrics")
"""What a sweep line holds: ``all`` the trace JSON; ``metrics`` only ``index``, ``point``,
``status``, ``message`` and ``metrics`` (the other parameter values are in the header)."""


@dataclass(frozen=True)
class SweepResult:
    """The runs of a sweep, sorted by index.

    Attributes
    ----------
    runs : tuple of dict
        One parsed JSON line per run (empty when the sweep ran with ``keep=False``).
    path : str or None
        The JSONL file, when one was written.
    computed, resumed : int
        Runs computed now, and runs found already done in the file.
    status_counts : dict
        Status -> number of the runs computed now, in order of first appearance.
    """

    runs: tuple[dict[str, Any], ...] = field(repr=False)
    path: str | None
    computed: int
    resumed: int
    status_counts: dict[str, int] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.runs) if self.runs else self.computed + self.resumed

    def statuses(self) -> dict[str, int]:
        """Status -> number of runs, in order of first appearance (without ``keep``: the
        runs computed now only)."""
        if not self.runs:
            return dict(self.status_counts)
        out: dict[str, int] = {}
        for r in self.runs:
            out[r["status"]] = out.get(r["status"], 0) + 1
        return out


@dataclass(frozen=True)
class _Options:
    reference: str | None
    engine: str
    t_end: float
    max_events: int
    tolerances: Tolerances | None
    fields: str = "all"


# -- workers ----------------------------------------------------------------------------
def _line(H: HybridAutomaton, index: int, parameters: dict, point: dict,
          options: _Options) -> tuple[str, str]:
    engine = "exact" if options.engine == "exact-scalar" else options.engine
    try:
        trace = simulate(H, parameters=parameters, t_end=options.t_end, engine=engine,
                         max_events=options.max_events, tolerances=options.tolerances)
    except HybridError as exc:
        return _error_line(H, index, parameters, point, options, exc)
    return _encode(index, point, trace, options)


def _encode(index: int, point: dict, trace, options: _Options) -> tuple[str, str]:
    if options.fields == "metrics":
        data = {"status": trace.status, "message": trace.message,
                "metrics": json_value(trace.metrics)}
    else:
        data = trace.to_json()
    return _dump(index, point, data), data["status"]


def _error_line(H, index, parameters, point, options, exc) -> tuple[str, str]:
    engine = "exact" if options.engine == "exact-scalar" else options.engine
    data = {"model": H.name, "engine": engine, "parameters": parameters,
            "status": "error", "message": str(exc), "t_end": None, "modes": [],
            "events": [], "metrics": {}}
    if options.fields == "metrics":
        data = {k: data[k] for k in ("status", "message", "metrics")}
    return _dump(index, point, data), "error"


def _dump(index: int, point: dict, data: dict) -> str:
    return json.dumps({"index": index, "point": point, **data}, ensure_ascii=False,
                      allow_nan=False, separators=(",", ":"))


def _run_batch(model: str | HybridAutomaton, items: Sequence[tuple], options: _Options
               ) -> list[tuple[int, str, str]]:
    """Worker task: simulate a batch of ``(index, parameters, point)``; returns
    ``(index, line, status)``. With the ``exact`` engine the batch runs together
    (:func:`hybrid.batch.simulate_batch`); a batch with a bad run falls back to one run at
    a time, so that only that run's line is an error."""
    H = worker_model(model) if isinstance(model, str) else model
    items = list(items)  # a _Batch computes its points here, in the worker
    if options.engine == "exact" and len(items) > 1:
        try:
            traces = simulate_batch(H, [params for _, params, _ in items],
                                    t_end=options.t_end, max_events=options.max_events,
                                    tolerances=options.tolerances)
        except HybridError:
            traces = None
        if traces is not None:
            return [(i, *_encode(i, point, trace, options))
                    for (i, _, point), trace in zip(items, traces)]
    return [(i, *_line(H, i, params, point, options)) for i, params, point in items]


def _transport(H: HybridAutomaton, reference: str | None) -> str | HybridAutomaton:
    if reference is not None:
        return reference
    ref = model_reference(H)
    if ref is not None:
        return ref
    try:
        pickle.dumps(H)
    except Exception:  # noqa: BLE001 - pickling fails in many ways (lambdas, locals)
        raise OptionError(f"model '{H.name}' has no reference (registered name or file) "
                          "and cannot be pickled for worker processes; pass the model "
                          "reference, or workers=1") from None
    return H


# -- the output file ------------------------------------------------------------------
def read_results(path: str | os.PathLike) -> list[dict[str, Any]]:
    """The runs of a sweep file (its complete lines after the header), parsed.

    A truncated last line (a sweep killed mid-write) is ignored; nothing is changed.

    Raises
    ------
    OptionError
        A complete line that is not a JSON object with an integer ``index``.
    """
    _, rows = read_journal(path, kind=JOURNAL_KIND)
    for number, row in enumerate(rows, 2):
        if not isinstance(row.get("index"), int):
            raise OptionError(f"{path}: line {number} is not a sweep result (no index)")
    return rows


def _settings(H: HybridAutomaton, items: "_Items", options: "_Options",
              base: Mapping[str, Any]) -> dict[str, Any]:
    """Everything a run's result depends on, for the journal's header."""
    try:
        from .model_json import dumps
        text = dumps(H)
    except (ValueError, HybridError):  # a .py model with expressions JSON cannot hold
        text = repr(compile_key(H))
    fingerprint = getattr(items.points, "fingerprint", None)
    points = json.dumps(fingerprint() if fingerprint is not None else list(items.points),
                        sort_keys=True, allow_nan=False)
    tol = options.tolerances if options.tolerances is not None else Tolerances()
    settings = {"model": H.name, "variant": H.variant,
                "structure": hashlib.sha256(text.encode("utf-8")).hexdigest()[:16],
                "parameters": {k: v for k, v in sorted(base.items())},
                "engine": options.engine, "t_end": options.t_end,
                "max_events": options.max_events, "tolerances": dataclasses.asdict(tol),
                "runs": len(items),
                "points": hashlib.sha256(points.encode("utf-8")).hexdigest()[:16]}
    if fingerprint is not None:
        settings["sampling"] = fingerprint()
    if options.fields != "all":  # absent for "all": journals written before stay valid
        settings["fields"] = options.fields
    return settings


class _Done:
    """The runs found in a journal being resumed: their indices (one byte per run of the
    sweep) and, when the caller keeps results, their rows."""

    def __init__(self, path: Path, items: "_Items", keep: bool):
        self.path, self.items, self.keep = path, items, keep
        self.seen = bytearray(len(items))
        drawn = isinstance(items.points, Samples)
        self._compare = (lambda i: i % SAMPLE_CHECK_STRIDE == 0) if drawn else (lambda i: True)
        self.rows: dict[int, dict] = {}
        self.count = 0
        self.number = 1

    def add(self, row: dict) -> None:
        self.number += 1
        i = row.get("index")
        if type(i) is not int or not 0 <= i < len(self.items) or \
                (self._compare(i) and
                 row.get("point") != json.loads(json.dumps(self.items.point(i)))):
            raise OptionError(f"{self.path}: line {self.number} does not belong to this sweep "
                              "(different grid, samples or model); use another --out file")
        if self.seen[i]:
            log.warning("%s: run %d appears twice; keeping the first", self.path, i)
            return
        self.seen[i] = 1
        self.count += 1
        if self.keep:
            self.rows[i] = row


# -- the driver -----------------------------------------------------------------------
class _Items(Sequence):
    """Item ``i`` of a sweep, ``(i, parameters, point)``, made when asked for: a sweep of
    a million samples never holds its points."""

    def __init__(self, points: Sequence[Mapping[str, Any]], defaults: Mapping[str, Any]):
        self.points, self.defaults = points, dict(defaults)

    def __len__(self) -> int:
        return len(self.points)

    def point(self, i: int) -> dict:
        return dict(self.points[i])

    def __getitem__(self, i):
        point = self.point(i)
        params = dict(self.defaults)
        params.update(point)
        return (i, params, point)


def _items(H: HybridAutomaton, points: Iterable[Mapping[str, Any]],
           base: Mapping[str, Any] | None) -> _Items:
    defaults = dict(H.parameter_values)
    if base:
        defaults.update(base)
    lazy = isinstance(points, Sequence) and hasattr(points, "fingerprint")
    if isinstance(points, Grid):
        points = _GridPoints(points)
    elif not lazy:
        points = [dict(p) for p in points]
    items = _Items(points, defaults)
    C = compile_automaton(H)
    names = set(defaults)
    for k in (range(len(items)) if not lazy else range(min(1, len(items)))):
        if not set(items.point(k)) <= names:  # an unknown name: raises, naming the known
            parameter_vector(C, H, items[k][1])
    for k in {0, len(items) - 1} if len(items) else ():
        parameter_vector(C, H, items[k][1])  # values checked before any work
    return items


class _GridPoints(Sequence):
    """A grid's points by index (:meth:`hybrid.grid.Grid.point`)."""

    def __init__(self, grid: Grid):
        self.grid = grid

    def __len__(self) -> int:
        return len(self.grid)

    def __getitem__(self, i):
        return self.grid.point(i)

    def __iter__(self):
        return iter(self.grid)


class _Batch(Sequence):
    """The items ``indices`` of a sweep whose points are computed, not stored (samples, a
    grid): made when the worker asks for them, so that the calling process sends a few
    numbers per run instead of drawing and pickling every point."""

    def __init__(self, items: _Items, indices: list[int]):
        self.items, self.indices = items, indices

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self.items[i] for i in self.indices[k]]
        return self.items[self.indices[k]]


def _batches(todo: Iterable[int], items: _Items, size: int) -> Iterator[Sequence[tuple]]:
    it = iter(todo)
    computed = isinstance(items.points, (_GridPoints, Samples))
    while indices := list(itertools.islice(it, size)):
        yield _Batch(items, indices) if computed else [items[i] for i in indices]


def sweep(model: HybridAutomaton | str, points: Grid | Iterable[Mapping[str, Any]], *,
          base: Mapping[str, Any] | None = None, out: str | os.PathLike | None = None,
          resume: bool = False, executor: Executor | None = None, workers: int | None = None,
          engine: str = "exact", t_end: float = 100.0, max_events: int = 10_000,
          tolerances: Tolerances | None = None, progress: bool | None = None,
          batch_size: int | None = None, force: bool = False, keep: bool = True,
          fields: str = "all") -> SweepResult:
    """Simulate ``model`` at every point; stream one JSON line per run to ``out``.

    Parameters
    ----------
    model : HybridAutomaton or str
        The automaton, or its reference (``NAME[:VARIANT]``, a file path).
    points : Grid or iterable of mappings
        Parameter values of each run (a :class:`hybrid.grid.Grid`, or samples).
    base : mapping, optional
        Parameter values common to every run (``--set``), under the points.
    out : path, optional
        The JSONL journal (:class:`hybrid.journal.Journal`): a header line pinning the
        model, the parameter values, the engine, the horizon, the tolerances and the
        points, then one line per run. An existing file is refused unless ``resume`` or
        ``force``; so is the model's own file, and a file another sweep is writing.
    resume : bool
        Skip the runs already in ``out`` (see the module docstring); a journal of other
        settings is refused, naming the setting that differs.
    force : bool
        Overwrite an existing ``out`` instead of refusing it.
    executor : concurrent.futures.Executor, optional
        Where batches run; not shut down by ``sweep``.
    workers : int, optional
        Size of the default process pool (default: the CPU count); ``1`` runs in the
        calling process. Ignored when ``executor`` is given.
    engine : {"exact", "exact-scalar", "numeric"}
        :data:`ENGINES`; the lines of ``exact`` and ``exact-scalar`` are the same.
    t_end, max_events, tolerances :
        As for :func:`hybrid.simulation.simulate`.
    progress : bool, optional
        Show a tqdm bar; by default only when stderr is a terminal.
    batch_size : int, optional
        Runs per task (default: about four tasks per worker, at most
        :data:`BATCH_CAP` runs each with the ``exact`` engine, 100 with the others).
    keep : bool
        Keep every run's parsed line in the result (default). ``False`` keeps only counts
        and statuses, so that memory stays constant however many runs there are (the
        lines are in ``out``); resuming then reads the file line by line.
    fields : {"all", "metrics"}
        What each line holds (:data:`FIELDS`).

    Returns
    -------
    SweepResult

    Raises
    ------
    ModelError
        Unknown parameter names in the points or ``base``.
    OptionError
        Bad options, or an ``out`` file that is not this sweep's journal (then it is left
        untouched).
    """
    reference = model if isinstance(model, str) else None
    H = worker_model(model) if reference else model
    if not isinstance(H, HybridAutomaton):
        raise OptionError(f"sweep: expected a HybridAutomaton or a model reference, got "
                          f"{type(model).__name__}")
    if engine not in ENGINES:
        raise OptionError(f"unknown engine {engine!r} (known: {', '.join(ENGINES)})")
    check_run_options(t_end=t_end, max_events=max_events, engine="exact")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise OptionError(f"workers must be an integer >= 1, got {workers!r}")
    if resume and out is None:
        raise OptionError("resume needs an output file")
    if fields not in FIELDS:
        raise OptionError(f"fields must be one of {', '.join(FIELDS)}, got {fields!r}")
    if not keep and out is None:
        raise OptionError("keep=False needs an output file (the runs go nowhere else)")
    items = _items(H, points, base)
    options = _Options(reference, engine, t_end, max_events, tolerances, fields)
    path = Path(out) if out is not None else None
    journal = None
    done = _Done(path, items, keep)
    if path is not None:
        base_values = dict(H.parameter_values, **(base or {}))
        journal = Journal.open(path, kind=JOURNAL_KIND, resume=resume, force=force,
                               settings=_settings(H, items, options, base_values),
                               protect=[H.source] if H.source else [], on_record=done.add)
    with journal if journal is not None else contextlib.nullcontext():
        if journal is not None:
            journal.start()
        return _run(H, reference, items, done, journal, options, executor, workers,
                    progress, batch_size)


def _run(H, reference, items: _Items, done: _Done, journal, options, executor, workers,
         progress, batch_size) -> SweepResult:
    n_todo = len(items) - done.count
    todo = (i for i in range(len(items)) if not done.seen[i])
    local = executor is None and (workers == 1 or n_todo <= 1)
    n_workers = workers or os.cpu_count() or 1
    cap = BATCH_CAP if options.engine == "exact" else 100
    size = batch_size or max(1, min(cap, -(-n_todo // (4 * n_workers))))
    rows = done.rows
    counts: dict[str, int] = {}
    with progress_bar(len(items), done.count, progress, H.name) as bar:
        def collect(lines: list[tuple[int, str, str]]) -> None:
            if journal is not None:
                journal.append(text for _, text, _ in lines)
            for i, text, status in lines:
                counts[status] = counts.get(status, 0) + 1
                if done.keep:
                    rows[i] = json.loads(text)
            if bar is not None:
                bar.update(len(lines))

        if local:
            for batch in _batches(todo, items, size):
                collect(_run_batch(H, batch, options))
        else:
            _distribute(H, reference, todo, items, size, options, executor, n_workers,
                        collect)
    return SweepResult(tuple(rows[i] for i in sorted(rows)),
                       str(journal.path) if journal is not None else None,
                       n_todo, done.count, counts)


def _distribute(H, reference, todo, items, size, options, executor, n_workers,
                collect) -> None:
    target = _transport(H, reference)  # loaded here and compiled: forked workers inherit
    calls = ((None, _run_batch, (target, batch, options))
             for batch in _batches(todo, items, size))
    run_unordered(calls, lambda _, lines: collect(lines), executor=executor,
                  workers=n_workers, window=4 * n_workers)


@contextlib.contextmanager
def dask_executor(address: str, *, workers: int = 2) -> Iterator[Executor]:
    """A ``concurrent.futures`` executor on a Dask ``distributed`` cluster.

    ``address`` is a scheduler address (``tcp://host:8786``) or ``"local"`` to start a
    ``LocalCluster`` of ``workers`` single-threaded worker processes for the duration.

    Raises
    ------
    OptionError
        When ``distributed`` is not installed (``pip install hybrid-verify[dask]``).
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise OptionError("--dask needs the 'distributed' package: "
                          "pip install 'hybrid-verify[dask]'") from None
    with contextlib.ExitStack() as stack:
        if address == "local":
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True,
                dashboard_address=None, silence_logs=logging.WARNING))
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(address, timeout="10s"))
            except (OSError, TimeoutError, ValueError) as exc:
                raise OptionError(f"cannot connect to the Dask scheduler at {address!r}: "
                                  f"{exc}") from None
        yield client.get_executor()
