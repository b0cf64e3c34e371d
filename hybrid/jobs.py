"""Running many jobs: worker processes, the model they load, progress bars.

Sweeps, validated runs and proof cells all farm work out the same way, with what this
module holds:

* :func:`run_unordered`: a windowed loop over any ``concurrent.futures.Executor`` (a
  local process pool made for the call, or a Dask cluster's) that collects results in
  the calling process as they finish;
* :func:`model_reference` and :func:`worker_model`: a worker gets a model as its
  reference (``NAME[:VARIANT]`` or a file path) and loads it once per process, from one
  bounded cache (:data:`MODEL_CACHE_SIZE` models);
* :func:`progress_bar`: a tqdm bar on stderr when it is a terminal.

Example
-------
>>> worker_model("bouncing_ball") is worker_model("bouncing_ball")
True
"""
from __future__ import annotations

import contextlib
import functools
import itertools
import os
import sys
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait
from typing import Any

from .automaton import HybridAutomaton
from .compiled import compile_key
from .errors import HybridError
from .registry import load_model

__all__ = ["run_unordered", "worker_model", "model_reference", "progress_bar",
           "exit_with_parent", "MODEL_CACHE_SIZE"]

MODEL_CACHE_SIZE = 16
"""Models a process keeps loaded by reference (the least recently used goes first)."""


@functools.lru_cache(maxsize=MODEL_CACHE_SIZE)
def worker_model(reference: str) -> HybridAutomaton:
    """The model a worker process loads for ``reference`` (the last
    :data:`MODEL_CACHE_SIZE` cached per process)."""
    return load_model(reference)


def model_reference(H: HybridAutomaton) -> str | None:
    """A reference that loads a model of the same structure as ``H``, if one exists."""
    candidates = []
    if H.source:
        candidates.append(H.source if not H.variant or not H.source.endswith(".py")
                          else f"{H.source}:{H.variant}")
    candidates.append(f"{H.name}:{H.variant}" if H.variant else H.name)
    key = compile_key(H)
    for ref in candidates:
        try:
            other = worker_model(ref)
        except (HybridError, OSError):
            continue
        if compile_key(other) == key and set(other.metrics) == set(H.metrics) and other == H:
            return ref  # the same model (initial state included: a --cfg may change it)
    return None


def progress_bar(total: int | None, initial: int, progress: bool | None, name: str,
                 unit: str = "run"):
    """A tqdm bar on stderr counting ``unit``s, shown when ``progress`` is true or, when it
    is None, when stderr is a terminal; else a context that yields None.

    >>> with progress_bar(3, 0, False, "demo") as bar:
    ...     bar is None
    True
    """
    enabled = sys.stderr.isatty() if progress is None else bool(progress)
    if not enabled:
        return contextlib.nullcontext(None)
    from tqdm import tqdm
    return tqdm(total=total, initial=initial, desc=name, unit=unit, file=sys.stderr)


def exit_with_parent(parent: int, interval: float = 0.5) -> None:
    """Pool initializer: end this worker process when process ``parent`` is gone.

    A pool's workers wait on a pipe that they themselves hold open, so when the calling
    process is killed (``kill -9``) they would wait for ever, holding their memory; a
    daemon thread checks every ``interval`` seconds whether the worker has been re-parented
    and exits it then.
    """
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(interval)
        os._exit(1)
    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def run_unordered(calls: Iterable[tuple[Any, Callable, tuple]],
                  collect: Callable[[Any, Any], None], *, executor: Executor | None = None,
                  workers: int = 1, window: int | None = None) -> None:
    """Run ``fn(*args)`` for each ``(tag, fn, args)`` of ``calls`` on ``executor`` (or on a
    process pool of ``workers`` made here and shut down after), keeping at most
    ``window`` (default ``4 * workers``) submitted at a time, and call
    ``collect(tag, result)`` in the calling process as each finishes.

    The pool forks while the caller has a single thread (workers inherit what it loaded
    and compiled) and spawns otherwise.

    >>> from concurrent.futures import ThreadPoolExecutor
    >>> got = []
    >>> with ThreadPoolExecutor(2) as ex:
    ...     run_unordered(((k, pow, (k, 2)) for k in range(4)),
    ...                   lambda k, r: got.append((k, r)), executor=ex)
    >>> sorted(got)
    [(0, 0), (1, 1), (2, 4), (3, 9)]
    """
    own = executor is None
    if own:
        import multiprocessing
        method = "fork" if threading.active_count() == 1 else "spawn"
        executor = ProcessPoolExecutor(max_workers=workers,
                                       mp_context=multiprocessing.get_context(method),
                                       initializer=exit_with_parent, initargs=(os.getpid(),))
    window = window or 4 * workers
    queue = iter(calls)
    pending: dict = {}
    try:
        def fill() -> None:
            for tag, fn, args in itertools.islice(queue, max(0, window - len(pending))):
                pending[executor.submit(fn, *args)] = tag
        fill()
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                collect(pending.pop(f), f.result())
            fill()
    finally:
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
