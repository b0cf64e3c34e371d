"""``check()`` as a whole and ``hybrid check`` on the command line."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest
import sympy as sp

from defective import CORRECT, DEFECTIVE, load, path
from hybrid.errors import ModelError
from hybrid.registry import load_model
from reports.cli import main
from verify.check import check
from verify.checks import CHECKS

BUILTIN = ("bouncing_ball", "thermostat", "water_tank")


@pytest.mark.parametrize("name", BUILTIN)
def test_builtin_models_check_clean(name):
    report = check(load_model(name))
    assert report.ok, [f.message for f in report.errors]
    assert report.checks == tuple(CHECKS)


@pytest.mark.parametrize("name", CORRECT)
def test_tricky_but_correct_models_give_no_error(name):
    report = check(load(name))
    assert report.ok, [f.message for f in report.errors]


def test_every_defective_model_gives_a_finding_of_its_kind():
    expected = {"overlap": "overlap", "overlap_priority": "overlap",
                "coverage_hole": "coverage-hole", "blocked": "blocked",
                "reset_outside": "reset-outside-invariant",
                "reset_bounds": "reset-outside-bounds",
                "flow_equality": "flow-leaves-equality", "graph_defects": "dead-edge",
                "livelock_self_loop": "livelock", "livelock_two_modes": "livelock",
                "unsupported_sin": "unsupported", "initial_outside": "initial-state",
                "pi_guards": "overlap"}
    assert set(expected) == set(DEFECTIVE)
    for name, kind in expected.items():
        assert kind in {f.kind for f in check(load(name)).findings}, name


def test_report_is_identical_run_to_run():
    first = check(load("coverage_hole")).to_dict()
    assert check(load("coverage_hole")).to_dict() == first


def test_unknown_check_name_and_bad_timeout_are_refused():
    with pytest.raises(ModelError, match="unknown check 'nope'"):
        check(load_model("thermostat"), checks=["nope"])
    with pytest.raises(ModelError, match="timeout"):
        check(load_model("thermostat"), timeout=-1)


def test_checks_run_in_registry_order_whatever_order_is_given():
    report = check(load_model("thermostat"), checks=["zeno", "structure", "zeno"])
    assert report.checks == ("structure", "zeno")


def run_cli(capsys, *argv):
    code = main(["check", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_exit_zero_on_clean_model_and_lists_the_zeno_warning(capsys):
    code, out, err = run_cli(capsys, "bouncing_ball")
    assert code == 0 and err == ""
    assert "zeno: 1 warning" in out and "WARNING  zeno" in out and "h = 0, v = 0" in out


def test_cli_exit_one_on_error_findings_with_json_witness(capsys):
    code, out, _ = run_cli(capsys, path("reset_outside"), "--json")
    data = json.loads(out)
    assert code == 1 and data["ok"] is False
    (f,) = data["findings"]
    assert set(f) >= {"check", "severity", "mode", "edges", "message", "witness"}
    w = f["witness"]
    pre, post = sp.Rational(w["state"]["x"]), sp.Rational(w["post"]["x"])
    assert post == pre - 3 and w["post_float"]["x"] == float(post)


def test_cli_check_option_selects_checks(capsys):
    code, out, _ = run_cli(capsys, path("overlap"), "--json", "--check", "graph")
    assert code == 0 and json.loads(out)["checks"] == ["graph"]


def test_cli_structural_problems_exit_one(tmp_path, capsys):
    model = tmp_path / "dangling.py"
    model.write_text("from hybrid import ModelBuilder\n"
                     "def build(variant=None):\n"
                     "    b = ModelBuilder('dangling')\n"
                     "    x = b.variable('x')\n"
                     "    b.mode('a', flow={x: 1})\n"
                     "    b.edge('g1', 'a', 'nowhere', guard=x >= 1)\n"
                     "    b.initial('a', {x: 0})\n"
                     "    return b.build()\n")
    code, out, _ = run_cli(capsys, str(model))
    assert code == 1 and "target mode 'nowhere' is not declared" in out


@pytest.mark.parametrize("argv, message", [
    (["no_such_model"], "unknown model 'no_such_model'"),
    (["thermostat", "--timeout", "0"], "--timeout must be a positive"),
    (["thermostat", "--check", "speed"], "unknown check 'speed'"),
])
def test_cli_unusable_input_exits_two_with_one_line(argv, message, capsys):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1


def test_cli_entry_point_runs_as_a_program():
    done = subprocess.run([sys.executable, "-m", "reports.cli", "check", "thermostat"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "hybrid check thermostat: ok" in done.stdout


def test_cli_summarises_many_unknowns_and_lists_them_with_verbose(tmp_path, capsys):
    model = tmp_path / "waves.py"
    model.write_text("import sympy as sp\n"
                     "from hybrid import ModelBuilder\n"
                     "def build(variant=None):\n"
                     "    b = ModelBuilder('waves')\n"
                     "    x = b.variable('x')\n"
                     "    b.mode('m', flow={x: 1})\n"
                     "    for k in range(5):\n"
                     "        b.edge(f'e{k}', 'm', 'm', guard=sp.sin(x) >= k, reset={x: 0})\n"
                     "    b.initial('m', {x: 0})\n"
                     "    return b.build()\n")
    code, terse, _ = run_cli(capsys, str(model), "--check", "determinism")
    assert code == 0
    assert "unknown x10  (unsupported expression sin(x))" in terse
    assert "m:e0/e1, m:e0/e2" in terse
    code, verbose, _ = run_cli(capsys, str(model), "--check", "determinism", "--verbose")
    assert verbose.count("could not decide whether the guards of") == 10
