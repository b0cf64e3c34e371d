"""SpaceEx ``local="true"`` parameters in networks: every instance of a component (a base
component or a network) has its own copy, distinct from the shared names of the same
spelling, and the configuration addresses it as ``INSTANCE.NAME`` (``a.b.NAME`` when
networks nest). Fixtures written for the suite (tests/data/spaceex/locals_*)."""
from __future__ import annotations

from pathlib import Path

import pytest
import sympy as sp

from hybrid.spaceex import SpaceExError, load, loads, to_spaceex_files

DATA = Path(__file__).parent / "data" / "spaceex"
NS = 'xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex"'


def _symbols(names: str) -> tuple[sp.Symbol, ...]:
    return sp.symbols(names, real=True)


def _round_trip(H) -> None:
    files = to_spaceex_files(H)
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H


# -- a local that meets a shared name bound later -------------------------------------------
def test_a_local_yields_its_name_to_the_shared_variable_of_the_same_spelling():
    H = load(DATA / "locals_shared.xml")
    assert [v.name for v in H.variables] == ["pulse_t", "t"]
    assert H.parameter_values == {"w": 1.5}
    t, pt, w = _symbols("t pulse_t w")
    assert dict(H.mode("on").flow) == {pt: 1, t: 1}
    assert dict(H.mode("off").flow) == {pt: 2, t: 1}
    assert H.mode("on").invariant == (pt <= w)
    assert {e.id: dict(e.reset) for e in H.edges} == {"t1": {pt: 0}, "t2": {pt: 0}}
    assert H.initial_mode == "on" and dict(H.initial) == {t: 0, pt: 0.5}
    _round_trip(H)


# -- the own variables of network instances --------------------------------------------------
def test_each_instance_of_a_network_has_its_own_local_variable():
    H = load(DATA / "locals_nested.xml")
    assert [v.name for v in H.variables] == [
        "s", "c1_m", "age", "y1", "second_age", "c2_m", "first_age", "y2", "c2_second_age",
        "m", "out_age"]
    s, y1, y2, m, m1, m2, k = _symbols("s y1 y2 m c1_m c2_m k")
    flow = dict(H.mode("up").flow)
    # s -> c1 (via its own m) -> y1 -> c2 (via its own m) -> y2 -> out -> the system's m
    assert flow[m1] == k * (s - m1) and flow[y1] == k * (m1 - y1)
    assert flow[m2] == k * (y1 - m2) and flow[y2] == k * (m2 - y2)
    assert flow[m] == k * (y2 - m)
    ages = _symbols("age second_age first_age c2_second_age out_age")
    assert all(flow[a] == 1 for a in ages)
    assert H.parameter_values == {"k": 2}
    assert dict(H.initial) == {s: 0, y1: 0, y2: 0, m: 1, m1: 2, m2: 3,
                               **dict(zip(ages, range(5)))}
    _round_trip(H)


def test_a_network_bound_once_keeps_the_plain_name_of_its_local_and_the_cfg_writes_it_c_m():
    H = load(DATA / "locals_nested.xml", cfg=DATA / "locals_nested_once.cfg")
    assert [v.name for v in H.variables] == ["s", "m", "age", "y", "second_age"]
    s, y, m, k = _symbols("s y m k")
    assert dict(H.mode("up").flow)[m] == k * (s - m)
    assert dict(H.mode("up").flow)[y] == k * (m - y)
    assert dict(H.initial)[m] == 1 and H.parameter_values == {"k": 1}
    _round_trip(H)


def test_an_instance_path_that_names_no_local_is_refused_in_one_line():
    with pytest.raises(SpaceExError) as err:
        load(DATA / "locals_nested.xml", init="loc(src) == up & c3.m == 0")
    assert str(err.value).count("\n") == 0
    assert "'c3.m' is not a parameter of an instance of the network" in str(err.value)


# -- a condition that leaves variables free ---------------------------------------------------
def test_variables_the_initial_condition_leaves_free_make_an_initial_set():
    H = load(DATA / "locals_free.xml")
    assert [v.name for v in H.variables] == ["x", "own", "y", "b_own"]
    x, own, y, b_own = _symbols("x own y b_own")
    assert dict(H.mode("one").flow) == {x: 1, own: -own, y: 1, b_own: -b_own}
    assert [(r.mode, r.condition) for r in H.initial_set] == [("one", sp.Eq(x, 0))]
    assert dict(H.initial) == {x: 0, own: 0, y: 0, b_own: 0}
    _round_trip(H)
    # every variable given one value: the initial state, no set
    G = load(DATA / "locals_free.xml", init="x == 0 & y == 1 & a.own == 2 & b.own == 3")
    assert not G.initial_set and dict(G.initial) == {x: 0, y: 1, own: 2, b_own: 3}


# -- local labels of networks, and refusals that stay ----------------------------------------
def _pairs() -> str:
    """Two instances of a network whose two switches synchronise on its own label go."""
    return f'''<sspaceex {NS} version="0.2" math="SpaceEx">
  <component id="switch">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="go" type="label" local="false"/>
    <location id="1" name="a"><flow>x' == 1</flow></location>
    <location id="2" name="b"><flow>x' == -1</flow></location>
    <transition source="1" target="2" asap="true"><label>go</label>
      <guard>x &gt;= 1</guard></transition>
    <transition source="2" target="1" asap="true"><label>go</label>
      <guard>x &lt;= 0</guard></transition>
  </component>
  <component id="pair">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="go" type="label" local="true"/>
    <bind component="switch" as="l"><map key="x">x</map></bind>
    <bind component="switch" as="r"><map key="x">x</map></bind>
  </component>
  <component id="sys">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any"/>
    <bind component="pair" as="p1"><map key="x">x</map></bind>
    <bind component="pair" as="p2"><map key="x">y</map></bind>
  </component>
</sspaceex>'''


def test_a_local_label_of_a_network_synchronises_the_parts_of_one_instance_only():
    H = loads(_pairs(), init="loc(p1.l) == a & loc(p1.r) == a & loc(p2.l) == a & "
                             "loc(p2.r) == a & x == 0 & y == 0", source="pairs.xml")
    assert sorted(m.id for m in H.modes) == ["a__a__a__a", "a__a__b__b", "b__b__a__a",
                                            "b__b__b__b"]
    x, y = _symbols("x y")
    first = [e for e in H.edges if e.source == "a__a__a__a"]
    assert sorted(e.target for e in first) == ["a__a__b__b", "b__b__a__a"]
    assert {e.guard for e in first} == {x >= 1, y >= 1}
    assert all(e.description.count(" + ") == 1 for e in H.edges)  # the two of one pair


def test_a_local_used_as_a_variable_and_as_a_constant_is_refused_under_its_path():
    xml = f'''<sspaceex {NS} version="0.2" math="SpaceEx">
  <component id="flow"><param name="x" type="real" local="false" dynamics="any"/>
    <location id="1" name="a"><flow>x' == 1</flow></location></component>
  <component id="gain"><param name="g" type="real" local="false" dynamics="const"/>
    <param name="z" type="real" local="false" dynamics="any"/>
    <location id="1" name="a"><flow>z' == g</flow></location></component>
  <component id="net"><param name="z" type="real" local="false" dynamics="any"/>
    <param name="q" type="real" local="true" dynamics="any"/>
    <bind component="flow" as="f"><map key="x">q</map></bind>
    <bind component="gain" as="h"><map key="g">q</map><map key="z">z</map></bind>
  </component>
  <component id="sys"><param name="z" type="real" local="false" dynamics="any"/>
    <bind component="net" as="n"><map key="z">z</map></bind></component>
</sspaceex>'''
    with pytest.raises(SpaceExError) as err:
        loads(xml, init="z == 0", source="mixed.xml")
    assert "'n.q' is a constant here but a variable" in str(err.value)
    assert "\0" not in str(err.value) and str(err.value).count("\n") == 0
