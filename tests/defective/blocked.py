"""Defect: a tank that fills up with no edge at its top (invariant x <= 5, guard x <= 0).

Expected: coverage error 'blocked' in mode 'fill', witness x = 5.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("blocked")
    x = b.variable("x", "m^3")
    b.mode("fill", flow={x: 1}, invariant=(x >= 0) & (x <= 5))
    b.mode("drain", flow={x: -1}, invariant=x >= 0)
    b.edge("refill", "drain", "fill", guard=x <= 0)
    b.edge("spill", "fill", "drain", guard=x <= 0)
    b.initial("fill", {x: 1})
    return b.build()
