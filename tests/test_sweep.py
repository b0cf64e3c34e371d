"""Grids, sweeps, resume, executors (process pool, Dask LocalCluster), engine agreement."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hybrid.errors import ModelError, OptionError, ParseError
from hybrid.grid import apply_assignments, parse_axis, parse_grid
from hybrid.registry import load_model
from hybrid.sweeps import SweepResult, dask_executor, read_results, sweep

HYBRID = [sys.executable, "-m", "reports.cli"]
REPO = Path(__file__).resolve().parents[1]


# -- grids ------------------------------------------------------------------------------
def test_grid_bounds_are_expressions_of_the_overridden_parameters():
    H = load_model("bouncing_ball")
    values = apply_assignments(H, ["g=2", "h0=3*g"])
    assert values["g"] == 2 and values["h0"] == 6
    axis = parse_axis(H, "h0=-g/2:g:5", values)
    assert axis.values == (-1.0, -0.25, 0.5, 1.25, 2.0)
    assert parse_axis(H, "e=0.5:0.9:1", values).values == (0.5,)


def test_grid_points_enumerate_the_product_first_axis_slowest():
    H = load_model("bouncing_ball")
    grid = parse_grid(H, ["h0=1:2:2", "e=0.1:0.3:3"])
    points = list(grid)
    assert len(grid) == 6 and points == [grid.point(i) for i in range(6)]
    assert points[:4] == [{"h0": 1.0, "e": 0.1}, {"h0": 1.0, "e": 0.2},
                          {"h0": 1.0, "e": 0.3}, {"h0": 2.0, "e": 0.1}]


def test_grid_errors_name_the_problem():
    H = load_model("bouncing_ball")
    with pytest.raises(ModelError, match=r"known: g, e, h0, v0"):
        parse_grid(H, ["gravity=1:2:3"])
    with pytest.raises(ModelError, match=r"known: g, e, h0, v0"):
        apply_assignments(H, ["k=1"])
    with pytest.raises(ParseError, match="undefined symbol 'h'"):
        parse_grid(H, ["h0=1:h:3"])
    with pytest.raises(OptionError, match="COUNT"):
        parse_grid(H, ["h0=1:2:x"])
    with pytest.raises(OptionError, match="COUNT must be at least 1"):
        parse_grid(H, ["h0=1:2:0"])
    with pytest.raises(OptionError, match="two grid axes"):
        parse_grid(H, ["h0=1:2:2", "h0=3:4:2"])
    with pytest.raises(OptionError, match=r"--set 'h0=1/v0': .* not a finite real number"):
        apply_assignments(H, ["h0=1/v0"])
    with pytest.raises(ModelError, match="real"):
        apply_assignments(H, ["h0=sqrt(-1)"])


# -- engines agree ----------------------------------------------------------------------
def by_index(result: SweepResult):
    return {r["index"]: r for r in result.runs}


def assert_engines_agree(H, grid, **options):
    exact = by_index(sweep(H, grid, engine="exact", workers=1, **options))
    numeric = by_index(sweep(H, grid, engine="numeric", workers=1, **options))
    assert len(exact) == len(numeric) == len(grid)
    for i, a in exact.items():
        b = numeric[i]
        assert a["status"] == b["status"], a["point"]
        assert a["modes"] == b["modes"], a["point"]
        assert [e["edge"] for e in a["events"]] == [e["edge"] for e in b["events"]]
        for ea, eb in zip(a["events"], b["events"]):
            assert abs(ea["t"] - eb["t"]) <= 1e-9, (a["point"], ea, eb)
        assert abs(a["t_end"] - b["t_end"]) <= 1e-9
    return exact


def test_water_tank_engines_agree_over_200_initial_conditions():
    H = load_model("water_tank")
    runs = assert_engines_agree(H, parse_grid(H, ["x10=0.1:2:20", "x20=0.1:2:10"]))
    for r in runs.values():  # and both match the analytic Zeno time
        p = r["parameters"]
        assert r["status"] == "zeno"
        assert r["t_end"] == pytest.approx((p["x10"] + p["x20"]) / 0.25, rel=1e-9)


def test_thermostat_engines_agree_over_200_initial_conditions():
    H = load_model("thermostat")
    runs = assert_engines_agree(H, parse_grid(H, ["x0=18.5:21.5:200"]), t_end=15.0)
    assert min(len(r["events"]) for r in runs.values()) >= 6
    assert all(r["numeric_modes"] == ["off", "on"] for r in runs.values())


# -- streaming and resume ---------------------------------------------------------------
def test_sweep_streams_lines_with_index_point_and_trace(tmp_path):
    H = load_model("bouncing_ball")
    out = tmp_path / "s.jsonl"
    result = sweep(H, parse_grid(H, ["h0=1:4:4"]), base={"e": 0.5}, out=out, workers=1)
    header, *lines = out.read_text().splitlines()
    assert len(lines) == 4 and result.computed == 4 and result.resumed == 0
    settings = json.loads(header)["settings"]
    assert json.loads(header)["journal"] == "sweep" and settings["runs"] == 4
    assert settings["parameters"]["e"] == 0.5 and settings["engine"] == "exact"
    row = json.loads(lines[2])
    assert row["index"] == 2 and row["point"] == {"h0": 3.0}
    assert row["parameters"]["e"] == 0.5 and row["parameters"]["h0"] == 3.0
    for key in ("status", "t_end", "modes", "events", "metrics"):
        assert key in row
    assert result.statuses() == {"zeno": 4}


def test_resume_after_a_truncated_last_line_completes_every_run_once(tmp_path):
    H = load_model("bouncing_ball")
    grid = parse_grid(H, ["h0=1:10:30"])
    full = tmp_path / "full.jsonl"
    sweep(H, grid, out=full, workers=1)
    reference = sorted(full.read_text().splitlines())
    part = tmp_path / "part.jsonl"
    lines = full.read_text().splitlines(keepends=True)
    part.write_text("".join(lines[:12]) + lines[12][:40])  # the header, 11 runs, killed
    result = sweep(H, grid, out=part, resume=True, workers=1)
    assert result.resumed == 11 and result.computed == 19
    assert sorted(part.read_text().splitlines()) == reference
    again = sweep(H, grid, out=part, resume=True, workers=1)
    assert again.computed == 0 and len(again) == 30
    assert sorted(part.read_text().splitlines()) == reference


def test_resume_refuses_a_file_from_another_sweep(tmp_path):
    H = load_model("bouncing_ball")
    out = tmp_path / "s.jsonl"
    sweep(H, parse_grid(H, ["h0=1:10:5"]), out=out, workers=1)
    with pytest.raises(OptionError, match=r"written by another sweep \(points: "):
        sweep(H, parse_grid(H, ["h0=2:10:5"]), out=out, resume=True, workers=1)
    out.write_text('{"index": 0}\nnot json\n')
    with pytest.raises(OptionError, match="line 2 is not JSON"):
        read_results(out)


def test_sweep_options_are_checked_before_any_work(tmp_path):
    H = load_model("bouncing_ball")
    grid = parse_grid(H, ["h0=1:2:2"])
    with pytest.raises(OptionError, match="resume needs"):
        sweep(H, grid, resume=True)
    with pytest.raises(OptionError, match="engine"):
        sweep(H, grid, engine="euler")
    with pytest.raises(ModelError, match="known"):
        sweep(H, [{"nope": 1.0}], workers=1)
    with pytest.raises(OptionError, match="does not exist"):
        sweep(H, grid, out=tmp_path / "missing" / "s.jsonl")


def test_samples_instead_of_a_grid():
    H = load_model("bouncing_ball")
    result = sweep(H, [{"h0": 4.905, "e": 0.5}, {"h0": 4.905 * 4}], workers=1)
    assert result.runs[0]["events"][0]["t"] == pytest.approx(1.0, rel=1e-12)
    assert result.runs[1]["events"][0]["t"] == pytest.approx(2.0, rel=1e-12)


# -- executors --------------------------------------------------------------------------
def test_process_pool_gives_the_same_lines_as_one_process(tmp_path):
    H = load_model("bouncing_ball")
    grid = parse_grid(H, ["h0=1:10:40", "e=0.5:0.8:2"])
    one, pool = tmp_path / "one.jsonl", tmp_path / "pool.jsonl"
    sweep(H, grid, out=one, workers=1)
    sweep(H, grid, out=pool, workers=2, batch_size=7)
    assert sorted(one.read_text().splitlines()) == sorted(pool.read_text().splitlines())


def test_a_model_without_reference_that_cannot_be_pickled_is_refused_for_workers():
    from hybrid import ModelBuilder
    b = ModelBuilder("local_model")
    x = b.variable("x")
    b.mode("m", flow={x: 1})
    b.edge("e", "m", "m", guard=x >= 1, reset={x: 0})
    b.initial("m", {x: 0})
    b.metric("n", lambda trace: len(trace.events))
    H = b.build()
    with pytest.raises(OptionError, match="cannot be pickled"):
        sweep(H, [{}, {}], workers=2, t_end=2.5)
    assert [r["metrics"]["n"] for r in sweep(H, [{}, {}], workers=1, t_end=2.5).runs] == [2, 2]


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_lines(tmp_path):
    pytest.importorskip("distributed")
    H = load_model("bouncing_ball")
    grid = parse_grid(H, ["h0=1:10:60"])
    one, dask = tmp_path / "one.jsonl", tmp_path / "dask.jsonl"
    sweep(H, grid, out=one, workers=1)
    with dask_executor("local", workers=2) as executor:
        sweep("bouncing_ball", grid, out=dask, executor=executor, batch_size=8)
    assert sorted(one.read_text().splitlines()) == sorted(dask.read_text().splitlines())


# -- the acceptance test: SIGKILL, resume, Dask ---------------------------------------
def cli(*args, **kw):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([*HYBRID, *args], capture_output=True, text=True, env=env,
                          cwd=REPO, **kw)


SWEEP = ["sweep", "bouncing_ball", "--grid", "h0=1:10:500", "--engine", "numeric",
         "--no-progress"]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "\nState:\tZ" not in state  # a zombie has exited


def _children(pid: int) -> list[int]:
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _started_sweep(out: Path, *, workers: int, batch: int, ready=lambda proc: True):
    """The 500-run sweep started in the background, once its journal has a first line
    and ``ready(proc)`` holds (or 60 s have passed)."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen([*HYBRID, *SWEEP, "--out", str(out), "--workers", str(workers),
                             "--batch-size", str(batch)], env=env, cwd=REPO,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not out.exists() or out.stat().st_size == 0
                                           or not ready(proc)):
        time.sleep(0.05)
    return proc


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_worker_processes_end_when_the_sweep_is_killed(tmp_path):
    out = tmp_path / "killed.jsonl"
    proc = _started_sweep(out, workers=2, batch=5,  # and the pool's two workers
                          ready=lambda p: len(_children(p.pid)) >= 2)
    children = _children(proc.pid)
    assert len(children) >= 2 and proc.poll() is None  # the two workers (and helpers)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(map(_alive, children)):
        time.sleep(0.1)
    assert not any(map(_alive, children)), "worker processes outlived the killed sweep"


@pytest.mark.slow
def test_sweep_killed_with_sigkill_and_resumed_equals_an_uninterrupted_sweep(tmp_path):
    out = tmp_path / "killed.jsonl"
    proc = _started_sweep(out, workers=1, batch=10)
    time.sleep(2.0)
    assert proc.poll() is None, "the sweep finished before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed = out.read_text().splitlines()
    assert 1 < len(killed) < 1 + 500
    resumed = cli(*SWEEP, "--out", str(out), "--resume", "--workers", "2")
    assert resumed.returncode == 0, resumed.stderr
    assert "resumed" in resumed.stdout
    lines = out.read_text().splitlines()
    indices = [json.loads(line)["index"] for line in lines[1:]]
    assert sorted(indices) == list(range(500))  # every run exactly once

    H = load_model("bouncing_ball")
    whole = tmp_path / "whole.jsonl"
    sweep(H, parse_grid(H, ["h0=1:10:500"]), engine="numeric", out=whole, workers=2)
    assert sorted(lines) == sorted(whole.read_text().splitlines())

    dask = tmp_path / "dask.jsonl"
    on_dask = cli(*SWEEP, "--out", str(dask), "--dask", "local", "--workers", "2")
    assert on_dask.returncode == 0, on_dask.stderr
    assert sorted(dask.read_text().splitlines()) == sorted(lines)
