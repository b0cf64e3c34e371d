"""Safety verdicts: can a run from the initial set reach the forbidden set?

:func:`verify_safety` answers with a :class:`SafetyResult`:

* ``safe``: every box of the initial set has a flowpipe (:mod:`.polynomial`) that encloses
  all its runs up to the horizon, and no box of it meets a forbidden region (decided in
  affine arithmetic, :mod:`.regions`). The proof covers the runs up to ``horizon`` and
  ``max_jumps`` transitions (``up_to`` says which limits some run reached: none means
  every run ended in a terminal mode before them, a proof for all time);
* ``unsafe``: a run from a point of the initial set enters the forbidden set, in the
  simulations of both engines (:mod:`.falsify`);
* ``unknown``: neither, with where the flowpipe meets the forbidden set and what was
  tried.

When the flowpipe of a box meets the forbidden set, points of that box are simulated
first (its centre and corners); if none is a counterexample the box is halved along its
widest side (relative to the initial set) and both halves get flowpipes of their own,
until every box is proved, a counterexample is found, or ``max_sets`` boxes were tried;
then seeded random points of the whole set are simulated (``falsify`` in all).

Example
-------
>>> from hybrid.registry import load_model
>>> r = verify_safety(load_model("gearbox"))
>>> r.verdict, [round(x, 2) for x in r.pipe.bounds("meshed")["I"]]
('safe', [16.68, 16.97])
>>> verify_safety(load_model("gearbox:GRBX01-I16")).verdict
'unsafe'
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hybrid.automaton import HybridAutomaton
from hybrid.errors import ModelError, OptionError
from hybrid.expressions import to_text
from hybrid.sets import Region

from .falsify import candidates, region_tests, replay_first
from .flowpipe import Flowpipe, Segment
from .linear import linear_flowpipe
from .polynomial import DEFAULT_PIECES, flowpipe
from .relational import relational_flowpipe
from .start import Start, starts

__all__ = ["verify_safety", "SafetyResult", "VERDICTS", "DEFAULT_HORIZON",
           "DEFAULT_MAX_SETS", "DEFAULT_FALSIFY"]

VERDICTS = ("safe", "unsafe", "unknown")
DEFAULT_HORIZON = 10.0
"""The horizon when neither the caller nor the model gives one (model time units)."""
DEFAULT_MAX_SETS = 64
"""Boxes of the initial set that may get a flowpipe of their own (refinement budget)."""
DEFAULT_FALSIFY = 64
"""Initial points simulated when the flowpipe cannot prove safety."""
MAX_MEETS = 20
"""Places where the flowpipe meets the forbidden set that a result lists."""


@dataclass
class SafetyResult:
    """What :func:`verify_safety` found (see the module docstring).

    ``pipe`` holds the segments of every box that was kept (not split further);
    ``meets`` lists where it meets the forbidden set (mode, time, box, region);
    ``undecided`` the reasons the validated runs gave up on some box; ``tried`` what was
    done, in words; ``counterexample`` the replayed run for ``unsafe``.
    """

    model: str
    verdict: str
    regions: tuple[Region, ...]
    starts: tuple[Start, ...]
    pipe: Flowpipe
    horizon: float
    max_jumps: int
    seconds: float = 0.0
    boxes: int = 0
    up_to: tuple[str, ...] = ()
    meets: list[dict] = field(default_factory=list)
    undecided: list[str] = field(default_factory=list)
    tried: list[str] = field(default_factory=list)
    counterexample: dict | None = None
    methods: tuple[str, ...] = ()
    semantics: str = "urgent"

    def bounds(self) -> dict[str, list[float]]:
        return self.pipe.bounds() if len(self.pipe) else {}

    def to_json(self, segments: bool = True) -> dict[str, Any]:
        """The verdict with the contract's keys (``verdict``, ``bounds``, ``modes``,
        ``counterexample``, ``sets``, ``seconds``) and more."""
        out = {"model": self.model, "verdict": self.verdict,
               "forbidden": [{"mode": r.mode, "condition": to_text(r.condition)}
                             for r in self.regions],
               "initial": [s.to_json() for s in self.starts],
               "horizon": self.horizon, "max_jumps": self.max_jumps,
               "semantics": self.semantics,
               "up_to": list(self.up_to), "methods": list(self.methods),
               "bounds": self.bounds(), "modes": self.pipe.mode_bounds() if len(self.pipe)
               else {},
               "counterexample": self.counterexample, "sets": self.pipe.pieces,
               "segments_count": len(self.pipe), "boxes": self.boxes,
               "meets": self.meets[:MAX_MEETS], "undecided": self.undecided[:MAX_MEETS],
               "tried": self.tried, "seconds": round(self.seconds, 3)}
        if segments:
            out["segments"] = [s.to_json(self.pipe.variables) for s in self.pipe.segments]
        return out


@dataclass
class _Box:
    start: Start
    pipe: Flowpipe | None = None
    complete: bool = False
    reasons: tuple[str, ...] = ()
    meets: list = field(default_factory=list)
    limits: frozenset = frozenset()
    method: str = ""
    deferred: bool = False
    """A complete flowpipe that meets the forbidden set, with the box-hull affine method
    still to try once the box's corners gave no counterexample."""


def verify_safety(H: HybridAutomaton, *, init: Mapping[str, tuple[float, float]] | None = None,
                  forbidden: Sequence[Region] | None = None, horizon: float | None = None,
                  max_jumps: int = 400, semantics: str | None = None,
                  max_sets: int = DEFAULT_MAX_SETS, falsify: int = DEFAULT_FALSIFY,
                  pieces: int = DEFAULT_PIECES, constant_inputs: bool = False,
                  progress=None, workers: int = 1) -> SafetyResult:
    """Decide whether a run of ``H`` from its initial set can reach the forbidden set.

    Parameters
    ----------
    H : HybridAutomaton
    init : mapping, optional
        Name -> (low, high) for state variables and parameters (:func:`.start.starts`);
        the model's initial set by default.
    forbidden : regions, optional
        The forbidden set; the model's specification by default.
    horizon, max_jumps : float, int
        How far the flowpipes go (time, transitions); ``horizon`` defaults to the
        specification's (a SpaceEx .cfg's ``time-horizon``), else :data:`DEFAULT_HORIZON`.
    semantics : {"urgent", "may"}, optional
        ``urgent``: the simulator's reading, an edge fires as soon as its guard holds;
        ``may``: SpaceEx's, an edge may fire whenever its guard holds (the affine and
        linearised methods; its runs include the urgent ones, and a counterexample is an
        urgent run, which is a may run too). Default: ``may`` when the model has
        may-transitions (``Edge.urgent`` false), else ``urgent``.
    max_sets, falsify, pieces : int
        The refinement budget (boxes), the simulated points, time pieces per stretch.
    constant_inputs : bool
        Accept inputs, held constant along each run.
    progress : callable, optional
        Called with ``(boxes done, boxes waiting)``.
    workers : int
        Processes that replay the initial points of the falsification (the same answer
        as one process: :func:`.falsify.replay_first`).

    Raises
    ------
    OptionError, ModelError
        No forbidden set, bad limits, an unsupported semantics, unknown names.
    """
    began = time.process_time(), time.perf_counter()
    if semantics is None:
        semantics = "may" if H.may_edges else "urgent"
    if semantics not in ("urgent", "may"):
        raise OptionError(f"--semantics {semantics}: expected urgent or may")
    regions = tuple(forbidden if forbidden is not None else H.specification.forbidden)
    if not regions:
        raise OptionError(f"model '{H.name}' has no forbidden set: give one (--forbidden)")
    if horizon is None:
        horizon = H.specification.horizon or DEFAULT_HORIZON
    if not (math.isfinite(horizon) and horizon > 0):
        raise OptionError(f"--horizon must be a positive number, got {horizon}")
    if max_jumps < 1 or max_sets < 1 or falsify < 0 or pieces < 1 or workers < 1:
        raise OptionError("--max-jumps, --max-sets, --pieces and --workers must be at least "
                          "1, --falsify at least 0")
    for r in regions:
        if r.mode is not None:
            H.mode(r.mode)
    tests = region_tests(H, regions)
    all_starts = starts(H, init, constant_inputs=constant_inputs)
    _check_free_names(regions, all_starts)
    widths = _widths(all_starts)
    result = SafetyResult(H.name, "unknown", regions, tuple(all_starts),
                          Flowpipe(tuple(v.name for v in H.variables), ()), horizon,
                          int(max_jumps), semantics=semantics)
    waiting = [_Box(s) for s in all_starts]
    kept: list[_Box] = []
    tried_points: set = set()
    simulated = 0
    while waiting:
        box = waiting.pop(0)
        _run(H, box, tests, horizon, max_jumps, pieces, semantics)
        result.boxes += 1
        if progress:
            progress(result.boxes, len(waiting))
        if box.complete and not box.meets:
            kept.append(box)
            continue
        # a counterexample first: the centre and the corners of this box
        points = [p for p in candidates(all_starts, [box.start], 1 + 2 ** min(10, len(
            box.start.free))) if _key(p) not in tried_points][:max(0, falsify - simulated)]
        tried_points.update(_key(p) for p in points)
        found, tried = replay_first(H, points, regions, horizon=horizon, max_jumps=max_jumps,
                                    workers=workers)
        simulated += tried
        if found:
            return _finish(result, "unsafe", kept + [box] + waiting, began,
                           counterexample=found, simulated=simulated)
        if box.deferred:   # a costlier method may still prove it
            box.deferred = False
            _affine(H, box, tests, horizon, max_jumps, semantics)
            if box.complete and not box.meets:
                kept.append(box)
                continue
        # a linearised flow's remainder grows with the square of the box: halves help
        split = _halves(box.start, widths) if box.reasons == () or box.complete or \
            box.method == "affine (linearised)" else None
        if split and result.boxes + len(waiting) + 2 <= max_sets:
            waiting += [_Box(s) for s in split]
        else:
            kept.append(box)
    verdict = "safe" if all(b.complete and not b.meets for b in kept) else "unknown"
    if verdict == "unknown":   # random points of the whole set, as many as are left
        points = [p for p in candidates(all_starts, [], max(0, falsify - simulated))
                  if _key(p) not in tried_points]
        found, tried = replay_first(H, points, regions, horizon=horizon, max_jumps=max_jumps,
                                    workers=workers)
        simulated += tried
        if found:
            return _finish(result, "unsafe", kept, began, counterexample=found,
                           simulated=simulated)
    return _finish(result, verdict, kept, began, simulated=simulated)


def _run(H, box: _Box, tests, horizon: float, max_jumps: int, pieces: int,
         semantics: str = "urgent") -> None:
    """The flowpipe of one box, and where it meets the forbidden set."""
    if semantics == "urgent" and not H.chosen_resets and not box.start.varying:
        pipe, runs = flowpipe(H, box.start, horizon=horizon, max_jumps=max_jumps,
                              pieces=pieces)
        box.pipe, box.complete, box.method = pipe, runs.complete, "polynomial"
        box.reasons = tuple(b.reason for b in runs.undecided)
        box.limits = frozenset("horizon" for s in pipe.segments if s.end == "horizon")
    else:   # validated runs follow urgent runs, one successor per jump, constant inputs
        box.pipe, box.complete, box.reasons = Flowpipe(tuple(v.name for v in H.variables),
                                                       ()), False, (
            "unsupported: may" if semantics == "may" else "unsupported: chosen resets"
            if H.chosen_resets else "unsupported: inputs that vary in time",)
    if semantics == "may" and not box.start.varying:
        # SpaceEx's reading: guards and invariants cut whole regions, which relational
        # boundaries (the gearbox's flanks) keep only in zonotopes
        _relational(H, box, tests, horizon, max_jumps, semantics)
        if box.complete:   # if it meets the forbidden set, falsification comes first
            box.deferred = bool(box.meets)
            return
    if any(r.startswith("unsupported:") for r in box.reasons):
        _affine(H, box, tests, horizon, max_jumps, semantics)
        return
    box.meets = _meets(box.pipe, tests)


def _affine(H, box: _Box, tests, horizon: float, max_jumps: int, semantics: str) -> None:
    """The affine method with box-hull jump sets (:mod:`.linear`) on a box; a complete
    flowpipe the box already has (zonotope jump sets, ``may``) is kept unless this one is
    complete and meets the forbidden set in fewer places."""
    before = replace(box) if box.complete else None
    try:   # a flow with no polynomial closed form: affine flows have Taylor steps
        pipe, linear = linear_flowpipe(H, box.start, horizon=horizon, max_jumps=max_jumps,
                                       semantics=semantics)
    except ModelError as exc:
        if before is None:
            box.reasons += (f"affine method: {exc}",)
        return
    box.pipe, box.complete = pipe, linear.complete
    box.method = "affine (linearised)" if linear.linearised else "affine"
    box.reasons = tuple(linear.reasons)
    box.limits = frozenset(linear.limits)
    box.meets = _meets(pipe, tests)
    jumped = any(seg.edges for seg in pipe.segments)
    if box.meets and box.complete and jumped and semantics == "urgent" and \
            not box.start.varying:   # zonotope jumps keep inputs constant
        _relational(H, box, tests, horizon, max_jumps, semantics)
    if before is not None and (not box.complete or len(before.meets) <= len(box.meets)):
        vars(box).update(vars(before))


def _relational(H, box: _Box, tests, horizon: float, max_jumps: int, semantics: str) -> None:
    """Try the affine method with zonotope jump sets (:mod:`.relational`) on a box: under
    ``may`` first, under ``urgent`` when the complete box-hull flowpipe has jumps and
    meets the forbidden set. Keep it when it is complete and the box's flowpipe is not, or
    when it meets the forbidden set in fewer places."""
    try:
        pipe, runs, _ = relational_flowpipe(H, box.start, horizon=horizon,
                                            max_jumps=max_jumps, semantics=semantics)
    except ModelError:   # a linearised flow
        return
    meets = _meets(pipe, tests)
    if runs.complete and (not box.complete or len(meets) < len(box.meets)):
        box.pipe, box.complete, box.method = pipe, True, "affine (zonotope jumps)"
        box.reasons, box.limits, box.meets = (), frozenset(runs.limits), meets


def _meets(pipe: Flowpipe, tests) -> list[dict]:
    """The pieces of ``pipe`` that may meet a forbidden region (one entry per piece)."""
    meets = []
    test_list, t_extra = tests
    for seg in pipe.segments:
        for k in range(len(seg.times)):
            cols = seg.boxes[k]
            if t_extra:
                cols = np.vstack([cols, seg.times[k][None, :]])
            for test in test_list:
                truth = test.on_box(seg.mode, cols)
                if truth is not False:
                    meets.append({"mode": seg.mode, "edges": list(seg.edges),
                                  "t": [float(v) for v in seg.times[k]],
                                  "box": {n: [float(a), float(b)] for n, (a, b) in
                                          zip(pipe.variables, seg.boxes[k])},
                                  "region": {"mode": test.region.mode,
                                             "condition": to_text(test.region.condition)},
                                  "certain": truth is True})
                    break
    return meets


def _finish(result: SafetyResult, verdict: str, boxes: list[_Box], began, *,
            counterexample: dict | None = None, simulated: int = 0) -> SafetyResult:
    done = [b for b in boxes if b.pipe is not None]
    result.verdict = verdict
    result.counterexample = counterexample
    result.pipe = Flowpipe(result.pipe.variables,
                           tuple(s for b in done for s in b.pipe.segments))
    result.meets = [m for b in done for m in b.meets]
    result.undecided = [r for b in done for r in b.reasons]
    result.up_to = tuple(sorted(set().union(*(b.limits for b in done)))) if done else ()
    result.methods = tuple(sorted({b.method for b in done if b.method}))
    proved = sum(1 for b in done if b.complete and not b.meets)
    result.tried = [f"flowpipes of {result.boxes} box(es) of the initial set, {proved} "
                    f"proved to miss the forbidden set",
                    f"{simulated} initial point(s) simulated with both engines"]
    result.seconds = time.perf_counter() - began[1]
    return result


def _widths(all_starts: Sequence[Start]) -> dict[str, float]:
    out: dict[str, float] = {}
    for s in all_starts:
        for n, (lo, hi) in s.free.items():
            out[n] = max(out.get(n, 0.0), hi - lo)
    return out


def _halves(s: Start, widths: Mapping[str, float]) -> list[Start] | None:
    """``s`` halved along its widest free side relative to the initial set (None for a
    point). An input that varies in time is never split: a run may cross from one half of
    its range to the other."""
    free = {n: iv for n, iv in s.free.items() if n not in s.varying}
    if not free:
        return None
    name = max(free, key=lambda n: (free[n][1] - free[n][0]) / (widths.get(n) or 1.0))
    lo, hi = free[name]
    mid = 0.5 * (lo + hi)
    if not lo < mid < hi:
        return None
    out = []
    for part in ((lo, mid), (mid, hi)):
        if name in s.state:
            out.append(replace(s, state={**s.state, name: part}))
        else:
            out.append(replace(s, parameters={**s.parameters, name: part}))
    return out


def _key(point) -> tuple:
    mode, state, params = point
    return mode, tuple(sorted(state.items())), tuple(sorted(params.items()))


def _check_free_names(regions: Sequence[Region], all_starts: Sequence[Start]) -> None:
    names = {n for s in all_starts for n in s.parameters}
    for r in regions:
        used = {x.name for x in r.condition.free_symbols} & names
        if used:
            raise ModelError(f"forbidden set: it uses the free parameter(s) "
                             f"{', '.join(sorted(used))}, which the flowpipe does not "
                             "bound; write the condition over the state")
