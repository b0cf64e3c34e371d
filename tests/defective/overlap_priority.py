"""Overlap settled by priority: 'trip' (priority 1) wins over 'stop' (priority 2).

Expected: determinism info 'overlap' for ('stop', 'trip'); no error.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("overlap_priority")
    x = b.variable("x", "degC")
    b.mode("on", flow={x: 1}, invariant=x <= 10)
    b.mode("off", flow={x: -1}, invariant=x >= 0)
    b.edge("stop", "on", "off", guard=x >= 8, priority=2)
    b.edge("trip", "on", "off", guard=x >= 9, priority=1)
    b.edge("start", "off", "on", guard=x <= 0)
    b.initial("on", {x: 0})
    return b.build()
