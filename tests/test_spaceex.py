"""SpaceEx XML import and export: the files of tests/data/spaceex, refusals, round trips."""
from __future__ import annotations

import logging
import re
import sys
import tracemalloc
import xml.sax
from pathlib import Path

import pytest
import sympy as sp
from xml.sax.handler import ContentHandler, feature_external_ges

from hybrid.builder import ModelBuilder
from hybrid.errors import ModelError
from hybrid.registry import available_models, load_model
from hybrid.spaceex import SpaceExError, load, loads, parse_cfg, to_spaceex_files
from hybrid.spaceex.syntax import parse_spaceex, to_spaceex
from reports.cli import main

DATA = Path(__file__).parent / "data" / "spaceex"
REFUSED = DATA / "refused"

# -- detecting file access: every open() while a load runs is recorded ------------------------
_OPENED: list[str] = []
_WATCH = {"on": False}


def _audit(event: str, args: tuple) -> None:
    if _WATCH["on"] and event == "open" and args and isinstance(args[0], (str, bytes, Path)):
        _OPENED.append(str(args[0]))


sys.addaudithook(_audit)


def _opened_while(func, *args, **kwargs) -> tuple[list[str], BaseException | None]:
    _OPENED.clear()
    _WATCH["on"] = True
    try:
        func(*args, **kwargs)
        error = None
    except Exception as exc:  # noqa: BLE001 - the caller inspects it
        error = exc
    finally:
        _WATCH["on"] = False
    return list(_OPENED), error


def _syms(*names: str):
    return sp.symbols(names, real=True)


# -- files written for the suite ---------------------------------------------------------------
def test_bouncing_ball_file_imports_with_the_bound_constants_and_the_cfg_state(caplog):
    with caplog.at_level(logging.WARNING, logger="hybrid.spaceex"):
        H = load(DATA / "bouncing_ball.xml")
    x, v, g, c = _syms("x", "v", "g", "c")
    assert H.name == "bouncing_ball"
    assert [var.name for var in H.variables] == ["x", "v"]
    assert H.parameter_values == {"g": 9.81, "c": 0.75}
    fall = H.mode("freefall")
    assert dict(fall.flow) == {x: v, v: -g}
    assert fall.invariant == (x >= 0)
    assert fall.description == "the ball in the air"
    hop = H.edge("hop")
    assert (hop.source, hop.target) == ("freefall", "freefall")
    assert hop.guard == sp.And(x <= 0, v < 0)
    assert dict(hop.reset) == {v: -c * v}
    assert H.initial_mode == "freefall" and dict(H.initial) == {x: 5, v: 0}
    # the transition has no asap attribute: a may-transition, as SpaceEx reads it
    assert hop.urgent is False and H.may_edges == (hop,)
    assert not caplog.records
    # on request, imported as urgent, and the log says what that changes
    with caplog.at_level(logging.WARNING, logger="hybrid.spaceex"):
        U = load(DATA / "bouncing_ball.xml", may="urgent")
    assert U.edge("hop").urgent is True
    assert any("without asap" in r.getMessage() and "line 17" in r.getMessage()
               for r in caplog.records)


def test_thermostat_base_component_takes_constants_from_the_initial_condition(caplog):
    with caplog.at_level(logging.WARNING, logger="hybrid.spaceex"):
        H = load(DATA / "thermostat.xml")
    T, K, h = _syms("T", "K", "h")
    assert H.parameter_values == {"K": 0.1, "h": 30}
    assert dict(H.mode("off").flow) == {T: -K * T}
    assert dict(H.mode("on").flow) == {T: K * (h - T)}
    assert H.mode("on").invariant == (T <= 22)
    assert [(e.id, e.source, e.target, e.guard) for e in H.edges] == [
        ("turn_on", "off", "on", T <= 19), ("turn_off", "on", "off", T >= 21)]
    assert H.initial_mode == "off" and dict(H.initial) == {T: 20}
    assert not caplog.records  # both transitions are urgent: nothing to warn about


def test_two_component_network_is_flattened_through_binds_and_maps():
    H = load(DATA / "network.xml")
    level, time, q, leak, zmax, horizon = _syms("level", "time", "inflow", "leak", "zmax",
                                                 "horizon")
    assert [v.name for v in H.variables] == ["level", "time"]
    # numbers in maps become parameter values; 'inflow' gets its value from the cfg
    assert H.parameter_values == {"inflow": 3, "leak": 0.5, "zmax": 4, "horizon": 100}
    filling, draining = H.mode("filling"), H.mode("draining")
    # the renamed tank flow, and the clock composed into every mode
    assert dict(filling.flow) == {level: q - leak * level, time: 1}
    assert dict(draining.flow) == {level: -leak * level, time: 1}
    assert filling.invariant == sp.And(level <= zmax, time <= horizon)
    assert draining.invariant == sp.And(level >= 0, time <= horizon)
    assert H.edge("full").guard == (level >= zmax)
    assert H.initial_mode == "filling" and dict(H.initial) == {level: 2, time: 0}


def test_urgent_transitions_keep_their_meaning_and_may_transitions_are_flagged(caplog):
    with caplog.at_level(logging.WARNING, logger="hybrid.spaceex"):
        H = load(DATA / "urgent.xml")
    (t,) = _syms("t")
    assert dict(H.edge("go").reset) == {t: 0} and dict(H.edge("back").reset) == {t: 0}
    assert (H.edge("go").urgent, H.edge("back").urgent) == (True, False)
    assert not caplog.records
    with caplog.at_level(logging.WARNING, logger="hybrid.spaceex"):
        U = load(DATA / "urgent.xml", may="urgent")
    assert U.edge("back").urgent is True
    messages = [r.getMessage() for r in caplog.records]
    assert len(messages) == 1 and "1 transition without asap" in messages[0]
    assert "line 17" in messages[0]  # 'back', not the asap transition 'go'
    with pytest.raises(SpaceExError) as err:
        load(DATA / "urgent.xml", may="refuse")
    assert err.value.line == 17 and "not urgent" in err.value.reason


# -- refusals: each construct, its message and its line ------------------------------------
REFUSALS = [
    ("nondeterministic_flow.xml", 7, "non-deterministic flow \"x' + y' >= 1\""),
    ("two_flow_equations.xml", 7, "two flow equations for 'x'"),
    ("havoc_assignment.xml", 11, "\"x' + y' <= 1\" constrains several variables after"),
    ("range_assignment.xml", 11, "a variable assigned a range"),
    ("assigned_twice.xml", 11, "'x' is assigned twice"),
    ("unknown_element.xml", 8, "unknown element <urgent> in <location>"),
    ("unknown_attribute.xml", 9, "time-driven transition (timedriven=\"true\""),
]


@pytest.mark.parametrize("name, line, message", REFUSALS, ids=[r[0] for r in REFUSALS])
def test_refused_construct_is_named_with_file_and_line(name, line, message):
    with pytest.raises(SpaceExError) as err:
        load(REFUSED / name, init="x == 0 & y == 0")
    assert err.value.line == line
    assert message in err.value.reason
    assert str(err.value).startswith(f"{REFUSED / name}:{line}: ")
    assert "\n" not in str(err.value)


def test_a_mistake_in_the_cfg_is_refused_naming_the_cfg_line(tmp_path):
    (tmp_path / "m.xml").write_bytes((DATA / "initial_box.xml").read_bytes())
    (tmp_path / "m.cfg").write_text('system = "m"\n\ninitially = "loc(m)==zz & x == 0"\n')
    with pytest.raises(SpaceExError) as err:
        load(tmp_path / "m.xml")
    assert err.value.source == str(tmp_path / "m.cfg") and err.value.line == 3
    assert "'zz' is not a location of the automaton" in err.value.reason


def test_billion_laughs_is_refused_at_the_doctype_without_expanding_anything():
    tracemalloc.start()
    try:
        with pytest.raises(SpaceExError) as err:
            load(REFUSED / "billion_laughs.xml")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert err.value.line == 2 and "document type declarations" in err.value.reason
    assert peak < 5 * 1024 * 1024  # lol9 expanded would be 3 GB


def test_external_entity_is_refused_and_the_file_it_names_is_never_opened():
    secret = REFUSED / "secret.txt"
    opened, error = _opened_while(load, REFUSED / "external_entity.xml")
    assert isinstance(error, SpaceExError) and error.line == 2
    assert "SECRET" not in str(error)
    assert not [p for p in opened if p.endswith("secret.txt")]
    assert any(p.endswith("external_entity.xml") for p in opened)  # the hook does see opens

    # control: a parser that follows external entities does open the secret file
    class Text(ContentHandler):
        content = ""

        def characters(self, data):
            Text.content += data
    parser = xml.sax.make_parser()
    parser.setFeature(feature_external_ges, True)
    parser.setContentHandler(Text())
    opened, error = _opened_while(parser.parse, str(REFUSED / "external_entity.xml"))
    assert error is None and "SECRET-CONTENT" in Text.content
    assert any(Path(p).resolve() == secret.resolve() for p in opened)


def test_oversized_and_deeply_nested_files_are_refused(tmp_path):
    deep = tmp_path / "deep.xml"
    deep.write_text("<sspaceex>" + "<component>" * 40 + "</component>" * 40 + "</sspaceex>")
    with pytest.raises(SpaceExError, match="nested deeper than 16 levels") as err:
        load(deep, init="x == 0")
    assert err.value.line == 1
    big = tmp_path / "big.xml"
    big.write_bytes(b"<sspaceex>" + b" " * (4 * 1024 * 1024) + b"</sspaceex>")
    with pytest.raises(SpaceExError, match="larger than"):
        load(big, init="x == 0")


def test_malformed_xml_names_the_line(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<sspaceex>\n  <component id='m'>\n</sspaceex>\n")
    with pytest.raises(SpaceExError, match="not well-formed") as err:
        load(bad)
    assert err.value.line == 3


def test_expression_text_never_reaches_eval(tmp_path):
    evil = (DATA / "thermostat.xml").read_text().replace(
        "T' == -K*T", "T' == __import__('os').system('echo pwned')")
    with pytest.raises(SpaceExError) as err:
        loads(evil, cfg=(DATA / "thermostat.cfg").read_text(), source="evil.xml")
    assert err.value.line == 12 and "location 'off' flow" in err.value.reason


def test_unknown_system_in_the_cfg_is_refused_naming_the_cfg_line():
    with pytest.raises(SpaceExError) as err:
        loads((DATA / "network.xml").read_text(), cfg='# x\nsystem = "plan"\n',
              source="n.xml", cfg_source="n.cfg")
    assert (err.value.source, err.value.line) == ("n.cfg", 2)
    assert "'plan' is not a component" in err.value.reason


def test_missing_initial_condition_says_how_to_give_one():
    xml_text = (DATA / "thermostat.xml").read_text()
    with pytest.raises(SpaceExError, match="no initial condition.*--init"):
        loads(xml_text, source="t.xml")
    H = loads(xml_text, init="loc(thermostat)==on & T == 25 & K == 0.2 & h == 28")
    assert H.initial_mode == "on" and H.parameter_values == {"K": 0.2, "h": 28}


# -- syntax and configuration -----------------------------------------------------------------
def test_spaceex_surface_syntax_translates_to_the_toolkit_grammar():
    x, y = _syms("x", "y")
    names = {"x": x, "y": y}

    def parse(text):
        return parse_spaceex(text, names, boolean=None, what="test", source="s", line=1)
    assert parse("x >= 0 && y <= 1") == sp.And(x >= 0, y <= 1)
    assert parse("x = 1 | y > 2") == sp.Or(sp.Eq(x, 1), y > 2)
    assert parse("x^2 + abs(y)") == x**2 + sp.Abs(y)
    assert parse("!(x > 1 & y > 1)") == sp.Not(sp.And(x > 1, y > 1))
    for expr in (sp.Or(x > 1, sp.And(y < 0, x <= -2)), x**3 - sp.Rational(1, 3) * y,
                 sp.Not(sp.And(x > 1, y > 1)), sp.Ne(x, 2)):
        assert parse(to_spaceex(expr)) == expr


def test_cfg_reads_quoted_multiline_values_and_refuses_a_repeated_key():
    cfg = parse_cfg('# c\nsystem = "sys"\ninitially = "x == 1 &\n  y == 2"\nscenario = supp\n',
                    source="a.cfg")
    assert cfg.system == "sys" and cfg.initially.value == "x == 1 &\n  y == 2"
    assert cfg.initially.line == 3 and cfg.get("scenario") == "supp"
    with pytest.raises(SpaceExError) as err:
        parse_cfg("system = a\nsystem = b\n", source="b.cfg")
    assert err.value.line == 2 and "given twice" in err.value.reason
    # an analysis option SpaceEx takes several times is kept, in order
    many = parse_cfg('directions = box\ndirections = "uni32"\n', source="c.cfg")
    assert many.get("directions") == "box\nuni32"


def test_an_empty_forbidden_setting_and_a_lowercase_math_attribute_are_accepted():
    xml = (DATA / "initial_box.xml").read_text().replace('math="SpaceEx"', 'math="spaceex"')
    H = loads(xml, cfg='system = "m"\ninitially = "x == 0 & y == 0"\nforbidden = ""\n')
    assert not H.specification and dict(H.initial) == dict.fromkeys(H.state_symbols, 0)


# -- export and round trips ------------------------------------------------------------------
def _rich_model():
    """Every feature SpaceEx has no place for: auxiliaries, priorities, impulses, labels,
    terminal modes, bounds, units, descriptions, analyses, disjunctions, Abs."""
    b = ModelBuilder("rich", description="a model with every feature", variant="demo")
    x = b.variable("x", "m", bounds=(0, None), description="position")
    v = b.variable("v", "m/s", description="velocity")
    k = b.parameter("k", 2, "1/s", "rate", source="Table 1 of the paper")
    c = b.parameter("c", 0.25, "1", "restitution")
    push = b.auxiliary("push", k * Abs_(v) + 1, "N", "contact force")
    b.mode("move", flow={x: v, v: -push}, invariant=(x >= 0) & (x <= 10), label="Σ1",
           description="moving")
    b.mode("stop", flow={x: 0, v: 0}, terminal=True, label="Σ2")
    b.edge("hit", "move", "move", guard=(x <= 0) & (v < 0), reset={v: -c * v},
           priority=1, impulse=-(1 + c) * push, description="impact")
    b.edge("rest", "move", "stop", guard=sp.Or(sp.Abs(v) <= 0.01, x >= 10) & (push <= 5),
           priority=2)
    b.initial("move", {x: k / 4, v: -1})
    b.analysis("sweep", title="rate sweep", grid={"k": "1:3:5"}, metrics=("impacts",), x="k")
    return b.build()


def Abs_(expr):
    return sp.Abs(expr)


def _round_trip(H):
    files = to_spaceex_files(H)
    return loads(files.xml, cfg=files.cfg, source=f"{H.name}.xml", cfg_source=f"{H.name}.cfg")


@pytest.mark.parametrize("name", sorted(available_models()))
def test_builtin_model_round_trips_through_spaceex(name):
    H = load_model(name)
    G = _round_trip(H)
    assert G == H
    assert [m.id for m in G.modes] == [m.id for m in H.modes]
    assert [(e.id, e.source, e.target) for e in G.edges] == \
        [(e.id, e.source, e.target) for e in H.edges]


def test_model_with_every_feature_round_trips_exactly():
    H = _rich_model()
    G = _round_trip(H)
    assert G.structure_key() == H.structure_key()
    assert G.edge("hit").impulse == H.edge("hit").impulse
    assert G.mode("stop").terminal and G.mode("move").label == "Σ1"


def test_exported_file_expands_auxiliaries_and_marks_every_transition_urgent():
    H = _rich_model()
    files = to_spaceex_files(H)
    assert files.xml.count('asap="true"') == len(H.edges)
    # read without the toolkit notes, the SpaceEx text alone has the expanded dynamics
    bare = re.sub(r"<note>.*?</note>", "", files.xml, flags=re.S)
    G = loads(bare, cfg=files.cfg, source="bare.xml")
    assert not G.auxiliaries
    for m in H.modes:
        assert dict(G.mode(m.id).flow) == {x: H.expand(f) for x, f in m.flow.items()}
        assert G.mode(m.id).invariant == H.expand(m.invariant)
    for e in H.edges:
        assert G.edge(e.id).guard == H.expand(e.guard)
    assert G.parameter_values == H.parameter_values
    assert dict(G.initial) == {x: H.expand(v).xreplace(H.parameter_substitution())
                               for x, v in H.initial.items()}


def test_a_model_edited_in_another_tool_is_read_as_its_spaceex_text(caplog):
    H = load_model("bouncing_ball")
    files = to_spaceex_files(H)
    edited = files.xml.replace("<guard>h &lt;= 0", "<guard>h &lt;= 1")
    cfg = files.cfg.replace("h == 10.0", "h == 3.0")
    with caplog.at_level(logging.WARNING, logger="hybrid.spaceex"):
        G = loads(edited, cfg=cfg, source="edited.xml")
    h, v = _syms("h", "v")
    assert G.edge("bounce").guard == sp.And(h <= 1, v <= 0)
    assert float(G.initial[h]) == 3.0 and G.initial[v] == H.initial[v]  # v keeps v0
    assert any("differs from the toolkit note" in r.getMessage() for r in caplog.records)


def test_imported_foreign_model_round_trips_through_export():
    H = load(DATA / "network.xml")
    assert _round_trip(H) == H


# -- registry and command line ---------------------------------------------------------------
def test_xml_model_reference_loads_through_the_registry_with_cfg_or_init():
    H = load_model(str(DATA / "thermostat.xml"))
    assert H.initial_mode == "off"
    G = load_model(str(DATA / "thermostat.xml"), init="loc(t)==on & T == 21 & K == 1 & h == 2")
    assert G.initial_mode == "on"
    with pytest.raises(ModelError, match="only to model files"):
        load_model("thermostat", init="x == 1")


def test_cli_export_spaceex_writes_model_and_cfg_that_show_reads(tmp_path, capsys):
    out = tmp_path / "ball.xml"
    assert main(["export", "bouncing_ball", "--format", "spaceex", "-o", str(out)]) == 0
    assert out.is_file() and out.with_suffix(".cfg").is_file()
    assert main(["show", str(out), "--format", "json"]) == 0
    shown = capsys.readouterr().out
    assert '"bounce"' in shown and '"g"' in shown
    assert load_model(str(out)) == load_model("bouncing_ball")


def test_cli_export_json_and_dot_go_to_stdout_or_file(tmp_path, capsys):
    assert main(["export", "thermostat", "--format", "dot"]) == 0
    assert capsys.readouterr().out.startswith('digraph "thermostat"')
    target = tmp_path / "t.json"
    assert main(["export", "thermostat", "--format", "json", "-o", str(target)]) == 0
    assert load_model(str(target)) == load_model("thermostat")


@pytest.mark.parametrize("argv, message", [
    (["export", str(DATA / "parallel.xml"), "--format", "json", "--init",
      "loc(third) == a & x == 0"],
     "parallel.xml: initial condition: loc(third): 'third' is not an automaton"),
    (["export", "thermostat", "--format", "spaceex"], "needs -o FILE.xml"),
    (["export", "thermostat", "--format", "json", "--out-cfg", "x.cfg"],
     "--out-cfg applies only"),
    (["show", "thermostat", "--cfg", "x.cfg"], "a configuration-file option applies only"),
    (["show", str(REFUSED / "billion_laughs.xml")], "billion_laughs.xml:2: document type"),
])
def test_cli_refusals_print_one_line_and_exit_2(argv, message, tmp_path, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_cli_export_to_a_missing_directory_writes_nothing(tmp_path, capsys):
    out = tmp_path / "nowhere" / "m.xml"
    cfg = tmp_path / "m.cfg"
    assert main(["export", "thermostat", "--format", "spaceex", "-o", str(out),
                 "--out-cfg", str(cfg)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not cfg.exists() and not list(tmp_path.iterdir())


# -- round trips keep the check findings and the simulation trace ---------------------------
def _references() -> list[str]:
    return [name if variant == "default" else f"{name}:{variant}"
            for name, info in sorted(available_models().items()) for variant in info.variants]


def _slow_if_large(ref: str):
    return pytest.param(ref, marks=pytest.mark.slow) if ref.startswith("amt_") else ref


@pytest.mark.parametrize("ref", _references())
def test_round_trip_gives_the_same_simulation_trace(ref):
    simulate = pytest.importorskip("hybrid.simulation").simulate
    H = load_model(ref)
    G = _round_trip(H)
    a, b = simulate(H).to_json(), simulate(G).to_json()
    # metrics are Python functions of the model module: no file format carries them
    assert b.pop("metrics") == {}
    a.pop("metrics")
    assert a == b


@pytest.mark.parametrize("ref", [_slow_if_large(r) for r in _references()])
def test_round_trip_gives_the_same_check_findings(ref, check_of):
    check = pytest.importorskip("verify.check").check
    G = _round_trip(load_model(ref))
    assert check(G).to_dict() == check_of(ref).to_dict()


def test_cli_check_of_an_exported_model_gives_the_findings_of_the_original(tmp_path, capsys):
    pytest.importorskip("reports.cli.cmd_check")
    out = tmp_path / "water_tank.xml"
    assert main(["export", "water_tank", "--format", "spaceex", "-o", str(out)]) == 0
    capsys.readouterr()
    status = main(["check", "water_tank", "--json"])
    original = capsys.readouterr().out
    assert main(["check", str(out), "--json"]) == status
    assert capsys.readouterr().out == original


def test_cli_simulate_of_an_exported_model_gives_the_trace_of_the_original(tmp_path, capsys):
    pytest.importorskip("reports.cli.cmd_simulate")
    import json
    out = tmp_path / "ball.xml"
    assert main(["export", "bouncing_ball", "--format", "spaceex", "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["simulate", "bouncing_ball", "--json"]) == 0
    original = json.loads(capsys.readouterr().out)
    assert main(["simulate", str(out), "--json"]) == 0
    imported = json.loads(capsys.readouterr().out)
    assert imported.pop("metrics") == {}  # Python functions: not carried by files
    original.pop("metrics")
    assert imported == original
