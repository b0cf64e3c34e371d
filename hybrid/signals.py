"""Input signals: an input (an uncontrolled variable) whose level changes along a run.

An input (:attr:`hybrid.automaton.Parameter.is_input`) is held at one value by default:
its default, or the value ``--input NAME=VALUE`` gives. An :class:`InputSignal` instead
holds it piecewise constant: a new level drawn uniformly over the input's range at
``0, period, 2 period, ...``. Level ``k`` comes from the seed and ``k`` alone, so a run is
reproducible and does not depend on how many levels another input drew. The simulator
stops its segment at each switch and goes on in the same mode with the new level
(:func:`hybrid.simulation.simulate`, ``signals=``); the trace lists the switches.

Example
-------
>>> s = InputSignal("u", 0.5, 1.5, period=2.0, seed=7)
>>> [round(s.level(k), 6) for k in range(3)] == [round(s.level(k), 6) for k in range(3)]
True
>>> all(0.5 <= s.level(k) <= 1.5 for k in range(100))
True
>>> parse_signal("u", "random:7:2", (0.5, 1.5)) == s
True
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import OptionError

__all__ = ["InputSignal", "parse_signal"]


@dataclass(frozen=True)
class InputSignal:
    """Input ``name`` held at a level drawn uniformly over ``[low, high]`` for each
    ``period`` (seconds), from ``seed``."""

    name: str
    low: float
    high: float
    period: float
    seed: int

    def __post_init__(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high) and
                self.low <= self.high):
            raise OptionError(f"input {self.name}: a signal needs a bounded range, got "
                              f"[{self.low:g}, {self.high:g}]")
        if not (math.isfinite(self.period) and self.period > 0):
            raise OptionError(f"input {self.name}: the period must be a positive number of "
                              f"seconds, got {self.period!r}")

    def level(self, k: int) -> float:
        """The level over ``[k period, (k + 1) period)``."""
        return float(np.random.default_rng([self.seed, k]).uniform(self.low, self.high))

    def switch_time(self, k: int) -> float:
        """When level ``k`` begins."""
        return k * self.period

    def __str__(self) -> str:
        return f"random:{self.seed}:{self.period:g}"


def parse_signal(name: str, text: str, input_range: tuple[float, float]) -> InputSignal:
    """The signal ``random:SEED:PERIOD`` for input ``name`` over ``input_range``.

    Raises
    ------
    OptionError
        A malformed text, a seed that is not a whole number, a bad period or an unbounded
        range, naming the input.
    """
    head, _, rest = text.partition(":")
    seed, _, period = rest.partition(":")
    if head != "random" or not period:
        raise OptionError(f"input {name}: expected random:SEED:PERIOD, got {text!r}")
    if not seed.isdigit():
        raise OptionError(f"input {name}: the seed must be a whole number, got {seed!r}")
    try:
        dt = float(period)
    except ValueError:
        raise OptionError(f"input {name}: the period must be a number of seconds, got "
                          f"{period!r}") from None
    lo, hi = (float(v) for v in input_range)
    return InputSignal(name, lo, hi, dt, int(seed))
