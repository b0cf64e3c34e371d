"""Closed-form flows: the state as a polynomial in time when the flow is nilpotent.

For a flow ``dx/dt = F(x)`` the Lie derivative of an expression ``g`` is
``L g = sum_i dg/dx_i * F_i``. When the repeated Lie derivatives of every state variable
vanish from some order on (constant accelerations, clocks, chains of integrators), the
Taylor series terminates and is exact:

    x(tau) = sum_k L^k x |_(x0) * tau^k / k!

and so is every polynomial ``f(x(tau))``. The coefficients are expressions of the entry
state (written with the state symbols themselves) and of the parameters. The bounded model
checker uses :func:`closed_form` for exact per-step flows; the exact simulation engine
uses :func:`lie_series` on each guard atom.

Example
-------
>>> import sympy as sp
>>> h, v, g = sp.symbols("h v g", real=True)
>>> cf = closed_form({h: v, v: -g})
>>> cf.solution[h]
-g*tau**2/2 + h + tau*v
>>> cf.degree
2
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from math import factorial
from types import MappingProxyType

import sympy as sp

from .errors import ModelError
from .expressions import MAX_DEGREE, MAX_NODES, MAX_TERMS, check_size

__all__ = ["lie_derivative", "expand_bounded", "ExpressionTooLarge", "MAX_DERIVED_DEGREE",
           "KINK_ORDER", "lie_series", "is_nilpotent", "linear_not_nilpotent", "ClosedForm",
           "closed_form", "mode_closed_form", "MAX_ORDER", "TAU"]

MAX_ORDER = 12
"""Highest Lie derivative tried before a flow is declared not nilpotent."""
MAX_SERIES_TERMS = 400
"""Most additive terms of a Lie derivative in a series: beyond, the series is taken not to
end (a short polynomial in time does not grow so; integrating numerically is then the
faster and still correct way: a 7-variable quadratic flow took 93 s of Lie series)."""
KINK_ORDER = 3
"""Lie derivatives consulted to tell which side of a kink (``Abs``, ``Min``, ``Max``) the
flow is on just after an instant where the kink's argument is zero."""
MAX_DERIVED_DEGREE = 4 * MAX_DEGREE
"""Largest total degree of a derived expression (a Lie derivative of a guard along a
flow multiplies degrees); beyond it the expression is not expanded."""
TAU = sp.Symbol("tau", real=True)
"""Default symbol of the time elapsed since mode entry."""


def lie_derivative(expr: sp.Expr, flow: Mapping[sp.Symbol, sp.Expr], *,
                   kink_order: int = KINK_ORDER) -> sp.Expr:
    """``L_F expr = sum_x d(expr)/dx * F[x]`` over the variables of ``flow``.

    ``Abs``, ``Min`` and ``Max`` of the state are piecewise polynomial. They are
    differentiated piece by piece, choosing the piece the flow is in *just after* the
    instant: ``Abs(g)`` is ``g`` where ``g > 0``, or ``g == 0`` and the first non-zero
    Lie derivative of ``g`` (up to ``kink_order``) is positive; ``-g`` otherwise. So the
    right-hand derivatives are exact at a kink too, as the just-after rule of
    :mod:`hybrid.guards` needs, and no ``sign`` or ``DiracDelta`` appears.

    Example
    -------
    >>> import sympy as sp
    >>> x, v = sp.symbols("x v", real=True)
    >>> lie_derivative(x**2, {x: v, v: 0})
    2*v*x
    >>> lie_derivative(sp.Abs(v), {x: v, v: -1}, kink_order=1)
    -Piecewise((1, v > 0), (-1, True))
    """
    state = set(flow)
    if any(a.free_symbols & state for a in expr.atoms(sp.Abs, sp.Min, sp.Max)):
        expr = _pieces(expr, flow, kink_order, {})
    return sp.Add(*[sp.diff(expr, x) * f for x, f in flow.items() if expr.has(x)])


def _pieces(e: sp.Basic, flow: Mapping, order: int, memo: dict) -> sp.Basic:
    """``e`` with every Abs/Min/Max of the state as a Piecewise of its just-after pieces
    (innermost first)."""
    if not e.args:
        return e
    hit = memo.get(e)
    if hit is not None:
        return hit
    args = [_pieces(a, flow, order, memo) for a in e.args]
    out = e.func(*args) if any(a is not b for a, b in zip(args, e.args)) else e
    if isinstance(out, (sp.Abs, sp.Min, sp.Max)) and out.free_symbols & set(flow):
        if isinstance(out, sp.Abs):
            g = args[0]
            out = sp.Piecewise((g, _positive_after(g, flow, order)), (-g, True))
        else:
            first, rest = args[0], args[1:]
            other = rest[0] if len(rest) == 1 else _pieces(out.func(*rest), flow, order, memo)
            gap = first - other if isinstance(out, sp.Max) else other - first
            out = sp.Piecewise((first, _positive_after(gap, flow, order, ties=True)),
                               (other, True))
    memo[e] = out
    return out


def _positive_after(g: sp.Expr, flow: Mapping, order: int, *, ties: bool = False) -> sp.Basic:
    """``g > 0`` just after the instant: ``g > 0``, or ``g == 0`` and the first non-zero
    derivative along the flow (up to ``order``) is positive. Identically zero up to the
    order counts as ``ties`` (either piece is then the same function)."""
    if order <= 0:
        return sp.Ge(g, 0) if ties else sp.Gt(g, 0)
    rate = lie_derivative(g, flow, kink_order=order - 1)
    if rate == 0:
        return sp.Ge(g, 0) if ties else sp.Gt(g, 0)
    return sp.Or(sp.Gt(g, 0), sp.And(sp.Eq(g, 0),
                                       _positive_after(rate, flow, order - 1, ties=ties)))


def expand_bounded(expr: sp.Expr, *, what: str) -> sp.Expr:
    """``sympy.expand(expr)``, refused first when the result would exceed the size limits
    of :mod:`hybrid.expressions` (total degree, terms, operations).

    Raises
    ------
    ExpressionTooLarge
        Naming ``what`` and the limit, before any expansion is attempted.
    """
    problem = check_size(expr, degree=MAX_DERIVED_DEGREE, terms=MAX_TERMS, nodes=MAX_NODES)
    if problem is not None:
        raise ExpressionTooLarge(f"{what} is too large: {problem}")
    return sp.expand(expr)


class ExpressionTooLarge(ModelError):
    """An expression the toolkit derives (a Lie derivative) grows beyond the size limits."""


def lie_series(expr: sp.Expr, flow: Mapping[sp.Symbol, sp.Expr], *,
               max_order: int = MAX_ORDER) -> tuple[sp.Expr, ...] | None:
    """Taylor coefficients ``c_k = L^k expr / k!`` of ``expr`` along the flow.

    Returns the coefficients up to the last non-zero one when ``L^(n) expr`` expands to
    zero for some ``n <= max_order + 1``, else ``None`` (the series does not terminate:
    not a polynomial in time). The zero expression gives ``()``.

    Example
    -------
    >>> import sympy as sp
    >>> x, v, a = sp.symbols("x v a", real=True)
    >>> lie_series(x - 1, {x: v, v: a})
    (x - 1, v, a/2)
    >>> lie_series(x, {x: -x, v: 0}) is None
    True
    """
    coeffs: list[sp.Expr] = []
    try:
        current = expand_bounded(expr, what="the expression")
        for k in range(max_order + 2):
            if current == 0:
                while coeffs and coeffs[-1] == 0:
                    coeffs.pop()
                return tuple(coeffs)
            if k > max_order:
                break
            coeffs.append(current / factorial(k))
            if len(sp.Add.make_args(current)) > MAX_SERIES_TERMS:
                return None
            current = expand_bounded(lie_derivative(current, flow),
                                     what=f"Lie derivative {k + 1}")
    except ExpressionTooLarge:
        return None  # growing too fast to be a short polynomial in time
    return None


def linear_not_nilpotent(flow: Mapping[sp.Symbol, sp.Expr],
                         state: Sequence[sp.Symbol] | None = None) -> bool:
    """True when the flow is affine in the state, ``x' = A x + b`` with numeric ``A``, and
    ``A`` is not nilpotent (``A^n != 0``): no Lie series of a state variable can end, so
    none needs to be tried. False otherwise (not affine, a parameter in ``A``, or
    nilpotent: the Lie series decide).

    Example
    -------
    >>> import sympy as sp
    >>> x, v = sp.symbols("x v", real=True)
    >>> linear_not_nilpotent({x: v, v: -x}), linear_not_nilpotent({x: v, v: 2})
    (True, False)
    """
    import numpy as np
    state = list(flow) if state is None else list(state)
    n = len(state)
    if n == 0:
        return False
    A = np.zeros((n, n))
    index = {x: i for i, x in enumerate(state)}
    for x, rhs in flow.items():
        try:
            poly = sp.Poly(sp.expand(rhs), *state)
        except sp.PolynomialError:
            return False
        if poly.total_degree() > 1:
            return False
        for y in state:
            c = poly.coeff_monomial(y)
            if not c.is_number:
                return False
            A[index[x], index[y]] = float(c)
    scale = float(np.abs(A).max())
    if scale == 0.0:
        return False
    power = np.linalg.matrix_power(A / scale, n)
    return float(np.abs(power).max()) > 1e-9


def is_nilpotent(flow: Mapping[sp.Symbol, sp.Expr], *, max_order: int = MAX_ORDER) -> bool:
    """True when every state variable's Lie series terminates (the flow is polynomial in t).

    Example
    -------
    >>> import sympy as sp
    >>> x, v = sp.symbols("x v", real=True)
    >>> is_nilpotent({x: v, v: 2}), is_nilpotent({x: -x, v: 0})
    (True, False)
    """
    return all(lie_series(x, flow, max_order=max_order) is not None for x in flow)


@dataclass(frozen=True)
class ClosedForm:
    """The exact solution of a nilpotent flow.

    Attributes
    ----------
    tau : Symbol
        Time since entry.
    coefficients : mapping Symbol -> tuple of Expr
        ``x -> (c_0, c_1, ...)`` with ``x(tau) = sum c_k tau^k``; ``c_k`` are expressions
        of the entry state (the state symbols) and the parameters.
    solution : mapping Symbol -> Expr
        ``x -> x(tau)`` as one polynomial expression in ``tau``.
    degree : int
        Highest power of ``tau`` in any variable.
    """

    tau: sp.Symbol
    coefficients: Mapping[sp.Symbol, tuple[sp.Expr, ...]]
    solution: Mapping[sp.Symbol, sp.Expr]
    degree: int

    def along(self, expr: sp.Expr) -> sp.Expr:
        """``expr`` along the flow: the state symbols replaced by ``x(tau)``."""
        return sp.expand(expr.xreplace(dict(self.solution)))


def closed_form(flow: Mapping[sp.Symbol, sp.Expr], *, tau: sp.Symbol = TAU,
                max_order: int = MAX_ORDER, where: str = "flow") -> ClosedForm:
    """The state as polynomials in ``tau`` for a nilpotent flow.

    Raises
    ------
    ModelError
        When the flow of some variable is not nilpotent (message names it and ``where``).
    """
    coefficients, solution, degree = {}, {}, 0
    for x in flow:
        series = lie_series(x, flow, max_order=max_order)
        if series is None:
            raise ModelError(f"{where}: the flow of '{x}' is not nilpotent (its Lie "
                             f"derivatives do not vanish up to order {max_order})")
        coefficients[x] = series
        solution[x] = sp.Add(*[c * tau**k for k, c in enumerate(series)])
        degree = max(degree, len(series) - 1)
    return ClosedForm(tau, MappingProxyType(coefficients), MappingProxyType(solution), degree)


def mode_closed_form(H, mode_id: str, *, tau: sp.Symbol = TAU,
                     max_order: int = MAX_ORDER) -> ClosedForm:
    """:func:`closed_form` of a mode of ``H`` (auxiliaries expanded, parameters symbolic).

    Example
    -------
    >>> from hybrid.registry import load_model
    >>> H = load_model("water_tank")
    >>> str(mode_closed_form(H, "fill1").solution[H.names["x2"]])
    '-tau*v2 + x2'
    """
    mode = H.mode(mode_id)
    flow = {x: H.expand(f) for x, f in mode.flow.items()}
    return closed_form(flow, tau=tau, max_order=max_order, where=f"mode '{mode_id}'")
