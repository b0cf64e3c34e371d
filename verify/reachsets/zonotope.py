"""Zonotopes with an interval remainder, rounding-safe: the sets of the affine-flow method.

A :class:`Zonotope` is ``{c + G e + r : e in [-1, 1]^m, |r_i| <= rad_i}``: a centre, one
generator per column and, per coordinate, a remainder radius (what rounding, Taylor
remainders and reduced generators add). Linear maps are exact on the generators (the
correlations of the initial set are kept: no wrapping of the box), the remainder is mapped
through the absolute matrix, and every operation widens it by a bound of its own
floating-point error. :meth:`Zonotope.reduce` keeps the ``order * n`` largest generators
and moves the others into the remainder (Girard's box reduction), so that the set stays a
fixed size over thousands of steps.

Example
-------
>>> import numpy as np
>>> Z = Zonotope.from_box(np.array([[0.0, 2.0], [1.0, 1.0]]))   # x in [0, 2], y = 1
>>> R = Z.map(np.array([[0.0, -1.0], [1.0, 0.0]]))              # a quarter turn
>>> [[round(float(v), 12) + 0.0 for v in row] for row in R.box()]
[[-1.0, -1.0], [0.0, 2.0]]
"""
from __future__ import annotations

import numpy as np

from ..affine import ULP

__all__ = ["Zonotope", "DEFAULT_ORDER"]

DEFAULT_ORDER = 20
"""Generators per dimension kept by :meth:`Zonotope.reduce`."""


class Zonotope:
    """``c + G e + [-rad, rad]`` (see the module docstring); arrays, not copied."""

    __slots__ = ("c", "G", "rad")

    def __init__(self, c: np.ndarray, G: np.ndarray, rad: np.ndarray):
        self.c, self.G, self.rad = c, G, rad

    @classmethod
    def from_box(cls, box: np.ndarray) -> "Zonotope":
        """The box (variables x (low, high)) as a zonotope: one generator per side of
        positive width."""
        lo, hi = box[:, 0], box[:, 1]
        c = 0.5 * (lo + hi)
        half = 0.5 * (hi - lo)
        wide = np.flatnonzero(half > 0)
        G = np.zeros((len(c), len(wide)))
        G[wide, np.arange(len(wide))] = half[wide]
        return cls(c, G, ULP * (np.abs(lo) + np.abs(hi)))

    @property
    def n(self) -> int:
        return len(self.c)

    def magnitude(self) -> np.ndarray:
        """Per coordinate, the largest absolute value of the set (no rounding slack)."""
        return np.abs(self.c) + np.abs(self.G).sum(axis=1) + self.rad

    def box(self) -> np.ndarray:
        """The interval hull (variables x (low, high)), rounded outwards."""
        spread = (np.abs(self.G).sum(axis=1) + self.rad) * (1 + 4 * ULP)
        return np.stack([np.nextafter(self.c - spread, -np.inf),
                         np.nextafter(self.c + spread, np.inf)], axis=1)

    def map(self, M: np.ndarray, v: np.ndarray | None = None,
            error: np.ndarray | float = 0.0) -> "Zonotope":
        """``M Z + v``, with ``error`` (per coordinate, or one number) added to the
        remainder besides the rounding of the products and the sum."""
        absM = np.abs(M)
        rounding = 2 * (self.n + 2) * ULP * (absM @ self.magnitude())
        c = M @ self.c
        if v is not None:
            c = c + v
            rounding = rounding + 2 * ULP * np.abs(v)
        return Zonotope(c, M @ self.G, absM @ self.rad + rounding + error)

    def plus_box(self, r: np.ndarray) -> "Zonotope":
        """``Z + [-r, r]`` with the box as generators of its own (one per positive side),
        so that later maps rotate it instead of wrapping it.

        >>> Z = Zonotope.from_box(np.array([[0.0, 2.0], [0.0, 0.0]])).plus_box(
        ...     np.array([0.0, 0.5]))
        >>> Z.G.shape, (Z.box().round(9) + 0.0).tolist()
        ((2, 2), [[0.0, 2.0], [-0.5, 0.5]])
        """
        wide = np.flatnonzero(r > 0)
        if not len(wide):
            return self
        E = np.zeros((self.n, len(wide)))
        E[wide, np.arange(len(wide))] = r[wide]
        return Zonotope(self.c, np.hstack([self.G, E]), self.rad)

    def reduce(self, order: int = DEFAULT_ORDER, *, boxed: bool = False) -> "Zonotope":
        """At most ``order * n`` generators: the smallest (by their 1-norm less their
        largest entry) are moved into the remainder, which then contains them; with
        ``boxed`` into ``n`` axis-aligned generators of their own instead (Girard's
        reduction), which later maps rotate instead of wrapping: what a flow with
        inputs that vary in time needs, where the inputs add generators at every step."""
        keep = order * self.n - (self.n if boxed else 0)
        m = self.G.shape[1]
        if m <= order * self.n:
            return self
        a = np.abs(self.G)
        score = a.sum(axis=0) - a.max(axis=0)
        order_ = np.argsort(score, kind="stable")
        small, large = order_[:m - keep], order_[m - keep:]
        extra = a[:, small].sum(axis=1) * (1 + 2 * m * ULP)
        if boxed:
            return Zonotope(self.c, self.G[:, np.sort(large)], self.rad).plus_box(extra)
        return Zonotope(self.c, self.G[:, np.sort(large)], self.rad + extra)
