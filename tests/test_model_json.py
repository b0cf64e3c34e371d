"""The JSON model format: round trips, the documented example, and refusals."""
from __future__ import annotations

import copy
import json
import os
from pathlib import Path

import pytest
import sympy as sp

from conftest import DATA
from hybrid.errors import ModelError, StructureError
from hybrid.model_json import (FORMAT, MAX_BYTES, MAX_NESTING, VERSION, dump, dumps, from_dict,
                               load, loads, to_dict)
from hybrid.registry import available_models, load_model

EXAMPLE = DATA / "json" / "heater.json"


# -- round trips -------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(available_models()))
def test_every_built_in_model_survives_the_json_round_trip(name, tmp_path):
    H = load_model(name)
    text = dumps(H)
    H2 = loads(text)
    assert H2 == H
    assert dumps(H2) == text  # the text is stable
    path = tmp_path / f"{name}.json"
    dump(H, path)
    assert path.read_text(encoding="utf-8") == text
    assert load(path) == H


@pytest.mark.parametrize("name", sorted(available_models()))
def test_every_built_in_model_survives_the_round_trip_with_changed_parameters(name):
    H = load_model(name)
    p = H.parameters[0]
    H2 = H.with_parameters({p.name: p.value * 3 + 1})
    assert loads(dumps(H2)) == H2 != H


def test_round_trip_keeps_every_field():
    H = load(EXAMPLE)
    again = loads(dumps(H))
    assert again.structure_key() == H.structure_key()
    assert again.parameter("P").source == "data sheet, table 3"
    assert again.edge("trip").impulse == sp.Symbol("P", real=True)
    assert again.variable("T").bounds == (-40, 80)


def test_round_trip_of_analyses():
    H = load_model("bouncing_ball")
    data = to_dict(H)
    data["analyses"] = [{"name": "e_sweep", "title": "Impacts against e",
                         "grid": {"e": "0.1:0.9:9"}, "metrics": ["impacts"], "x": "e",
                         "group": None, "description": ""}]
    H2 = from_dict(data)
    assert loads(dumps(H2)) == H2
    assert H2.analyses[0].grid == {"e": "0.1:0.9:9"}


def test_dump_is_atomic_and_leaves_no_temporary_file(tmp_path):
    H = load_model("thermostat")
    dump(H, tmp_path / "t.json")
    assert [p.name for p in tmp_path.iterdir()] == ["t.json"]


# -- the documented example --------------------------------------------------------------
def test_the_documented_example_loads_and_reads_as_documented():
    H = load(EXAMPLE)
    T, t = H.state_symbols
    a, P, T_out = (H.names[n] for n in ("a", "P", "T_out"))
    assert [m.id for m in H.modes] == ["off", "on", "tripped"]
    assert [e.id for e in H.edges] == ["switch_on", "switch_off", "trip"]
    assert H.expand(H.mode("on").flow[T]) == P - a * (T - T_out)
    assert H.mode("tripped").terminal and H.mode("tripped").invariant is sp.true
    assert H.edge("switch_off").priority == 2
    assert H.edge("switch_on").reset == {t: 0}
    assert H.initial_mode == "off" and H.initial == {T: 20, t: 0}
    assert H.parameter("T_out").value == 5 and isinstance(H.parameter("T_out").value, int)
    assert H.source == str(EXAMPLE)


def test_the_example_in_docs_model_format_is_the_tested_file():
    doc = (Path(__file__).parents[1] / "docs" / "model-format.md").read_text(encoding="utf-8")
    block = doc.split("```json\n", 1)[1].split("```", 1)[0]
    assert json.loads(block) == json.loads(EXAMPLE.read_text(encoding="utf-8"))


# -- refusals: one clear line naming the file and the place ------------------------------
def _ball() -> dict:
    return to_dict(load_model("bouncing_ball"))


def _refused(data, match: str, *, error=ModelError) -> str:
    text = data if isinstance(data, str) else json.dumps(data)
    with pytest.raises(error) as info:
        loads(text, source="m.json")
    message = str(info.value)
    assert message.startswith("m.json: "), message
    assert "\n" not in message
    assert match in message, message
    return message


def _edit(path: list, value) -> dict:
    data = _ball()
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


@pytest.mark.parametrize("path, where", [
    (["colour"], "top level: unknown key 'colour'"),
    (["modes", 0, "colour"], "modes[0]: unknown key 'colour'"),
    (["edges", 0, "colour"], "edges[0]: unknown key 'colour'"),
    (["variables", 1, "colour"], "variables[1]: unknown key 'colour'"),
    (["parameters", 2, "colour"], "parameters[2]: unknown key 'colour'"),
    (["initial", "colour"], "initial: unknown key 'colour'"),
])
def test_unknown_keys_are_refused_with_their_path(path, where):
    message = _refused(_edit(path, "red"), where)
    assert "allowed:" in message


@pytest.mark.parametrize("path, where", [
    (["modes", 0, "flow", "z"], "mode 'fall'.flow.z: undefined symbol 'z'"),
    (["edges", 0, "reset", "z"], "edge 'bounce'.reset.z: undefined symbol 'z'"),
    (["initial", "state", "z"], "initial.state.z: undefined symbol 'z'"),
])
def test_unknown_variables_in_maps_are_refused_with_their_path(path, where):
    _refused(_edit(path, "0"), where)


@pytest.mark.parametrize("path", [["name"], ["modes"], ["initial"], ["format"],
                                  ["variables"]])
def test_missing_required_keys_are_named(path):
    _refused(_edit(path, KeyError), f"missing key {path[-1]!r}")


@pytest.mark.parametrize("text, match", [
    ('{"x": NaN}', "non-finite number NaN is not allowed"),
    ('{"x": Infinity}', "non-finite number Infinity is not allowed"),
    ('{"x": -Infinity}', "non-finite number -Infinity is not allowed"),
    ('{"x": 1e999}', "number 1e999 is outside the range of a double"),
    ('{"x": 1, "x": 2}', "duplicate key 'x' in one object"),
    ('{"x": ', "not valid JSON: Expecting value at line 1 column 7"),
    ("[1, 2", "not valid JSON"),
])
def test_non_finite_numbers_duplicate_keys_and_bad_json_are_refused(text, match):
    _refused(text, match)


def test_a_non_finite_parameter_value_is_refused_where_it_is():
    text = dumps(load_model("bouncing_ball")).replace('"value": 9.81', '"value": 1e400')
    _refused(text, "outside the range of a double")
    _refused(_edit(["parameters", 0, "value"], 10**400), "parameters[0].value: number outside")


@pytest.mark.parametrize("path, value, where", [
    (["parameters", 0, "value"], "9.81", "parameters[0].value: expected a number, got \"9.81\""),
    (["parameters", 0, "value"], True, "parameters[0].value: expected a number, got true"),
    (["parameters", 0, "unit"], 3, "parameters[0].unit: expected a string, got int"),
    (["modes"], {}, "modes: expected an array, got dict"),
    (["modes", 0], [], "modes[0]: expected an object, got list"),
    (["modes", 0, "terminal"], "yes", "mode 'fall'.terminal: expected true or false"),
    (["modes", 0, "flow"], ["v"], "mode 'fall'.flow: expected an object"),
    (["modes", 0, "invariant"], 0, "mode 'fall'.invariant: expected a string, got int"),
    (["edges", 0, "priority"], 1.5, "edge 'bounce'.priority: expected an integer or null"),
    (["edges", 0, "guard"], None, "edge 'bounce'.guard: expected a string, got NoneType"),
    (["variables", 0, "bounds"], [0], "variables[0].bounds: expected [lower, upper]"),
    (["variables", 0, "bounds"], [0, "top"], "variables[0].bounds: expected a number"),
    (["format"], "other", "format: expected 'hybrid-automaton', got 'other'"),
    (["version"], 2, "version: this toolkit reads version 1, got 2"),
])
def test_wrong_types_are_refused_with_their_place(path, value, where):
    _refused(_edit(path, value), where)


def test_expression_errors_name_the_place_and_column():
    message = _refused(_edit(["edges", 0, "guard"], "h <= 0 and v < w"),
                       "edge 'bounce'.guard: undefined symbol 'w' at column 16")
    assert message == "m.json: edge 'bounce'.guard: undefined symbol 'w' at column 16: 'w'"
    _refused(_edit(["modes", 0, "invariant"], "h + 1"),
             "mode 'fall'.invariant: expected a condition")
    _refused(_edit(["modes", 0, "flow", "v"], "g > 1"), "mode 'fall'.flow.v: expected a number")


def test_code_in_a_guard_is_refused_and_never_run(tmp_path):
    marker = tmp_path / "pwned"
    payload = f"__import__('os').system('touch {marker}')"
    _refused(_edit(["edges", 0, "guard"], payload),
             "edge 'bounce'.guard: unexpected character at column 1")
    assert not marker.exists()


def test_structural_problems_of_a_file_are_all_reported_naming_the_file():
    data = _ball()
    data["edges"].append(copy.deepcopy(data["edges"][0]))            # duplicate edge id
    data["edges"][1]["target"] = "rise"                              # and unknown mode
    data["modes"][0]["flow"].pop("v")                                # missing flow
    with pytest.raises(StructureError) as info:
        loads(json.dumps(data), source="m.json")
    message = str(info.value)
    assert message.startswith("m.json: model 'bouncing_ball' has 3 structural problems: ")
    assert {(p.where, p.symbol) for p in info.value.problems} == {
        ("mode 'fall'", "v"), ("edge 'bounce'", "bounce"), ("edge 'bounce'", "rise")}


# -- file limits -------------------------------------------------------------------------
def test_a_file_over_the_size_limit_is_refused_before_reading(tmp_path):
    path = tmp_path / "big.json"
    data = _ball()
    data["description"] = "x" * MAX_BYTES
    path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(ModelError, match=r"big.json: file larger than 4 MiB"):
        load(path)
    with pytest.raises(ModelError, match=r"<string>: file larger than 4 MiB"):
        loads(json.dumps(data))


def test_deep_nesting_is_refused():
    deep = "[" * (MAX_NESTING + 1) + "]" * (MAX_NESTING + 1)
    _refused('{"description": ' + deep + "}", f"nested deeper than {MAX_NESTING} levels")
    # brackets inside strings do not count
    data = _ball()
    data["description"] = "[" * 100
    assert loads(json.dumps(data)).description == "[" * 100


def test_missing_unreadable_and_non_utf8_files_are_model_errors(tmp_path):
    with pytest.raises(ModelError, match="nope.json: no such file"):
        load(tmp_path / "nope.json")
    with pytest.raises(ModelError, match="is a directory"):
        load(tmp_path)
    bad = tmp_path / "latin1.json"
    bad.write_bytes('{"name": "caf\xe9"}'.encode("latin-1"))
    with pytest.raises(ModelError, match="latin1.json: not UTF-8 text"):
        load(bad)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="root reads files whatever their permissions")
def test_a_file_without_read_permission_is_a_model_error(tmp_path):
    path = tmp_path / "secret.json"
    path.write_text(dumps(load_model("bouncing_ball")), encoding="utf-8")
    path.chmod(0)
    with pytest.raises(ModelError, match="secret.json: cannot be read"):
        load(path)


def test_format_constants():
    assert (FORMAT, VERSION, MAX_BYTES, MAX_NESTING) == ("hybrid-automaton", 1, 4 * 2**20, 12)
