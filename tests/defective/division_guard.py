"""Correct but tricky: guards with a division; z3's x/0 is arbitrary, so the side
condition x != 0 is needed to see that 1/x >= 1 (0 < x <= 1) and x <= 0 never overlap.

Expected: no error.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("division_guard")
    x = b.variable("x", "1")
    b.mode("m", flow={x: 1}, invariant=x <= 2)
    b.mode("near", flow={x: 0}, terminal=True)
    b.mode("below", flow={x: 0}, terminal=True)
    b.edge("close", "m", "near", guard=1 / x >= 1)
    b.edge("neg", "m", "below", guard=x <= 0)
    b.edge("far", "m", "near", guard=x >= 2)
    b.initial("m", {x: 0})
    return b.build()
