"""Initial sets and forbidden sets: the regions, the point runs start from, the JSON model
format, SpaceEx configurations (fixtures written for the suite), show and reach."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
import sympy as sp

from hybrid.builder import ModelBuilder
from hybrid.errors import ModelError, StructureError
from hybrid.model_json import dumps, loads as json_loads
from hybrid.sets import Region, Specification, contains, region_box, region_point
from hybrid.simulation import simulate
from hybrid.spaceex import SpaceExError, load, loads, to_spaceex_files
from reports.cli import main

DATA = Path(__file__).parent / "data" / "spaceex"
x, v = sp.symbols("x v", real=True)


def _in(H, region, point) -> bool:
    """The point satisfies the region's condition, substituted into the sympy condition."""
    subs = {**H.parameter_substitution(), **point}
    return bool(H.expand(region.condition).xreplace(subs))


# -- regions -----------------------------------------------------------------------------------
def test_a_box_gives_its_bounds_and_its_centre():
    r = Region("m", (x >= -1) & (x <= 3) & (v <= 2) & (2 * v >= -2))
    assert region_box(r, (x, v), {}) == {x: (-1.0, 3.0), v: (-1.0, 2.0)}
    assert region_point(r, (x, v), {}) == {x: 1.0, v: 0.5}


def test_a_polyhedron_whose_box_centre_is_outside_gives_a_point_inside():
    r = Region("m", (x - v >= 2.5) & (x <= 3) & (x >= 0) & (v >= 0) & (v <= 1))
    box_centre = {x: 1.5, v: 0.5}
    assert not contains(r, "m", box_centre, {})
    p = region_point(r, (x, v), {})
    assert contains(r, "m", p, {}) and p[x] - p[v] >= 2.5 - 1e-9


def test_parameters_in_a_region_take_their_values_and_an_empty_region_is_refused():
    a = sp.Symbol("a", real=True)
    r = Region("m", (x >= a) & (x <= 2 * a))
    assert region_point(r, (x,), {a: 2.0}) == {x: 3.0}
    with pytest.raises(ModelError, match="empty"):
        region_point(Region("m", (x >= 2) & (x <= 1)), (x,), {})


# -- the automaton and its JSON form -------------------------------------------------------------
def _ball(**sets):
    b = ModelBuilder("ball")
    h, w = b.variable("h"), b.variable("w")
    g = b.parameter("g", 9.81)
    b.mode("fall", flow={h: w, w: -g}, invariant=h >= 0)
    b.edge("bounce", "fall", "fall", guard=(h <= 0) & (w < 0), reset={w: -w / 2})
    b.initial("fall", {h: 10, w: 0})
    H = b.build()
    return H._copy(**sets) if sets else H


def test_sets_are_part_of_the_automaton_its_equality_and_its_json_form():
    h, w = sp.symbols("h w", real=True)
    H = _ball(initial_set=(Region("fall", (h >= 9) & (h <= 11) & sp.Eq(w, 0)),),
              specification=Specification((Region(None, h >= 12),)))
    assert H != _ball()
    doc = json.loads(dumps(H))
    assert doc["initial"]["set"] == [{"mode": "fall",
                                      "condition": "w == 0 and h >= 9 and h <= 11"}]
    assert doc["specification"]["forbidden"] == [{"mode": None, "condition": "h >= 12"}]
    again = json_loads(dumps(H))
    assert again == H and again.initial_set == H.initial_set
    assert again.specification == H.specification


def test_a_region_in_an_unknown_mode_or_over_unknown_symbols_is_a_structure_error():
    h, z = sp.symbols("h z", real=True)
    with pytest.raises(StructureError) as err:
        _ball(initial_set=(Region("rise", h >= 0),),
              specification=Specification((Region(None, z >= 1),)))
    text = str(err.value)
    assert "initial set region 1" in text and "mode 'rise' is not declared" in text
    assert "forbidden set region 1" in text and "undefined symbol 'z'" in text


# -- SpaceEx configurations ------------------------------------------------------------------------
def test_a_spaceex_initial_set_and_forbidden_set_load_and_the_run_starts_inside():
    H = load(DATA / "ball_sets.xml")
    assert len(H.initial_set) == 2 and {r.mode for r in H.initial_set} == {"fall"}
    assert H.specification.forbidden == (Region(None, x >= 10.5),)
    point = dict(H.initial)
    assert point == {x: sp.Rational(101, 10), v: 0}  # the centre of the first box
    assert _in(H, H.initial_set[0], point)
    trace = simulate(H, t_end=2.0)
    assert trace.initial == {"x": 10.1, "v": 0.0} and trace.events


def test_every_region_point_is_in_its_region_substituted_back():
    H = load(DATA / "ball_sets.xml")
    for region in H.initial_set:
        p = region_point(region, H.state_symbols, {})
        assert _in(H, region, p)


def test_initial_and_forbidden_sets_survive_export_and_re_import():
    H = load(DATA / "ball_sets.xml")
    files = to_spaceex_files(H)
    assert "forbidden = \"x >= 10.5\"" in files.cfg and " | " in files.cfg
    again = loads(files.xml, cfg=files.cfg, source="again.xml")
    assert again == H


def test_a_box_with_a_constraint_on_one_variable_only_starts_at_its_centre():
    H = load(DATA / "initial_box.xml")
    y = sp.Symbol("y", real=True)
    assert H.initial_set == (Region("a", sp.Eq(y, 0) & (x >= 0) & (x <= 1)),)
    assert dict(H.initial) == {x: sp.Rational(1, 2), y: 0}


def test_forbidden_locations_of_a_network_expand_to_the_modes_that_match():
    xml = (DATA / "composition.xml").read_text()
    cfg = (DATA / "composition.cfg").read_text() + \
        'forbidden = "loc(h1) == heat & x1 >= 25 | n >= 100"\n'
    H = loads(xml, cfg=cfg, source="composition.xml")
    regions = H.specification.forbidden
    heat = sorted(r.mode for r in regions if r.mode is not None)
    assert heat == ["heat__cool__count", "heat__heat__count"]
    assert [r.mode for r in regions if r.mode is None] == [None]


def test_an_initial_set_over_several_location_combinations_builds_the_product_from_each():
    xml = (DATA / "composition.xml").read_text()
    init = ("loc(h1) == heat & loc(h2) == heat & x1 == 20 & x2 == 20 & n == 0 & _tt == 0 & "
            "t == 0 & h2.t == 0 | loc(h1) == cool & loc(h2) == cool & x1 >= 19 & x1 <= 21 "
            "& x2 == 20 & n == 0 & _tt == 0 & t == 0 & h2.t == 0")
    H = loads(xml, init=init, source="composition.xml")
    assert [r.mode for r in H.initial_set] == ["heat__heat__count", "cool__cool__count"]
    assert H.initial_mode == "heat__heat__count"


def test_a_spaceex_initial_set_that_cannot_give_a_point_is_refused_in_one_line():
    xml = (DATA / "initial_box.xml").read_text()
    with pytest.raises(SpaceExError) as err:
        loads(xml, init="loc(m) == a & x >= 2 & x <= 1 & y == 0", source="empty.xml")
    assert "initial condition: the region of mode 'a' is empty" in str(err.value)


# -- commands ------------------------------------------------------------------------------------
def test_show_lists_the_initial_set_and_the_forbidden_set(capsys):
    assert main(["show", str(DATA / "ball_sets.xml")]) == 0
    out = capsys.readouterr().out
    assert "initial set (2 regions; runs start from the state above):" in out
    assert "forbidden:\n  any mode: x ≥ 10.5" in out
    assert main(["show", str(DATA / "ball_sets.xml"), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["initial"]["set"]) == 2
    assert doc["specification"]["forbidden"] == [{"mode": None, "condition": "x >= 10.5"}]


def test_reach_on_a_model_without_terminal_modes_says_so_and_names_the_forbidden_set(capsys):
    assert main(["reach", str(DATA / "ball_sets.xml")]) == 2
    err = capsys.readouterr().err
    assert "has no terminal mode" in err and "--target MODE" in err
    assert "x ≥ 10.5 in any mode" in err and err.count("\n") == 1


def test_reach_with_a_target_says_when_no_path_leads_there(capsys):
    assert main(["reach", "thermostat", "--target", "off", "--depth", "1"]) == 0
    out = capsys.readouterr().out  # off -> on is the only path of one transition
    assert "0 graph paths" in out and "no path of at most 1 transitions leads from the " \
        "initial mode to off" in out


def test_cfg_option_picks_another_configuration_on_every_command_that_loads_the_file(
        tmp_path, capsys):
    other = tmp_path / "other.cfg"
    other.write_text('system = "sys"\ninitially = "loc(ball) == fall & x == 3 & v == 1"\n')
    model = str(DATA / "ball_sets.xml")
    assert main(["show", model, "--cfg", str(other), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["initial"] == {"mode": "fall", "state": {"x": "3", "v": "1"}}
    assert main(["simulate", model, "--cfg", str(other), "--json", "--t-end", "0.1"]) == 0
    assert json.loads(capsys.readouterr().out)["events"] == []  # rising from x = 3
    assert main(["check", model, "--cfg", str(tmp_path / "missing.cfg")]) == 2
    assert "missing.cfg" in capsys.readouterr().err
    out = tmp_path / "again.xml"
    assert main(["export", model, "--cfg", str(other), "--format", "spaceex", "-o",
                 str(out)]) == 0
    assert "x == 3" in (tmp_path / "again.cfg").read_text()


def test_without_a_location_the_initial_set_is_every_location_and_runs_start_where_allowed():
    xml = (DATA / "inputs.xml").read_text()
    H = loads(xml, init="x >= 3 & x <= 5", source="inputs.xml")  # no loc(tank) term
    assert [r.mode for r in H.initial_set] == ["fill", "drain"]
    assert H.initial_mode == "fill" and dict(H.initial) == {x: 4}
    # x = 4 satisfies both invariants: the first region, fill, is where runs start
    H = loads(xml, init="x >= 11 & x <= 13", source="inputs.xml")
    assert H.initial_mode == "drain"  # x = 12 is outside fill's invariant x <= 10


def test_cfg_section_headings_are_skipped():
    from hybrid.spaceex import parse_cfg
    cfg = parse_cfg('system = "m"\n[nonlinear]\n#a comment\nset-aggregation = chull\n',
                    source="s.cfg")
    assert cfg.system == "m" and cfg.get("set-aggregation") == "chull"


def test_the_specification_horizon_survives_json_and_spaceex_and_a_bad_one_is_refused():
    from hybrid.spaceex import loads as spaceex_loads
    from hybrid.spaceex.errors import SpaceExError
    from hybrid.spaceex.writer import to_spaceex_files
    b = ModelBuilder("clocked")
    x = b.variable("x")
    b.mode("m", flow={x: 1})
    b.initial("m", {x: 0})
    b.forbidden("m", x >= 3)
    b.horizon(2.5)
    H = b.build()
    assert H.specification.horizon == 2.5
    assert json_loads(dumps(H)) == H
    files = to_spaceex_files(H)
    assert "time-horizon = 2.5" in files.cfg
    G = spaceex_loads(files.xml, cfg=files.cfg, source="c.xml", cfg_source="c.cfg")
    assert G.specification.horizon == 2.5
    with pytest.raises(SpaceExError, match="time-horizon 'soon' is not a positive number"):
        spaceex_loads(files.xml, cfg=files.cfg.replace("time-horizon = 2.5",
                                                       "time-horizon = soon"),
                      source="c.xml", cfg_source="c.cfg")


def test_a_region_that_is_not_linear_gets_a_point_inside_it_its_deepest():
    from hybrid.sets import Region, contains, region_point
    x, y = sp.symbols("x y", real=True)
    disc = Region("p", y**2 + (x + sp.Rational(2, 3))**2 <= sp.Rational(1, 24))
    point = region_point(disc, (x, y), {})
    assert contains(disc, "p", point, {})
    assert point[x] == pytest.approx(-2 / 3, abs=1e-6) and point[y] == pytest.approx(0, abs=1e-6)
    assert region_point(disc, (x, y), {}) == point   # the same point every time
    ring = Region("p", (x**2 + y**2 >= 4) & (x**2 + y**2 <= 1))   # empty
    with pytest.raises(Exception, match="cannot find a state"):
        region_point(ring, (x, y), {})
