"""Polynomials in the dwell time with affine coefficients: values, slopes, crossing times.

Along a mode's polynomial closed form every atom function is ``sum_k c_k tau**k`` whose
coefficients ``c_k`` are affine forms over the box (:class:`verify.affine.Affine`). Here:
its enclosure at a time (:func:`poly_interval`), its slope over a window
(:func:`derivative_range`), the shapes that decide whether a crossing is unique
(:func:`bends_across`, :func:`vertex`), and the crossing time itself as an affine form,
verified on both sides (:func:`root`).

Example
-------
>>> forms = [Affine.constant(-1.0, 1), Affine.constant(2.0, 1)]       # 2 tau - 1
>>> [round(t, 12) for t in root(forms, 0.0, 1.0, -1, 1, 1).interval()]
[0.5, 0.5]
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..affine import ULP, Affine
from .options import ROOT_BISECTIONS, ROOT_WIDENINGS

__all__ = ["lift", "restrict", "sign_of", "poly_interval", "horner", "interval_time",
           "derivative_range", "is_parabola", "bends_across", "vertex", "root"]


def lift(v, m: int) -> Affine:
    """``v`` as an affine form over ``m`` symbols (a number becomes a constant)."""
    return v if isinstance(v, Affine) else Affine.constant(float(v), m)


def restrict(x: Affine, parent: Sequence[tuple[float, float]],
             box: Sequence[tuple[float, float]]) -> Affine:
    """An enclosure over ``parent`` rewritten for the sub-box ``box`` (same remainder).

    >>> x = Affine.symbol(150.0, 50.0, 0, 1) * 3.0 + 1.0   # 3 Fs + 1 over Fs in [100, 200]
    >>> [round(v, 9) for v in restrict(x, [(100.0, 200.0)], [(120.0, 130.0)]).interval()]
    [361.0, 391.0]
    """
    g = x.g.copy()
    c = x.c
    for i, ((pl, ph), (bl, bh)) in enumerate(zip(parent, box)):
        if i >= g.shape[0] or ph == pl:
            continue
        half = 0.5 * (ph - pl)
        shift = (0.5 * (bl + bh) - 0.5 * (pl + ph)) / half
        scale = 0.5 * (bh - bl) / half
        c += g[i] * shift
        g[i] *= scale
    slack = 4 * ULP * (abs(x.c) + float(np.abs(x.g).sum()))
    return Affine(c, g, x.r + slack)


def sign_of(lo: float, hi: float) -> int:
    """The sign of every value in ``[lo, hi]``: +1, -1, or 0 when it holds zero or both."""
    return 1 if lo > 0 else -1 if hi < 0 else 0


def horner(forms: Sequence[Affine], tau: Affine) -> Affine:
    """``sum_k forms[k] * tau**k`` in affine arithmetic."""
    out = forms[-1]
    for c in reversed(forms[:-1]):
        out = out * tau + c
    return out


def poly_interval(forms: Sequence[Affine], t: float) -> tuple[float, float]:
    """Enclosure of the polynomial at the time ``t`` over the whole box."""
    return horner(forms, Affine.constant(t, forms[0].g.shape[0])).interval()


def interval_time(lo: float, hi: float, new: int) -> Affine:
    """An event time known only to lie in ``[lo, hi]``: a new noise symbol (index
    ``new``) of its own."""
    g = np.zeros(new + 1)
    g[new] = 0.5 * (hi - lo)
    return Affine(0.5 * (lo + hi), g, 0.0)


def derivative_range(forms: Sequence[Affine], a: float, b: float) -> tuple[float, float]:
    """Enclosure of the polynomial's slope over ``tau`` in ``[a, b]`` (``0 <= a``)."""
    lo = hi = 0.0
    for k in range(1, len(forms)):
        clo, chi = forms[k].interval()
        ta, tb = k * a ** (k - 1), k * b ** (k - 1)
        p = (clo * ta, clo * tb, chi * ta, chi * tb)
        lo, hi = lo + min(p), hi + max(p)
    slack = 8 * ULP * (abs(lo) + abs(hi))
    return lo - slack, hi + slack


def is_parabola(forms: Sequence[Affine]) -> bool:
    """At most quadratic in tau for every parameter of the box."""
    return len(forms) >= 3 and all(c.interval() == (0.0, 0.0) for c in forms[3:])


def bends_across(forms: Sequence[Affine], sign: int) -> bool:
    """A parabola that starts on side ``sign`` and curves towards the other side
    (convex from below, concave from above): its sign changes once at most after the
    start, so a crossing it has is unique even where it is not monotone."""
    if not is_parabola(forms):
        return False
    lo, hi = forms[2].interval()
    return (sign < 0 and lo > 0) or (sign > 0 and hi < 0)


def vertex(forms: Sequence[Affine], sign: int) -> Affine | None:
    """The vertex time of a parabola turning back to the side ``sign`` it starts on (so
    that past the vertex it never crosses), else None."""
    if not is_parabola(forms) or sign == 0:
        return None
    lo, hi = forms[2].interval()
    if not ((sign > 0 and lo > 0) or (sign < 0 and hi < 0)):
        return None
    return -forms[1] / (forms[2] * 2.0)


def _centre_root(c: Sequence[float], a: float, b: float, sa: int,
                 from_zero: bool) -> tuple[float, float] | None:
    """A bracket of the root of the centre polynomial ``c`` in ``[a, b]``, bisected to a
    few ulps; None when its signs at the ends are equal."""
    def p(t):
        return sum(ck * t ** k for k, ck in enumerate(c))
    lo, hi = a, b
    if from_zero and np.sign(p(lo)) != sa:
        lo = 0.5 * (a + b)
        for _ in range(ROOT_BISECTIONS):
            if np.sign(p(lo)) == sa or lo <= 1e-300:
                break
            lo *= 0.5
    if np.sign(p(lo)) == np.sign(p(hi)):
        return None
    for _ in range(ROOT_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if np.sign(p(mid)) == np.sign(p(lo)):
            lo = mid
        else:
            hi = mid
    return lo, hi


def root(forms: Sequence[Affine], a: float, b: float, sa: int, sb: int, new: int,
         from_zero: bool = False, tighten: int = 0) -> Affine | None:
    """The crossing time as an affine function of the noise symbols, verified, or None.

    The atom's polynomial is monotone on ``[a, b]`` with signs ``sa`` at ``a`` and ``sb``
    at ``b`` for every parameter (checked by the caller), so its root there is unique.
    ``from_zero``: ``a`` is 0 and the sign ``sa`` just after it is assumed (the value at
    0 may be zero); the root then lies in ``(0, high]``, and the lower bound needs
    checking only where it is positive.

    ``tc + d . eps`` is the implicit function's linearisation at the centre; its error
    bound ``rho`` becomes the coefficient of a new symbol (index ``new``), so that every
    quantity computed from the event time stays correlated with it. ``rho`` is doubled
    until both ends are verified, then (``tighten`` times) bisected between the last
    bound that failed and the first that held: a bound within ``2**-tighten`` of the
    smallest one this test verifies instead of within a factor two.
    """
    m = max(f.g.shape[0] for f in forms)
    forms = [f if f.g.shape[0] == m else f + Affine.constant(0.0, m) for f in forms]
    c = [f.c for f in forms]
    bracket = _centre_root(c, a, b, sa, from_zero)
    if bracket is None:
        return None
    tc = 0.5 * (bracket[0] + bracket[1])
    grad = sum(f.g * tc ** k for k, f in enumerate(forms))
    slope = sum(k * ck * tc ** (k - 1) for k, ck in enumerate(c) if k)
    if slope == 0:
        return None
    d = -grad / slope
    rho = 4 * ULP * max(tc, 1e-300) + sum(f.r * tc ** k for k, f in enumerate(forms)) / abs(slope)
    return _verified(forms, a, b, sa, sb, new, m, tc, d, rho, from_zero, tighten)


def _verified(forms, a, b, sa, sb, new, m, tc, d, rho, from_zero, tighten=0
              ) -> Affine | None:
    """``tc + d . eps`` widened by ``rho`` until both ends are verified (the polynomial
    has sign ``sa`` at the lower end, ``sb`` at the upper one, for every parameter)."""
    spread = float(np.abs(d).sum())

    def holds(r: float) -> bool:
        return (sign_of(*horner(forms, Affine(tc + r, d, 0.0)).interval()) == sb
                and sign_of(*horner(forms, Affine(tc - r, d, 0.0)).interval()) == sa)
    failed = 0.0
    for _ in range(ROOT_WIDENINGS):
        low = Affine(tc - rho, d, 0.0)
        high = Affine(tc + rho, d, 0.0)
        high_ok = sign_of(*horner(forms, high).interval()) == sb
        if high_ok and sign_of(*horner(forms, low).interval()) == sa:
            for _ in range(tighten):
                mid = 0.5 * (failed + rho)
                if holds(mid):
                    rho = mid
                else:
                    failed = mid
            g = np.zeros(max(new + 1, m))
            g[:m] = d
            g[new] += rho
            # the unique root in [a, b] lies between both bounds when they straddle it
            # (from zero: in (0, high], and low holds the sign where it is positive)
            positive = not from_zero or tc + rho - spread > 0   # high(p) > 0 for every p
            if tc + spread - rho <= b and positive and (from_zero or tc - spread + rho >= a):
                return Affine(tc, g, 0.0)
            return None
        if high_ok and from_zero and tc + rho + spread <= b and tc + rho - spread > 0:
            # the root lies in (0, high]: half of high plus a new symbol of half its top
            g = np.zeros(max(new + 1, m))
            g[:m] = 0.5 * d
            top = tc + rho + spread
            g[new] += 0.5 * top
            return Affine(0.5 * (tc + rho), g, 0.0)
        failed = rho
        rho *= 2
        if rho > (b - a):
            return None
    return None
