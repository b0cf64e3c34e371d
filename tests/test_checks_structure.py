"""Check ``structure``: core validation as findings, unsupported expressions, initial state."""
from __future__ import annotations

import sympy as sp

from defective import at, exact_model, holds, load
from hybrid import ModelBuilder
from hybrid.errors import StructureError
from verify.check import check, report_structure_error


def test_unsupported_function_of_the_state_is_named_and_never_passes():
    report = check(load("unsupported_sin"))
    (u,) = report.by_check("structure")
    assert (u.severity, u.kind, u.mode) == ("warning", "unsupported", "swing")
    assert "sin(theta)" in u.message and "omega" in u.message
    unknown = [f for f in report.findings if f.kind == "unknown"]
    assert unknown and all("sin(theta)" in f.message for f in unknown)
    assert not any(f.kind == "dead-edge" for f in report.findings)


def test_initial_state_outside_the_initial_invariant_is_an_error():
    (f,) = check(load("initial_outside"), checks=["structure"]).findings
    assert (f.severity, f.kind, f.mode) == ("error", "initial-state", "fall")
    H = exact_model("initial_outside")
    s = at(H, f.witness.state)
    assert s == dict(H.initial) and not holds(H.mode("fall").invariant, s)


def test_structural_problems_of_the_core_become_error_findings():
    b = ModelBuilder("dangling")
    x = b.variable("x")
    b.mode("a", flow={x: 1})
    b.edge("g1", "a", "nowhere", guard=x >= 1)
    b.edge("g2", "a", "a", guard=sp.Symbol("y", real=True) >= 1)
    b.initial("a", {x: 0})
    try:
        b.build()
    except StructureError as exc:
        report = report_structure_error(exc)
    assert not report.ok
    assert [(f.kind, f.edges) for f in report.findings] == [("structure", ("g1",)),
                                                              ("structure", ("g2",))]
    assert "nowhere" in report.findings[0].message and "'y'" in report.findings[1].message


def test_correct_models_have_no_structure_findings():
    for name in ("impact_family", "pi_guards", "division_guard"):
        assert check(load(name), checks=["structure"]).findings == (), name
