"""Distributions of a sweep's metrics: read a sweep file line by line and summarise.

:func:`summarize` reads the JSON lines of :func:`hybrid.sweeps.sweep` (either ``fields``)
once, keeping one float per run and metric (8 bytes: a million runs of two metrics take
16 MB), and returns a :class:`Summary`: for every numeric metric its mean with a 95 %
confidence interval, its deviation, quantiles and a histogram; for every categorical
metric (strings, or the metrics named as ``cases``) the probability of each value with
its 95 % Wilson interval; the statuses of the runs.

Example
-------
>>> import tempfile, os
>>> from hybrid.registry import load_model
>>> from hybrid.sampling import parse_samples
>>> from hybrid.sweeps import sweep
>>> H = load_model("bouncing_ball")
>>> path = os.path.join(tempfile.mkdtemp(), "ball.jsonl")
>>> _ = sweep(H, parse_samples(H, ["e=uniform:0.5:0.9"], runs=200, seed=1), out=path,
...           workers=1, fields="metrics", keep=False, t_end=5.0)
>>> s = summarize(path)
>>> s.runs, sorted(s.numeric)
(200, ['impacts'])
>>> m = s.numeric["impacts"]
>>> m.low <= m.mean <= m.high and m.minimum >= 1
True
"""
from __future__ import annotations

import math
import os
from array import array
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import OptionError
from .journal import read_journal_lines

__all__ = ["Summary", "MetricSummary", "CaseSummary", "summarize", "wilson_interval"]

Z95 = 1.959963984540054
"""The two-sided 95 % quantile of the standard normal distribution."""


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a proportion ``k/n`` (95 % by default).

    >>> [round(v, 4) for v in wilson_interval(60, 100)]
    [0.502, 0.6906]
    """
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass(frozen=True)
class MetricSummary:
    """A numeric metric over the runs that have it: ``n`` values, their ``mean`` with the
    95 % interval [``low``, ``high``] (normal approximation), ``std``, ``quantiles``
    (5, 25, 50, 75, 95 %), and a histogram: ``counts`` over ``edges``."""

    name: str
    n: int
    mean: float
    low: float
    high: float
    std: float
    minimum: float
    maximum: float
    quantiles: dict[str, float]
    edges: tuple[float, ...] = field(repr=False)
    counts: tuple[int, ...] = field(repr=False)
    values: np.ndarray = field(repr=False, compare=False)


@dataclass(frozen=True)
class CaseSummary:
    """A categorical metric: value -> (count, probability, Wilson 95 % low, high)."""

    name: str
    n: int
    values: dict[str, tuple[int, float, float, float]]


@dataclass(frozen=True)
class Summary:
    """What :func:`summarize` found in a sweep file."""

    path: str
    runs: int
    statuses: dict[str, int]
    numeric: dict[str, MetricSummary]
    cases: dict[str, CaseSummary]

    def to_json(self) -> dict:
        """A JSON-ready dict (histograms included, the raw values not)."""
        return {
            "path": self.path, "runs": self.runs, "statuses": self.statuses,
            "numeric": {k: {"n": m.n, "mean": m.mean, "mean_95": [m.low, m.high],
                            "std": m.std, "min": m.minimum, "max": m.maximum,
                            "quantiles": m.quantiles,
                            "histogram": {"edges": list(m.edges), "counts": list(m.counts)}}
                        for k, m in self.numeric.items()},
            "cases": {k: {"n": c.n, "values": {v: {"count": n, "probability": p,
                                                   "probability_95": [lo, hi]}
                                               for v, (n, p, lo, hi) in c.values.items()}}
                      for k, c in self.cases.items()},
        }


def _case_key(value) -> str:
    return "null" if value is None else str(value)


def summarize(path: str | os.PathLike, *, metrics: Sequence[str] | None = None,
              cases: Sequence[str] = (), bins: int = 50) -> Summary:
    """Summarise the runs of the sweep file ``path`` (module docstring).

    ``metrics`` limits the metrics summarised (default: all); a metric named in ``cases``
    is counted by value even if it is a number (``clutch_case``). Runs without a value of
    a metric (``None``) are left out of that metric's numbers.

    Raises
    ------
    OptionError
        Not a sweep file, a line that is not a run, or a metric named that no run has.
    """
    numbers: dict[str, array] = {}
    counts: dict[str, dict[str, int]] = {}
    statuses: dict[str, int] = {}
    runs = 0
    wanted = None if metrics is None else set(metrics) | set(cases)
    for number, row in read_journal_lines(path, kind="sweep"):
        if type(row.get("index")) is not int or not isinstance(row.get("metrics", {}), dict):
            raise OptionError(f"{path}: line {number} is not a sweep result")
        runs += 1
        status = str(row.get("status"))
        statuses[status] = statuses.get(status, 0) + 1
        for name, value in (row.get("metrics") or {}).items():
            if wanted is not None and name not in wanted:
                continue
            if name in cases or isinstance(value, str):
                box = counts.setdefault(name, {})
                box[_case_key(value)] = box.get(_case_key(value), 0) + 1
            elif isinstance(value, (int, float)) and not isinstance(value, bool) \
                    and math.isfinite(value):
                numbers.setdefault(name, array("d")).append(float(value))
            else:
                numbers.setdefault(name, array("d"))
    for name in wanted or ():
        if name not in numbers and name not in counts:
            raise OptionError(f"{path}: no run has the metric {name!r}")
    numeric = {name: _numeric(name, np.frombuffer(values, dtype=float), bins)
               for name, values in sorted(numbers.items()) if name not in counts}
    case_out = {}
    for name, box in sorted(counts.items()):
        n = sum(box.values())
        case_out[name] = CaseSummary(name, n, {
            v: (k, k / n, *wilson_interval(k, n)) for v, k in sorted(box.items())})
    return Summary(str(path), runs, statuses, numeric, case_out)


def _numeric(name: str, v: np.ndarray, bins: int) -> MetricSummary:
    n = len(v)
    if n == 0:
        nan = math.nan
        return MetricSummary(name, 0, nan, nan, nan, nan, nan, nan, {}, (), (), v)
    mean = float(v.mean())
    std = float(v.std(ddof=1)) if n > 1 else 0.0
    half = Z95 * std / math.sqrt(n)
    q = np.quantile(v, [0.05, 0.25, 0.5, 0.75, 0.95])
    lo, hi = float(v.min()), float(v.max())
    hist, edges = np.histogram(v, bins=bins, range=(lo, hi if hi > lo else lo + 1.0))
    return MetricSummary(name, n, mean, mean - half, mean + half, std, lo, hi,
                         {k: float(x) for k, x in zip(("5%", "25%", "50%", "75%", "95%"), q)},
                         tuple(float(e) for e in edges), tuple(int(c) for c in hist), v)
