"""``simulate_batch()``: many runs of one automaton at once, identical to ``simulate()``.

A sweep runs thousands of engagements of one automaton that differ only in parameters and
initial values. :func:`simulate_batch` keeps one driver state per run (the driver of
:func:`hybrid.simulation.simulate`: event choice by priority, resets, Zeno detection,
statuses) and advances them together: at every step the live runs are grouped by their
current mode, and each group goes through the batch exact engine
(:class:`hybrid.engines.batch.BatchExactEngine`) as arrays. Small groups, modes without a
closed form and runs the batch engine hands back go through the scalar exact engine, so
the traces are those :func:`hybrid.simulation.simulate` returns with ``engine="exact"``,
event by event and bit for bit (tests/test_batch.py compares them).

Example
-------
>>> from hybrid.registry import load_model
>>> from hybrid.simulation import simulate
>>> H = load_model("bouncing_ball")
>>> runs = [{"h0": h} for h in (1.0, 2.0, 4.905)]
>>> batch = simulate_batch(H, runs, t_end=3.0)
>>> [tr.status for tr in batch]
['zeno', 't_end', 't_end']
>>> batch[1].to_json() == simulate(H, parameters=runs[1], t_end=3.0).to_json()
True
"""
from __future__ import annotations

import gc
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .automaton import HybridAutomaton
from .compiled import compile_automaton
from .engines import ExactEngine, Tolerances
from .engines.batch import BatchExactEngine
from .simulation import _DEFAULT_TOLERANCES, _initial, _Run, _trace, check_run_options
from .simulation import parameter_vector, simulate
from .trace import Trace
from .vectorized import array_function, columns

__all__ = ["simulate_batch", "MIN_GROUP"]

MIN_GROUP = 8
"""Groups of fewer runs in one mode go through the scalar engine (numpy's call overhead
is larger than the work)."""


def simulate_batch(H: HybridAutomaton, parameters: Sequence[Mapping[str, Any] | None], *,
                   t_end: float = 100.0, max_events: int = 10_000,
                   initial: Sequence[Mapping[str, float] | None] | None = None,
                   tolerances: Tolerances | None = None,
                   min_group: int = MIN_GROUP) -> list[Trace]:
    """One :class:`hybrid.trace.Trace` per entry of ``parameters`` (exact engine).

    Parameters
    ----------
    H : HybridAutomaton
    parameters : sequence of mappings
        Parameter overrides of each run (``None`` or ``{}``: the defaults).
    t_end, max_events, tolerances :
        As for :func:`hybrid.simulation.simulate`, the same for every run.
    initial : sequence of mappings, optional
        Initial-value overrides of each run, by variable name.
    min_group : int
        Smallest group of runs in one mode that is advanced as arrays.

    Raises
    ------
    ModelError, OptionError
        As :func:`hybrid.simulation.simulate` does, for the first run that has them.
    """
    check_run_options(t_end=t_end, max_events=max_events, engine="exact")
    if H.chosen_resets:  # values picked per jump: the scalar driver's, run by run
        return [simulate(H, parameters=p, t_end=t_end, max_events=max_events,
                         initial=initial[k] if initial is not None else None,
                         tolerances=tolerances) for k, p in enumerate(parameters)]
    paused = gc.isenabled()
    gc.disable()  # many small objects, no cycles: collecting while they are made costs 1/3
    try:
        return _simulate_batch(H, parameters, t_end=t_end, max_events=max_events,
                               initial=initial, tolerances=tolerances, min_group=min_group)
    finally:
        if paused:
            gc.enable()


def _simulate_batch(H, parameters, *, t_end, max_events, initial, tolerances, min_group):
    tol = tolerances if tolerances is not None else _DEFAULT_TOLERANCES
    C = compile_automaton(H, jet_order=tol.jet_order)
    scalar = ExactEngine(C, tol)
    batch = BatchExactEngine(C, tol)
    t_end = float(t_end)
    runs, starts = [], []
    for k, overrides in enumerate(parameters):
        p = parameter_vector(C, H, overrides)
        x0, m0 = _initial(C, H, p, initial[k] if initial is not None else None, None)
        run = _Run(C, scalar, tol, p, t_end, max_events)
        run.policy = "urgent" if H.may_edges else ""  # the batch takes may edges at once
        run.begin(m0, x0)
        runs.append(run)
        starts.append((x0, m0))
    params = _Parameters([run.p for run in runs])
    live = list(range(len(runs)))
    while live:
        groups: dict[int, list[int]] = {}
        for k in live:
            run = runs[k]
            mode = run.next_mode()
            if mode is not None:
                groups.setdefault(mode.index, []).append(k)
        for m, members in groups.items():
            mode = C.modes[m]
            if len(members) < min_group or not batch.supports(mode):
                for k in members:
                    runs[k].step(mode)
                continue
            _advance(batch, mode, [runs[k] for k in members], params.of(members), t_end)
        live = [k for k in live if not runs[k].status]
    return [_trace(H, C, run, "exact", run.p, x0, m0)
            for run, (x0, m0) in zip(runs, starts)]


class _Parameters:
    """The runs' parameter vectors by column: a column the same in every run stays the
    run's own value (a float or an int), one that differs is an array."""

    def __init__(self, vectors: Sequence[tuple]):
        columns = list(zip(*vectors)) if vectors else []
        self.constant = [all(v == c[0] and type(v) is type(c[0]) for v in c) for c in columns]
        self.values = [c[0] if same else np.array(c, dtype=float)
                       for c, same in zip(columns, self.constant)]

    def of(self, rows: Sequence[int]) -> list:
        """The columns for the runs ``rows``."""
        index = np.asarray(rows)
        return [v if same else v[index] for v, same in zip(self.values, self.constant)]


def _advance(batch: BatchExactEngine, mode, runs: list[_Run], P: list, t_end: float) -> None:
    """One segment of every run in ``runs`` (all in ``mode``), as arrays where possible:
    the segment, then the reset and impulse of each run's one enabled edge."""
    t0 = np.array([r.t for r in runs])
    X = np.array([r.x for r in runs], dtype=float)
    outs = batch.segments(mode, t0, X, P, t_end)
    fired = _resets(batch.compiled, runs, outs, P)
    for k, (run, out) in enumerate(zip(runs, outs)):
        if out is None:
            run.step(mode)
        else:
            run.apply(mode, out, fired.get(k))


def _resets(C, runs: list[_Run], outs: list, P: list) -> dict[int, tuple]:
    """``(post, impulse)`` by run position, for the runs whose segment ended with exactly
    one enabled edge, computed per edge as arrays (:mod:`hybrid.vectorized`); a run
    missing from the result is fired by the scalar driver."""
    by_edge: dict[int, list[int]] = {}
    for k, out in enumerate(outs):
        if out is not None and out.kind == "event" and len(out.enabled) == 1:
            by_edge.setdefault(out.enabled[0], []).append(k)
    fired: dict[int, tuple] = {}
    for e, rows in by_edge.items():
        edge = C.edges[e]
        if len(rows) < MIN_GROUP:
            continue
        reset = array_function(edge.reset.function()) if edge.reset else None
        impulse = array_function(edge.impulse.function()) if edge.impulse else None
        if (edge.reset and reset is None) or (edge.impulse and impulse is None):
            continue
        index = np.asarray(rows)
        pre = np.array([outs[k].x for k in rows], dtype=float)
        xs = list(pre.T)
        sub = [v[index] if isinstance(v, np.ndarray) else v for v in P]
        try:
            with np.errstate(divide="raise", over="raise", invalid="raise", under="ignore"):
                post = columns(reset, xs, sub, len(rows)).tolist() if reset else None
                imp = columns(impulse, xs, sub, len(rows))[:, 0].tolist() if impulse \
                    else None
        except (FloatingPointError, ArithmeticError, ValueError):
            continue
        for i, k in enumerate(rows):
            fired[k] = (tuple(post[i]) if post is not None else outs[k].x,
                        imp[i] if imp is not None else None)
    return fired
