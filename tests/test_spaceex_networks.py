"""SpaceEx networks as people write them: parallel composition with label synchronisation,
names scoped per instance, layout from the model editor (fixtures written for the suite)."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import sympy as sp

from hybrid.simulation import simulate
from hybrid.spaceex import SpaceExError, load, loads, to_spaceex_files
from hybrid.spaceex.product import Move, Part, compose
from reports.cli import main

DATA = Path(__file__).parent / "data" / "spaceex"
NS = 'xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex"'


def _real(name: str, *, const: bool = False, local: bool = False, extra: str = "") -> str:
    dynamics = "const" if const else "any"
    return (f'<param name="{name}" type="real" local="{str(local).lower()}" d1="1" d2="1" '
            f'dynamics="{dynamics}" {extra}/>')


def _lockstep(extra_param: str = "", extra_transition: str = "", extra_map: str = "") -> str:
    """Two copies of a two-location automaton whose every transition is labelled ``go``."""
    return f'''<sspaceex {NS} version="0.2" math="SpaceEx">
  <component id="step">
    {_real("x", extra=extra_param)}
    <param name="go" type="label" local="false"/>
    <location id="1" name="a"><flow>x' == 1</flow></location>
    <location id="2" name="b"><flow>x' == 1</flow></location>
    <transition source="1" target="2" asap="true" {extra_transition}>
      <label>go</label><guard>x &gt;= 1</guard><assignment>x := 0</assignment>
      {"<waypoints><point x='1' y='2'/></waypoints>" if extra_transition else ""}
    </transition>
    <transition source="2" target="1" asap="true"><label>go</label></transition>
  </component>
  <component id="sys">
    {_real("x")}{_real("y")}
    <param name="go" type="label" local="false"/>
    <bind component="step" as="p"><map key="x" {extra_map}>x</map></bind>
    <bind component="step" as="q"><map key="x">y</map></bind>
  </component>
</sspaceex>'''


# -- the composition fixture: two heaters and a counter ----------------------------------------
def test_heaters_and_counter_compose_with_labels_scoped_names_and_a_size_report():
    H = load(DATA / "composition.xml")
    assert [v.name for v in H.variables] == ["x1", "t", "x2", "h2_t", "n", "u_tt"]
    # c is 0.1 in h1 and 0.2 in h2: two constants; t is local to each heater
    assert H.parameter_values == {"c": 0.1, "h2_c": 0.2}
    x1, x2, c, c2, t, t2, n = sp.symbols("x1 x2 c h2_c t h2_t n", real=True)
    assert dict(H.mode("cool__heat__count").flow)[x2] == c2 * (30 - x2)
    assert dict(H.mode("cool__heat__count").flow)[x1] == -c * x1
    assert H.mode("heat__heat__count").invariant == sp.And(x1 <= 22, x2 <= 22)
    assert "3 automata (h1, h2, counter): 4 of 4 location combinations" in H.description
    # the counter moves with every 'on' of either heater, never alone
    ons = [e for e in H.edges if "counter" in e.description]
    assert {e.id for e in ons} == {"on1_1", "on1_2", "on2_1", "on2_2"}
    for e in ons:
        heater_t = t if e.id.startswith("on1") else t2
        assert dict(e.reset) == {heater_t: 0, n: n + 1}
    # 'off' is local to each heater: the two heaters never switch off together
    offs = [e for e in H.edges if ".off" in e.description]
    assert len(offs) == 4 and all(" + " not in e.description for e in offs)
    assert H.initial_mode == "cool__heat__count"
    assert dict(H.initial) == {x1: 20, x2: 19, n: 0, t: 0, t2: 0,
                               sp.Symbol("u_tt", real=True): 0}


def test_the_counter_counts_every_switch_on_of_both_heaters_in_a_simulated_run():
    H = load(DATA / "composition.xml")
    trace = simulate(H, t_end=30.0)
    ons = [ev for ev in trace.events if ev.edge.startswith("on")]
    offs = [ev for ev in trace.events if "_off" in ev.edge]
    assert trace.status == "t_end" and len(ons) >= 5 and len(offs) >= 5
    assert trace.final["n"] == len(ons)
    for ev in ons:  # each synchronised jump: the heater's guard held, its clock restarts
        x = "x1" if ev.edge.startswith("on1") else "x2"
        clock = "t" if x == "x1" else "h2_t"
        assert ev.pre[x] <= 18 + 1e-9 and ev.post[clock] == 0.0
        assert ev.post["n"] == ev.pre["n"] + 1


def test_the_composition_survives_export_and_re_import():
    H = load(DATA / "composition.xml")
    files = to_spaceex_files(H)
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H


def test_interleaved_copies_without_labels_move_one_at_a_time():
    H = load(DATA / "parallel.xml", init="loc(first) == a & loc(second) == a & x == 0 & "
                                           "y == 0 & u == 2 & w == 0")
    assert sorted(m.id for m in H.modes) == ["a__a", "a__b", "b__a", "b__b"]
    assert sorted((e.source, e.target) for e in H.edges) == [
        ("a__a", "a__b"), ("a__a", "b__a"), ("a__b", "b__b"), ("b__a", "b__b")]
    assert all(" + " not in e.description for e in H.edges)


# -- the product is built from the initial location ----------------------------------------
def test_only_the_location_combinations_reachable_from_the_initial_one_become_modes():
    H = loads(_lockstep(), init="loc(p) == a & loc(q) == a & x == 0 & y == 0",
              source="lockstep.xml")
    assert [m.id for m in H.modes] == ["a__a", "b__b"]
    assert "2 of 4 location combinations" in H.description
    go = H.edge("go_1")
    x, y = sp.symbols("x y", real=True)
    assert go.guard == sp.And(x >= 1, y >= 1) and dict(go.reset) == {x: 0, y: 0}


def test_a_product_over_the_limit_is_refused_in_one_line():
    a = Part("a", {str(k): ({}, sp.true) for k in range(3)},
             tuple(Move(f"m{k}", str(k), str((k + 1) % 3), None, sp.true, {}, True, k)
                   for k in range(3)), frozenset())
    with pytest.raises(SpaceExError) as err:
        compose([a, a], ("0", "0"), source="big.xml", limit=5)
    assert "reaches more than 5 location combinations" in str(err.value)
    assert len(compose([a, a], ("0", "0"), source="big.xml").modes) == 9


def test_two_different_flows_of_one_shared_variable_are_refused():
    xml = _lockstep().replace("""<location id="2" name="b"><flow>x' == 1</flow>""",
                              """<location id="2" name="b"><flow>x' == 2</flow>""")
    xml = xml.replace('<bind component="step" as="q"><map key="x">y</map>',
                      '<bind component="step" as="q"><map key="x">x</map>')
    with pytest.raises(SpaceExError) as err:
        loads(xml, init="loc(p) == a & loc(q) == b & x == 0", source="two.xml")
    with pytest.raises(SpaceExError) as unknown:
        loads(xml, init="loc(p) == a & loc(q) == b & x == 0 & y == 0", source="two.xml")
    assert "'y' is not a variable or constant of the model (known: x)" in str(unknown.value)
    assert "'x' has different flow equations in automata 'p' and 'q'" in str(err.value)


def test_initial_conditions_name_the_automata_and_refuse_unknown_ones():
    with pytest.raises(SpaceExError) as err:
        loads(_lockstep(), init="loc(r) == a & loc(q) == a & x == 0 & y == 0",
              source="lockstep.xml")
    assert "loc(r): 'r' is not an automaton of the network (automata: p, q)" in str(err.value)
    with pytest.raises(SpaceExError) as err:
        loads(_lockstep(), init="loc(p) == a & loc(q) == a & x == 0 & q.z == 0",
              source="lockstep.xml")
    assert "'q.z' is not a parameter of an instance of the network" in str(err.value)


# -- the model editor's layout and SpaceEx defaults ------------------------------------------
def test_layout_from_the_model_editor_is_accepted_and_changes_nothing():
    plain = loads(_lockstep(), init="loc(p) == a & loc(q) == a & x == 0 & y == 0",
                  source="lockstep.xml")
    drawn = loads(_lockstep(extra_param='x="10" y="20" width="30" height="5" '
                                        'placement="left"',
                            extra_transition='timedriven="false"',
                            extra_map='x="3" y="4"').replace(
        '<map key="x">y</map>', '<map key="x"><link/>y</map>'),
        init="loc(p) == a & loc(q) == a & x == 0 & y == 0", source="lockstep.xml")
    assert drawn == plain


def test_a_time_driven_transition_is_refused_naming_the_feature():
    xml = _lockstep(extra_transition='timedriven="true"')
    with pytest.raises(SpaceExError) as err:
        loads(xml, init="loc(p) == a & loc(q) == a & x == 0 & y == 0", source="td.xml")
    assert err.value.line == 7 and "time-driven transition" in str(err.value)


def test_cli_simulates_a_network_file(capsys):
    assert main(["simulate", str(DATA / "composition.xml"), "--json", "--t-end", "10"]) == 0
    out = capsys.readouterr().out
    assert '"status": "t_end"' in out and '"on1_1"' in out


# -- urgent locations -------------------------------------------------------------------------
def test_an_urgent_location_is_left_at_the_instant_it_is_entered():
    H = load(DATA / "urgent_location.xml")
    assert H.mode("pick").invariant == sp.false  # flow false: no time passes there
    trace = simulate(H, t_end=3.5)
    picks = [ev for ev in trace.events if ev.source == "pick"]
    assert [ev.t for ev in picks] == pytest.approx([1.0, 2.0, 3.0], abs=1e-12)
    entries = [ev.t for ev in trace.events if ev.target == "pick"]
    assert entries == [ev.t for ev in picks]  # left at the instant of entry
    assert trace.final["n"] == 3.0
    files = to_spaceex_files(H)
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H


def test_flow_true_and_a_missing_flow_leave_the_rate_free(caplog):
    xml = (DATA / "urgent_location.xml").read_text().replace("<flow>false</flow>",
                                                              "<flow>true</flow>")
    H = loads(xml, init="loc(ticker) == wait & x == 0 & n == 0", source="u.xml")
    rates = [p for p in H.parameters if p.name.endswith("_rate")]
    assert rates and all(p.is_input and p.input_range == (-math.inf, math.inf)
                         for p in rates)
    # a location that gives y no flow equation where another does: any rate there
    with caplog.at_level("WARNING"):
        F = load(DATA / "free_rate.xml", init="loc(m) == a & x == 0 & y == 0")
    y, y_rate = sp.Symbol("y", real=True), F.parameter("y_rate")
    assert dict(F.mode("a").flow)[y] == y_rate.symbol and dict(F.mode("b").flow)[y] == 0
    assert "free_rate.xml:7: location 'a' gives y no flow equation" in caplog.text


