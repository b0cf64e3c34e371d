"""Defect: a self-loop whose guard still holds after its own reset (x >= 0, x := x + 1).

Expected: zeno error 'livelock' for ('tick',), witness with x >= 0 and post x + 1.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("livelock_self_loop")
    x = b.variable("x", "1")
    b.mode("m", flow={x: -1})
    b.edge("tick", "m", "m", guard=x >= 0, reset={x: x + 1})
    b.initial("m", {x: 0})
    return b.build()
