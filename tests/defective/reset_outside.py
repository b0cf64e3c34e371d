"""Defect: edge 'go' resets x to x - 3 from x in [1, 2], outside the target's x >= 0.

Expected: resets error 'reset-outside-invariant' on 'go' with a pre-state x in [1, 2]
and post-state x - 3 < 0.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("reset_outside")
    x = b.variable("x", "m")
    b.mode("a", flow={x: 1}, invariant=x <= 2)
    b.mode("b", flow={x: 0}, invariant=x >= 0, terminal=True)
    b.edge("go", "a", "b", guard=x >= 1, reset={x: x - 3})
    b.initial("a", {x: 0})
    return b.build()
