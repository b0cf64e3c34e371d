"""A guard the solver cannot decide quickly: used with a tiny time-out, the overlap
question must come back 'unknown' (a warning), never as a pass.
"""
import sympy as sp

from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("hard_nonlinear")
    a, c, d, e, f, g = (b.variable(n) for n in "acdefg")
    hard = sp.And(sp.Eq(a**2 * c**2 + d**2 * e**2 + f**2 * g**2, 1),
                  a * c * d * e * f * g > sp.Rational(1, 30),
                  sp.Eq(a * d + c * e + f * g, sp.Rational(3, 2)),
                  a**3 + c**3 + d**3 + e**3 + f**3 + g**3 < 1)
    b.mode("m", flow={s: 0 for s in (a, c, d, e, f, g)})
    b.mode("n", flow={s: 0 for s in (a, c, d, e, f, g)}, terminal=True)
    b.edge("hard", "m", "n", guard=hard)
    b.edge("any", "m", "n", guard=a >= 0)
    b.initial("m", {s: 0 for s in (a, c, d, e, f, g)})
    return b.build()
