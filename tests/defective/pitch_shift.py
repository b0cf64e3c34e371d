"""Correct but tricky: a tooth angle kept in range by an edge that shifts it by one pitch.

From psi = 5 the self-loop fires twice at one instant (5 -> 3 -> 1) and stops: a finite
chain, not a livelock. Expected: no error; a zeno info 'instant-chain' for ('shift',).
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("pitch_shift")
    psi = b.variable("psi", "rad")
    b.mode("turn", flow={psi: 1})
    b.edge("shift", "turn", "turn", guard=psi >= 1, reset={psi: psi - 2})
    b.initial("turn", {psi: 0})
    return b.build()
