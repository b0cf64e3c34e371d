"""hybrid simulate / hybrid sweep on the command line: output, files, errors."""
import json

import pytest

from reports.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_simulate_prints_the_event_table_and_metrics(capsys):
    code, out, err = run(capsys, "simulate", "bouncing_ball", "--t-end", "4")
    assert code == 0 and err == ""
    assert "bouncing_ball: t_end at t = 4" in out
    rows = [line.split() for line in out.splitlines() if line.strip().startswith(("1 ", "2 "))]
    assert [r[2] for r in rows] == ["bounce", "bounce"]
    assert float(rows[0][1]) == pytest.approx((2 * 10 / 9.81) ** 0.5, rel=1e-9)
    assert "impacts  2" in out


def test_simulate_json_has_the_contract_keys_and_honours_set_expressions(capsys):
    code, out, _ = run(capsys, "simulate", "bouncing_ball", "--json", "--set", "g=9.81",
                       "--set", "h0=g/2", "--engine", "numeric")
    data = json.loads(out)
    assert code == 0
    assert data["parameters"]["h0"] == pytest.approx(4.905)
    assert data["events"][0]["t"] == pytest.approx(1.0, rel=1e-12)
    assert data["engine"] == "numeric" and data["status"] == "zeno"
    assert data["t_end"] == pytest.approx(1 + 2 * 0.8 * 9.81 / (9.81 * 0.2), rel=1e-9)


def test_simulate_with_initial_state_and_mode(capsys):
    code, out, _ = run(capsys, "simulate", "thermostat", "--json", "--mode", "on",
                       "--initial", "x=19", "--t-end", "30")
    data = json.loads(out)
    assert data["initial_mode"] == "on" and data["initial"] == {"x": 19.0}
    assert data["events"][0]["edge"] == "turn_off"


@pytest.mark.parametrize("suffix,magic", [(".svg", b"<?xml"), (".png", b"\x89PNG")])
def test_simulate_plot_writes_the_figure(tmp_path, capsys, suffix, magic):
    path = tmp_path / f"ball{suffix}"
    code, _, _ = run(capsys, "simulate", "bouncing_ball", "--plot", str(path))
    assert code == 0 and path.read_bytes().startswith(magic)


@pytest.mark.parametrize("argv,message", [
    (["simulate", "bouncing_ball", "--set", "gravity=1"], "known: g, e, h0, v0"),
    (["simulate", "bouncing_ball", "--set", "h0"], "expected NAME=VALUE"),
    (["simulate", "bouncing_ball", "--initial", "z=1"], "known: h, v"),
    (["simulate", "bouncing_ball", "--t-end", "-1"], "t_end"),
    (["simulate", "no_such_model"], "unknown model"),
    (["sweep", "bouncing_ball", "--grid", "q=1:2:3"], "known: g, e, h0, v0"),
    (["sweep", "bouncing_ball", "--grid", "h0=1:2:3", "--resume"], "--resume needs --out"),
    (["sweep", "bouncing_ball", "--grid", "h0=1:2:3", "--metric", "speed"], "known: impacts"),
    (["sweep", "bouncing_ball", "--grid", "h0=1:1/v0:3"], "not a finite real number"),
    (["crosscheck", "water_tank", "--grid", "w=0.6:0.7:2", "--prove-until", "fill2"],
     "--prove-until needs --prove"),
    (["crosscheck", "water_tank", "--grid", "w=0.6:0.7:2", "--prove", "--prove-until",
      "tank9"], "no mode 'tank9'"),
    (["crosscheck", "water_tank", "--grid", "w=0.6:0.7:2", "--journal", "p.jsonl"],
     "--journal needs --prove"),
    (["crosscheck", "water_tank", "--grid", "w=0.6:0.7:2", "--prove", "--resume"],
     "--resume needs --journal"),
    (["crosscheck", "water_tank", "--grid", "w=0.6:0.7:2", "--prove", "--cells", "4"],
     "--cells needs --journal"),
    (["crosscheck", "water_tank", "--grid", "w=0.6:0.7:2", "--prove", "--journal", "p.jsonl",
      "--cells", "0"], "--cells must be at least 1"),
    (["crosscheck", "water_tank", "--grid", "w=0.6:0.7:2", "--prove", "--journal",
      "no/such/dir/p.jsonl"], "its directory does not exist"),
])
def test_bad_input_is_one_line_on_stderr_with_status_2(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_bad_input_writes_no_file(tmp_path, capsys):
    plot, jsonl = tmp_path / "f.svg", tmp_path / "s.jsonl"
    code, _, err = run(capsys, "simulate", "bouncing_ball", "--plot", str(tmp_path / "f.pdf"))
    assert code == 2 and ".svg or .png" in err
    code, _, _ = run(capsys, "simulate", "bouncing_ball", "--set", "x=1", "--plot", str(plot))
    assert code == 2 and not plot.exists()
    code, _, _ = run(capsys, "sweep", "bouncing_ball", "--grid", "h0=1:2:3", "--out",
                     str(jsonl), "--plot", str(tmp_path / "f.gif"))
    assert code == 2 and not jsonl.exists()
    assert list(tmp_path.iterdir()) == []


def test_sweep_without_out_prints_json_lines_in_run_order(capsys):
    code, out, err = run(capsys, "sweep", "bouncing_ball", "--grid", "h0=1:3:3",
                         "--set", "e=0.5", "--workers", "1")
    rows = [json.loads(line) for line in out.splitlines()]
    assert code == 0 and [r["index"] for r in rows] == [0, 1, 2]
    assert [r["point"]["h0"] for r in rows] == [1.0, 2.0, 3.0]
    assert all(r["parameters"]["e"] == 0.5 for r in rows)
    assert "3 runs (3 computed, 0 resumed)" in err


def test_sweep_with_out_and_plot_over_two_axes(tmp_path, capsys):
    out, plot = tmp_path / "s.jsonl", tmp_path / "s.svg"
    code, text, _ = run(capsys, "sweep", "bouncing_ball", "--grid", "e=0.5:0.8:4",
                        "--grid", "h0=1:10:3", "--out", str(out), "--plot", str(plot),
                        "--metric", "impacts", "--workers", "2")
    assert code == 0 and "12 runs (12 computed, 0 resumed)" in text
    assert len(out.read_text().splitlines()) == 1 + 12  # the header, then the runs
    assert plot.read_bytes().startswith(b"<?xml")
    code, text, _ = run(capsys, "sweep", "bouncing_ball", "--grid", "e=0.5:0.8:4",
                        "--grid", "h0=1:10:3", "--out", str(out), "--resume")
    assert code == 0 and "0 computed, 12 resumed" in text


def test_plot_vars_selects_the_drawn_variables_and_refuses_unknown_ones(tmp_path):
    import subprocess
    import sys
    out = tmp_path / "fig.svg"
    ok = subprocess.run([sys.executable, "-m", "reports.cli", "simulate", "bouncing_ball",
                         "--t-end", "2", "--plot", str(out), "--vars", "h"],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    svg = out.read_text()
    assert "h [m]" in svg and "v [m/s]" not in svg
    bad = tmp_path / "bad.svg"
    proc = subprocess.run([sys.executable, "-m", "reports.cli", "simulate", "bouncing_ball",
                           "--plot", str(bad), "--vars", "h,nope"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "unknown variable 'nope'" in proc.stderr and "Traceback" not in proc.stderr
    assert not bad.exists()
