"""Parameter grids and assignments read from text: ``NAME=START:STOP:COUNT``, ``NAME=VALUE``.

Values and bounds are expressions of the model's parameters, read by the restricted parser
:func:`hybrid.expressions.parse_expr` (never ``eval``) and evaluated with the model's
parameter values after the assignments (``--set``) are applied, in the order given:
``dtheta0=-pi/N:pi/N:100`` spans one tooth pitch whatever ``N`` is set to. A grid is the
Cartesian product of its axes, the first axis varying slowest.

Example
-------
>>> from hybrid.registry import load_model
>>> H = load_model("bouncing_ball")
>>> values = apply_assignments(H, ["g=2*4.905"])
>>> grid = parse_grid(H, ["h0=g/2:g:3", "e=0.5:0.7:2"], values)
>>> len(grid), grid.point(1)
(6, {'h0': 4.905, 'e': 0.7})
"""
from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .automaton import HybridAutomaton
from .errors import ModelError, OptionError
from .expressions import parse_expr

__all__ = ["Axis", "Grid", "evaluate_value", "parse_assignment", "apply_assignments",
           "parse_axis", "parse_grid", "grid_from_mapping", "MAX_GRID_POINTS"]

Number = int | float

MAX_GRID_POINTS = 100_000
"""Most points a grid may have (the product of its axes' counts). A sweep keeps every
run's result in memory, so a larger grid would exhaust it; the limit is checked before
anything is allocated."""


@dataclass(frozen=True)
class Axis:
    """One swept parameter and its values."""

    name: str
    values: tuple[Number, ...]


@dataclass(frozen=True)
class Grid:
    """The Cartesian product of axes; point ``i`` is a ``{name: value}`` dict."""

    axes: tuple[Axis, ...]

    def __len__(self) -> int:
        return math.prod(len(a.values) for a in self.axes) if self.axes else 0

    def __iter__(self) -> Iterator[dict[str, Number]]:
        names = [a.name for a in self.axes]
        for combo in itertools.product(*(a.values for a in self.axes)):
            yield dict(zip(names, combo))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    def point(self, index: int) -> dict[str, Number]:
        """The ``index``-th point (first axis slowest)."""
        if not 0 <= index < len(self):
            raise IndexError(f"grid point {index} out of range 0..{len(self) - 1}")
        out = {}
        for axis in reversed(self.axes):
            index, k = divmod(index, len(axis.values))
            out[axis.name] = axis.values[k]
        return {a.name: out[a.name] for a in self.axes}


def _names(H: HybridAutomaton) -> dict[str, sp.Symbol]:
    return {p.name: p.symbol for p in H.parameters}


def evaluate_value(H: HybridAutomaton, text: str, values: Mapping[str, Number], *,
                   what: str = "value") -> Number:
    """Evaluate expression text of the parameters to a finite real number.

    Integers stay integers (``N=30``); everything else becomes a float.

    Raises
    ------
    ParseError
        Text outside the grammar or a name that is not a parameter.
    OptionError
        A value that is not a finite real number.
    """
    expr = parse_expr(text, _names(H), boolean=False)
    subs = {p.symbol: sp.Integer(values[p.name]) if isinstance(values[p.name], int)
            else sp.Float(values[p.name]) for p in H.parameters}
    value = expr.xreplace(subs)
    if isinstance(value, sp.Integer):
        return int(value)
    number = complex(sp.N(value, 17))
    if number.imag != 0 or not math.isfinite(number.real):
        raise OptionError(f"{what} {text!r} is not a finite real number ({sp.N(value)})")
    return number.real


def _split(text: str, what: str) -> tuple[str, str]:
    name, sep, rest = text.partition("=")
    name = name.strip()
    if not sep or not name or not rest.strip():
        form = "START:STOP:COUNT" if what == "grid axis" else "VALUE"
        raise OptionError(f"{what} {text!r}: expected NAME={form}")
    return name, rest


def parse_assignment(H: HybridAutomaton, text: str,
                     values: Mapping[str, Number]) -> tuple[str, Number]:
    """``NAME=VALUE`` with ``VALUE`` an expression of the parameters.

    Raises ``ModelError`` naming the known parameters when ``NAME`` is unknown.
    """
    name, rest = _split(text, "assignment")
    H.parameter(name)
    try:
        return name, evaluate_value(H, rest.strip(), values, what=f"value of {name}")
    except (ModelError, OptionError) as exc:
        raise type(exc)(f"--set {text!r}: {exc}") from None


def apply_assignments(H: HybridAutomaton, texts: Sequence[str]) -> dict[str, Number]:
    """The model's parameter values with each ``NAME=VALUE`` applied in turn."""
    values = dict(H.parameter_values)
    for text in texts:
        name, value = parse_assignment(H, text, values)
        values[name] = value
    return values


_COUNT = re.compile(r"\s*\d+\s*")


def parse_axis(H: HybridAutomaton, text: str, values: Mapping[str, Number]) -> Axis:
    """``NAME=START:STOP:COUNT``: ``COUNT`` equally spaced values, both ends included.

    Raises
    ------
    ModelError
        Unknown parameter (the message names the known ones) or unreadable bounds.
    OptionError
        A malformed axis or a count below 1.
    """
    name, rest = _split(text, "grid axis")
    H.parameter(name)
    parts = rest.split(":")
    if len(parts) != 3 or not _COUNT.fullmatch(parts[2]):
        raise OptionError(f"grid axis {text!r}: expected NAME=START:STOP:COUNT with an "
                          "integer COUNT")
    digits = parts[2].strip().lstrip("0") or "0"
    if len(digits) > len(str(MAX_GRID_POINTS)) or int(digits) > MAX_GRID_POINTS:
        raise OptionError(f"grid axis {_short(text)}: COUNT above the maximum of "
                          f"{MAX_GRID_POINTS:,} grid points")
    count = int(digits)
    if count < 1:
        raise OptionError(f"grid axis {text!r}: COUNT must be at least 1")
    try:
        start = evaluate_value(H, parts[0].strip(), values, what="start")
        stop = evaluate_value(H, parts[1].strip(), values, what="stop")
    except (ModelError, OptionError) as exc:
        raise type(exc)(f"grid axis {text!r}: {exc}") from None
    if count == 1:
        return Axis(name, (start,))
    return Axis(name, tuple(float(v) for v in np.linspace(start, stop, count)))


def _count(text: str) -> int | None:
    """The COUNT of an axis text, when it is a number no longer than the limit allows."""
    count = text.rpartition(":")[2].strip()
    digits = count.lstrip("0") or "0"
    if not count.isdigit() or len(digits) > len(str(MAX_GRID_POINTS)):
        return None  # parse_axis says what is wrong
    return int(digits)


def _short(text: str, width: int = 60) -> str:
    return repr(text) if len(text) <= width else repr(text[:width - 3] + "...")


def parse_grid(H: HybridAutomaton, texts: Sequence[str],
               values: Mapping[str, Number] | None = None) -> Grid:
    """A grid from several axis texts; a parameter may be swept once only."""
    values = dict(H.parameter_values) if values is None else values
    counts = [_count(t) for t in texts]
    if math.prod(c for c in counts if c is not None) > MAX_GRID_POINTS:
        raise OptionError(f"the grid has {math.prod(counts):,} points, above the maximum of "
                          f"{MAX_GRID_POINTS:,}; use fewer points per axis")
    axes = [parse_axis(H, t, values) for t in texts]
    seen = set()
    for a in axes:
        if a.name in seen:
            raise OptionError(f"parameter {a.name!r} is swept by two grid axes")
        seen.add(a.name)
    return Grid(tuple(axes))


def grid_from_mapping(H: HybridAutomaton, grid: Mapping[str, str],
                      values: Mapping[str, Number] | None = None) -> Grid:
    """A grid from ``{name: "START:STOP:COUNT"}`` (a model's declared analysis)."""
    return parse_grid(H, [f"{k}={v}" for k, v in grid.items()], values)
