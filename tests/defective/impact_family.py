"""Correct but tricky: an impact self-loop and a stick edge split contact by the speed.

The sleeve is pushed (v' = 1) against a stop at x = 1 (invariant x <= 1). At contact it
either bounces (v > 1/10: v := -v/2, an impact self-loop) or sticks (v <= 1/10). The two
guards touch at v = 1/10; after a bounce the state sits on the contact boundary with the
flow leaving it, so the bounce does not fire again. Expected: no error.
"""
import sympy as sp

from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("impact_family")
    x, v = b.variable("x", "m"), b.variable("v", "m/s")
    b.mode("free", flow={x: v, v: 1}, invariant=x <= 1)
    b.mode("contact", flow={x: 0, v: 0}, terminal=True)
    b.edge("bounce", "free", "free", guard=(x >= 1) & (v > sp.Rational(1, 10)),
           reset={v: -v / 2})
    b.edge("stick", "free", "contact", guard=(x >= 1) & (v <= sp.Rational(1, 10)),
           reset={v: 0})
    b.initial("free", {x: 0, v: 0})
    return b.build()
