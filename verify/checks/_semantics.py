"""The guard semantics (:mod:`hybrid.semantics`) as exact sympy conditions.

The simulator decides a condition at an instant atom by atom (``hybrid.semantics``): an
equality atom ``f == 0`` pointwise; an inequality atom by the value it takes *just after*
the instant, i.e. the sign of the first of ``f, L f, L² f, L³ f`` (Lie derivatives along
the mode's flow) that is not zero, and sign 0 when all are. That gives both rules of
DESIGN.md: a guard reached on its boundary while the flow enters it fires, and a guard
on its boundary with the flow leaving it does not. :func:`just_after` writes the same
rule as a sympy condition on one state, exactly (no tolerances), so that z3 can reason
about "the edge fires here", "the invariant is left here".

Example
-------
>>> import sympy as sp
>>> h, v = sp.symbols("h v", real=True)
>>> fires = just_after(h <= 0, {h: v, v: sp.Integer(-10)}, [h, v])
>>> bool(fires.xreplace({h: 0, v: 3})), bool(fires.xreplace({h: 0, v: -3}))
(False, True)
"""
from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping

import sympy as sp
from sympy.core.relational import Relational

from hybrid.closed_form import lie_derivative
from hybrid.guards import decompose
from hybrid.semantics import JET_ORDER, POINTWISE, signs_where

__all__ = ["jet", "just_after", "atom_functions", "canonical", "core", "conjuncts", "closure",
           "after_reset", "JET_ORDER"]


def jet(f: sp.Expr, flow: Mapping[sp.Symbol, sp.Expr], order: int = JET_ORDER
        ) -> tuple[sp.Expr, ...]:
    """``(f, L f, ..., L^order f)``, expanded.

    Example
    -------
    >>> import sympy as sp
    >>> h, v = sp.symbols("h v")
    >>> jet(h, {h: v, v: -10}, order=2)
    (h, v, -10)
    """
    out = [sp.expand(f)]
    for _ in range(order):
        out.append(sp.expand(lie_derivative(out[-1], flow)))
    return tuple(out)


def _rel(op, d: sp.Expr) -> sp.Basic:
    """``d op 0`` built without sympy's (slow) evaluation unless ``d`` is a number."""
    return op(d, 0) if d.is_Number else op(d, 0, evaluate=False)


def _signs(derivs: tuple[sp.Expr, ...]) -> tuple[sp.Basic, sp.Basic, sp.Basic]:
    """(positive, negative, zero) just after: the sign of the first non-zero derivative."""
    pos, neg = sp.false, sp.false
    for d in reversed(derivs):
        zero = _rel(sp.Eq, d)
        pos = sp.Or(_rel(sp.Gt, d), sp.And(zero, pos))
        neg = sp.Or(_rel(sp.Lt, d), sp.And(zero, neg))
    zero = sp.And(*[_rel(sp.Eq, d) for d in derivs])
    return pos, neg, zero


def _atom_condition(f: sp.Expr, op: str, flow: Mapping[sp.Symbol, sp.Expr],
                    persist: bool) -> sp.Basic:
    """The rules of :mod:`hybrid.semantics` as a condition on the state: ``f == 0`` at
    the instant (rule 1), every other atom (and, with ``persist``, ``==`` too) by the
    sign of ``f`` just after (rule 2), with the band of width zero (exact)."""
    if op in POINTWISE and not persist:
        return sp.Eq(f, 0)
    pos, neg, zero = _signs(jet(f, flow))
    by_sign = {1: pos, -1: neg, 0: zero}
    signs = signs_where(op)
    if len(signs) == 1:
        return by_sign[next(iter(signs))]
    (missing,) = {-1, 0, 1} - signs   # the three signs partition the states
    return sp.Not(by_sign[missing])


def _tree(tree: tuple, atoms: list) -> sp.Basic:
    kind = tree[0]
    if kind == "atom":
        return atoms[tree[1]]
    if kind == "and":
        return sp.And(*[_tree(t, atoms) for t in tree[1]])
    if kind == "or":
        return sp.Or(*[_tree(t, atoms) for t in tree[1]])
    if kind == "not":
        return sp.Not(_tree(tree[1], atoms))
    return sp.true if tree[1] else sp.false


def just_after(condition: sp.Basic, flow: Mapping[sp.Symbol, sp.Expr],
               state: Iterable[sp.Symbol], *, persist: bool = False) -> sp.Basic:
    """Where ``condition`` holds in the simulator's sense: equalities now, the rest just after.

    ``Abs``, ``Min`` and ``Max`` are split into cases as :func:`hybrid.guards.decompose`
    splits them; each inequality atom becomes "the first non-zero derivative among
    ``f .. L³f`` has the right sign". With ``persist=True`` an equality atom must also
    hold just after (``f .. L³f`` all zero): the flow stays on the surface.
    """
    return _just_after(condition, tuple(flow.items()), tuple(state), persist)


@functools.lru_cache(maxsize=4096)
def _just_after(condition: sp.Basic, flow: tuple, state: tuple, persist: bool) -> sp.Basic:
    """:func:`just_after` on hashable arguments, cached: a model whose modes share their
    guards and flows (a generated one of 10,000 modes) derives each condition once."""
    flow_map = dict(flow)
    tree, table = decompose(condition, state)
    atoms = [_atom_condition(table.functions[a.function], a.op, flow_map, persist)
             for a in table.atoms]
    return _tree(tree, atoms)


def atom_functions(condition: sp.Basic, state: Iterable[sp.Symbol]) -> tuple[sp.Expr, ...]:
    """The functions ``f`` of the atoms ``f op 0`` of a condition (after case splits)."""
    return tuple(decompose(condition, state)[1].functions)


def after_reset(expr: sp.Basic, reset: Mapping[sp.Symbol, sp.Expr]) -> sp.Basic:
    """``expr`` evaluated on the post-state: each reset variable replaced simultaneously."""
    return expr.xreplace(dict(reset)) if reset else expr


# -- syntax --------------------------------------------------------------------------------
def canonical(atom: Relational) -> Relational:
    """``p >= 0``, ``p > 0``, ``p == 0`` or ``p != 0`` with ``p = lhs - rhs`` expanded.

    Example
    -------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> canonical(1 <= x), canonical(x < 2), canonical(sp.Eq(2, x))
    (x - 1 >= 0, 2 - x > 0, Eq(x - 2, 0))
    """
    op = atom.rel_op
    p = sp.expand(atom.lhs - atom.rhs)
    if op in ("<", "<="):
        p, op = -p, ">" if op == "<" else ">="
    if op in ("==", "!=") and p.could_extract_minus_sign():
        p = -p
    return {"==": sp.Eq, "!=": sp.Ne, ">": sp.Gt, ">=": sp.Ge}[op](p, 0, evaluate=False)


def core(atom: Relational) -> sp.Expr:
    """The expression an atom compares, without constant term, scale, sign or ``Abs``.

    Example
    -------
    >>> import sympy as sp
    >>> w, v = sp.symbols("w v")
    >>> core(w - v < -2), core(sp.Abs(3*v - 3*w) <= 1), core(2*w > 2*v + 1)
    (v - w, v - w, v - w)
    """
    f = canonical(atom).lhs
    _, rest = f.as_coeff_Add()
    if isinstance(rest, sp.Mul):
        rest = rest.as_coeff_Mul()[1]
    if isinstance(rest, sp.Abs):
        rest = sp.expand(rest.args[0])
    if isinstance(rest, sp.Add):
        rest = rest.primitive()[1]
    elif isinstance(rest, sp.Mul):
        rest = rest.as_coeff_Mul()[1]
    return -rest if rest.could_extract_minus_sign() else rest


def conjuncts(expr: sp.Basic) -> tuple[sp.Basic, ...]:
    """The top-level conjuncts of a condition, canonical, in a deterministic order.

    Example
    -------
    >>> import sympy as sp
    >>> x, y = sp.symbols("x y")
    >>> conjuncts((x >= 1) & (2 > y))
    (x - 1 >= 0, 2 - y > 0)
    """
    args = expr.args if isinstance(expr, sp.And) else (expr,)
    out = (canonical(a) if isinstance(a, Relational) else a for a in args)
    return tuple(sorted(dict.fromkeys(out), key=sp.default_sort_key))


def closure(expr: sp.Basic) -> sp.Basic:
    """The closure of a condition: in negation normal form, ``<`` becomes ``<=``, ``>``
    becomes ``>=`` and ``!=`` becomes true (exact for continuous atom functions).

    Example
    -------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> closure(~(x >= 1) & sp.Ne(x, 0))
    x <= 1
    """
    e = sp.to_nnf(expr, simplify=False)
    return e.replace(lambda a: isinstance(a, Relational) and a.rel_op in ("<", ">", "!="),
                     lambda a: sp.true if a.rel_op == "!=" else
                     (sp.Ge if a.rel_op == ">" else sp.Le)(a.lhs, a.rhs))
