"""Check ``graph``: dead edges, unreachable modes, sinks."""
from __future__ import annotations

from defective import load
from verify.check import check


def graph(name):
    return [(f.kind, f.severity, f.mode, f.edges)
            for f in check(load(name), checks=["graph"]).findings]


def test_dead_edge_unreachable_mode_and_sink_are_reported_in_place():
    assert graph("graph_defects") == [
        ("dead-edge", "warning", "a", ("ac",)),
        ("unreachable-mode", "warning", "c", ()),
        ("sink", "warning", "b", ()),
    ]


def test_mode_whose_only_edges_are_dead_is_a_sink():
    assert ("sink", "warning", "fill", ("spill",)) in graph("blocked")
    assert ("unreachable-mode", "warning", "drain", ()) in graph("blocked")


def test_edge_undecided_for_an_unsupported_flow_is_unknown_not_dead():
    assert graph("unsupported_sin") == [("unknown", "warning", "swing", ("catch",))]


def test_terminal_modes_are_not_sinks():
    assert graph("impact_family") == []


def test_edge_always_preempted_by_a_better_priority_is_dead():
    from hybrid import ModelBuilder
    b = ModelBuilder("preempted")
    x, y = b.variable("x"), b.variable("y")
    b.mode("m", flow={x: 1, y: 0}, invariant=x <= 1)
    b.mode("end", flow={x: 0, y: 0}, terminal=True)
    b.edge("first", "m", "end", guard=x >= 1, priority=0)
    b.edge("second", "m", "end", guard=(x >= 1) & (y > 0), priority=1)
    b.initial("m", {x: 0, y: 1})
    findings = check(b.build(), checks=["graph"]).findings
    assert [(f.kind, f.edges) for f in findings] == [("dead-edge", ("second",))]
