"""Affine arithmetic with a rounding-safe remainder, for validated runs over parameter boxes.

An :class:`Affine` value is ``c + g . eps + [-r, r]`` for every ``eps`` in ``[-1, 1]^m``:
a centre, one coefficient per noise symbol (one per free parameter, and one more for each
new uncertainty a computation introduces, such as an event time's error bound) and a
remainder. Vectors of different lengths are padded with zeros (a later symbol does not
occur in earlier values). Sums and scalings are exact in the noise symbols; a product keeps the linear
part and moves the quadratic one into the remainder, so quantities that depend on the same
parameters stay correlated (``x - x`` is zero, not an interval twice as wide). Every
operation widens the remainder by a few units in the last place of its operands, so that
floating-point rounding never makes an enclosure too narrow.

Functions that are not polynomial (``Abs``, ``Min``, ``Max``) are exact when the sign of
their argument is decided on the box and become an interval otherwise.

Example
-------
>>> x = Affine.symbol(2.0, 0.5, 0, 1)        # x in [1.5, 2.5]
>>> lo, hi = (x * x).interval()             # contains [2.25, 6.25]
>>> round(lo, 9), round(hi, 9)
(1.75, 6.25)
>>> lo, hi = (x - x).interval()
>>> abs(lo) < 1e-14 and abs(hi) < 1e-14
True
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["Affine", "ULP", "FUNCTIONS", "interval_of"]

ULP = 2.0 ** -52
"""Relative rounding slack added per operation (twice the unit roundoff)."""


class Affine:
    """``c + g . eps + [-r, r]`` with ``eps`` in ``[-1, 1]^m`` (see the module docstring)."""

    __slots__ = ("c", "g", "r")

    def __init__(self, c: float, g: np.ndarray, r: float = 0.0):
        self.c = float(c)
        self.g = g
        self.r = float(r)

    # -- construction -------------------------------------------------------------------
    @classmethod
    def constant(cls, value: float, m: int) -> "Affine":
        """An exact constant (its own rounding added to the remainder)."""
        return cls(value, np.zeros(m), ULP * abs(float(value)))

    @classmethod
    def symbol(cls, centre: float, radius: float, index: int, m: int) -> "Affine":
        """``centre + radius * eps[index]``: a free parameter over its box."""
        g = np.zeros(m)
        g[index] = radius
        return cls(centre, g, ULP * (abs(centre) + abs(radius)))

    @classmethod
    def from_interval(cls, lo: float, hi: float, m: int) -> "Affine":
        c = 0.5 * (lo + hi)
        return cls(c, np.zeros(m), 0.5 * (hi - lo) + ULP * (abs(lo) + abs(hi)))

    # -- views ----------------------------------------------------------------------------
    @property
    def radius(self) -> float:
        """Half-width of the enclosure."""
        return float(np.abs(self.g).sum()) + self.r

    def interval(self) -> tuple[float, float]:
        """The enclosure ``[lo, hi]`` (rounded outwards)."""
        rad = self.radius * (1 + 4 * ULP)
        return (math.nextafter(self.c - rad, -math.inf), math.nextafter(self.c + rad, math.inf))

    def _mag(self) -> float:
        return abs(self.c) + float(np.abs(self.g).sum()) + self.r

    def __repr__(self) -> str:
        lo, hi = self.interval()
        return f"Affine([{lo!r}, {hi!r}])"

    # -- arithmetic -----------------------------------------------------------------------
    def _lift(self, other) -> "Affine":
        if isinstance(other, Affine):
            return other
        if isinstance(other, (int, float, np.floating, np.integer)):
            return Affine.constant(float(other), self.g.shape[0])
        return NotImplemented

    def __add__(self, other):
        o = self._lift(other)
        if o is NotImplemented:
            return o
        g1, g2 = _align(self.g, o.g)
        return Affine(self.c + o.c, g1 + g2,
                      self.r + o.r + 2 * ULP * (self._mag() + o._mag()))

    __radd__ = __add__

    def __neg__(self):
        return Affine(-self.c, -self.g, self.r)

    def __sub__(self, other):
        o = self._lift(other)
        if o is NotImplemented:
            return o
        return self + (-o)

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, other):
        if isinstance(other, (int, float, np.floating, np.integer)):
            k = float(other)
            return Affine(self.c * k, self.g * k,
                          self.r * abs(k) + 2 * ULP * self._mag() * abs(k))
        if not isinstance(other, Affine):
            return NotImplemented
        a1, a2 = float(np.abs(self.g).sum()), float(np.abs(other.g).sum())
        rest = a1 * a2 + (abs(self.c) + a1) * other.r + (abs(other.c) + a2) * self.r \
            + self.r * other.r
        g1, g2 = _align(self.g, other.g)
        return Affine(self.c * other.c, self.c * g2 + other.c * g1,
                      rest + 4 * ULP * self._mag() * other._mag())

    __rmul__ = __mul__

    def reciprocal(self) -> "Affine":
        """``1 / self`` (an interval; the divisor's enclosure must exclude zero)."""
        lo, hi = self.interval()
        if lo <= 0 <= hi:
            raise ZeroDivisionError("the divisor's enclosure contains zero")
        a, b = sorted((1.0 / lo, 1.0 / hi))
        return Affine.from_interval(a * (1 - 4 * ULP), b * (1 + 4 * ULP), self.g.shape[0])

    def __truediv__(self, other):
        if isinstance(other, (int, float, np.floating, np.integer)):
            k = float(other)
            if k == 0:
                raise ZeroDivisionError("division by zero")
            return self * (1.0 / k) + Affine(0.0, np.zeros_like(self.g),
                                             4 * ULP * self._mag() / abs(k))
        if not isinstance(other, Affine):
            return NotImplemented
        return self * other.reciprocal()

    def __rtruediv__(self, other):
        return self.reciprocal() * other

    def __pow__(self, n):
        if isinstance(n, float) and n.is_integer():
            n = int(n)
        if not isinstance(n, (int, np.integer)) or n < 0:
            raise TypeError(f"unsupported power {n!r} of an affine value")
        out = Affine.constant(1.0, self.g.shape[0])
        base, k = self, int(n)
        while k:
            if k & 1:
                out = out * base
            k >>= 1
            if k:
                base = base * base
        return out


def _align(g1: np.ndarray, g2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pad two coefficient vectors to one length (symbols added later are trailing)."""
    n1, n2 = g1.shape[0], g2.shape[0]
    if n1 == n2:
        return g1, g2
    if n1 < n2:
        return np.concatenate([g1, np.zeros(n2 - n1)]), g2
    return g1, np.concatenate([g2, np.zeros(n1 - n2)])


def interval_of(value) -> tuple[float, float]:
    """The enclosure of an :class:`Affine` or a float."""
    if isinstance(value, Affine):
        return value.interval()
    v = float(value)
    return (math.nextafter(v, -math.inf), math.nextafter(v, math.inf))


def _abs(x):
    if not isinstance(x, Affine):
        return abs(x)
    lo, hi = x.interval()
    if lo >= 0:
        return x
    if hi <= 0:
        return -x
    return Affine.from_interval(0.0, max(-lo, hi), x.g.shape[0])


def _min(*args):
    return _pick(args, lambda d: d <= 0, min)


def _max(*args):
    return _pick(args, lambda d: d >= 0, max)


def _pick(args: Sequence, first_wins, fold):
    out = args[0]
    for other in args[1:]:
        if not isinstance(out, Affine) and not isinstance(other, Affine):
            out = fold(out, other)
            continue
        m = (out if isinstance(out, Affine) else other).g.shape[0]
        a = out if isinstance(out, Affine) else Affine.constant(out, m)
        b = other if isinstance(other, Affine) else Affine.constant(other, m)
        lo, hi = (a - b).interval()
        if first_wins(hi) and first_wins(lo):
            out = a
        elif not first_wins(hi) and not first_wins(lo):
            out = b
        else:
            (la, ha), (lb, hb) = a.interval(), b.interval()
            out = Affine.from_interval(fold(la, lb), fold(ha, hb), m)
    return out


FUNCTIONS = {"Abs": _abs, "Min": _min, "Max": _max}
"""``sympy.lambdify`` namespace for the non-polynomial functions of affine values."""
