"""A pendulum: the flow uses sin(theta), which the SMT encoding does not support.

Expected: structure warning 'unsupported' naming sin(theta); the checks that need the
flow report 'unknown' (a warning), never a pass; no error.
"""
import sympy as sp

from hybrid import ModelBuilder


def build(variant=None):
    b = ModelBuilder("unsupported_sin")
    th, w = b.variable("theta", "rad"), b.variable("omega", "rad/s")
    b.mode("swing", flow={th: w, w: -sp.sin(th)}, invariant=th <= 1)
    b.mode("stop", flow={th: 0, w: 0}, terminal=True)
    b.edge("catch", "swing", "stop", guard=th >= 1)
    b.initial("swing", {th: 0, w: 1})
    return b.build()
