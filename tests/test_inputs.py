"""Inputs: uncontrolled variables of SpaceEx models become parameters with a range that a
run holds constant (fixture tests/data/spaceex/inputs.xml, written for the suite)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import sympy as sp

from hybrid.automaton import Parameter
from hybrid.errors import StructureError
from hybrid.model_json import dumps, loads as json_loads
from hybrid.signals import InputSignal
from hybrid.simulation import simulate
from hybrid.spaceex import SpaceExError, load, loads, to_spaceex_files
from reports.cli import main

DATA = Path(__file__).parent / "data" / "spaceex"
MODEL = str(DATA / "inputs.xml")


def test_an_uncontrolled_variable_imports_as_an_input_with_the_invariants_range():
    H = load(MODEL)
    assert [v.name for v in H.variables] == ["x"]
    u = H.parameter("u")
    assert u.is_input and u.input_range == (0.5, 1.5) and u.value == 1


def test_the_value_an_input_holds_changes_the_run_as_the_flow_says():
    H = load(MODEL)
    low = simulate(H, parameters={"u": 0.5}, t_end=30.0)
    high = simulate(H, parameters={"u": 1.5}, t_end=30.0)
    # x' = u - x/10 from x = 1 settles at 10 u: with u = 0.5 it never reaches 6
    assert low.events == () and low.final["x"] == pytest.approx(5 - 4 * math.exp(-3),
                                                                 rel=1e-6)
    assert high.events and high.events[0].edge == "t1" and high.events[0].pre["x"] >= 6 - 1e-9


def test_simulate_input_option_takes_a_value_or_a_seeded_draw_and_refuses_the_rest(capsys):
    assert main(["simulate", MODEL, "--input", "u=1.5", "--json", "--t-end", "5"]) == 0
    assert json.loads(capsys.readouterr().out)["parameters"]["u"] == 1.5
    draws = []
    for _ in range(2):
        assert main(["simulate", MODEL, "--input", "u=random:7", "--json", "--t-end", "1"]) == 0
        draws.append(json.loads(capsys.readouterr().out)["parameters"]["u"])
    assert draws[0] == draws[1] and 0.5 <= draws[0] <= 1.5 and draws[0] != 1.0
    for argv, message in ((["--input", "u=3"], "outside the input's range [0.5, 1.5]"),
                          (["--input", "u=random:x"], "the seed must be a whole number"),
                          (["--input", "v=1"], "unknown parameter 'v'")):
        assert main(["simulate", MODEL, *argv]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1
    assert main(["simulate", "bouncing_ball", "--input", "g=1"]) == 2
    assert "'g' is a parameter, not an input (inputs: none)" in capsys.readouterr().err


def test_a_piecewise_constant_signal_drives_the_flow_level_by_level():
    H = load(MODEL)
    signal = InputSignal("u", 0.5, 1.5, period=1.0, seed=11)
    tr = simulate(H, t_end=3.5, signals=[signal])
    levels = [signal.level(k) for k in range(4)]
    assert [(t, name) for t, name, _ in tr.inputs] == [(1.0, "u"), (2.0, "u"), (3.0, "u")]
    assert [v for _, _, v in tr.inputs] == levels[1:] and tr.parameters["u"] == levels[0]
    assert tr.status == "t_end" and not tr.events    # x stays below 6
    # x' = u_k - x / 10 over each piece, from x = 1: the closed form piece by piece
    x = 1.0
    for u, dt in zip(levels, (1.0, 1.0, 1.0, 0.5)):
        x = 10 * u + (x - 10 * u) * math.exp(-dt / 10)
    assert tr.final["x"] == pytest.approx(x, rel=1e-7)
    assert simulate(H, t_end=3.5, signals=[signal]).dumps() == tr.dumps()
    other = simulate(H, t_end=3.5, signals=[InputSignal("u", 0.5, 1.5, 1.0, seed=12)])
    assert other.final["x"] != tr.final["x"]


def test_simulate_input_option_takes_a_signal_and_refuses_a_bad_one(capsys):
    argv = ["simulate", MODEL, "--input", "u=random:11:1", "--t-end", "3.5", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert [s["t"] for s in out["inputs"]] == [1.0, 2.0, 3.0]
    assert out["parameters"]["u"] == InputSignal("u", 0.5, 1.5, 1.0, 11).level(0)
    for text, message in (("u=random:11:0", "the period must be a positive number"),
                          ("u=random:x:1", "the seed must be a whole number"),
                          ("u=random:1:s", "the period must be a number of seconds")):
        assert main(["simulate", MODEL, "--input", text]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1
    assert main(["simulate", "bouncing_ball", "--input", "g=random:1:1"]) == 2
    assert "'g' is a parameter, not an input" in capsys.readouterr().err


def test_inputs_survive_json_and_spaceex_round_trips():
    H = load(MODEL)
    assert json_loads(dumps(H)) == H
    assert json.loads(dumps(H))["parameters"][0]["input_range"] == [0.5, 1.5]
    files = to_spaceex_files(H.with_parameters(u=0.75))
    assert 'controlled="false"' in files.xml
    again = loads(files.xml, cfg=files.cfg, source="again.xml")
    assert again == H.with_parameters(u=0.75) and again.parameter("u").value == 0.75


def test_an_input_value_outside_its_range_is_a_structure_error():
    H = load(MODEL)
    u = sp.Symbol("u", real=True)
    with pytest.raises(StructureError, match=r"value 2 of the input is outside its range"):
        H._copy(parameters=(Parameter("u", u, 2, input_range=(0.5, 1.5)),))
    cfg = (DATA / "inputs.cfg").read_text().replace("x == 1", "x == 1 & u == 9")
    with pytest.raises(SpaceExError, match=r"input 'u' is given 9, outside its range"):
        loads((DATA / "inputs.xml").read_text(), cfg=cfg, source="inputs.xml")
