"""Defect: a contact split by the relative speed dw that forgets dw == 0.

Like the paper's g2/g3/g4 split of cone contact by omega_slv - omega_gr, but the printed
table only has dw > 0 and dw < 0. With dw constant in mode 'free', a contact with dw = 0
fires nothing. Expected: coverage error 'coverage-hole' in 'free' for ('g2', 'g4'), the
witness at x >= 1 with dw = 0; and, since the invariant x <= 1 is left there unguarded, a
coverage error 'blocked'.
"""
from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("coverage_hole")
    x, dw = b.variable("x", "m"), b.variable("dw", "rad/s")
    b.mode("free", flow={x: 1, dw: 0}, invariant=x <= 1)
    b.mode("ahead", flow={x: 0, dw: -1}, terminal=True)
    b.mode("behind", flow={x: 0, dw: 1}, terminal=True)
    b.edge("g2", "free", "ahead", guard=(x >= 1) & (dw > 0))
    b.edge("g4", "free", "behind", guard=(x >= 1) & (dw < 0))
    b.initial("free", {x: 0, dw: 1})
    return b.build()
