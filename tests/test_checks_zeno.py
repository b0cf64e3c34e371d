"""Check ``zeno``: instantaneous cycles, Zeno (warning) versus livelock (error)."""
from __future__ import annotations

import pytest
import sympy as sp

from defective import at, exact_model, holds, load
from hybrid.registry import load_model
from verify.check import check


def zeno(H):
    return check(H, checks=["zeno"]).findings


def test_bouncing_ball_zeno_is_a_warning_at_rest_on_the_floor():
    (f,) = zeno(load_model("bouncing_ball"))
    assert (f.severity, f.kind, f.mode, f.edges) == ("warning", "zeno", "fall", ("bounce",))
    assert dict(f.witness.state) == {"h": 0, "v": 0} == dict(f.witness.post)
    H = load_model("bouncing_ball").concrete(exact=True)
    assert holds(H.edge("bounce").guard, at(H, f.witness.post))   # fires again at once


def test_water_tank_zeno_is_a_warning_with_both_tanks_empty():
    (f,) = zeno(load_model("water_tank"))
    assert (f.severity, f.kind, f.edges) == ("warning", "zeno", ("to_tank2", "to_tank1"))
    assert dict(f.witness.state) == {"x1": 0, "x2": 0}


def test_self_loop_whose_guard_holds_after_its_reset_is_a_livelock():
    (f,) = zeno(load("livelock_self_loop"))
    assert (f.severity, f.kind, f.edges) == ("error", "livelock", ("tick",))
    H = exact_model("livelock_self_loop")
    guard = H.edge("tick").guard
    assert holds(guard, at(H, f.witness.state)) and holds(guard, at(H, f.witness.post))
    assert f.witness.post["x"] == f.witness.state["x"] + 1


def test_overlapping_thresholds_make_a_two_mode_livelock():
    (f,) = zeno(load("livelock_two_modes"))
    assert (f.severity, f.kind, f.edges) == ("error", "livelock", ("turn_on", "turn_off"))
    H = exact_model("livelock_two_modes")
    s = at(H, f.witness.state)
    assert holds(H.edge("turn_on").guard, s) and holds(H.edge("turn_off").guard, s)
    assert holds(H.mode("off").invariant & H.mode("on").invariant, s)


@pytest.mark.parametrize("name", ["impact_family", "equality_guard", "boundary_touch"])
def test_impacts_and_equality_guards_that_do_not_refire_give_no_finding(name):
    assert zeno(load(name)) == ()


def test_contact_only_ball_is_zeno_not_livelock_thanks_to_the_boundary_rule():
    (f,) = zeno(load("ball_contact_only"))
    assert (f.severity, f.kind) == ("warning", "zeno")
    H = exact_model("ball_contact_only")
    h, v = H.variable("h").symbol, H.variable("v").symbol
    # just after a bounce the guard h <= 0 holds, but the ball leaves it: no re-firing
    after_bounce = {h: sp.Integer(0), v: sp.Integer(4)}
    assert holds(H.edge("bounce").guard, after_bounce)
    assert dict(f.witness.state) == {"h": 0, "v": 0}


def test_pitch_shift_repeated_at_one_instant_is_a_finite_chain_not_a_livelock():
    (f,) = zeno(load("pitch_shift"))
    assert (f.severity, f.kind, f.edges) == ("info", "instant-chain", ("shift",))
    H = exact_model("pitch_shift")
    guard = H.edge("shift").guard
    s, post = at(H, f.witness.state), at(H, f.witness.post)
    assert holds(guard, s) and holds(guard, post)        # fires twice in a row ...
    psi = H.variable("psi").symbol
    assert post[psi] == s[psi] - 2                       # ... moving towards the range


def test_cycle_preempted_by_a_better_priority_edge_is_not_reported():
    from hybrid import ModelBuilder
    b = ModelBuilder("preempted")
    x = b.variable("x")
    b.mode("m", flow={x: -1})
    b.mode("end", flow={x: 0}, terminal=True)
    b.edge("stop", "m", "end", guard=x >= 0, priority=0)
    b.edge("tick", "m", "m", guard=x >= 0, reset={x: x + 1}, priority=1)
    b.initial("m", {x: 0})
    assert zeno(b.build()) == ()


@pytest.mark.parametrize("name", ["livelock_self_loop", "livelock_two_modes"])
def test_livelock_witness_replayed_in_the_simulator_jumps_without_time_passing(name):
    from hybrid.simulation import simulate
    H = load(name)
    (f,) = zeno(H)
    w = f.witness
    trace = simulate(H, initial={k: float(v) for k, v in w.state.items()}, mode=w.mode,
                     t_end=1.0, max_events=50)
    cycle = [e.edge for e in trace.events[:2 * len(f.edges)]]
    assert cycle == list(f.edges) * 2
    assert all(e.t == 0.0 for e in trace.events) and trace.status == "zeno"
