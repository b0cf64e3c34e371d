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
from .compiled import compile_automaton, compile_key
from .engines import Tolerances
from .errors import HybridError, OptionError
from .grid import Grid
from .jobs import model_reference, progress_bar, run_unordered, worker_model
from .journal import Journal, read_journal
from .simulation import check_run_options, parameter_vector, simulate

__all__ = ["sweep", "SweepResult", "dask_executor", "read_results"]

log = logging.getLogger(__name__)

JOURNAL_KIND = "sweep"
"""The journal kind of a sweep's output file (:mod:`hybrid.journal`)."""


@dataclass(frozen=True)
class SweepResult:
    """The runs of a sweep, sorted by index.

    Attributes
    ----------
    runs : tuple of dict
        One parsed JSON line per run.
    path : str or None
        The JSONL file, when one was written.
    computed, resumed : int
        Runs computed now, and runs found already done in the file.
    """

    runs: tuple[dict[str, Any], ...] = field(repr=False)
    path: str | None
    computed: int
    resumed: int

    def __len__(self) -> int:
        return len(self.runs)

    def statuses(self) -> dict[str, int]:
        """Status -> number of runs, in order of first appearance."""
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


# -- workers ----------------------------------------------------------------------------
def _line(H: HybridAutomaton, index: int, parameters: dict, point: dict,
          options: _Options) -> str:
    try:
        data = simulate(H, parameters=parameters, t_end=options.t_end, engine=options.engine,
                        max_events=options.max_events,
                        tolerances=options.tolerances).to_json()
    except HybridError as exc:
        data = {"model": H.name, "engine": options.engine, "parameters": parameters,
                "status": "error", "message": str(exc), "t_end": None, "modes": [],
                "events": [], "metrics": {}}
    return json.dumps({"index": index, "point": point, **data}, ensure_ascii=False,
                      allow_nan=False, separators=(",", ":"))


def _run_batch(model: str | HybridAutomaton, items: Sequence[tuple], options: _Options
               ) -> list[tuple[int, str]]:
    """Worker task: simulate a batch of ``(index, parameters, point)``; returns lines."""
    H = worker_model(model) if isinstance(model, str) else model
    return [(i, _line(H, i, params, point, options)) for i, params, point in items]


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


def _settings(H: HybridAutomaton, items: Sequence[tuple], options: "_Options",
              base: Mapping[str, Any]) -> dict[str, Any]:
    """Everything a run's result depends on, for the journal's header."""
    try:
        from .model_json import dumps
        text = dumps(H)
    except (ValueError, HybridError):  # a .py model with expressions JSON cannot hold
        text = repr(compile_key(H))
    points = json.dumps([it[2] for it in items], sort_keys=True, allow_nan=False)
    tol = options.tolerances if options.tolerances is not None else Tolerances()
    return {"model": H.name, "variant": H.variant,
            "structure": hashlib.sha256(text.encode("utf-8")).hexdigest()[:16],
            "parameters": {k: v for k, v in sorted(base.items())},
            "engine": options.engine, "t_end": options.t_end,
            "max_events": options.max_events, "tolerances": dataclasses.asdict(tol),
            "runs": len(items),
            "points": hashlib.sha256(points.encode("utf-8")).hexdigest()[:16]}


def _resume(path: Path, records: Sequence[dict], items: Sequence[tuple]) -> dict[int, dict]:
    done: dict[int, dict] = {}
    for number, row in enumerate(records, 2):
        i = row.get("index")
        if not isinstance(i, int) or not 0 <= i < len(items) or \
                row.get("point") != json.loads(json.dumps(items[i][2])):
            raise OptionError(f"{path}: line {number} does not belong to this sweep "
                              "(different grid, samples or model); use another --out file")
        if i in done:
            log.warning("%s: run %d appears twice; keeping the first", path, i)
            continue
        done[i] = row
    return done


# -- the driver -----------------------------------------------------------------------
def _items(H: HybridAutomaton, points: Iterable[Mapping[str, Any]],
           base: Mapping[str, Any] | None) -> list[tuple]:
    defaults = dict(H.parameter_values)
    if base:
        defaults.update(base)
    items = []
    for i, point in enumerate(points):
        params = dict(defaults)
        params.update(point)
        items.append((i, params, dict(point)))
    names = set(defaults)
    C = compile_automaton(H)
    for _, params, _ in items:
        if len(params) != len(names):
            parameter_vector(C, H, params)  # an unknown name: raises, naming the known
    for _, params, _ in items[:1] + items[-1:]:
        parameter_vector(C, H, params)  # values checked before any work
    return items


def _batches(todo: Sequence[tuple], size: int) -> Iterator[Sequence[tuple]]:
    for start in range(0, len(todo), size):
        yield todo[start:start + size]


def sweep(model: HybridAutomaton | str, points: Grid | Iterable[Mapping[str, Any]], *,
          base: Mapping[str, Any] | None = None, out: str | os.PathLike | None = None,
          resume: bool = False, executor: Executor | None = None, workers: int | None = None,
          engine: str = "exact", t_end: float = 100.0, max_events: int = 10_000,
          tolerances: Tolerances | None = None, progress: bool | None = None,
          batch_size: int | None = None, force: bool = False) -> SweepResult:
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
    engine, t_end, max_events, tolerances :
        As for :func:`hybrid.simulation.simulate`.
    progress : bool, optional
        Show a tqdm bar; by default only when stderr is a terminal.
    batch_size : int, optional
        Runs per task (default: about four tasks per worker, at most 100 runs each).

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
    check_run_options(t_end=t_end, max_events=max_events, engine=engine)
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise OptionError(f"workers must be an integer >= 1, got {workers!r}")
    if resume and out is None:
        raise OptionError("resume needs an output file")
    items = _items(H, points, base)
    options = _Options(reference, engine, t_end, max_events, tolerances)
    path = Path(out) if out is not None else None
    journal = None
    if path is not None:
        base_values = dict(H.parameter_values, **(base or {}))
        journal = Journal.open(path, kind=JOURNAL_KIND, resume=resume, force=force,
                               settings=_settings(H, items, options, base_values),
                               protect=[H.source] if H.source else [])
    with journal if journal is not None else contextlib.nullcontext():
        done = _resume(path, journal.records, items) if journal is not None else {}
        if journal is not None:
            journal.start()
        return _run(H, reference, items, done, journal, options, executor, workers,
                    progress, batch_size)


def _run(H, reference, items, done, journal, options, executor, workers, progress,
         batch_size) -> SweepResult:
    todo = [it for it in items if it[0] not in done]
    local = executor is None and (workers == 1 or len(todo) <= 1)
    n_workers = workers or os.cpu_count() or 1
    size = batch_size or max(1, min(100, -(-len(todo) // (4 * n_workers))))
    rows = dict(done)
    with progress_bar(len(items), len(done), progress, H.name) as bar:
        def collect(lines: list[tuple[int, str]]) -> None:
            if journal is not None:
                journal.append(text for _, text in lines)
            for i, text in lines:
                rows[i] = json.loads(text)
            if bar is not None:
                bar.update(len(lines))

        if local:
            for batch in _batches(todo, size):
                collect(_run_batch(H, batch, options))
        else:
            _distribute(H, reference, todo, size, options, executor, n_workers, collect)
    return SweepResult(tuple(rows[i] for i in sorted(rows)),
                       str(journal.path) if journal is not None else None,
                       len(todo), len(done))


def _distribute(H, reference, todo, size, options, executor, n_workers, collect) -> None:
    target = _transport(H, reference)  # loaded here and compiled: forked workers inherit
    calls = ((None, _run_batch, (target, list(batch), options))
             for batch in _batches(todo, size))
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
