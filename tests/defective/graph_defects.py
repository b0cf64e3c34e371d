"""Defects of the mode graph: a dead edge, a mode reachable only through it, a sink.

Expected: graph warnings 'dead-edge' for 'ac' (x >= 2 never holds in x <= 1),
'unreachable-mode' for 'c', 'sink' for 'b' (no edge out, not terminal).
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("graph_defects")
    x = b.variable("x", "s")
    b.mode("a", flow={x: 1}, invariant=x <= 1)
    b.mode("b", flow={x: 0})
    b.mode("c", flow={x: 0}, terminal=True)
    b.edge("ab", "a", "b", guard=x >= 1)
    b.edge("ac", "a", "c", guard=x >= 2)
    b.initial("a", {x: 0})
    return b.build()
