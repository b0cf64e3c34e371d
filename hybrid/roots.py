"""Real roots of low-degree polynomials in an interval, in pure-Python floats.

The exact engine asks, for every atom of a mode, where the polynomial ``p(tau)`` has
roots in ``(lo, hi]``. Degrees are small (1-4) and the call is made for every atom at
every mode entry, so this module avoids numpy (whose call overhead is 20x the work):

* degree 1 and 2: closed form; the quadratic uses the cancellation-free formula
  ``q = -(b + sign(b) sqrt(b^2 - 4ac)) / 2``, roots ``q/a`` and ``c/q`` (accurate to a
  few ulps); a discriminant within rounding of zero is a double root ``-b/2a`` (a
  tangential touch); two close roots, where the formula loses digits, get one Newton
  step each;
* degree 3 and more: the roots of the derivative split the interval into monotone
  pieces; a sign change in a piece is solved by safeguarded Newton-bisection to full
  precision, and a critical point where ``p`` vanishes (within rounding of its terms) is
  a multiple root / touch.

Coefficients are given lowest order first: ``[c0, c1, c2]`` is ``c0 + c1 t + c2 t^2``.
Exactly zero leading coefficients are dropped, so a vanishing ``t^2`` term degrades to
the linear case instead of dividing by zero.

Example
-------
>>> real_roots([-1.0, 0.0, 1.0], 0.0, 10.0)
[1.0]
>>> real_roots([1.0, -2.0, 1.0], 0.0, 10.0)      # double root: a touch
[1.0]
>>> round(smallest_root([10.0, 0.0, -4.905], 0.0, float("inf")), 14)   # sqrt(10/4.905)
1.42784312292706
"""
from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["polyval", "derivative", "real_roots", "smallest_root"]

_EPS = 2.220446049250313e-16


def polyval(coeffs: Sequence[float], t: float) -> float:
    """``sum c_k t^k`` by Horner's rule.

    Example
    -------
    >>> polyval([1.0, 2.0, 3.0], 2.0)
    17.0
    """
    acc = 0.0
    for c in reversed(coeffs):
        acc = acc * t + c
    return acc


def derivative(coeffs: Sequence[float]) -> list[float]:
    """Coefficients of ``p'``.

    Example
    -------
    >>> derivative([1.0, 2.0, 3.0])
    [2.0, 6.0]
    """
    return [k * coeffs[k] for k in range(1, len(coeffs))]


def _scale(coeffs: Sequence[float], t: float) -> float:
    at = abs(t)
    acc = 0.0
    for c in reversed(coeffs):
        acc = acc * at + abs(c)
    return acc


def _trim(coeffs: Sequence[float]) -> list[float]:
    n = len(coeffs)
    while n and coeffs[n - 1] == 0.0:
        n -= 1
    return list(coeffs[:n])


def _polish(coeffs: Sequence[float], r: float) -> float:
    d = derivative(coeffs)
    slope = polyval(d, r)
    if slope == 0.0:
        return r
    better = r - polyval(coeffs, r) / slope
    return better if abs(polyval(coeffs, better)) <= abs(polyval(coeffs, r)) else r


def _quadratic(c: float, b: float, a: float) -> list[float]:
    disc = b * b - 4.0 * a * c
    tol = 16.0 * _EPS * (b * b + 4.0 * abs(a * c))
    if disc < -tol:
        return []
    if disc <= tol:
        return [-b / (2.0 * a)]
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    r1, r2 = q / a, c / q
    return [r1, r2] if r1 <= r2 else [r2, r1]


def _bracketed(coeffs: Sequence[float], a: float, b: float, fa: float) -> float:
    d = derivative(coeffs)
    x = 0.5 * (a + b)
    for _ in range(200):
        fx = polyval(coeffs, x)
        if fx == 0.0:
            return x
        if (fx < 0.0) == (fa < 0.0):
            a, fa = x, fx
        else:
            b = x
        if b - a <= 4.0 * _EPS * max(abs(a), abs(b)):
            break
        slope = polyval(d, x)
        step = x - fx / slope if slope != 0.0 else a - 1.0
        x = step if a < step < b else 0.5 * (a + b)
    return x


def _isolate(coeffs: list[float], lo: float, hi: float) -> list[float]:
    bound = 1.0 + max(abs(c / coeffs[-1]) for c in coeffs[:-1])
    hi = min(hi, bound)
    lo = max(lo, -bound)
    if hi <= lo:
        return []
    crit = [c for c in real_roots(derivative(coeffs), lo, hi) if c < hi]
    roots = [c for c in crit if abs(polyval(coeffs, c)) <= 16.0 * _EPS * _scale(coeffs, c)]
    points = [lo, *crit, hi]
    for a, b in zip(points, points[1:]):
        fa, fb = polyval(coeffs, a), polyval(coeffs, b)
        if fb == 0.0 and b > lo:
            roots.append(b)
        elif fa != 0.0 and (fa < 0.0) != (fb < 0.0):
            roots.append(_bracketed(coeffs, a, b, fa))
    roots.sort()
    out: list[float] = []
    for r in roots:
        if not out or r - out[-1] > 4.0 * _EPS * max(1.0, abs(r)):
            out.append(r)
    return out


def real_roots(coeffs: Sequence[float], lo: float, hi: float) -> list[float]:
    """Distinct real roots of the polynomial in ``(lo, hi]``, ascending.

    A multiple root (tangential touch) is reported once. The zero polynomial and
    non-zero constants have no roots.

    Parameters
    ----------
    coeffs : sequence of float
        Lowest order first.
    lo, hi : float
        The interval; ``hi`` may be ``inf``.

    Example
    -------
    >>> [round(r, 12) for r in real_roots([0.0, -1.0, 0.0, 1.0], -5.0, 5.0)]  # t^3 - t
    [-1.0, 0.0, 1.0]
    """
    c = _trim(coeffs)
    deg = len(c) - 1
    if deg <= 0:
        return []
    if deg == 1:
        roots = [-c[0] / c[1]]
    elif deg == 2:
        roots = _quadratic(c[0], c[1], c[2])
        if len(roots) == 2 and roots[1] - roots[0] < 1e-4 * max(abs(roots[0]), abs(roots[1])):
            roots = [_polish(c, r) for r in roots]  # close roots: the formula loses digits
    else:
        return [r for r in _isolate(c, lo, hi) if lo < r <= hi]
    return [r for r in roots if lo < r <= hi]


def smallest_root(coeffs: Sequence[float], lo: float, hi: float) -> float | None:
    """The smallest root in ``(lo, hi]``, or ``None``.

    Example
    -------
    >>> smallest_root([-2.0, 1.0], 0.0, 1.0) is None
    True
    """
    roots = real_roots(coeffs, lo, hi)
    return roots[0] if roots else None
