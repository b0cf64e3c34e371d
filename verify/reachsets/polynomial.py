"""Flowpipes of piecewise-polynomial flows: closed forms over affine enclosures, exact in time.

Where every mode a run reaches has a polynomial closed form (nilpotent flows: constant
accelerations, clocks, chains of integrators), the state after a dwell ``tau`` is a
polynomial in ``tau`` whose coefficients are polynomials of the entry state. Validated
runs (:mod:`verify.validated`) follow every run from a box of initial states at once with
affine arithmetic: each event time is an affine form of the initial state with a proved
remainder, each exit state the closed form at that time, each reset applied to it. With
recording on they also keep, for every stretch of flow, the closed form evaluated over
``pieces`` equal pieces of ``[0, tau_max]`` (``tau_max`` the largest dwell over the box):
each piece's box encloses the state of every run of the box while it is in the mode at a
time of that piece. No time step is taken: the event times are as tight as the affine
forms, whatever the horizon. A box whose runs cannot be told apart (two guards crossing
together, a grazing contact) is split by the validated runs themselves.

Example
-------
>>> from hybrid.registry import load_model
>>> from verify.reachsets.start import starts
>>> H = load_model("gearbox")
>>> pipe, runs = flowpipe(H, starts(H)[0], horizon=0.3)
>>> runs.complete, pipe.modes()
(True, ['free', 'meshed'])
>>> lo, hi = pipe.bounds("meshed")["I"]
>>> 16.5 < lo < hi < 17.1
True
"""
from __future__ import annotations

import numpy as np

from hybrid.automaton import HybridAutomaton
from hybrid.sets import Region, region_box

from ..validated import validated_runs
from ..validated.results import ValidatedRuns
from .flowpipe import Flowpipe, Segment
from .start import Start, start_model

__all__ = ["flowpipe", "DEFAULT_PIECES"]


def _invariant_box(H: HybridAutomaton, mode, free) -> np.ndarray:
    """The bounds (variables x (low, high)) the one-variable conjuncts of ``mode``'s
    invariant give: every run satisfies the invariant while it is in the mode. A conjunct
    that depends on a free parameter (``free``: names) gives none."""
    region = Region(mode.id, H.expand(mode.invariant))
    values = {s: v for s, v in H.parameter_substitution().items()
              if s.name not in free}
    box = region_box(region, H.state_symbols, values)
    return np.array([box[x] for x in H.state_symbols], dtype=float)


def _segment(v, n: int, invariant: np.ndarray, horizon: float) -> Segment | None:
    """The segment of a recorded visit (``n`` variables, then the clock). Each piece's
    time is the intersection of the runner's window (sums of intervals) and the clock's
    enclosure, cut at the latest time the stretch ends (every run leaves by then, so the
    pieces that begin later hold no run and are dropped); each box but the first (which
    holds the entry instant) is cut to the bounds of the mode's invariant (runs satisfy it
    while they flow; a piece cut to nothing holds no run). None when no piece is left.
    Times stop at the horizon: the flowpipe is the reach set up to it."""
    times = np.stack([np.maximum(v.times[:, 0], v.boxes[:, n, 0]),
                      np.minimum(v.times[:, 1], v.boxes[:, n, 1])], axis=1)
    boxes = v.boxes[:, :n, :]
    if v.exit is not None:
        latest = v.exit[n][1]
        keep = times[:, 0] <= latest
        keep[0] = True
        times, boxes = times[keep], boxes[keep]
        times[:, 1] = np.minimum(times[:, 1], latest)
    times[:, 1] = np.minimum(times[:, 1], horizon)
    cut = np.stack([np.maximum(boxes[:, :, 0], invariant[None, :, 0]),
                    np.minimum(boxes[:, :, 1], invariant[None, :, 1])], axis=2)
    # the first piece holds the entry instant: a run that enters inside a guard leaves at
    # once, even outside the invariant (the simulator tests guards first): not cut
    cut[0] = boxes[0]
    boxes = cut
    keep = (boxes[:, :, 0] <= boxes[:, :, 1]).all(axis=1) & (times[:, 0] <= times[:, 1])
    if not keep.any():
        return None
    return Segment(v.mode, v.edges, v.end, v.dwell, times[keep], boxes[keep])

DEFAULT_PIECES = 16
"""Time pieces per stretch of flow."""
HORIZON_EXTENSIONS = 3
"""Times the validated runs go 25 % further when an event straddles the horizon (the
flowpipe is then cut at the horizon)."""


def flowpipe(H: HybridAutomaton, start: Start, *, horizon: float, max_jumps: int = 400,
             pieces: int = DEFAULT_PIECES, max_boxes: int = 400
             ) -> tuple[Flowpipe, ValidatedRuns]:
    """The flowpipe of the runs of ``H`` from ``start`` up to ``horizon`` (or
    ``max_jumps`` transitions), and the validated runs it comes from (their ``complete``
    says whether every box was decided: only then does the flowpipe enclose every run).

    Raises
    ------
    ModelError, OptionError
        A mode without a polynomial closed form is reported by the validated runs as an
        undecided box (``unsupported: ...``), not raised.
    """
    F, free = start_model(H, start, clock=True)
    t_end = horizon
    for _ in range(HORIZON_EXTENSIONS + 1):
        runs = validated_runs(F, free=free, t_end=t_end, max_events=max_jumps,
                              max_boxes=max_boxes, record=pieces)
        if not any("after the horizon" in b.reason for b in runs.undecided):
            break
        # an event straddles the horizon: follow the runs a little further and cut there
        t_end *= 1.25
    n = len(H.variables)   # then the clock, then the free parameters
    limits = {m.id: _invariant_box(H, m, start.parameters) for m in H.modes}
    segments = tuple(s for s in (_segment(v, n, limits[v.mode], horizon)
                                 for box in runs.boxes for v in box.visits) if s is not None)
    return Flowpipe(tuple(v.name for v in H.variables), segments), runs
