"""Defect: mode 'locked' couples w1 == w2 but drives them with different torques.

Expected: flows error 'flow-leaves-equality' in 'locked', witness with w1 == w2 where
the rate of change of w1 - w2 is not zero.
"""
import sympy as sp

from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("flow_equality")
    w1, w2 = b.variable("w1", "rad/s"), b.variable("w2", "rad/s")
    T = b.parameter("T", 2.0, "N m", "drive torque")
    b.mode("locked", flow={w1: T - w1, w2: T - 2 * w2}, invariant=sp.Eq(w1, w2))
    b.initial("locked", {w1: 0, w2: 0})
    return b.build()
