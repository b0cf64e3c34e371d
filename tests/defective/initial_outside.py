"""Defect: the initial state h0 = -1 lies below the floor (invariant h >= 0).

Expected: structure error 'initial-state' with witness h = -1, v = 0.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("initial_outside")
    h, v = b.variable("h", "m"), b.variable("v", "m/s")
    h0 = b.parameter("h0", -1.0, "m", "initial height")
    b.mode("fall", flow={h: v, v: -10}, invariant=h >= 0)
    b.edge("bounce", "fall", "fall", guard=(h <= 0) & (v < 0), reset={v: -v / 2})
    b.initial("fall", {h: h0, v: 0})
    return b.build()
