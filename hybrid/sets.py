"""Sets of states: an initial set and a forbidden set, as unions of regions.

A :class:`Region` is a mode (``None``: any mode) and a condition on the state variables
and parameters, a sympy Boolean: ``(x >= 0) & (x <= 1) & (v == 0)`` is a box, a linear
condition is a polyhedron. An automaton's initial set is a tuple of regions (their
union); its point (:attr:`hybrid.automaton.HybridAutomaton.initial`) is the one runs
start from by default, and :func:`region_point` finds one inside a region (the centre of
its box, or of the largest ball inside a polyhedron). A :class:`Specification` holds the
forbidden set that safety questions ask about.

Example
-------
>>> import sympy as sp
>>> x, v = sp.symbols("x v", real=True)
>>> r = Region("fall", (x >= 1) & (x <= 3) & sp.Eq(v, 0))
>>> region_box(r, (x, v), {})
{x: (1.0, 3.0), v: (0.0, 0.0)}
>>> region_point(r, (x, v), {})
{x: 2.0, v: 0.0}
>>> contains(r, "fall", {x: 2.5, v: 0.0}, {}), contains(r, "fall", {x: 4.0, v: 0.0}, {})
(True, False)
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from .errors import ModelError

__all__ = ["Region", "Specification", "region_box", "linear_conjuncts", "bounding_box",
           "region_point", "contains", "conjuncts", "midpoint"]

Interval = tuple[float, float]


@dataclass(frozen=True)
class Region:
    """States in mode ``mode`` (``None``: in every mode) that satisfy ``condition``."""

    mode: str | None
    condition: sp.Basic = sp.true


@dataclass(frozen=True)
class Specification:
    """What a model must not do: reach a state of ``forbidden`` (a union of regions);
    ``horizon`` is the time up to which the question is asked (None: the analysis's
    default; a SpaceEx .cfg's ``time-horizon``)."""

    forbidden: tuple[Region, ...] = field(default_factory=tuple)
    horizon: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "forbidden", tuple(self.forbidden))

    def __bool__(self) -> bool:
        return bool(self.forbidden)


def conjuncts(condition: sp.Basic) -> tuple[sp.Basic, ...]:
    """The top-level conjuncts of ``condition`` (``true`` has none)."""
    if condition is sp.true:
        return ()
    return tuple(condition.args) if isinstance(condition, sp.And) else (condition,)


def _linear_atom(atom: sp.Basic, variables: Sequence[sp.Symbol], values: Mapping
                 ) -> tuple[dict[sp.Symbol, float], str, float] | None:
    """``(coefficients, op, constant)`` for an atom ``sum(c_i x_i) op constant`` with
    ``op`` one of ``<=``, ``>=``, ``==`` (strict relations read as non-strict), or None."""
    ops = {sp.LessThan: "<=", sp.StrictLessThan: "<=", sp.GreaterThan: ">=",
           sp.StrictGreaterThan: ">=", sp.Equality: "=="}
    op = ops.get(type(atom))
    if op is None:
        return None
    expr = sp.expand((atom.lhs - atom.rhs).xreplace(values))
    try:
        poly = sp.Poly(expr, *variables)
    except sp.PolynomialError:
        return None
    if poly.total_degree() > 1:
        return None
    coeffs = {}
    for x in variables:
        c = poly.coeff_monomial(x)
        if not c.is_number:
            return None
        if float(c) != 0.0:  # (a sympy Float 0.0 is not equal to the Integer 0)
            coeffs[x] = float(c)
    constant = poly.coeff_monomial(1)
    if not constant.is_number or not coeffs:
        return None
    return coeffs, op, 0.0 - float(constant)  # (0.0 - 0.0 is 0.0, -0.0 would print)


def linear_conjuncts(condition: sp.Basic, variables: Sequence[sp.Symbol], values: Mapping
                     ) -> list[tuple[np.ndarray, float]]:
    """The linear top-level conjuncts of ``condition`` as rows ``a . x <= b`` over
    ``variables`` (an equality gives two rows; strict relations read as non-strict; the
    conjuncts that are not linear are left out, so the rows hold wherever it holds).

    >>> x, v = sp.symbols("x v", real=True)
    >>> [(a.tolist(), b) for a, b in linear_conjuncts((x - v >= 2) & (x**2 <= 3), [x, v], {})]
    [([-1.0, 1.0], -2.0)]
    """
    rows = []
    for atom in conjuncts(condition):
        found = _linear_atom(atom, variables, values)
        if found is None:
            continue
        coeffs, op, b = found
        a = np.array([coeffs.get(x, 0.0) for x in variables])
        if op in ("<=", "=="):
            rows.append((a, b))
        if op in (">=", "=="):
            rows.append((-a, 0.0 - b))
    return rows


def region_box(region: Region, variables: Sequence[sp.Symbol], values: Mapping
               ) -> dict[sp.Symbol, Interval]:
    """The bounds that the one-variable conjuncts of ``region`` give each variable
    (``-inf``/``inf`` where none); parameters take ``values`` (symbol -> number)."""
    box = {x: (-math.inf, math.inf) for x in variables}
    for atom in conjuncts(region.condition):
        found = _linear_atom(atom, variables, values)
        if found is None or len(found[0]) != 1:
            continue
        (x, c), op, b = next(iter(found[0].items())), found[1], found[2]
        lo, hi = box[x]
        bound = b / c + 0.0
        if op == "==":
            lo, hi = max(lo, bound), min(hi, bound)
        elif (op == "<=") == (c > 0):
            hi = min(hi, bound)
        else:
            lo = max(lo, bound)
        box[x] = (lo, hi)
    return box


def bounding_box(region: Region, variables: Sequence[sp.Symbol], values: Mapping
                 ) -> dict[sp.Symbol, Interval]:
    """The smallest box around the polyhedron of ``region``'s linear conjuncts (two linear
    programs per variable, scipy's HiGHS), within :func:`region_box`; the box of the
    one-variable bounds when every conjunct is one. Conjuncts that are not linear are left
    out: the box contains the region.

    >>> x, v = sp.symbols("x v", real=True)
    >>> r = Region("fall", (x - v >= 2.5) & (x <= 3) & (v >= 0) & (v <= 1) & (x >= 0))
    >>> {k: (round(lo, 5), round(hi, 5)) for k, (lo, hi) in bounding_box(r, (x, v), {}).items()}
    {x: (2.5, 3.0), v: (0.0, 0.5)}
    """
    box = region_box(region, variables, values)
    rows, rhs, eq_rows, eq_rhs = [], [], [], []
    for atom in conjuncts(region.condition):
        found = _linear_atom(atom, variables, values)
        if found is None or len(found[0]) < 2:
            continue
        coeffs, op, b = found
        a = [coeffs.get(x, 0.0) for x in variables]
        if op == "==":
            eq_rows.append(a)
            eq_rhs.append(b)
        else:
            sign = 1.0 if op == "<=" else -1.0
            rows.append([sign * c for c in a])
            rhs.append(sign * b)
    if not rows and not eq_rows:
        return box
    from scipy.optimize import linprog  # only for a region that is not a box

    bounds = [(None if math.isinf(lo) else lo, None if math.isinf(hi) else hi)
              for lo, hi in box.values()]
    out = {}
    for k, x in enumerate(variables):
        ends = []
        for sign in (1.0, -1.0):
            cost = [0.0] * len(variables)
            cost[k] = sign
            res = linprog(cost, A_ub=rows or None, b_ub=rhs or None, A_eq=eq_rows or None,
                          b_eq=eq_rhs or None, bounds=bounds, method="highs")
            if res.status == 2:    # infeasible: the region is empty
                raise ModelError(f"the region of mode '{region.mode}' is empty")
            ends.append(sign * res.fun if res.status == 0 else sign * -math.inf)
        lo, hi = box[x]
        # widen by the solver's feasibility tolerance: the box must contain the region
        slack = 1e-6 * max(1.0, abs(ends[0]), abs(ends[1]))
        out[x] = (max(lo, ends[0] - slack), min(hi, ends[1] + slack))
    return out


def contains(region: Region, mode: str, state: Mapping[sp.Symbol, float], values: Mapping,
             *, tol: float = 1e-9) -> bool:
    """Whether ``state`` in ``mode`` is in ``region`` (relations within ``tol``)."""
    if region.mode is not None and region.mode != mode:
        return False
    subs = {**values, **state}
    for atom in conjuncts(region.condition):
        if isinstance(atom, sp.Rel) and not isinstance(atom, sp.Ne):
            gap = float((atom.lhs - atom.rhs).xreplace(subs))
            scale = tol * max(1.0, abs(float(atom.lhs.xreplace(subs))),
                              abs(float(atom.rhs.xreplace(subs))))
            ok = {sp.Equality: abs(gap) <= scale, sp.LessThan: gap <= scale,
                  sp.StrictLessThan: gap <= scale, sp.GreaterThan: gap >= -scale,
                  sp.StrictGreaterThan: gap >= -scale}[type(atom)]
        else:
            ok = bool(atom.xreplace(subs))
        if not ok:
            return False
    return True


def region_point(region: Region, variables: Sequence[sp.Symbol], values: Mapping
                 ) -> dict[sp.Symbol, float]:
    """A state of ``region``: the centre of its box when it lies in the region (a
    one-sided bound gives the bound, an unbounded variable 0), else the centre of the
    largest ball inside the polyhedron of its linear conjuncts (an LP through scipy),
    else, for conjuncts that are not linear (``x**2 + y**2 <= 1``), the point where the
    largest of ``lhs - rhs`` is smallest (Nelder-Mead from the previous candidate, so the
    answer does not depend on chance).

    Raises
    ------
    ModelError
        When neither is in the region (a set that is empty, or not convex).
    """
    box = region_box(region, variables, values)
    for x, (lo, hi) in box.items():
        if lo > hi:
            raise ModelError(f"the region of mode '{region.mode}' is empty: {x} >= {lo:g} "
                             f"and {x} <= {hi:g}")
    point = {x: midpoint(lo, hi) for x, (lo, hi) in box.items()}
    if contains(region, region.mode or "", point, values):
        return point
    ball = _chebyshev_centre(region, variables, values)
    if ball is not None and contains(region, region.mode or "", ball, values):
        return ball
    deepest = _deepest(region, variables, values, ball or point)
    if deepest is not None and contains(region, region.mode or "", deepest, values):
        return deepest
    raise ModelError(f"cannot find a state in the region of mode '{region.mode}' "
                     f"({region.condition}): give the initial state as a point")


def _deepest(region: Region, variables: Sequence[sp.Symbol], values: Mapping,
             start: Mapping[sp.Symbol, float]) -> dict[sp.Symbol, float] | None:
    """The minimiser of ``max(lhs - rhs)`` over the inequality conjuncts (None when the
    region has other conjuncts or nothing to minimise)."""
    from scipy.optimize import minimize  # only for a region that is not linear
    from sympy.core.relational import Relational

    parts = []
    for atom in conjuncts(region.condition):
        if not isinstance(atom, Relational) or atom.rel_op not in ("<", "<=", ">", ">="):
            return None
        diff = (atom.lhs - atom.rhs) if atom.rel_op in ("<", "<=") else (atom.rhs - atom.lhs)
        parts.append(diff.xreplace(dict(values)))
    if not parts or any(p.free_symbols - set(variables) for p in parts):
        return None
    def worst(z):   # sympy evaluation: a rare case, no code is generated for it
        point = {x: sp.Float(v) for x, v in zip(variables, z)}
        try:
            values = [complex(p.xreplace(point)) for p in parts]
        except (TypeError, ValueError, OverflowError, ZeroDivisionError):
            return math.inf
        return max(v.real if abs(v.imag) < 1e-300 else math.inf for v in values)
    z0 = [float(start.get(x, 0.0)) for x in variables]
    found = minimize(worst, z0, method="Nelder-Mead",
                     options={"xatol": 1e-12, "fatol": 1e-14, "maxiter": 4000})
    return dict(zip(variables, map(float, found.x)))


def midpoint(lo: float, hi: float) -> float:
    """The middle of ``[lo, hi]``; the finite end of a half-bounded interval; 0 for the
    whole line."""
    if math.isfinite(lo) and math.isfinite(hi):
        return (lo + hi) / 2
    if math.isfinite(lo):
        return lo
    return hi if math.isfinite(hi) else 0.0


def _chebyshev_centre(region: Region, variables: Sequence[sp.Symbol], values: Mapping
                      ) -> dict[sp.Symbol, float] | None:
    """The centre of the largest ball in ``{x : A x <= b, E x = f}`` (linear conjuncts)."""
    from scipy.optimize import linprog  # only for a region that is not a box

    n = len(variables)
    rows, rhs, eq_rows, eq_rhs = [], [], [], []
    for atom in conjuncts(region.condition):
        found = _linear_atom(atom, variables, values)
        if found is None:
            continue
        coeffs, op, b = found
        a = [coeffs.get(x, 0.0) for x in variables]
        if op == "==":
            eq_rows.append(a + [0.0])
            eq_rhs.append(b)
        else:
            sign = 1.0 if op == "<=" else -1.0
            row = [sign * c for c in a]
            rows.append(row + [math.sqrt(sum(c * c for c in row))])
            rhs.append(sign * b)
    cost = [0.0] * n + [-1.0]
    bounds = [(None, None)] * n + [(0, None)]
    res = linprog(cost, A_ub=rows or None, b_ub=rhs or None, A_eq=eq_rows or None,
                  b_eq=eq_rhs or None, bounds=bounds, method="highs")
    if res.status not in (0, 3):  # 3: unbounded radius, the centre is still a point
        return None
    if res.x is None:
        return None
    return {x: float(v) for x, v in zip(variables, res.x[:n])}
