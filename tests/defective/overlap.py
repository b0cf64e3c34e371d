"""Defect: two edges of mode 'on' whose guards overlap (x >= 8 and x >= 9), no priority.

Expected: determinism error 'overlap' in mode 'on' for edges ('stop', 'trip').
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("overlap")
    x = b.variable("x", "degC")
    b.mode("on", flow={x: 1}, invariant=x <= 10)
    b.mode("off", flow={x: -1}, invariant=x >= 0)
    b.edge("stop", "on", "off", guard=x >= 8)
    b.edge("trip", "on", "off", guard=x >= 9)
    b.edge("start", "off", "on", guard=x <= 0)
    b.initial("on", {x: 0})
    return b.build()
