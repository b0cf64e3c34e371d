"""SpaceEx constructs people write that the importer reads with their meaning: bounded
rates (flow inequalities) as inputs, ``x = e`` in an assignment as a reset, variables
without a flow that transitions assign (fixtures written for the suite)."""
from __future__ import annotations

import json
import math
import logging
from pathlib import Path

import pytest
import sympy as sp

from hybrid.simulation import simulate
from hybrid.spaceex import SpaceExError, load, loads, to_spaceex_files
from reports.cli import main
from verify.check import check

DATA = Path(__file__).parent / "data" / "spaceex"
NS = 'xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex"'


def _model(flow_a: str, assignment: str = "", extra: str = "") -> str:
    flow_b = "x' == -1" + (" &amp; k' == 0" if "k'" in flow_a else "")
    return f'''<sspaceex {NS} version="0.2" math="SpaceEx">
  <component id="m">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="k" type="real" local="false" d1="1" d2="1" dynamics="any" />{extra}
    <location id="1" name="a"><invariant>x &lt;= 4</invariant><flow>{flow_a}</flow></location>
    <location id="2" name="b"><invariant>x &gt;= 0</invariant><flow>{flow_b}</flow></location>
    <transition source="1" target="2" asap="true"><guard>x &gt;= 4</guard>
      <assignment>{assignment or "x' == x"}</assignment></transition>
    <transition source="2" target="1" asap="true"><guard>x &lt;= 0</guard></transition>
  </component>
</sspaceex>'''


def test_a_bounded_rate_is_an_input_over_its_range_and_survives_a_round_trip():
    H = load(DATA / "rate_bounds.xml")
    level = sp.Symbol("level", real=True)
    rate = H.parameter("level_rate")
    assert rate.is_input and tuple(rate.input_range) == (1.0, 2.0) and rate.value == 1.5
    assert dict(H.mode("fill").flow) == {level: rate.symbol}
    assert dict(H.mode("drain").flow) == {level: -1}
    files = to_spaceex_files(H)
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H
    # the rate a run holds decides when the tank is full: 10 / rate
    for value in (1.0, 1.5, 2.0):
        tr = simulate(H, parameters={"level_rate": value}, t_end=30)
        assert tr.events[0].edge == "full" and tr.events[0].t == pytest.approx(10 / value)


@pytest.mark.parametrize("flow, span", [
    ("x' &gt;= 1 &amp; x' &lt;= 3 &amp; k' == 0", (1.0, 3.0)),
    ("1 &lt;= x' &lt;= 3 &amp; k' == 0", (1.0, 3.0)),
    ("3 &gt;= x' &amp; x' &gt; 1 &amp; k' == 0", (1.0, 3.0)),
    ("x' &gt;= 0.5 &amp; k' == 0", (0.5, float("inf"))),
])
def test_the_forms_of_a_rate_bound_give_one_range(flow, span):
    H = loads(_model(flow), init="x == 0 & k == 0", source="rates.xml")
    assert tuple(H.parameter("x_rate").input_range) == span


def test_rate_bounds_that_are_not_numbers_are_refused_in_one_line():
    with pytest.raises(SpaceExError) as err:
        loads(_model("x' &lt;= k &amp; k' == 0"), init="x == 0 & k == 0", source="r.xml")
    assert err.value.line == 5 and "not a number" in err.value.reason
    with pytest.raises(SpaceExError) as err:
        loads(_model("x' &gt;= 3 &amp; x' &lt;= 1 &amp; k' == 0"), init="x == 0 & k == 0",
              source="r.xml")
    assert "empty range [3, 1]" in err.value.reason


def test_x_equals_e_in_an_assignment_is_a_reset_and_the_log_says_how_it_was_read(caplog):
    with caplog.at_level(logging.WARNING, logger="hybrid.spaceex"):
        H = loads(_model("x' == 1 &amp; k' == 0", assignment="k = 1 &amp; x := 0"),
                  init="x == 0 & k == 0", source="eq.xml")
    x, k = sp.symbols("x k", real=True)
    (edge,) = [e for e in H.edges if e.source == "a"]
    assert dict(edge.reset) == {k: 1, x: 0}
    assert any("read as the assignment k' :=" in r.getMessage() and "eq.xml:8" in r.getMessage()
               for r in caplog.records)
    # x == e without a prime is still a condition on the state before the jump: refused
    with pytest.raises(SpaceExError, match="condition on the state"):
        loads(_model("x' == 1 &amp; k' == 0", assignment="k == 1"), init="x == 0 & k == 0",
              source="eq.xml")


def test_a_variable_without_a_flow_that_a_transition_assigns_is_discrete():
    H = loads(_model("x' == 1", assignment="k := k + 1"), init="x == 0 & k == 0", source="discrete.xml")
    x, k = sp.symbols("x k", real=True)
    assert [v.name for v in H.variables] == ["x", "k"] and not H.parameters
    assert dict(H.mode("a").flow) == {x: 1, k: 0} and dict(H.mode("b").flow)[k] == 0
    tr = simulate(H, t_end=20)
    counts = [e.post["k"] for e in tr.events if e.source == "a"]
    assert counts == [1, 2, 3]  # one count per trip (t = 4, 12, 20), kept between jumps
    files = to_spaceex_files(H)
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H


# -- nondeterministic resets -----------------------------------------------------------------
def test_a_reset_to_a_range_is_a_choice_the_policy_makes_and_survives_round_trips():
    from hybrid.model_json import from_dict, to_dict
    H = load(DATA / "havoc_reset.xml")
    x, n, rmax = sp.symbols("x n rmax", real=True)
    (edge,) = H.edges
    assert dict(edge.choose) == {x: (0, rmax)} and dict(edge.reset) == {n: n + 1}
    files = to_spaceex_files(H)
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H
    assert from_dict(to_dict(H)) == H
    # urgent/latest: the middle of [0, 1]; the timer runs 2 - 0.5 between restarts
    tr = simulate(H, t_end=6)
    assert [round(e.t, 9) for e in tr.events] == [2.0, 3.5, 5.0]
    assert [e.post["x"] for e in tr.events] == [0.5] * 3 and tr.choices == 3
    # random: every value in [0, rmax], the restarts as far apart as the value says
    for seed in range(20):
        tr = simulate(H, t_end=20, policy=f"random:{seed}", parameters={"rmax": 1.5})
        posts = [e.post["x"] for e in tr.events]
        assert all(0.0 <= v <= 1.5 for v in posts) and len(set(posts)) == len(posts)
        gaps = [b.t - a.t for a, b in zip(tr.events, tr.events[1:])]
        assert gaps == pytest.approx([2.0 - v for v in posts[:-1]])
        assert [e.post["n"] for e in tr.events] == list(range(1, len(tr.events) + 1))


def test_the_analyses_take_the_imported_nondeterministic_reset(capsys):
    model = str(DATA / "havoc_reset.xml")
    assert main(["reach", model, "--target", "run", "--json"]) == 0
    reached = json.loads(capsys.readouterr().out)
    assert any("nondeterministic resets (restart)" in a for a in reached["approximations"])
    # x restarts anywhere in [0, 1]: never above the invariant's 2, whatever the value
    assert main(["verify", model, "--forbidden", "x >= 2.01", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["verdict"] == "safe"
    assert main(["check", model]) == 0


def test_choice_bounds_may_use_the_state_before_the_jump():
    H = loads(_model("x' == 1", assignment="x' &gt;= x - 1 &amp; x' &lt;= x"),
              init="x == 0 & k == 0", source="h.xml")
    x = sp.Symbol("x", real=True)
    assert dict(H.edges[0].choose) == {x: (x - 1, x)}
    tr = simulate(H, t_end=9.0)   # the middle of [x - 1, x] from x = 4: 3.5, then down to 0
    assert [e.post["x"] for e in tr.events][:2] == [3.5, 0.0]
    files = to_spaceex_files(H)
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H
    with pytest.raises(SpaceExError) as err:   # a constraint on two post-state variables
        loads(_model("x' == 1 &amp; k' == 0", assignment="x' + k' &lt;= 1"),
              init="x == 0 & k == 0", source="h.xml")
    assert "constrains several variables after the jump" in err.value.reason
    assert err.value.line == 8


def test_a_choice_bound_malformed_in_the_core_is_refused():
    from hybrid import ModelBuilder
    from hybrid.errors import StructureError
    b = ModelBuilder("bad")
    y = b.variable("y")
    b.mode("m", flow={y: 1})
    b.edge("e", "m", "m", guard=y >= 1, choose={y: (None, None)})
    b.initial("m", {y: 0})
    with pytest.raises(StructureError, match="at least one of them a bound"):
        b.build()


# -- constants given a range in the initial condition -----------------------------------------
def test_a_constant_with_a_range_is_an_input_held_constant_and_exports_as_a_constant():
    from hybrid.spaceex.context import RANGED_CONSTANT
    H = load(DATA / "ranged_constant.xml")
    h = sp.Symbol("h", real=True)
    c = H.parameter("c")
    assert c.is_input and tuple(c.input_range) == (1.0, 2.0) and c.value == 1.5
    assert c.source == RANGED_CONSTANT
    # the range left the initial set: it is over the state only
    assert [r.condition for r in H.initial_set] == [sp.Eq(h, 6)]
    for value in (1.0, 2.0):
        tr = simulate(H, parameters={"c": value}, t_end=10)
        assert tr.events[0].t == pytest.approx(6 / value)
    files = to_spaceex_files(H)
    assert 'name="c" type="real" local="false" d1="1" d2="1" dynamics="const"' in files.xml
    assert 'controlled="false"' not in files.xml
    assert "1.0 <= c & c <= 2.0" in files.cfg
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H


def test_a_look_up_table_is_refused_by_name():
    with pytest.raises(SpaceExError) as err:
        loads(_model("x' == lut([x], [0, 1], [1, 2]) &amp; k' == 0"), init="x == 0 & k == 0",
              source="lut.xml")
    assert err.value.line == 5 and "lut(...) look-up tables" in err.value.reason


# -- outputs defined in the invariants ---------------------------------------------------------
def test_an_output_defined_by_the_invariants_is_an_auxiliary():
    H = load(DATA / "outputs.xml")
    x, v, y = sp.symbols("x v y", real=True)
    assert [a.name for a in H.auxiliaries] == ["y"] and H.auxiliaries[0].expr == 2 * x + v
    assert [p.name for p in H.parameters] == [] and [w.name for w in H.variables] == ["x", "v"]
    assert H.mode("move").invariant == (x <= 10)   # the definition left the invariant
    assert H.specification.forbidden[0].condition == (2 * x + v >= 5)
    files = to_spaceex_files(H)
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H
    # y = 4 - 3 exp(-t/2) along the run: the reach set stays below 5
    from verify.reachsets import verify_safety
    assert verify_safety(H, horizon=10).verdict == "safe"


def test_an_output_defined_differently_in_two_locations_is_refused():
    xml = _model("x' == 1").replace('<param name="k" type="real" local="false" d1="1" d2="1" '
                                    'dynamics="any" />',
                                    '<param name="y" type="real" local="false" d1="1" d2="1" '
                                    'dynamics="any" />')
    xml = xml.replace("<invariant>x &lt;= 4</invariant>", "<invariant>x &lt;= 4 &amp; y == x"
                      "</invariant>").replace("<invariant>x &gt;= 0</invariant>",
                                              "<invariant>x &gt;= 0 &amp; y == 2*x</invariant>")
    with pytest.raises(SpaceExError, match="not the same way in every one"):
        loads(xml, init="x == 0", source="out.xml")


def test_review_cases_of_choices_clocks_and_ranges():
    from hybrid import ModelBuilder
    from hybrid.errors import StructureError
    from hybrid.horizons import global_clocks
    # a choice bound through an auxiliary of the state: its value before the jump
    b = ModelBuilder("aux_bound")
    x, y = b.variable("x"), b.variable("y")
    a = b.auxiliary("a", 2 * x)
    b.mode("m", flow={x: 1, y: 0}, invariant=x <= 1)
    b.edge("e", "m", "m", guard=x >= 1, choose={y: (a, a + 1)}, reset={x: 0})
    b.initial("m", {x: 0, y: 0})
    H = b.build()
    assert [e.post["y"] for e in simulate(H, t_end=2.5).events] == [2.5, 2.5]
    assert check(H, timeout=5.0).ok
    # a clock that a jump chooses anew is no global clock: a blocked run stays blocked
    b = ModelBuilder("chosen_clock")
    x, t = b.variable("x"), b.variable("t")
    b.mode("a", flow={x: 1, t: 1})
    b.mode("b", flow={x: 1, t: 1}, invariant=t <= 5)
    b.edge("go", "a", "b", guard=x >= 2, choose={t: (0, 1)})
    b.initial("a", {x: 0, t: 0})
    H = b.build()
    assert [c.name for c in global_clocks(H)] == ["x"]   # t is chosen anew by 'go'
    assert simulate(H, t_end=30).status == "blocked"
    # a constant with different ranges in two disjuncts is refused, not widened
    xml = (DATA / "ranged_constant.xml").read_text()
    with pytest.raises(SpaceExError, match="different ranges in different disjuncts"):
        loads(xml, init="loc(tank)==drain & h == 6 & c >= 1 & c <= 2 | "
                        "loc(tank)==drain & h == 3 & c >= 5 & c <= 6", source="r.xml")


# -- flow true: any derivative ------------------------------------------------------------------
def test_flow_true_gives_every_variable_an_unbounded_rate_input(capsys):
    H = load(DATA / "flow_true.xml")
    x, t = sp.symbols("x t", real=True)
    rates = {p.name: p for p in H.parameters}
    assert dict(H.mode("drift").flow) == {x: rates["x_rate"].symbol, t: rates["t_rate"].symbol}
    assert all(p.is_input and tuple(p.input_range) == (-math.inf, math.inf) and p.value == 0
               for p in rates.values())
    files = to_spaceex_files(H)
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H
    # a run takes one of the rates: 0 unless told; the cart then drifts as the input says
    tr = simulate(H, t_end=3.0, parameters={"x_rate": 2.0, "t_rate": 1.0})
    assert tr.final_mode == "drift" and tr.final["x"] == pytest.approx(1.0 + 2.0 * 1.0)
    # a flowpipe needs bounded rates: refused in one line, proved once they are bounded
    model = str(DATA / "flow_true.xml")
    assert main(["verify", model, "--horizon", "3"]) == 2
    assert "bound it with --init" in capsys.readouterr().err
    argv = ["verify", model, "--horizon", "3", "--init", "x_rate=-1:1", "--init",
            "t_rate=0:1", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["verdict"] == "safe" and sorted(out["initial"][0]["varying"]) == [
        "t_rate", "x_rate"]
    assert 3.0 <= out["bounds"]["x"][1] < 3.1   # 1 in drive, then at most 1 per second
