"""Correct but tricky: a coupling w1 == w2 preserved by the flow only on the invariant.

The Lie derivative of w1 - w2 is -(w1 - w2) = w2 - w1: not zero as an expression
(sympy cannot prove it), but zero wherever the invariant holds (z3 proves it).
Expected: no error.
"""
import sympy as sp

from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("coupled_equal_flows")
    w1, w2 = b.variable("w1", "rad/s"), b.variable("w2", "rad/s")
    b.mode("locked", flow={w1: 2 - w1, w2: 2 - w2}, invariant=sp.Eq(w1, w2))
    b.initial("locked", {w1: 0, w2: 0})
    return b.build()
