"""A mode visit: the atom polynomials at entry, their ranges over a piece, atom truth.

At a mode entry the coefficients of every atom polynomial are affine forms over the box
(:class:`Entry`). Over a piece ``[a, b]`` of the dwell time each function's range is
enclosed (:func:`ranges`), and each atom is decided for *all* parameters of the box at once
in three values (:func:`piece_truth`, :func:`instant_truth`), by the rules of
:mod:`hybrid.semantics`: equalities at the instant, the rest just after it.

Example
-------
>>> import numpy as np
>>> from verify.affine import Affine
>>> E = Entry(np.array([[-1.0, 2.0]]), np.array([[-1.0, 2.0]]),
...           [[Affine.constant(-1.0, 1), Affine.constant(2.0, 1)]], np.array([False]))
>>> lo, hi = ranges(E, 0.0, 0.25)                        # 2 tau - 1 over [0, 1/4]
>>> round(float(lo[0]), 9), round(float(hi[0]), 9)
(-1.0, -0.5)
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from hybrid.semantics import Truth

from ..affine import ULP, Affine
from .polynomials import lift

__all__ = ["Entry", "entry", "ranges", "assumed_range", "piece_truth", "instant_truth",
           "first_step", "may_vanish", "weights", "INSTANT"]

INSTANT = 1e-12
"""Length (relative to the time, at least 1) of the piece that decides an atom just after
an instant."""


@dataclass
class Entry:
    """The atom polynomials of one mode visit: intervals and affine forms.

    ``lo, hi`` (functions x degree) enclose the coefficients, ``forms[j][k]`` are the
    coefficients themselves; ``zero`` flags the functions exactly zero at entry;
    ``assumed`` the signs just after entry a branch assumes (function -> sign; 2 and -2
    for "on that side the whole visit").
    """

    lo: np.ndarray
    hi: np.ndarray
    forms: list
    zero: np.ndarray
    shifted: tuple | None = None   # coefficients with the zero functions divided by tau
    facts: frozenset = frozenset()
    assumed: dict = field(default_factory=dict)


def entry(mode, state: Sequence[Affine], zero: np.ndarray, m: int) -> Entry:
    """The entry of ``mode`` (:class:`verify.validated.forms.ModeForms`) at ``state``."""
    if mode.coefficients is None:
        return Entry(np.zeros((0, 1)), np.zeros((0, 1)), [], np.zeros(0, dtype=bool))
    flat = mode.coefficients(*state)
    n, d = len(mode.functions), mode.degree
    forms = [[None] * d for _ in range(n)]
    lo, hi = np.zeros((n, d)), np.zeros((n, d))
    for j in range(n):
        for k in range(d):
            if mode.exact_zero[j, k] or (k == 0 and zero[j]):
                forms[j][k] = Affine.constant(0.0, m)
                continue
            a = lift(flat[j * d + k], m)
            forms[j][k] = a
            lo[j, k], hi[j, k] = a.interval()
    return Entry(lo, hi, forms, zero)


def _shifted(E: Entry) -> tuple[np.ndarray, np.ndarray]:
    """The coefficient bounds with the functions zero at entry divided by tau."""
    if E.shifted is None:
        d = E.lo.shape[1]
        slo = np.where(E.zero[:, None], np.roll(E.lo, -1, axis=1), E.lo)
        shi = np.where(E.zero[:, None], np.roll(E.hi, -1, axis=1), E.hi)
        if d:
            slo[E.zero, d - 1] = 0.0
            shi[E.zero, d - 1] = 0.0
        E.shifted = (slo, shi)
    return E.shifted


def ranges(E: Entry, a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure of every atom polynomial over tau in [a, b] (zero ones divided by tau)."""
    n, d = E.lo.shape
    lo, hi = np.zeros(n), np.zeros(n)
    shifted_lo, shifted_hi = _shifted(E)
    for k in range(d):
        # 0 <= a <= b, so tau**k runs over [a**k, b**k]: each term's extremes are at
        # an end, chosen by the sign of the coefficient bound
        ta, tb = a ** k, b ** k
        clo, chi = shifted_lo[:, k], shifted_hi[:, k]
        lo += np.where(clo >= 0, clo * ta, clo * tb)
        hi += np.where(chi >= 0, chi * tb, chi * ta)
    slack = 8 * ULP * (np.abs(lo) + np.abs(hi)) + 1e-300
    lo, hi = lo - slack, hi + slack
    for f, sgn in E.assumed.items():
        lo[f], hi[f] = assumed_range(E, f, sgn, a, b)
    return lo, hi


def assumed_range(E: Entry, f: int, sgn: int, a: float, b: float) -> tuple[float, float]:
    """Range of function ``f`` over ``[a, b]`` (``(0, b]`` when a = 0) given that its
    sign just after entry is ``sgn``: ``f = f(0) + tau * g(tau)`` with ``f(0)`` on
    that side (or zero)."""
    if abs(sgn) == 2:   # on that side for the whole visit
        return (1e-300, math.inf) if sgn > 0 else (-math.inf, -1e-300)
    lo0, hi0 = (0.0, 0.0) if E.zero[f] else (E.lo[f, 0], E.hi[f, 0])
    lo0, hi0 = (max(lo0, 0.0), hi0) if sgn > 0 else (lo0, min(hi0, 0.0))
    glo = ghi = 0.0
    for k in range(1, E.lo.shape[1]):
        ta, tb = a ** (k - 1), b ** (k - 1)
        p = (E.lo[f, k] * ta, E.lo[f, k] * tb, E.hi[f, k] * ta, E.hi[f, k] * tb)
        glo, ghi = glo + min(p), ghi + max(p)
    slack = 8 * ULP * (abs(glo) + abs(ghi) + abs(lo0) + abs(hi0)) + 1e-300
    glo, ghi = glo - slack, ghi + slack
    if a == 0.0 and ((sgn > 0 and glo > 0) or (sgn < 0 and ghi < 0)):
        # on its side at 0 and moving away: strictly on that side over (0, b]
        return (1e-300, max(1e-300, hi0 + b * ghi)) if sgn > 0 else \
            (min(-1e-300, lo0 + b * glo), -1e-300)
    lo = lo0 + min(a * glo, b * glo) - slack
    hi = hi0 + max(a * ghi, b * ghi) + slack
    return lo, hi


def _decide(mode, f: np.ndarray, pos: np.ndarray, neg: np.ndarray,
            still: np.ndarray) -> np.ndarray:
    """Each atom by the sign of its function where it is known (the rules of
    hybrid.semantics), UNKNOWN elsewhere, and by its rule for a function identically
    zero along the flow where that is known."""
    out = np.full(len(f), int(Truth.UNKNOWN))
    out[pos] = mode.when_positive[pos]
    out[neg] = mode.when_negative[neg]
    out[still] = mode.when_still[still]
    return out


def piece_truth(mode, E: Entry, lo: np.ndarray, hi: np.ndarray) -> tuple[int, ...]:
    """Three-valued truth of each atom over a piece whose function ranges are ``lo, hi``
    (an atom holds over the piece when it holds at every instant of it)."""
    f = mode.atom_function
    return tuple(_decide(mode, f, lo[f] > 0, hi[f] < 0, mode.still(E.zero)[f]).tolist())


def instant_truth(mode, E: Entry, a: float) -> list[int]:
    """Three-valued truth of each atom at the instant ``a``: equalities at the point,
    the other atoms just after it (decided on a short piece when that can)."""
    if not mode.atoms:
        return []
    lo, hi = ranges(E, a, a + INSTANT * max(1.0, a))
    if a == 0.0:
        for g, sgn in E.assumed.items():
            lo[g], hi[g] = (1e-300, 1e-300) if sgn > 0 else (-1e-300, -1e-300)
    plo, phi = E.lo[:, 0].copy(), E.hi[:, 0].copy()
    plo[E.zero] = 0.0
    phi[E.zero] = 0.0
    f = mode.atom_function
    point = mode.pointwise
    pos = np.where(point, plo[f] > 0, lo[f] > 0)
    neg = np.where(point, phi[f] < 0, hi[f] < 0)
    out = _decide(mode, f, pos, neg, mode.still(E.zero)[f])
    at_zero = point & E.zero[f] & ~mode.still(E.zero)[f]
    out[at_zero] = int(Truth.TRUE)
    return out.tolist()


def first_step(E: Entry, t_left: float) -> float:
    """Length of the first piece the scan tries: about half the time before which no
    atom function that is nonzero just after entry can reach zero, bounding its
    higher-order terms. Only a starting length: every piece is still checked."""
    if E.shifted is None or not E.lo.size:
        return 1e-9
    slo, shi = E.shifted
    margin = np.where(slo[:, 0] > 0, slo[:, 0], np.where(shi[:, 0] < 0, -shi[:, 0], 0.0))
    d = slo.shape[1]
    best = t_left
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        for k in range(1, d):
            size = np.maximum(np.abs(slo[:, k]), np.abs(shi[:, k]))
            ok = (margin > 0) & (size > 0)
            if ok.any():
                best = min(best, float(np.min((margin[ok] / ((d - 1) * size[ok]))
                                              ** (1.0 / k))))
    if not math.isfinite(best):
        best = t_left
    return float(min(max(0.5 * best, 1e-9), max(t_left, 1e-9)))


def may_vanish(E: Entry) -> frozenset:
    """Functions that may be identically zero along the flow for some parameter of the
    box (every coefficient's enclosure holds 0)."""
    n, d = E.lo.shape
    return frozenset(f for f in range(n) if f not in E.assumed and all(
        E.lo[f, k] <= 0 <= E.hi[f, k] for k in range(1 if E.zero[f] else 0, d)))


def weights(E: Entry, functions: Sequence[int], m: int) -> np.ndarray:
    """How much the given functions' coefficients depend on each free parameter."""
    w = np.zeros(m)
    for j in functions:
        for a in E.forms[j]:
            w += np.abs(a.g[:m])
    return w


def sides_known(E: Entry, mode, sides: frozenset) -> None:
    """Narrow the entry values by the known sides of functions (universe index, sign)."""
    for u, side in sides:
        for j, (uj, o) in enumerate(zip(mode.uids, mode.orient)):
            if uj == u and not E.zero[j]:
                if side * o > 0:
                    E.lo[j, 0] = max(E.lo[j, 0], 0.0)
                else:
                    E.hi[j, 0] = min(E.hi[j, 0], 0.0)


def assumed_signs(assumed: Mapping[int, int] | None) -> dict:
    """A branch's assumed signs as a fresh dict."""
    return dict(assumed or {})
