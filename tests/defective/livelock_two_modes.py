"""Defect: a thermostat whose switching thresholds overlap (on below 21, off above 19).

Between 19 and 21 both switches fire at once, forever. Expected: zeno error 'livelock'
for the cycle ('turn_on', 'turn_off'), witness 19 <= x <= 21.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("livelock_two_modes")
    x = b.variable("x", "degC")
    b.mode("off", flow={x: -x / 10}, invariant=x >= 18)
    b.mode("on", flow={x: (30 - x) / 10}, invariant=x <= 22)
    b.edge("turn_on", "off", "on", guard=x <= 21)
    b.edge("turn_off", "on", "off", guard=x >= 19)
    b.initial("off", {x: 20})
    return b.build()
