"""Correct but tricky: a bouncing ball whose guard is only the contact h <= 0.

After a bounce the ball is at h = 0 moving up: the guard holds there, but on its
boundary with the flow leaving it, so it does not fire (DESIGN.md). Expected: no error;
a Zeno warning at h = v = 0 as for the built-in ball.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("ball_contact_only")
    h, v = b.variable("h", "m"), b.variable("v", "m/s")
    b.mode("fall", flow={h: v, v: -10}, invariant=h >= 0)
    b.edge("bounce", "fall", "fall", guard=h <= 0, reset={v: -v * 4 / 5})
    b.initial("fall", {h: 1, v: 0})
    return b.build()
