"""Conditions on one state built from sympy pieces without rebuilding sympy trees.

A check's question is a conjunction of sympy conditions, some of them evaluated on a
post-state (``R(x)`` for a reset ``R``) or negated. Substituting resets into large sympy
conditions and re-simplifying them is slow; here a condition is a small tree of
:class:`At`, :class:`AllOf` and :class:`Negation` over sympy leaves. :func:`encode`
translates each sympy leaf once (the encoder caches it) and substitutes on the z3 side;
:func:`truth` evaluates the tree at an exact state, substituting numbers only, which is
how a witness is confirmed in sympy.

Example
-------
>>> import sympy as sp
>>> from verify.smt import Encoder
>>> x = sp.Symbol("x", real=True)
>>> cond = AllOf((x >= 1, Negation(at(x >= 3, {x: x + 1}))))   # 1 <= x and not x + 1 >= 3
>>> truth(cond, {x: sp.Rational(3, 2)}), truth(cond, {x: sp.Integer(2)})
(True, False)
>>> term, side = encode(Encoder([x]), cond)
>>> print(term)
And(1 <= x, Not(3 <= 1 + x))
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import sympy as sp
import z3

from ..smt import Encoder

__all__ = ["At", "AllOf", "Negation", "Condition", "at", "encode", "truth"]


@dataclass(frozen=True)
class At:
    """``condition`` evaluated at the state ``x -> mapping[x]`` (a reset, or several)."""

    condition: "Condition"
    mapping: tuple[tuple[sp.Symbol, sp.Expr], ...]


@dataclass(frozen=True)
class AllOf:
    """The conjunction of ``parts``."""

    parts: tuple


@dataclass(frozen=True)
class Negation:
    """The negation of ``part`` (its side conditions still hold: the state is in the domain)."""

    part: "Condition"


Condition = sp.Basic | At | AllOf | Negation


def at(condition: Condition, mapping: Mapping[sp.Symbol, sp.Expr]) -> Condition:
    """``condition`` on the post-state of ``mapping`` (variables not named unchanged)."""
    mapping = {s: e for s, e in mapping.items() if e != s}
    if not mapping:
        return condition
    if isinstance(condition, AllOf):
        return AllOf(tuple(at(p, mapping) for p in condition.parts))
    if isinstance(condition, Negation):
        return Negation(at(condition.part, mapping))
    if isinstance(condition, At):
        inner = dict(condition.mapping)
        composed = {s: inner.get(s, s).xreplace(mapping) for s in set(inner) | set(mapping)}
        return at(condition.condition, composed)
    return At(condition, tuple(sorted(mapping.items(), key=lambda kv: kv[0].name)))


def encode(enc: Encoder, cond: Condition) -> tuple[z3.BoolRef, list[z3.BoolRef]]:
    """The z3 term of ``cond`` and the side conditions (divisors non-zero) it needs."""
    if isinstance(cond, AllOf):
        terms, side = [], []
        for p in cond.parts:
            t, s = encode(enc, p)
            terms.append(t)
            side += s
        return z3.And(terms) if terms else z3.BoolVal(True, enc.ctx), side
    if isinstance(cond, Negation):
        t, s = encode(enc, cond.part)
        return z3.Not(t), s
    if isinstance(cond, At):
        t, s = encode(enc, cond.condition)
        pairs, side = [], []
        for sym, expr in cond.mapping:
            e, es = enc.encode(expr)
            pairs.append((enc.vars[sym], e))
            side += es
        return z3.substitute(t, *pairs), [z3.substitute(c, *pairs) for c in s] + side
    term, side = enc.encode(cond)
    return term, list(side)


def truth(cond: Condition, state: Mapping[sp.Symbol, sp.Expr]) -> bool:
    """Whether ``cond`` holds exactly at ``state`` (symbol -> number)."""
    if isinstance(cond, AllOf):
        return all(truth(p, state) for p in cond.parts)
    if isinstance(cond, Negation):
        return not truth(cond.part, state)
    if isinstance(cond, At):
        values = dict(state)
        for s, e in cond.mapping:
            v = e.xreplace(dict(state))
            values[s] = v if isinstance(v, sp.Rational) else sp.simplify(v)
        return truth(cond.condition, values)
    value = cond.xreplace(dict(state))
    if value not in (sp.true, sp.false):
        value = sp.simplify(value)
    return value is sp.true
