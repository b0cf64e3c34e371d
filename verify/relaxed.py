"""Conditions decided with a tolerance band: what *may* hold, what *must* hold, robustly.

The simulator decides an atom ``f op 0`` by the sign of ``f`` outside a small band around
zero and by derivatives inside it (:mod:`hybrid.semantics`); the exact semantics by the sign
of ``f`` and, at zero, of its derivatives. :func:`relax` writes, in z3, a superset
(``may``) and a subset (``must``) of where a condition holds in *both* semantics, using a
band :func:`band_expr` a thousand times wider than the simulator's; ``robust=True`` gives
where it holds and where it fails *robustly* (beyond a band the simulator's width). The
bounded model checker (:mod:`verify.bmc`) builds on these; :func:`holds` is the robust
truth in floats, for the witness search's event scan.

Example
-------
>>> import sympy as sp, z3
>>> from verify.smt import Encoder
>>> x = sp.Symbol("x", real=True)
>>> enc = Encoder([x])
>>> may, must = relax(enc, sp.Eq(x, 1), [x], rtol=1e-3)
>>> z3.simplify(z3.substitute(may, (enc.vars[x], z3.RealVal("1.0005", enc.ctx))))
True
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import sympy as sp
import z3

from hybrid.guards import decompose, term_scale
from hybrid.semantics import POINTWISE, signs_where

from .smt import Encoder, rationalize

__all__ = ["RTOL", "TIME_TOL", "TIGHT", "band_expr", "relax", "float_truth", "holds"]

RTOL = 1e-6
"""Relative half-width of the band around an atom's zero (times its term scale)."""
TIME_TOL = 1e-9
"""Time resolution of the band (times the atom's rate along the flow), model time units."""
TIGHT = 1e-3
"""How much narrower the robust band is (``RTOL * TIGHT`` is the simulator's tolerance)."""


def band_expr(f: sp.Expr, flow: Mapping[sp.Symbol, sp.Expr], *, rtol: float = RTOL,
              time_tol: float = TIME_TOL) -> sp.Expr:
    """The zero band ``rtol * S(f) + time_tol * |L f|`` of an atom function ``f``.

    ``S`` is the sum of the absolute values of the terms of ``f``
    (:func:`hybrid.guards.term_scale`) and ``L f`` its rate along ``flow``: the
    simulator's at-zero test (:mod:`hybrid.guards`) with a thousand times its tolerances
    by default.

    Example
    -------
    >>> import sympy as sp
    >>> x, v = sp.symbols("x v", real=True)
    >>> band_expr(x - 1, {x: v, v: sp.Integer(0)}, rtol=0.5, time_tol=0.25)
    0.25*Abs(v) + 0.5*Abs(x) + 0.5
    """
    rate = sp.expand(sum(sp.diff(f, x) * g for x, g in flow.items()))
    return sp.Float(rtol) * term_scale(f) + sp.Float(time_tol) * sp.Abs(rate)


def relax(enc: Encoder, condition: sp.Basic, state: Sequence[sp.Symbol],
          flow: Mapping[sp.Symbol, sp.Expr] | None = None, *, rtol: float = RTOL,
          time_tol: float = TIME_TOL, side: list | None = None, robust: bool = False
          ) -> tuple[z3.BoolRef, z3.BoolRef]:
    """A condition as two z3 terms: where it *may* hold and where it *must* hold.

    Each atom ``f op 0`` of the condition (:func:`hybrid.guards.decompose`) gets the zero
    band ``|f| <= band`` of :func:`band_expr` (rates along ``flow``; none without it).
    Outside the band the exact semantics and the simulator both decide the atom by the
    sign of ``f``; inside it, either truth value may occur (the just-after rule consults
    derivatives there). ``may`` is thus a superset and ``must`` a subset of the states
    where the condition holds, in the exact semantics and in the simulator's; ``not``
    swaps the two. An equality must hold only exactly at zero.

    With ``robust=True`` the pair is instead ``(holds, fails)`` *robustly*: an equality
    holds in its band and fails outside it, an inequality holds or fails only beyond its
    band, on its side. Both are subsets of the exact truth and falsity; the witness
    search ends a dwell where the guard holds robustly, so that the simulator's
    just-after rule cannot decide otherwise at the same state.

    Example
    -------
    >>> import sympy as sp, z3
    >>> x = sp.Symbol("x", real=True)
    >>> enc = Encoder([x])
    >>> may, must = relax(enc, x >= 1, [x], rtol=0.1)
    >>> [z3.simplify(z3.substitute(t, (enc.vars[x], z3.RealVal("0.95", enc.ctx))))
    ...  for t in (may, must)]
    [True, False]
    """
    side = [] if side is None else side
    tree, table = decompose(condition, state)
    flow = flow or {}
    terms = []
    for a in table.atoms:
        f = table.functions[a.function]
        F, s1 = enc.encode(f)
        band, s2 = enc.encode(rationalize(band_expr(f, flow, rtol=rtol, time_tol=time_tol)))
        side += [*s1, *s2]
        terms.append((_robust if robust else _atom)(a.op, F, band))
    return (_combine_robust if robust else _combine)(tree, terms, enc.ctx)


def _sides(op: str) -> tuple[bool, bool]:
    """Whether ``f op 0`` holds with ``f`` above the band, and below it: the sign rule of
    :mod:`hybrid.semantics` (outside the band, ``f`` has its own sign just after)."""
    signs = signs_where(op)
    return 1 in signs, -1 in signs


def _atom(op: str, f: z3.ArithRef, band: z3.ArithRef) -> tuple[z3.BoolRef, z3.BoolRef]:
    """``(may, must)`` of the atom ``f op 0`` with the zero band ``|f| <= band``.

    An equality (judged at the instant) may hold in the band and must hold only at 0;
    any other atom holds outside the band on the sides its rule gives, and inside the
    band it may hold either way (the just-after sign is decided by derivatives there)."""
    if op in POINTWISE:
        return z3.And(f <= band, f >= -band), f == 0
    above, below = _sides(op)
    if above and below:
        return z3.BoolVal(True, f.ctx), z3.Or(f > band, f < -band)
    return (f >= -band, f > band) if above else (f <= band, f < -band)


def _robust(op: str, f: z3.ArithRef, band: z3.ArithRef) -> tuple[z3.BoolRef, z3.BoolRef]:
    """``(holds, fails)`` robustly of the atom ``f op 0`` (see :func:`relax`)."""
    inside = z3.And(f <= band, f >= -band)
    if op in POINTWISE:
        return inside, z3.Not(inside)
    above, below = _sides(op)
    if above and below:
        return z3.Not(inside), inside
    return (f > band, f < -band) if above else (f < -band, f > band)


def _combine_robust(tree: tuple, atoms: list, ctx: z3.Context
                    ) -> tuple[z3.BoolRef, z3.BoolRef]:
    kind = tree[0]
    if kind == "atom":
        return atoms[tree[1]]
    if kind == "not":
        yes, no = _combine_robust(tree[1], atoms, ctx)
        return no, yes
    if kind in ("and", "or"):
        parts = [_combine_robust(t, atoms, ctx) for t in tree[1]]
        first, second = (z3.And, z3.Or) if kind == "and" else (z3.Or, z3.And)
        return first([p[0] for p in parts]), second([p[1] for p in parts])
    value = z3.BoolVal(bool(tree[1]), ctx)
    return value, z3.Not(value)


def _combine(tree: tuple, atoms: list, ctx: z3.Context) -> tuple[z3.BoolRef, z3.BoolRef]:
    kind = tree[0]
    if kind == "atom":
        return atoms[tree[1]]
    if kind == "not":
        may, must = _combine(tree[1], atoms, ctx)
        return z3.Not(must), z3.Not(may)
    if kind in ("and", "or"):
        parts = [_combine(t, atoms, ctx) for t in tree[1]]
        op = z3.And if kind == "and" else z3.Or
        return op([p[0] for p in parts]), op([p[1] for p in parts])
    value = z3.BoolVal(bool(tree[1]), ctx)
    return value, value


def float_truth(op: str, f: float, band: float) -> tuple[bool, bool]:
    """``(holds, fails)`` robustly of ``f op 0`` in floats, as :func:`_robust`."""
    inside = abs(f) <= band
    if op in POINTWISE:
        return inside, not inside
    above, below = _sides(op)
    if above and below:
        return not inside, inside
    return (f > band, f < -band) if above else (f < -band, f > band)


def holds(tree: tuple, truth: list, fails: bool = False) -> bool:
    """Whether a decomposed condition robustly holds (or, with ``fails``, fails)."""
    kind = tree[0]
    if kind == "atom":
        return truth[tree[1]][1 if fails else 0]
    if kind == "not":
        return holds(tree[1], truth, not fails)
    if kind in ("and", "or"):
        every = (kind == "and") != fails
        parts = (holds(t, truth, fails) for t in tree[1])
        return all(parts) if every else any(parts)
    return bool(tree[1]) != fails
