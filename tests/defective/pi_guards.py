"""Transcendental constants: guards theta <= pi/N and theta >= 355/(113 N) with N = 1.

355/113 exceeds pi by 2.7e-7, so the guards never overlap: the rationalised pi (30
digits) must keep them apart. A second pair, theta <= tan(alpha) (alpha = 0.5) and
theta >= 0.5463, does overlap, in a sliver of width 2.5e-6. Expected: exactly one
overlap error, for ('up', 'tan_hi'), with a witness between 0.5463 and tan(0.5).
"""
import sympy as sp

from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("pi_guards")
    th = b.variable("theta", "rad")
    N = b.parameter("N", 1, "1", "teeth")
    alpha = b.parameter("alpha", 0.5, "rad", "cone angle")
    b.mode("turn", flow={th: 1}, invariant=th <= 4)
    b.mode("done", flow={th: 0}, terminal=True)
    b.edge("low", "turn", "done", guard=(th <= sp.pi / N) & (th >= 3))
    b.edge("high", "turn", "done", guard=th >= sp.Rational(355, 113) / N)
    b.edge("up", "turn", "done", guard=(th <= sp.tan(alpha)) & (th >= sp.Rational(1, 2)))
    b.edge("tan_hi", "turn", "done", guard=(th >= 0.5463) & (th <= 1))
    b.initial("turn", {th: 0})
    return b.build()
