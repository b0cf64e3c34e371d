"""The declaration API (hybrid.builder.ModelBuilder)."""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from conftest import ball_builder
from hybrid.builder import ModelBuilder
from hybrid.errors import ModelError, StructureError


def test_declared_symbols_are_real_and_named():
    b = ModelBuilder("m")
    x = b.variable("x", "m", bounds=(0, 5), description="position")
    k = b.parameter("k", 2.0, "1/s", "rate", source="measured")
    a = b.auxiliary("a", k * x, "m/s", "speed")
    assert all(s.is_real for s in (x, k, a))
    assert (x.name, k.name, a.name) == ("x", "k", "a")
    b.mode("run", flow={x: -a})
    b.initial("run", {x: 1})
    H = b.build()
    assert H.variable("x").bounds == (0, 5) and H.variable("x").unit == "m"
    p = H.parameter("k")
    assert (p.value, p.unit, p.description, p.source) == (2.0, "1/s", "rate", "measured")
    assert H.auxiliaries[0].expr == k * x


def test_python_numbers_and_booleans_become_sympy_objects():
    b = ModelBuilder("m")
    x = b.variable("x")
    b.mode("run", flow={x: 2}, invariant=True)
    b.edge("e", "run", "run", guard=False, reset={x: 0.5})
    b.initial("run", {x: 0})
    H = b.build()
    assert H.mode("run").flow[x] == sp.Integer(2)
    assert H.mode("run").invariant is sp.true
    assert H.edge("e").guard is sp.false
    assert H.edge("e").reset[x] == sp.Float(0.5)


def test_text_expressions_are_refused_by_the_builder():
    b = ModelBuilder("m")
    x = b.variable("x")
    with pytest.raises(ModelError, match="expected a sympy expression or a number, got str"):
        b.mode("run", flow={x: "x + 1"})


def test_defaults_of_modes_and_edges():
    b, s = ball_builder()
    H = b.build()
    m, e = H.mode("fall"), H.edge("bounce")
    assert (m.label, m.terminal, m.description) == ("fall", False, "")
    assert (e.priority, e.description, e.impulse, e.is_self_loop) == (None, "", None, True)


def test_edge_options_are_kept():
    b, s = ball_builder()
    b.mode("rest", flow={s["h"]: 0, s["v"]: 0}, label="at rest", terminal=True,
           description="the ball lies still")
    b.edge("stop", "fall", "rest", guard=(s["h"] <= 0) & (s["v"] > -0.1), reset={s["v"]: 0},
           priority=0, description="too slow to bounce", impulse=-s["v"])
    H = b.build()
    m, e = H.mode("rest"), H.edge("stop")
    assert (m.label, m.terminal) == ("at rest", True)
    assert (e.priority, e.description, e.impulse) == (0, "too slow to bounce", -s["v"])
    assert not e.is_self_loop


def test_build_collects_problems_instead_of_failing_at_declaration():
    b = ModelBuilder("m")
    x = b.variable("x")
    b.mode("run", flow={})                 # accepted now, reported by build()
    b.edge("e", "run", "elsewhere")
    with pytest.raises(StructureError) as info:
        b.build()
    assert {p.symbol for p in info.value.problems} >= {"x", "elsewhere"}


def test_initial_sets_mode_and_values():
    b, s = ball_builder()
    b.initial("fall", {s["h"]: s["g"], s["v"]: -1})
    H = b.build()
    assert H.initial_mode == "fall"
    assert H.initial == {s["h"]: s["g"], s["v"]: -1}


def test_metrics_and_analyses_are_attached():
    b, s = ball_builder()
    b.metric("impacts", lambda trace: len(trace.events))
    b.analysis("restitution", title="Impacts against e", grid={"e": "0.1:0.9:9"},
               metrics=["impacts"], x="e")
    H = b.build()
    assert H.metrics["impacts"](type("T", (), {"events": [1, 2]})()) == 2
    [a] = H.analyses
    assert (a.name, dict(a.grid), a.metrics, a.x, a.group) == (
        "restitution", {"e": "0.1:0.9:9"}, ("impacts",), "e", None)


def test_analysis_over_an_unknown_parameter_is_a_problem():
    b, s = ball_builder()
    b.analysis("bad", title="t", grid={"mass": "1:2:3"}, metrics=[], x="mass")
    with pytest.raises(StructureError, match="analysis 'bad': grid over unknown parameter"):
        b.build()


def test_numpy_parameter_values_are_stored_as_python_numbers():
    b = ModelBuilder("m")
    x = b.variable("x")
    b.parameter("k", np.float64(0.25))
    b.parameter("n", np.int64(3))
    b.mode("run", flow={x: 1})
    b.initial("run", {x: 0})
    H = b.build()
    assert [type(p.value) for p in H.parameters] == [float, int]


def test_source_of_the_build_is_recorded():
    b, _ = ball_builder()
    assert b.build(source="file.py").source == "file.py"
