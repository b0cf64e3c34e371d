"""Exploring an initial box: run it, split what cannot be decided, branch what is narrow.

:func:`explore` runs a root box with a :class:`verify.validated.runner.BoxRunner`; a box
whose runs cannot be followed is halved along the parameter that matters most and both
halves are run again (resuming from the last mode entry that does not yet depend on the
split parameter), until every box is decided, a box is too narrow to split, or the budget
of boxes is spent. A box narrow enough *branches* instead of splitting.
:func:`explore_all` explores the whole initial set, in this process or in pieces on
worker processes.

Example
-------
>>> from hybrid.registry import load_model
>>> boxes, count = explore_all(load_model("water_tank"), {"w": (0.6, 0.7)},
...                            ProofOptions(t_end=4.0), None, None)
>>> [(b.decided, b.runs) for b in boxes], count
([(True, ((('to_tank2',), 'horizon'),))], 1)
"""
from __future__ import annotations

import logging
from collections import OrderedDict
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from hybrid.automaton import HybridAutomaton

from .options import ProofOptions
from .records import Checkpoint, Undecided, Unsupported
from .results import BoxRun
from .runner import BoxRunner

__all__ = ["explore", "explore_all", "explore_job", "chunks", "split_axis",
           "RUNNER_CACHE_SIZE"]

log = logging.getLogger(__name__)

RUNNER_CACHE_SIZE = 8
"""Box runners a process keeps (one per model, parameter values, box and options)."""

_RUNNERS: OrderedDict = OrderedDict()


class _Pending(NamedTuple):
    """A box waiting to be run: its splits without progress, the progress of its parent,
    where it resumes, and the parameters the last failure did not depend on (they do not
    keep a box from branching)."""

    box: list
    stale: int
    before: int
    start: Checkpoint | None
    idle: frozenset


def _runner(H: HybridAutomaton, bounds, options: ProofOptions, record: int = 0
            ) -> BoxRunner:
    key = (H.structure_key(), tuple(H.parameter_values.items()), tuple(bounds.items()),
           float(options.t_end), options.max_events, options.stop_at, record)
    runner = _RUNNERS.get(key)
    if runner is None:
        runner = BoxRunner(H, bounds, t_end=options.t_end, max_events=options.max_events,
                           stop_at=options.stop_at, record=record)
        _RUNNERS[key] = runner
        while len(_RUNNERS) > RUNNER_CACHE_SIZE:
            _RUNNERS.popitem(last=False)
    else:
        _RUNNERS.move_to_end(key)
    return runner


def explore(H: HybridAutomaton, bounds: Mapping[str, tuple[float, float]], root,
            options: ProofOptions, progress=None, *, max_boxes: int | None = None,
            record: int = 0) -> tuple[list[BoxRun], int]:
    """Split-and-run over one root box (in this process); the boxes and how many ran.
    With ``record``, each decided box keeps its runs' visits (``BoxRun.visits``)."""
    max_boxes = options.max_boxes if max_boxes is None else max_boxes
    runner = _runner(H, bounds, options, record)
    names = list(bounds)
    widths = np.array([hi - lo for lo, hi in bounds.values()], dtype=float)
    stack = [_Pending(list(root), 0, -1, None, frozenset())]
    done: list[BoxRun] = []
    count = 0
    while stack:
        item = stack.pop()
        count += 1
        named = dict(zip(names, item.box))
        rel = np.array([hi - lo for lo, hi in item.box]) / np.where(widths > 0, widths, 1.0)
        branch = all(r <= options.branch_width or k in item.idle for k, r in enumerate(rel))
        try:
            runs = runner.run(item.box, branch=branch, start=item.start)
        except Unsupported as exc:
            done.append(BoxRun(named, (), False, reason=f"unsupported: {exc}"))
            break
        except Undecided as exc:
            stale = 0 if runner.progress > item.before else item.stale + 1
            halves = _halves(runner, item._replace(stale=stale), exc, widths, branch,
                             options) if count + len(stack) < max_boxes else None
            if halves is None:
                why = exc.reason if stale <= options.patience else \
                    f"{exc.reason} (no progress after {options.patience} splits)"
                done.append(BoxRun(named, (), False, branch, why))
            else:
                stack += halves
        else:
            unique = tuple(dict.fromkeys((edges, status) for edges, status, _ in runs))
            done.append(BoxRun(named, unique, True, branch and len(unique) > 1,
                               visits=tuple(runner.visits)))
        if progress:
            progress(count, len(stack))
    for item in stack:   # left over when the budget ran out
        done.append(BoxRun(dict(zip(names, item.box)), (), False,
                           reason=f"not run: more than {max_boxes} boxes"))
    return done, count


def _halves(runner: BoxRunner, item: _Pending, exc: Undecided, widths, branch: bool,
            options: ProofOptions) -> list[_Pending] | None:
    """The halves of a box that could not be decided (right, then left: the left runs
    first), or None when it cannot be split (too narrow, out of patience, or a failure
    that splitting does not help)."""
    stale = item.stale
    # wide boxes halve their widest side until they may branch; narrow ones the parameter
    # the undecided functions depend on most; halfway through its patience a narrow box
    # stops trusting the weights and halves its widest relevant side instead
    axis = split_axis(item.box, widths, exc.weights, options.min_width,
                      by_weight=branch and 2 * stale <= options.patience) \
        if exc.split and stale <= options.patience else None
    if axis is None:
        return None
    lo, hi = item.box[axis]
    mid = 0.5 * (lo + hi)
    left, right = list(item.box), list(item.box)
    left[axis], right[axis] = (lo, mid), (mid, hi)
    progress_now = max(runner.progress, item.before)
    # a checkpoint that depends on the split parameter would keep its remainder: the
    # halves then start again from the initial state
    resume = runner.resume_point(axis)
    w = exc.weights
    idle = frozenset(k for k in range(len(item.box))
                     if w is not None and k < len(w) and w[k] == 0
                     and np.any(w[:len(item.box)] > 0))
    return [_Pending(right, stale, progress_now, resume, idle),
            _Pending(left, stale, progress_now, resume, idle)]


def explore_job(reference: str, values, bounds, root, options: ProofOptions, max_boxes: int,
                record: int = 0):
    """Worker task: :func:`explore` on the model loaded from its reference."""
    from hybrid.jobs import worker_model
    H = worker_model(reference).with_parameters(values)
    return explore(H, bounds, root, options, None, max_boxes=max_boxes, record=record)


def chunks(box, n: int) -> list:
    """``box`` cut into about ``n`` equal pieces (halving the widest side each time)."""
    out = [list(box)]
    while len(out) < n:
        piece = out.pop(0)
        k = int(np.argmax([hi - lo for lo, hi in piece]))
        lo, hi = piece[k]
        left, right = list(piece), list(piece)
        left[k], right[k] = (lo, 0.5 * (lo + hi)), (0.5 * (lo + hi), hi)
        out += [left, right]
    return out


def split_axis(box, widths, weights, min_width, by_weight: bool = True) -> int | None:
    """The parameter to halve: the one the undecided functions depend on most
    (``by_weight``), else the widest (relative to the initial set) of those they depend
    on at all; the widest when nothing is known.

    >>> split_axis([(0.0, 1.0), (0.0, 0.5)], np.array([1.0, 1.0]), None, 1e-9)
    0
    """
    w = np.array([hi - lo for lo, hi in box]) / np.where(widths > 0, widths, 1.0)
    ok = w > min_width
    if not ok.any():
        return None
    if weights is not None and np.any(weights[:len(w)][ok] > 0):
        weights = weights[:len(w)]
        score = np.where(ok & (weights > 0), weights if by_weight else w, -1.0)
    else:
        score = np.where(ok, w, -1.0)
    return int(np.argmax(score))


def explore_all(H: HybridAutomaton, bounds: dict, options: ProofOptions,
                workers: int | None, progress, record: int = 0
                ) -> tuple[list[BoxRun], int]:
    """The boxes of the whole initial set: in this process, or in pieces on workers."""
    roots = chunks(list(bounds.values()), 1 if not workers or workers < 2 else 4 * workers)
    reference = None
    if len(roots) > 1:
        from hybrid.jobs import model_reference
        reference = model_reference(H)
        if reference is None:
            log.info("model '%s' has no reference for worker processes: one process",
                     H.name)
            roots = [list(bounds.values())]
    if len(roots) == 1:
        return explore(H, bounds, roots[0], options, progress, record=record)
    from hybrid.jobs import run_unordered
    share = max(1, options.max_boxes // len(roots))
    values = dict(H.parameter_values)
    done: list[BoxRun] = []
    count = 0

    def collect(_, result) -> None:
        nonlocal count
        done.extend(result[0])
        count += result[1]
        if progress:
            progress(count, 0)
    run_unordered(((None, explore_job, (reference, values, bounds, root, options, share,
                                        record))
                   for root in roots), collect, workers=workers, window=len(roots))
    return done, count
