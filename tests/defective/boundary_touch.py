"""Correct but tricky: a thermostat whose guards touch the invariant boundaries exactly.

'off' (x >= 18) switches on at x <= 18, 'on' (x <= 22) off at x >= 22: each guard is
enabled only on the invariant's boundary, where the flow leaves the invariant.
Expected: no error.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("boundary_touch")
    x = b.variable("x", "degC")
    b.mode("off", flow={x: -x / 10}, invariant=x >= 18)
    b.mode("on", flow={x: (30 - x) / 10}, invariant=x <= 22)
    b.edge("turn_on", "off", "on", guard=x <= 18)
    b.edge("turn_off", "on", "off", guard=x >= 22)
    b.initial("off", {x: 20})
    return b.build()
