"""The automaton: validation (every structural error at once), graph, parameters."""
from __future__ import annotations

from fractions import Fraction

import networkx as nx
import numpy as np
import pytest
import sympy as sp

from conftest import ball_builder
from hybrid.automaton import Edge, HybridAutomaton, Mode, Variable
from hybrid.builder import ModelBuilder
from hybrid.errors import ModelError, StructureError
from hybrid.model_json import dumps


def _problems(builder: ModelBuilder) -> list:
    with pytest.raises(StructureError) as info:
        builder.build()
    return info.value.problems


# -- each structural error kind: raised by a small model, naming place and symbol ----------
def test_undefined_symbol_names_the_edge_and_the_symbol():
    b, s = ball_builder()
    w = sp.Symbol("w", real=True)
    b.edge("kick", "fall", "fall", guard=s["h"] >= w)
    [p] = _problems(b)
    assert (p.where, p.symbol) == ("edge 'kick'", "w")
    assert "undefined symbol 'w' in guard" in str(p)


def test_undefined_symbol_in_a_flow_names_the_mode():
    b = ModelBuilder("m")
    x = b.variable("x")
    b.mode("run", flow={x: sp.Symbol("c", real=True)})
    b.initial("run", {x: 0})
    [p] = _problems(b)
    assert (p.where, p.symbol) == ("mode 'run'", "c")
    assert "flow of 'x'" in p.message


def test_symbol_with_other_assumptions_is_undefined_with_a_hint():
    b, s = ball_builder()
    b.edge("kick", "fall", "fall", guard=sp.Symbol("h") <= 0)  # not real=True
    [p] = _problems(b)
    assert p.symbol == "h" and "other assumptions" in p.message


def test_missing_flow_names_the_mode_and_the_variable():
    b = ModelBuilder("m")
    x, y = b.variable("x"), b.variable("y")
    b.mode("run", flow={x: 1})
    b.initial("run", {x: 0, y: 0})
    [p] = _problems(b)
    assert (p.where, p.symbol) == ("mode 'run'", "y")
    assert str(p) == "mode 'run': no flow for variable 'y'"


def test_reset_of_an_unknown_variable_names_the_edge_and_the_variable():
    b, s = ball_builder()
    z = sp.Symbol("z", real=True)
    b.edge("jump", "fall", "fall", guard=s["h"] <= 0, reset={z: 1})
    [p] = _problems(b)
    assert (p.where, p.symbol) == ("edge 'jump'", "z")
    assert "reset of 'z', which is not a state variable" in p.message


def test_edge_to_an_unknown_mode_names_the_edge_and_the_mode():
    b, s = ball_builder()
    b.edge("escape", "fall", "orbit", guard=s["h"] > 100)
    [p] = _problems(b)
    assert (p.where, p.symbol) == ("edge 'escape'", "orbit")
    assert "target mode 'orbit' is not declared" in p.message


def test_edge_from_an_unknown_mode_names_the_source():
    b, s = ball_builder()
    b.edge("enter", "space", "fall")
    [p] = _problems(b)
    assert (p.where, p.symbol) == ("edge 'enter'", "space")
    assert "source mode 'space'" in p.message


def test_guard_that_is_not_a_boolean_names_the_edge():
    b, s = ball_builder()
    b.edge("odd", "fall", "fall", guard=s["h"] - 1)
    [p] = _problems(b)
    assert p.where == "edge 'odd'"
    assert p.message == "guard is not a Boolean condition: h - 1"


def test_invariant_that_is_not_a_boolean_names_the_mode():
    b = ModelBuilder("m")
    x = b.variable("x")
    b.mode("run", flow={x: 1}, invariant=x)
    b.initial("run", {x: 0})
    [p] = _problems(b)
    assert p.where == "mode 'run'" and "invariant is not a Boolean" in p.message


def test_condition_as_a_flow_is_refused():
    b = ModelBuilder("m")
    x = b.variable("x")
    b.mode("run", flow={x: x > 1})
    b.initial("run", {x: 0})
    [p] = _problems(b)
    assert "flow of 'x' must be a number" in p.message


@pytest.mark.parametrize("kind", ["mode", "edge"])
def test_duplicate_id_names_the_id(kind):
    b, s = ball_builder()
    if kind == "mode":
        b.mode("fall", flow={s["h"]: 0, s["v"]: 0})
    else:
        b.edge("bounce", "fall", "fall", guard=s["h"] <= 0)
    [p] = _problems(b)
    assert (p.where, p.symbol) == (f"{kind} 'bounce'" if kind == "edge" else "mode 'fall'",
                                   "bounce" if kind == "edge" else "fall")
    assert f"duplicate {kind} id" in p.message


def test_name_used_twice_across_kinds_is_refused():
    b, s = ball_builder()
    b.parameter("h", 1.0)
    problems = _problems(b)
    assert any(p.where == "parameter 'h'" and "already used by a variable" in p.message
               for p in problems)


def test_missing_initial_value_and_unknown_initial_mode():
    b = ModelBuilder("m")
    x, y = b.variable("x"), b.variable("y")
    b.mode("run", flow={x: 1, y: 1})
    b.initial("idle", {x: 0})
    problems = _problems(b)
    assert {(p.where, p.symbol) for p in problems} == {
        ("initial condition", "idle"), ("initial condition", "y")}


def test_no_initial_mode_is_a_problem():
    b = ModelBuilder("m")
    x = b.variable("x")
    b.mode("run", flow={x: 1})
    assert [str(p) for p in _problems(b)] == [
        "initial condition: no initial mode",
        "initial condition: no initial value for variable 'x'"]


def test_initial_value_may_not_use_the_state():
    b = ModelBuilder("m")
    x, y = b.variable("x"), b.variable("y")
    b.mode("run", flow={x: 1, y: 1})
    b.initial("run", {x: 0, y: x})
    [p] = _problems(b)
    assert p.where == "initial condition" and p.symbol == "x"


def test_auxiliary_cycle_is_refused():
    b, s = ball_builder()
    a1 = sp.Symbol("a1", real=True)
    a2 = b.auxiliary("a2", a1 + 1)
    b.auxiliary("a1", a2 * 2)
    problems = _problems(b)
    assert any("cycle" in p.message for p in problems)


def test_bad_priority_and_non_identifier_ids():
    b, s = ball_builder()
    b.edge("e2", "fall", "fall", guard=s["h"] <= 0, priority=1.5)
    b.mode("bad id", flow={s["h"]: 0, s["v"]: 0})
    messages = [str(p) for p in _problems(b)]
    assert "edge 'e2': priority must be an integer, got 1.5" in messages
    assert any(m.startswith("mode 'bad id'") and "identifier" in m for m in messages)


@pytest.mark.parametrize("name, message", [
    ("sin", "reserved by the expression grammar"),
    ("pi", "reserved by the expression grammar"),
    ("true", "reserved by the expression grammar"),
    ("_x", "must start with an ASCII letter"),
    ("ω", "must start with an ASCII letter"),
    ("2x", "must be an identifier"),
])
def test_symbol_names_must_be_writable_in_model_text(name, message):
    # regression: such names were accepted but the JSON file could not be read back
    b, s = ball_builder()
    b.parameter(name, 1.0)
    [p] = _problems(b)
    assert p.where == f"parameter {name!r}" and message in p.message


def test_all_problems_are_collected_in_one_structure_error():
    b = ModelBuilder("broken")
    x, y = b.variable("x"), b.variable("y")
    w = sp.Symbol("w", real=True)
    b.mode("a", flow={x: w})                       # undefined w; no flow for y
    b.mode("a", flow={x: 1, y: 1})                 # duplicate mode id
    b.edge("e", "a", "nowhere", guard=x + 1,       # unknown target; guard not Boolean
           reset={sp.Symbol("z", real=True): 0})   # reset of unknown variable
    b.initial("a", {x: 0, y: 0})
    with pytest.raises(StructureError) as info:
        b.build()
    found = {(p.where, p.symbol) for p in info.value.problems}
    assert found >= {("mode 'a'", "w"), ("mode 'a'", "y"), ("mode 'a'", "a"),
                     ("edge 'e'", "nowhere"), ("edge 'e'", "z")}
    assert any("guard is not a Boolean" in p.message for p in info.value.problems)
    assert len(info.value.problems) == 6
    message = str(info.value)
    assert message.startswith("model 'broken' has 6 structural problems: ")
    assert "\n" not in message
    assert isinstance(info.value, ModelError) and isinstance(info.value, ValueError)


# -- the graph ---------------------------------------------------------------------------
def test_graph_is_a_multidigraph_with_self_loops_keyed_by_edge_id(ball):
    g = ball.graph
    assert isinstance(g, nx.MultiDiGraph)
    assert list(nx.selfloop_edges(g, keys=True)) == [("fall", "fall", "bounce")]
    assert g.edges["fall", "fall", "bounce"]["edge"] is ball.edge("bounce")
    assert g.nodes["fall"]["mode"] is ball.mode("fall")


def test_graph_keeps_parallel_edges():
    b, s = ball_builder()
    b.edge("bounce_hard", "fall", "fall", guard=(s["h"] <= 0) & (s["v"] < -10),
           reset={s["v"]: 0}, priority=0)
    H = b.build()
    assert sorted(k for _, _, k in H.graph.edges(keys=True)) == ["bounce", "bounce_hard"]
    assert [e.id for e in H.out_edges("fall")] == ["bounce", "bounce_hard"]


def test_lookup_errors_name_the_known_ids(ball):
    with pytest.raises(ModelError, match="no mode 'rise'.*modes: fall"):
        ball.mode("rise")
    with pytest.raises(ModelError, match="no edge 'g1'"):
        ball.edge("g1")
    with pytest.raises(ModelError, match="unknown parameter 'k'.*known: g, e"):
        ball.parameter("k")


# -- parameters --------------------------------------------------------------------------
def test_with_parameters_changes_only_the_named_defaults(ball):
    H2 = ball.with_parameters({"e": 0.5})
    assert H2.parameter_values == {"g": 9.81, "e": 0.5}
    assert ball.parameter_values == {"g": 9.81, "e": 0.8}  # the original is unchanged
    assert H2.with_parameters(e=0.8) == ball
    assert H2 != ball


@pytest.mark.parametrize("overrides, message", [
    ({"k": 1.0}, "unknown parameter 'k'"),
    ({"e": "0.5"}, "parameter 'e': value must be a finite number"),
    ({"e": True}, "parameter 'e': value must be a finite number"),
    ({"e": float("nan")}, "parameter 'e': value must be a finite number"),
    ({"e": float("inf")}, "parameter 'e': value must be a finite number"),
])
def test_with_parameters_refuses_unknown_names_and_non_numbers(ball, overrides, message):
    with pytest.raises(ModelError, match=message):
        ball.with_parameters(overrides)


def test_concrete_substitutes_parameters_everywhere(ball):
    C = ball.concrete({"e": 0.5})
    h, v = C.state_symbols
    assert C.parameters == () and C.auxiliaries == ()
    assert C.mode("fall").flow[v] == sp.Float(-9.81)
    assert C.edge("bounce").reset[v] == -0.5 * v
    assert C.initial == {h: 1, v: 0}
    assert all(expr.free_symbols <= {h, v} for m in C.modes for expr in m.flow.values())


def test_concrete_exact_gives_the_rational_of_the_decimal(ball):
    C = ball.concrete(exact=True)
    v = C.state_symbols[1]
    assert C.mode("fall").flow[v] == sp.Rational(-981, 100)
    assert C.edge("bounce").reset[v] == sp.Rational(-4, 5) * v


def test_concrete_expands_auxiliaries():
    b = ModelBuilder("aux")
    x = b.variable("x")
    k = b.parameter("k", 2)
    dbl = b.auxiliary("dbl", k * x)
    quad = b.auxiliary("quad", 2 * dbl)
    b.mode("m", flow={x: -quad}, invariant=dbl <= 10)
    b.edge("reset", "m", "m", guard=quad >= 8, reset={x: dbl / 4})
    b.initial("m", {x: 1})
    H = b.build()
    assert H.expand(H.mode("m").flow[x]) == -2 * k * x
    C = H.concrete({"k": 3})
    assert C.mode("m").flow[x] == -6 * x
    assert C.mode("m").invariant == (3 * x <= 10)
    assert C.edge("reset").guard == (6 * x >= 8)
    assert C.edge("reset").reset[x] == sp.Rational(3, 4) * x


def test_expand_leaves_expressions_without_auxiliaries_alone(ball):
    h = ball.state_symbols[0]
    assert ball.expand(h + 1) == h + 1
    assert ball.expand(None) is None


def test_parameter_values_of_numpy_and_fractions_keep_their_value(ball):
    # regression: Fraction(1, 2) became sp.Integer(0); np.float64 broke exact=True and
    # np.int64 broke the JSON dump
    v = ball.state_symbols[1]
    for value in (Fraction(1, 2), np.float64(0.5)):
        for exact in (False, True):
            reset = ball.concrete({"e": value}, exact=exact).edge("bounce").reset[v]
            assert float(reset.coeff(v)) == -0.5
    assert ball.concrete({"e": Fraction(1, 3)}).edge("bounce").reset[v] == -v / 3
    H = ball.with_parameters(e=np.int64(1))
    assert type(H.parameter("e").value) is int
    assert '"value": 1,' in dumps(H)


def test_parameter_substitution_applies_overrides(ball):
    subs = ball.parameter_substitution({"g": 10})
    assert {s.name: v for s, v in subs.items()} == {"g": 10, "e": sp.Float(0.8)}


# -- records -----------------------------------------------------------------------------
def test_records_are_immutable(ball):
    with pytest.raises(AttributeError):
        ball.mode("fall").id = "other"
    with pytest.raises(TypeError):
        ball.edge("bounce").reset[ball.state_symbols[0]] = 0


def test_mode_label_defaults_to_its_id():
    assert Mode("m", {}).label == "m"


def test_equality_compares_structure_not_identity():
    b1, _ = ball_builder()
    b2, _ = ball_builder()
    assert b1.build() == b2.build()
    b3, s = ball_builder()
    b3.edge("stick", "fall", "fall", guard=s["h"] <= 0, reset={s["v"]: 0}, priority=1)
    assert b3.build() != b1.build()


def test_direct_construction_validates_too():
    x = sp.Symbol("x", real=True)
    with pytest.raises(StructureError, match="no flow for variable 'x'"):
        HybridAutomaton(name="d", variables=(Variable("x", x),), modes=(Mode("m", {}),),
                        edges=(Edge("e", "m", "m"),), initial_mode="m",
                        initial={x: sp.Integer(0)})


def test_an_automaton_is_read_only_once_built(ball):
    with pytest.raises(AttributeError, match="read-only"):
        ball.name = "other"
    with pytest.raises(AttributeError, match="read-only"):
        del ball.modes
    assert ball.name == "ball"


def test_with_parameters_changes_values_only_and_shares_the_structure(ball):
    """No rebuild, no revalidation: the graph and the expanded auxiliaries are shared."""
    graph, names = ball.graph, ball.names
    slower = ball.with_parameters(g=1.62)
    assert slower.graph is graph and slower.names is names
    assert slower.parameter_values["g"] == 1.62 and ball.parameter_values["g"] == 9.81
    assert slower != ball and slower.with_parameters(g=9.81) == ball
    with pytest.raises(AttributeError):
        slower.parameters = ()
