"""Check ``coverage``: holes in split triggers and unguarded invariant exits."""
from __future__ import annotations

import sympy as sp

from defective import at, exact_model, flow_rate, holds, load
from verify.check import check
from verify.checks.coverage import families


def coverage(name):
    return check(load(name), checks=["coverage"]).findings


def test_split_trigger_missing_the_equal_case_is_a_hole_with_a_witness():
    hole, blocked = coverage("coverage_hole")
    assert (hole.severity, hole.kind, hole.mode, hole.edges) == \
        ("error", "coverage-hole", "free", ("g2", "g4"))
    H = exact_model("coverage_hole")
    x, dw = H.variable("x").symbol, H.variable("dw").symbol
    s = at(H, hole.witness.state)
    assert holds(H.mode("free").invariant, s)
    assert holds(x >= 1, s)                                   # the trigger holds
    assert not holds(H.edge("g2").guard, s) and not holds(H.edge("g4").guard, s)
    assert s[dw] == 0
    assert (blocked.kind, blocked.mode) == ("blocked", "free")


def test_unguarded_invariant_exit_is_blocked_with_the_exit_state():
    (f,) = coverage("blocked")
    assert (f.severity, f.kind, f.mode) == ("error", "blocked", "fill")
    H = exact_model("blocked")
    x = H.variable("x").symbol
    s = at(H, f.witness.state)
    assert s[x] == 5                                          # on the boundary x <= 5 ...
    assert flow_rate(H, "fill", x, s) > 0                     # ... with the flow leaving it
    assert not holds(H.edge("spill").guard, s)


def test_families_group_edges_that_split_one_trigger_by_one_condition():
    H = load("coverage_hole")
    (T, members), = families(H.out_edges("free"))
    x = H.variable("x").symbol
    assert T == (x - 1 >= 0,) and [e.id for e in members] == ["g2", "g4"]


def test_three_way_split_with_tolerance_band_is_a_family_and_covers_its_trigger():
    from hybrid import ModelBuilder
    b = ModelBuilder("g2g3g4")
    x, w = b.variable("x"), b.variable("w")
    eps = sp.Rational(1, 100)
    b.mode("cone", flow={x: 1, w: 0}, invariant=x <= 1)
    b.mode("end", flow={x: 0, w: 0}, terminal=True)
    b.edge("g2", "cone", "end", guard=(x >= 1) & (w > eps))
    b.edge("g3", "cone", "end", guard=(x >= 1) & (sp.Abs(w) <= eps))
    b.edge("g4", "cone", "end", guard=(x >= 1) & (w < -eps))
    b.edge("other", "cone", "end", guard=w >= 5)
    b.initial("cone", {x: 0, w: 0})
    H = b.build()
    (T, members), = families(H.out_edges("cone"))
    assert [e.id for e in members] == ["g2", "g3", "g4"]
    assert check(H, checks=["coverage"]).findings == ()


def test_correct_models_have_no_coverage_findings():
    for name in ("impact_family", "boundary_touch", "equality_guard", "ball_contact_only"):
        assert coverage(name) == (), name


def test_equality_trigger_the_flow_only_passes_through_is_not_a_hole():
    from hybrid import ModelBuilder
    b = ModelBuilder("slot_wall")
    phi, w = b.variable("phi"), b.variable("w")
    b.mode("free", flow={phi: w, w: 0})
    b.mode("wall", flow={phi: 0, w: 0}, terminal=True)
    b.edge("hit", "free", "wall", guard=sp.Eq(phi, -1) & (w < 0))
    b.edge("rest", "free", "wall", guard=sp.Eq(phi, -1) & sp.Eq(w, 0))
    b.initial("free", {phi: 0, w: -1})
    H = b.build()
    assert len(families(H.out_edges("free"))) == 1       # a family: hit / rest split by w
    assert check(H, checks=["coverage"]).findings == ()  # w > 0 at the wall: moving away


def test_remainders_on_two_different_expressions_are_not_a_split():
    from hybrid import ModelBuilder
    b = ModelBuilder("tooth_shift")
    x, psi, w = b.variable("x"), b.variable("psi"), b.variable("w")
    b.mode("m", flow={x: 1, psi: w, w: 0})
    b.edge("lo", "m", "m", guard=(x < 1) & (psi <= -1) & (w < 0), reset={psi: psi + 2})
    b.edge("hi", "m", "m", guard=(x < 1) & (psi >= 1) & (w > 0), reset={psi: psi - 2})
    b.initial("m", {x: 0, psi: 0, w: 0})
    assert families(b.build().out_edges("m")) == []
