"""Zeno detection: events that accumulate at a finite time.

After every event the driver asks :func:`accumulation_time` whether the most recent
events repeat one cycle of edges (period 1 to ``max_period``) ``cycles`` times with cycle
durations that shrink geometrically at a constant ratio ``r < 1``. If so the events
accumulate at ``T + D * r / (1 - r)`` (``T`` the last cycle's end, ``D`` its duration:
the sum of the remaining geometric series). A cycle that takes no time at all (within
``time_tol``) accumulates at once.

Example
-------
>>> times = [1.0, 2.0, 2.5, 2.75, 2.875]        # gaps 1, 1/2, 1/4, 1/8
>>> accumulation_time(times, ["b"] * 5)
3.0
>>> accumulation_time(times, ["a", "b", "a", "b", "c"]) is None
True
"""
from __future__ import annotations

from collections.abc import Sequence

__all__ = ["accumulation_time"]


def _period_repeats(edges: Sequence[str], period: int, cycles: int) -> bool:
    n = len(edges)
    return all(edges[n - 1 - i] == edges[n - 1 - i - period]
               for i in range(period * (cycles - 1)))


def accumulation_time(times: Sequence[float], edges: Sequence[str], *, cycles: int = 4,
                      ratio_tol: float = 1e-6, time_tol: float = 1e-12,
                      max_period: int = 8) -> float | None:
    """Estimated accumulation time of the events, or ``None`` when they do not look Zeno.

    Parameters
    ----------
    times, edges : sequences
        Event times and edge ids, oldest first.
    cycles : int
        Number of cycle durations that must shrink at one ratio.
    ratio_tol : float
        Largest difference between the ratios of consecutive cycle durations.
    """
    n = len(times)
    if n < cycles + 1 or edges[-1] not in edges[max(0, n - 1 - max_period):n - 1]:
        return None  # a cycle of period k needs edges[-1] == edges[-1 - k]
    for period in range(1, max_period + 1):
        if n < cycles * period + 1:
            break
        if not _period_repeats(edges, period, cycles):
            continue
        ends = [times[n - 1 - k * period] for k in range(cycles + 1)]
        durations = [ends[k] - ends[k + 1] for k in range(cycles)]
        if all(d <= time_tol for d in durations):
            return times[-1]
        if any(d <= 0.0 for d in durations):
            continue
        ratios = [durations[k] / durations[k + 1] for k in range(cycles - 1)]
        r = ratios[0]
        if 0.0 < r < 1.0 - ratio_tol and all(abs(q - r) <= ratio_tol for q in ratios):
            return ends[0] + durations[0] * r / (1.0 - r)
    return None
