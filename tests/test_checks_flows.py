"""Check ``flows``: equality invariants must have a zero Lie derivative."""
from __future__ import annotations

import sympy as sp

from defective import at, exact_model, flow_rate, holds, load
from verify.check import check


def flows(name):
    return check(load(name), checks=["flows"]).findings


def test_equality_invariant_broken_by_the_flow_is_an_error_on_the_surface():
    (f,) = flows("flow_equality")
    assert (f.severity, f.kind, f.mode) == ("error", "flow-leaves-equality", "locked")
    H = exact_model("flow_equality")
    w1, w2 = H.variable("w1").symbol, H.variable("w2").symbol
    s = at(H, f.witness.state)
    assert holds(H.mode("locked").invariant, s)               # on w1 == w2
    assert flow_rate(H, "locked", w1 - w2, s) != 0            # and drifting off it


def test_equality_preserved_only_on_the_invariant_is_proved_by_z3():
    H = exact_model("coupled_equal_flows")
    w1, w2 = H.variable("w1").symbol, H.variable("w2").symbol
    m = H.mode("locked")
    rate = sp.simplify(sp.diff(w1 - w2, w1) * m.flow[w1] + sp.diff(w1 - w2, w2) * m.flow[w2])
    assert rate != 0                                          # sympy alone cannot decide
    assert flows("coupled_equal_flows") == ()
