"""Check ``resets``: post-states outside the target invariant or the variables' bounds."""
from __future__ import annotations

from defective import at, exact_model, holds, load
from verify.check import check


def resets(name):
    return check(load(name), checks=["resets"]).findings


def test_reset_landing_outside_target_invariant_gives_pre_and_post_state():
    (f,) = resets("reset_outside")
    assert (f.severity, f.kind, f.mode, f.edges, f.witness.edge) == \
        ("error", "reset-outside-invariant", "a", ("go",), "go")
    H = exact_model("reset_outside")
    e = H.edge("go")
    pre = at(H, f.witness.state)
    assert holds(H.mode("a").invariant, pre) and holds(e.guard, pre)
    post = {x: e.reset.get(x, x).xreplace(pre) for x in H.state_symbols}
    assert at(H, f.witness.post) == post                      # the reported post-state
    assert not holds(H.mode("b").invariant, post)


def test_reset_leaving_declared_bounds_is_a_warning():
    (f,) = resets("reset_bounds")
    assert (f.severity, f.kind, f.edges) == ("warning", "reset-outside-bounds", ("kick",))
    assert abs(f.witness.post["v"]) > 10 and abs(f.witness.state["v"]) <= 10
    assert f.witness.post["v"] == 2 * f.witness.state["v"]


def test_impact_resets_land_inside_their_invariants():
    for name in ("impact_family", "ball_contact_only", "equality_guard", "boundary_touch"):
        assert resets(name) == (), name


def test_reset_of_an_edge_preempted_by_a_better_priority_is_not_checked_there():
    from hybrid import ModelBuilder
    b = ModelBuilder("preempted_reset")
    x = b.variable("x")
    b.mode("a", flow={x: 1}, invariant=x <= 3)
    b.mode("b", flow={x: 0}, invariant=x >= 0, terminal=True)
    b.edge("far", "a", "b", guard=x >= 2, priority=0)
    b.edge("near", "a", "b", guard=x >= 1, reset={x: 2 - x}, priority=1)
    b.initial("a", {x: 0})
    # x := 2 - x leaves x >= 0 only from x > 2, where 'far' is taken instead
    assert check(b.build(), checks=["resets"]).findings == ()
