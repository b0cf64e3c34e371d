"""Correct but tricky: a clock with an equality guard t == 1 that resets t := 0.

Expected: no error and no Zeno finding (after the reset t = 0, the guard is false).
"""
import sympy as sp

from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("equality_guard")
    t, n = b.variable("t", "s"), b.variable("n", "1")
    b.mode("tick", flow={t: 1, n: 0}, invariant=(t >= 0) & (t <= 1))
    b.edge("wrap", "tick", "tick", guard=sp.Eq(t, 1), reset={t: 0, n: n + 1})
    b.initial("tick", {t: 0, n: 0})
    return b.build()
