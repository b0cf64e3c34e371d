"""The case map of a one-parameter sweep: where along the axis each case of a run holds.

A *case* is the value of a categorical metric of a run (the synchronizer's ``clutch_case``).
Over an axis of equally spaced values (``dtheta0=-pi/N:pi/N:100``), :func:`case_map` runs
every point, then refines each boundary between neighbours of different cases by bisection,
so the end points and shares it reports move continuously with the model's parameters (a
calibration can fit them) instead of jumping from grid point to grid point.

Example
-------
>>> from hybrid.registry import load_model
>>> H = load_model("bouncing_ball")
>>> m = case_map(H, "h0=1:20:20", "impacts", t_end=3.0, refine=20)
>>> [case for case, low, high in m.intervals]      # bounces within 3 s, by drop height
[5, 3, 2, 1]
>>> round(m.low(1), 4), round(9.81 / 2 * (3 / (1 + 2 * 0.8)) ** 2, 4)  # 2nd bounce at 3 s
(6.5303, 6.5303)
>>> round(m.share(1), 4)
0.7089
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .automaton import HybridAutomaton
from .batch import simulate_batch
from .errors import ModelError
from .grid import parse_axis
from .simulation import simulate

__all__ = ["CaseMap", "case_map", "MAX_REFINE"]

MAX_REFINE = 40
"""Most bisection steps per boundary (2**-40 of a grid step is below a double's resolution
for any axis of fewer than a million points)."""


@dataclass(frozen=True)
class CaseMap:
    """The cases along one axis.

    Attributes
    ----------
    axis : str
        The swept parameter.
    start, stop : float
        The axis' end values.
    points : tuple of (value, case, metrics)
        Every grid point, its case and all its metrics.
    intervals : tuple of (case, low, high)
        Maximal stretches of one case, in axis order, with refined end points.
    """

    axis: str
    start: float
    stop: float
    points: tuple[tuple[float, Any, Mapping[str, Any]], ...]
    intervals: tuple[tuple[Any, float, float], ...]

    def cases(self) -> list[Any]:
        """The cases that occur, in order of first occurrence along the axis."""
        return list(dict.fromkeys(c for c, _, _ in self.intervals))

    def low(self, case: Any) -> float | None:
        """The lowest axis value of ``case`` (``None`` if it never occurs)."""
        return min((lo for c, lo, _ in self.intervals if c == case), default=None)

    def high(self, case: Any) -> float | None:
        """The highest axis value of ``case`` (``None`` if it never occurs)."""
        return max((hi for c, _, hi in self.intervals if c == case), default=None)

    def share(self, case: Any) -> float:
        """The fraction of the axis where ``case`` holds (refined end points)."""
        width = abs(self.stop - self.start)
        if width == 0:
            return float(all(c == case for c, _, _ in self.intervals))
        return sum(abs(hi - lo) for c, lo, hi in self.intervals if c == case) / width

    def mean(self, case: Any, metric: str) -> float | None:
        """Mean of ``metric`` over the grid points of ``case`` (``None`` if none has one)."""
        values = [float(m[metric]) for _, c, m in self.points
                  if c == case and isinstance(m.get(metric), (int, float))]
        return sum(values) / len(values) if values else None

    def min(self, case: Any, metric: str) -> float | None:
        """Least ``metric`` over the grid points of ``case`` (``None`` if none has one)."""
        values = [float(m[metric]) for _, c, m in self.points
                  if c == case and isinstance(m.get(metric), (int, float))]
        return min(values) if values else None

    def to_json(self) -> dict[str, Any]:
        return {"axis": self.axis, "start": self.start, "stop": self.stop,
                "intervals": [{"case": c, "low": lo, "high": hi} for c, lo, hi in self.intervals]}


def case_map(H: HybridAutomaton, axis: str, case: str, *,
             parameters: Mapping[str, float] | None = None, t_end: float = 1.0,
             engine: str = "exact", refine: int = 8) -> CaseMap:
    """Run the sweep ``axis`` (``NAME=START:STOP:COUNT``) and map where each ``case`` holds.

    Each boundary between neighbouring points of different cases is refined by ``refine``
    bisection steps (one run each); a boundary sits at the midpoint of its last bracket.

    Raises
    ------
    ModelError
        ``case`` is not a metric of the model, or the axis names no parameter.
    """
    if case not in H.metrics:
        raise ModelError(f"model '{H.name}' has no metric {case!r} "
                         f"(metrics: {', '.join(H.metrics) or 'none'})")
    if not (isinstance(refine, int) and 0 <= refine <= MAX_REFINE):
        raise ModelError(f"refine must be an integer from 0 to {MAX_REFINE}, got {refine!r}")
    base = {**H.parameter_values, **(parameters or {})}
    ax = parse_axis(H, axis, base)

    def run(value: float) -> tuple[Any, Mapping[str, Any]]:
        trace = simulate(H, parameters={**base, ax.name: value}, t_end=t_end, engine=engine)
        return trace.metrics.get(case), trace.metrics

    values = [float(v) for v in ax.values]
    if engine == "exact":  # the grid in one batch: the same traces as one by one
        traces = simulate_batch(H, [{**base, ax.name: v} for v in values], t_end=t_end)
        points = [(v, tr.metrics.get(case), tr.metrics) for v, tr in zip(values, traces)]
    else:
        points = [(v, *run(v)) for v in values]
    intervals: list[list[Any]] = []
    for k, (value, c, _) in enumerate(points):
        if intervals and intervals[-1][0] == c:
            intervals[-1][2] = value
            continue
        if intervals:
            edge = _bisect(run, points[k - 1][0], points[k - 1][1], value, refine)
            intervals[-1][2] = edge
            intervals.append([c, edge, value])
        else:
            intervals.append([c, value, value])
    return CaseMap(ax.name, float(ax.values[0]), float(ax.values[-1]), tuple(points),
                   tuple((c, float(lo), float(hi)) for c, lo, hi in intervals))


def _bisect(run, lo: float, case_lo: Any, hi: float, steps: int) -> float:
    """The point between ``lo`` (of ``case_lo``) and ``hi`` where the case changes first."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi) or not math.isfinite(mid):
            break
        if run(mid)[0] == case_lo:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
