"""Check ``determinism``: overlapping guards of one mode, with witnesses substituted back."""
from __future__ import annotations

import sympy as sp

from defective import at, exact_model, holds, load
from verify.check import check


def determinism(name, **options):
    return check(load(name), checks=["determinism"], **options).findings


def test_overlapping_guards_without_priority_are_an_error_with_a_witness_in_both():
    (f,) = determinism("overlap")
    assert (f.check, f.severity, f.kind, f.mode, f.edges) == \
        ("determinism", "error", "overlap", "on", ("stop", "trip"))
    H = exact_model("overlap")
    s = at(H, f.witness.state)
    assert holds(H.mode("on").invariant, s)
    assert holds(H.edge("stop").guard, s) and holds(H.edge("trip").guard, s)


def test_overlap_settled_by_priority_is_info_and_the_model_is_ok():
    report = check(load("overlap_priority"), checks=["determinism"])
    (f,) = report.findings
    assert (f.severity, f.kind, f.edges) == ("info", "overlap", ("stop", "trip"))
    assert "'trip' (priority 1) wins" in f.message
    assert report.ok


def test_pi_and_tan_constants_are_exact_enough_to_separate_and_to_overlap():
    (f,) = determinism("pi_guards")
    assert (f.kind, f.edges) == ("overlap", ("up", "tan_hi"))
    H = exact_model("pi_guards")  # tan(1/2) kept symbolic: checked against the real value
    s = at(H, f.witness.state)
    assert holds(H.edge("up").guard, s) and holds(H.edge("tan_hi").guard, s)
    theta = f.witness.state["theta"]
    assert sp.Rational("0.5463") <= theta <= sp.tan(sp.Rational(1, 2))


def test_divisor_side_condition_prevents_a_spurious_overlap_at_zero():
    assert determinism("division_guard") == ()


def test_impact_self_loop_and_stick_edge_touching_at_a_boundary_do_not_overlap():
    assert determinism("impact_family") == ()


def test_solver_time_out_is_an_unknown_warning_not_a_pass():
    (f,) = determinism("hard_nonlinear", timeout=0.001)
    assert (f.severity, f.kind, f.edges) == ("warning", "unknown", ("hard", "any"))
    assert "time-out" in f.message and f.witness is None
