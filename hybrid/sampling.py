"""Monte-Carlo samples of parameters: ``NAME=uniform:LO:HI`` or ``NAME=normal:MU:SIGMA``.

:class:`Samples` is a sequence of ``runs`` parameter points. Point ``i`` is drawn from its
own generator, ``numpy.random.default_rng([seed, i])``, one value per distribution in the
order given, so a point does not depend on which process draws it, on the points drawn
before it, or on how many runs the study has: a sweep over samples can be resumed,
distributed and extended, and it never holds the points in memory. The bounds may be
expressions of the parameters (``dtheta0=uniform:-pi/N:pi/N``).

Example
-------
>>> from hybrid.registry import load_model
>>> H = load_model("bouncing_ball")
>>> S = parse_samples(H, ["e=uniform:0.5:0.9", "h0=normal:10:0.5"], runs=1000, seed=7)
>>> len(S), S[3] == parse_samples(H, ["e=uniform:0.5:0.9", "h0=normal:10:0.5"],
...                                 runs=5, seed=7)[3]
(1000, True)
>>> sorted(S[0])
['e', 'h0']
>>> all(0.5 <= S[i]["e"] < 0.9 for i in range(1000))
True
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .automaton import HybridAutomaton
from .errors import OptionError
from .grid import evaluate_value

__all__ = ["Distribution", "Samples", "parse_samples", "MAX_RUNS"]

MAX_RUNS = 100_000_000
"""Most runs a sample may have."""

_KINDS = {"uniform": ("LO", "HI"), "normal": ("MU", "SIGMA")}


@dataclass(frozen=True)
class Distribution:
    """One sampled parameter: ``uniform`` on [a, b) or ``normal`` with mean a, deviation b."""

    name: str
    kind: str
    a: float
    b: float

    def text(self) -> str:
        return f"{self.name}={self.kind}:{self.a!r}:{self.b!r}"


@dataclass(frozen=True)
class Samples(Sequence):
    """``runs`` points, point ``i`` drawn from ``default_rng([seed, i])`` (module docstring)."""

    distributions: tuple[Distribution, ...]
    runs: int
    seed: int

    def __len__(self) -> int:
        return self.runs

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(self.runs))]
        if i < 0:
            i += self.runs
        if not 0 <= i < self.runs:
            raise IndexError(f"sample {i} out of range 0..{self.runs - 1}")
        rng = np.random.default_rng([self.seed, i])
        out = {}
        for d in self.distributions:
            value = rng.uniform(d.a, d.b) if d.kind == "uniform" else rng.normal(d.a, d.b)
            out[d.name] = float(value)
        return out

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.distributions)

    def fingerprint(self) -> dict:
        """What fixes every point (for a sweep journal's header, instead of the points)."""
        return {"samples": [d.text() for d in self.distributions], "runs": self.runs,
                "seed": self.seed, "generator": "numpy default_rng([seed, index])"}


def _distribution(H: HybridAutomaton, text: str, values: Mapping[str, float]) -> Distribution:
    name, sep, rest = text.partition("=")
    name = name.strip()
    kind, _, bounds = rest.strip().partition(":")
    parts = bounds.split(":")
    if not sep or not name or kind not in _KINDS or len(parts) != 2:
        raise OptionError(f"sample {text!r}: expected NAME=uniform:LO:HI or "
                          "NAME=normal:MU:SIGMA")
    H.parameter(name)  # raises, naming the known parameters
    first, second = _KINDS[kind]
    a = float(evaluate_value(H, parts[0], values, what=f"{first} of {name}"))
    b = float(evaluate_value(H, parts[1], values, what=f"{second} of {name}"))
    if kind == "uniform" and not a < b:
        raise OptionError(f"sample {text!r}: LO must be below HI")
    if kind == "normal" and not (b > 0 and math.isfinite(b)):
        raise OptionError(f"sample {text!r}: SIGMA must be positive")
    return Distribution(name, kind, a, b)


def parse_samples(H: HybridAutomaton, texts: Sequence[str], *, runs: int, seed: int = 0,
                  values: Mapping[str, float] | None = None) -> Samples:
    """Samples from ``NAME=uniform:LO:HI`` / ``NAME=normal:MU:SIGMA`` texts.

    Raises
    ------
    OptionError
        A text of another form, a parameter sampled twice, bad bounds, or ``runs`` or
        ``seed`` out of range.
    ModelError
        A name that is not a parameter.
    """
    if type(runs) is not int or not 1 <= runs <= MAX_RUNS:
        raise OptionError(f"--runs must be an integer from 1 to {MAX_RUNS:,}, got {runs!r}")
    if type(seed) is not int or seed < 0:
        raise OptionError(f"--seed must be a non-negative integer, got {seed!r}")
    values = dict(H.parameter_values) if values is None else values
    found = tuple(_distribution(H, t, values) for t in texts)
    names = [d.name for d in found]
    for name in names:
        if names.count(name) > 1:
            raise OptionError(f"parameter {name!r} is sampled twice")
    if not found:
        raise OptionError("no --sample given")
    return Samples(found, runs, seed)
