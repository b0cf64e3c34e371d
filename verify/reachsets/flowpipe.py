"""A flowpipe: boxes that enclose every run from an initial set, piece by piece in time.

A :class:`Flowpipe` is a list of :class:`Segment` (one stretch of flow in one mode, for
one box of initial states): for each time piece of the stretch, an interval of global
time and a box of the state. Every run from the initial set is, at each time ``t`` it
spends in a mode, inside the box of some piece of that mode whose time interval holds
``t`` (:meth:`Flowpipe.contains` is that test, the one the soundness tests apply to
simulated runs). Its bounds are the hull of its boxes, overall (:meth:`Flowpipe.bounds`)
or per mode (:meth:`Flowpipe.mode_bounds`).

Example
-------
>>> import numpy as np
>>> seg = Segment("fall", (), "bounce", (0.5, 0.5), np.array([[0.0, 0.5]]),
...               np.array([[[0.0, 1.0], [-5.0, 0.0]]]))
>>> fp = Flowpipe(("h", "v"), (seg,))
>>> fp.bounds()["v"], fp.contains("fall", 0.25, [0.5, -2.0]), fp.contains("fall", 0.75, [0.5, -2.0])
([-5.0, 0.0], True, False)
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Segment", "Flowpipe"]


@dataclass(frozen=True)
class Segment:
    """One stretch of flow in ``mode`` after the transitions ``edges``, ended by ``end``
    (an edge id, ``horizon``, ``terminal``, ``stopped`` or ``continue``); ``dwell`` encloses
    its duration; ``times[k]`` (low, high) and ``boxes[k]`` (variables x (low, high))
    enclose the global time and the state over time piece ``k``."""

    mode: str
    edges: tuple[str, ...]
    end: str
    dwell: tuple[float, float]
    times: np.ndarray
    boxes: np.ndarray

    def hull(self) -> np.ndarray:
        """The box (variables x (low, high)) of all the pieces."""
        return np.stack([self.boxes[:, :, 0].min(axis=0), self.boxes[:, :, 1].max(axis=0)],
                        axis=1)

    def to_json(self, variables: Sequence[str]) -> dict:
        return {"mode": self.mode, "edges": list(self.edges), "end": self.end,
                "dwell": list(self.dwell),
                "t": [float(self.times[:, 0].min()), float(self.times[:, 1].max())],
                "box": {v: [float(lo), float(hi)] for v, (lo, hi) in zip(variables,
                                                                        self.hull())}}


@dataclass(frozen=True)
class Flowpipe:
    """The segments of every run from an initial set over ``variables`` (names)."""

    variables: tuple[str, ...]
    segments: tuple[Segment, ...]

    def __len__(self) -> int:
        return len(self.segments)

    @property
    def pieces(self) -> int:
        """How many boxes the flowpipe holds."""
        return sum(len(s.times) for s in self.segments)

    def bounds(self, mode: str | None = None) -> dict[str, list[float]]:
        """Variable -> [low, high] over every box (of ``mode`` only, if given); ``t``
        included (the global time) when it is not a state variable."""
        segs = [s for s in self.segments if mode is None or s.mode == mode]
        if not segs:
            return {}
        lo = np.min([s.boxes[:, :, 0].min(axis=0) for s in segs], axis=0)
        hi = np.max([s.boxes[:, :, 1].max(axis=0) for s in segs], axis=0)
        out = {v: [float(a), float(b)] for v, a, b in zip(self.variables, lo, hi)}
        out.setdefault("t", self.time(mode))
        return out

    def time(self, mode: str | None = None) -> list[float]:
        """[low, high] of the global times at which some run is in ``mode`` (any mode)."""
        segs = [s for s in self.segments if mode is None or s.mode == mode]
        return [float(min(s.times[:, 0].min() for s in segs)),
                float(max(s.times[:, 1].max() for s in segs))]

    def modes(self) -> list[str]:
        """The modes the flowpipe reaches, in order of first appearance."""
        return list(dict.fromkeys(s.mode for s in self.segments))

    def mode_bounds(self) -> dict[str, dict]:
        """Mode -> {``t``: [low, high] of the time spent reachable there, ``bounds``}."""
        return {m: {"t": self.time(m), "bounds": self.bounds(m)} for m in self.modes()}

    def contains(self, mode: str, t: float, state: Sequence[float], tol: float = 0.0
                 ) -> bool:
        """Whether some piece of ``mode`` whose time interval holds ``t`` holds ``state``
        (each bound widened by ``tol`` times the magnitude of the bound, at least 1)."""
        return bool(self.contains_all(mode, np.array([t]), np.asarray([state]), tol)[0])

    def contains_all(self, mode: str, t: np.ndarray, states: np.ndarray, tol: float = 0.0
                     ) -> np.ndarray:
        """:meth:`contains` for many points at once: ``t`` (points), ``states`` (points x
        variables) -> bool per point."""
        t = np.asarray(t, dtype=float)
        x = np.asarray(states, dtype=float)
        found = np.zeros(len(t), dtype=bool)
        for s in self.segments:
            if s.mode != mode:
                continue
            times = s.times + tol * np.maximum(1.0, np.abs(s.times)) * np.array([-1.0, 1.0])
            boxes = s.boxes + tol * np.maximum(1.0, np.abs(s.boxes)) * np.array([-1.0, 1.0])
            for k in range(len(times)):
                left = ~found
                if not left.any():
                    return found
                ok = left & (times[k, 0] <= t) & (t <= times[k, 1])
                if ok.any():
                    inside = ((boxes[k, :, 0] <= x[ok]) & (x[ok] <= boxes[k, :, 1])).all(axis=1)
                    found[np.flatnonzero(ok)[inside]] = True
        return found
