"""The core subcommands: ``hybrid list`` and ``hybrid show``, and bad input (exit 2)."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import DATA
from hybrid.model_json import dumps
from hybrid.registry import load_model
from reports.cli import main

ROOT = Path(__file__).resolve().parents[1]


def hybrid(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run the real command line in a child process (as a user would)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS="100")
    return subprocess.run([sys.executable, "-m", "reports.cli", *args], capture_output=True,
                          text=True, cwd=cwd or ROOT, env=env, timeout=300)


def run(capsys, *args: str) -> tuple[int, str, str]:
    """Run the command line in this process; returns (status, stdout, stderr)."""
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


def assert_one_line_error(err: str, *fragments: str) -> None:
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err, err


# -- hybrid list -------------------------------------------------------------------------
def test_list_shows_the_three_models(capsys):
    status, out, err = run(capsys, "list")
    assert (status, err) == (0, "")
    lines = {line.split()[0]: line for line in out.splitlines()}
    assert {"bouncing_ball", "thermostat", "water_tank"} <= set(lines)
    assert "Bouncing ball: a ball falls under gravity" in lines["bouncing_ball"]
    assert "Thermostat:" in lines["thermostat"] and "Water tanks:" in lines["water_tank"]


def test_list_json(capsys):
    status, out, _ = run(capsys, "list", "--json")
    data = json.loads(out)
    assert status == 0
    assert data["thermostat"] == {"variants": ["default"], "module": "models.thermostat",
                                  "summary": data["thermostat"]["summary"]}
    assert data["thermostat"]["summary"].startswith("Thermostat:")


def test_list_shows_third_party_models_and_marks_broken_ones(capsys, third_party):
    status, out, _ = run(capsys, "list")
    lines = {line.split()[0]: line for line in out.splitlines()}
    assert status == 0
    assert lines["gear"].endswith("  [slow, fast]")
    assert "(unusable: " in lines["broken_gear"] and not lines["broken_gear"].endswith("]")
    assert {"bouncing_ball", "thermostat", "water_tank"} <= set(lines)


# -- hybrid show -------------------------------------------------------------------------
def test_show_json_has_the_contract_keys(capsys):
    status, out, err = run(capsys, "show", "bouncing_ball", "--format", "json")
    assert (status, err) == (0, "")
    data = json.loads(out)
    assert {"modes", "edges", "parameters", "variables"} <= set(data)
    assert data["parameters"]["g"] == {"value": 9.81, "unit": "m/s^2",
                                       "description": "gravitational acceleration"}
    assert data["parameters"]["e"]["value"] == 0.8
    assert list(data["parameters"]) == ["g", "e", "h0", "v0"]
    assert [v["name"] for v in data["variables"]] == ["h", "v"]
    assert data["variables"][0]["unit"] == "m"
    [mode] = data["modes"]
    assert (mode["id"], mode["flow"], mode["invariant"]) == ("fall", {"h": "v", "v": "-g"},
                                                            "h >= 0")
    [edge] = data["edges"]
    assert (edge["id"], edge["source"], edge["target"], edge["reset"]) == (
        "bounce", "fall", "fall", {"v": "-e*v"})
    assert data["graph"] == {"modes": 1, "edges": 1, "self_loops": 1}


def test_show_text_lists_parameters_modes_and_edges(capsys):
    status, out, _ = run(capsys, "show", "thermostat")
    assert status == 0
    assert out.startswith("thermostat — Thermostat:")
    assert "  K = 0.1 1/s  (heat-exchange rate constant)" in out
    assert "  turn_on: off → on" in out and "    guard: x ≤ xₒₙ" in out


def test_show_dot_lists_modes_and_edges(capsys):
    status, out, _ = run(capsys, "show", "water_tank", "--format", "dot")
    assert status == 0 and out.startswith('digraph "water_tank" {')
    assert '"fill1" -> "fill2" [label="to_tank2"];' in out
    assert '"fill2" -> "fill1" [label="to_tank1"];' in out


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz `dot` is not installed")
@pytest.mark.parametrize("name", ["bouncing_ball", "thermostat", "water_tank"])
def test_show_dot_renders_with_graphviz(capsys, name):
    status, out, _ = run(capsys, "show", name, "--format", "dot")
    assert status == 0
    svg = subprocess.run(["dot", "-Tsvg"], input=out, capture_output=True, text=True,
                         check=True, timeout=60).stdout
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    H = load_model(name)
    for m in H.modes:
        assert f"<title>{m.id}</title>" in svg
    assert svg.count('class="edge"') == len(H.edges)


def test_show_a_json_file_with_parameter_sources(capsys):
    status, out, _ = run(capsys, "show", str(DATA / "json" / "heater.json"), "--format",
                         "json")
    data = json.loads(out)
    assert status == 0 and data["name"] == "heater"
    assert data["parameters"]["P"] == {"value": 2.5, "unit": "degC/s",
                                       "description": "heating power",
                                       "source": "data sheet, table 3"}
    assert "source" not in data["parameters"]["a"]


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz `dot` is not installed")
def test_dot_quotes_labels_with_quotes_and_newlines(tmp_path, capsys):
    path = tmp_path / "odd.json"
    data = json.loads(dumps(load_model("bouncing_ball")))
    data["modes"][0]["label"] = 'say "hi"\\ now'
    path.write_text(json.dumps(data))
    status, out, _ = run(capsys, "show", str(path), "--format", "dot")
    assert status == 0
    svg = subprocess.run(["dot", "-Tsvg"], input=out, capture_output=True, text=True,
                         check=True, timeout=60).stdout
    assert "say &quot;hi&quot;" in svg


# -- bad input: one line on stderr naming the problem, exit 2, no traceback ---------------
def test_unknown_model_is_exit_2_with_one_line(capsys):
    status, out, err = run(capsys, "show", "pendulum")
    assert (status, out) == (2, "")
    assert_one_line_error(err, "hybrid show: error: unknown model 'pendulum'", "bouncing_ball")


def test_unknown_variant_is_exit_2_with_one_line(capsys):
    status, _, err = run(capsys, "show", "bouncing_ball:heavy")
    assert status == 2
    assert_one_line_error(err, "no variant 'heavy' (variants: default)")


def test_bad_model_file_names_the_file_and_the_place(tmp_path, capsys):
    path = tmp_path / "ball.json"
    path.write_text(dumps(load_model("bouncing_ball")).replace('"h >= 0"', '"h >= "'))
    status, out, err = run(capsys, "show", str(path))
    assert (status, out) == (2, "")
    assert_one_line_error(err, f"{path}: mode 'fall'.invariant: unexpected end of expression")


def test_bad_python_model_is_one_line(tmp_path, capsys):
    path = tmp_path / "model.py"
    path.write_text("def build(:\n")
    status, _, err = run(capsys, "show", str(path))
    assert status == 2
    assert_one_line_error(err, str(path), "invalid syntax")


def test_guard_with_python_code_is_refused_and_creates_nothing(tmp_path):
    marker = tmp_path / "pwned"
    path = tmp_path / "evil.json"
    text = dumps(load_model("bouncing_ball"))
    guard = json.loads(text)["edges"][0]["guard"]
    payload = f"__import__('os').system('touch {marker}')"
    path.write_text(text.replace(json.dumps(guard), json.dumps(payload)))
    before = sorted(tmp_path.iterdir())
    for fmt in ("text", "json", "dot"):
        result = hybrid("show", str(path), "--format", fmt, cwd=tmp_path)
        assert result.returncode == 2, result.stderr
        assert result.stdout == ""
        assert_one_line_error(result.stderr, f"{path}: edge 'bounce'.guard: ",
                              "unexpected character at column 1")
    assert not marker.exists()
    assert sorted(tmp_path.iterdir()) == before


def test_the_real_command_shows_a_model():
    result = hybrid("show", "bouncing_ball", "--format", "json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["parameters"]["e"]["unit"] == "1"


def test_an_os_error_is_one_line_and_exit_2(capsys, monkeypatch):
    import reports.cli.cmd_show as cmd_show

    def fail(args):
        raise PermissionError(13, "Permission denied", "out.json")
    monkeypatch.setattr(cmd_show, "run", fail)
    status, out, err = run(capsys, "show", "bouncing_ball")
    assert (status, out) == (2, "")
    assert err == "hybrid show: error: out.json: Permission denied\n"


@pytest.mark.parametrize("args", [["show"], ["show", "bouncing_ball", "--format", "svg"],
                                  ["frobnicate"], []])
def test_usage_errors_exit_2_with_one_line(args):
    result = hybrid(*args)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and result.stderr.startswith("hybrid")
    assert ": error: " in result.stderr and "--help)" in result.stderr
    assert "Traceback" not in result.stderr and "usage:" not in result.stderr


@pytest.mark.parametrize("args, absent", [
    (["--help"], ("sympy", "scipy", "z3", "numpy", "hybrid.automaton")),
    (["list"], ("sympy", "scipy", "z3", "numpy", "hybrid.automaton")),
])
def test_help_and_list_import_nothing_heavy(args, absent):
    """``hybrid --help`` and ``hybrid list`` start at once: they import none of the
    toolkit's heavy modules (a list of modules, not a timing)."""
    code = ("import sys, contextlib, io\n"
            "from reports.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n"
            f"        main({args!r})\n"
            "    except SystemExit:\n"
            "        pass\n"
            "print(' '.join(sorted(m for m in sys.modules)))\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=120, cwd=ROOT).stdout.split()
    for name in absent:
        assert name not in out, name


def test_a_model_file_edited_between_two_commands_in_one_process_is_read_again(
        capsys, tmp_path):
    """Built-in models are built once per process; a model file is read afresh."""
    data = json.loads(dumps(load_model("bouncing_ball")))
    path = tmp_path / "ball.json"
    t_first = []
    for h0 in (10.0, 2.5):
        for p in data["parameters"]:
            if p["name"] == "h0":
                p["value"] = h0
        path.write_text(json.dumps(data), encoding="utf-8")
        status, out, _ = run(capsys, "simulate", str(path), "--json", "--t-end", "3")
        assert status == 0
        t_first.append(json.loads(out)["events"][0]["t"])
    g = 9.81
    assert t_first == pytest.approx([(2 * 10.0 / g) ** 0.5, (2 * 2.5 / g) ** 0.5], rel=1e-9)
