"""Defect (warning): a reset that doubles the speed can leave the declared bounds |v| <= 10.

Expected: resets warning 'reset-outside-bounds' on 'kick'; no error.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("reset_bounds")
    x = b.variable("x", "m")
    v = b.variable("v", "m/s", bounds=(-10, 10))
    b.mode("run", flow={x: v, v: 0}, invariant=x <= 1)
    b.mode("after", flow={x: v, v: 0}, terminal=True)
    b.edge("kick", "run", "after", guard=x >= 1, reset={x: 0, v: 2 * v})
    b.initial("run", {x: 0, v: 1})
    return b.build()
