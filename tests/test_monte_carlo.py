"""Monte-Carlo sweeps: reproducible samples, metrics-only lines, constant-memory resume,
and the summary of the distributions."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from hybrid.errors import ModelError, OptionError
from hybrid.registry import load_model
from hybrid.sampling import parse_samples
from hybrid.summary import summarize, wilson_interval
from hybrid.sweeps import SAMPLE_CHECK_STRIDE, read_results, sweep

BALL = ["e=uniform:0.5:0.9", "h0=normal:5:0.5"]


def test_a_sample_depends_only_on_seed_and_index():
    H = load_model("bouncing_ball")
    a = parse_samples(H, BALL, runs=1000, seed=3)
    b = parse_samples(H, BALL, runs=10, seed=3)
    assert [a[i] for i in range(10)] == [b[i] for i in range(10)]
    assert a[0] != parse_samples(H, BALL, runs=1000, seed=4)[0]
    e = np.array([a[i]["e"] for i in range(1000)])
    h = np.array([a[i]["h0"] for i in range(1000)])
    assert 0.5 <= e.min() and e.max() < 0.9 and abs(e.mean() - 0.7) < 0.02
    assert abs(h.mean() - 5) < 0.1 and abs(h.std() - 0.5) < 0.05


def test_bounds_may_be_expressions_of_the_parameters():
    H = load_model("amt_synchronizer")
    s = parse_samples(H, ["dtheta0=uniform:-pi/N:pi/N"], runs=500, seed=0)
    pitch = math.pi / H.parameter("N").value
    assert all(-pitch <= s[i]["dtheta0"] < pitch for i in range(500))


@pytest.mark.parametrize("text, error", [
    ("e=uniform:0.9:0.5", OptionError), ("e=normal:1:0", OptionError),
    ("e=beta:1:2", OptionError), ("e=uniform:1", OptionError), ("nope=uniform:0:1", ModelError),
])
def test_bad_samples_are_refused(text, error):
    with pytest.raises(error):
        parse_samples(load_model("bouncing_ball"), [text], runs=10)


def test_metrics_only_lines_hold_the_point_status_and_metrics(tmp_path):
    H = load_model("bouncing_ball")
    out = tmp_path / "mc.jsonl"
    result = sweep(H, parse_samples(H, BALL, runs=50, seed=1), out=out, workers=1,
                   fields="metrics", keep=False, t_end=5.0)
    assert result.runs == () and result.computed == 50
    rows = read_results(out)
    assert set(rows[0]) == {"index", "point", "status", "message", "metrics"}
    full = sweep(H, parse_samples(H, BALL, runs=50, seed=1), workers=1, t_end=5.0)
    assert result.statuses() == full.statuses() and sum(full.statuses().values()) == 50
    by_index = {r["index"]: r for r in full.runs}
    assert all(r["metrics"] == by_index[r["index"]]["metrics"] and
               r["point"] == by_index[r["index"]]["point"] for r in rows)


def test_a_killed_monte_carlo_sweep_resumes_without_loss_or_double(tmp_path):
    H = load_model("bouncing_ball")
    samples = parse_samples(H, BALL, runs=300, seed=5)
    whole = tmp_path / "whole.jsonl"
    sweep(H, samples, out=whole, workers=1, fields="metrics", keep=False, t_end=5.0)
    cut = tmp_path / "cut.jsonl"
    data = whole.read_bytes()
    cut.write_bytes(data[:len(data) // 2 + 17])  # killed mid-line
    result = sweep(H, samples, out=cut, resume=True, workers=1, fields="metrics",
                   keep=False, t_end=5.0)
    assert 0 < result.resumed < 300 and result.resumed + result.computed == 300
    a = sorted(cut.read_text().splitlines()[1:])
    b = sorted(whole.read_text().splitlines()[1:])
    assert a == b
    # another seed is another sweep: refused, the file untouched
    before = cut.read_bytes()
    with pytest.raises(OptionError, match="written by another sweep"):
        sweep(H, parse_samples(H, BALL, runs=300, seed=6), out=cut, resume=True,
              workers=1, fields="metrics", keep=False, t_end=5.0)
    assert cut.read_bytes() == before
    # a line whose point is not the one drawn for its index (checked one index in 61)
    lines = whole.read_text().splitlines(keepends=True)
    k = next(n for n, line in enumerate(lines[1:], 1)
             if json.loads(line)["index"] == SAMPLE_CHECK_STRIDE)
    row = json.loads(lines[k])
    row["point"]["e"] += 1e-9
    lines[k] = json.dumps(row, separators=(",", ":")) + "\n"
    forged = tmp_path / "forged.jsonl"
    forged.write_text("".join(lines[:k + 1]))
    with pytest.raises(OptionError, match="does not belong to this sweep"):
        sweep(H, samples, out=forged, resume=True, workers=1, fields="metrics", keep=False,
              t_end=5.0)


def test_the_summary_matches_numbers_computed_from_the_lines(tmp_path):
    H = load_model("amt_synchronizer")
    out = tmp_path / "mc.jsonl"
    samples = parse_samples(H, ["dtheta0=uniform:-pi/N:pi/N", "Fs=normal:150:10"], runs=200,
                            seed=2)
    sweep(H, samples, out=out, workers=1, fields="metrics", keep=False, t_end=1.0)
    s = summarize(out, cases=["clutch_case"])
    rows = read_results(out)
    t = np.array([r["metrics"]["t_sum"] for r in rows])
    m = s.numeric["t_sum"]
    assert m.n == 200 and m.mean == pytest.approx(t.mean())
    assert m.std == pytest.approx(t.std(ddof=1))
    assert m.low < t.mean() < m.high and sum(m.counts) == 200
    assert m.quantiles["50%"] == pytest.approx(np.median(t))
    cases = s.cases["clutch_case"].values
    for value, (k, p, lo, hi) in cases.items():
        assert k == sum(str(r["metrics"]["clutch_case"]) == value for r in rows)
        assert lo <= p <= hi and (lo, hi) == wilson_interval(k, 200)
    assert sum(k for k, *_ in cases.values()) == 200


def test_the_wilson_interval_covers_the_true_proportion_about_95_percent():
    rng = np.random.default_rng(0)
    hits = 0
    for _ in range(2000):
        k = int(rng.binomial(200, 0.1))
        lo, hi = wilson_interval(k, 200)
        hits += lo <= 0.1 <= hi
    assert 0.93 <= hits / 2000 <= 0.97


def test_the_command_line_samples_and_summarises(tmp_path):
    out, plot = tmp_path / "mc.jsonl", tmp_path / "mc.svg"
    run = subprocess.run([sys.executable, "-m", "reports.cli", "sweep", "bouncing_ball",
                          "--sample", "e=uniform:0.5:0.9", "--runs", "40", "--seed", "1",
                          "--fields", "metrics", "--out", str(out), "--workers", "1",
                          "--t-end", "5"], capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    assert "40 runs (40 computed, 0 resumed)" in run.stdout
    run = subprocess.run([sys.executable, "-m", "reports.cli", "summary", str(out),
                          "--plot", str(plot), "--json"], capture_output=True, text=True,
                         check=False)
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    assert data["runs"] == 40 and data["numeric"]["impacts"]["n"] == 40
    assert plot.read_bytes().startswith(b"<?xml")
    bad = subprocess.run([sys.executable, "-m", "reports.cli", "sweep", "bouncing_ball",
                          "--sample", "e=uniform:0.5:0.9"], capture_output=True, text=True,
                         check=False)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "--runs" in bad.stderr


def test_a_grid_sweep_without_keeping_results_resumes_line_by_line(tmp_path):
    from hybrid.grid import parse_grid
    H = load_model("bouncing_ball")
    grid = parse_grid(H, ["h0=1:10:80"])
    whole, cut = tmp_path / "whole.jsonl", tmp_path / "cut.jsonl"
    kept = sweep(H, grid, out=whole, workers=1, t_end=5.0)
    data = whole.read_bytes()
    cut.write_bytes(data[:2 * len(data) // 3 + 5])
    result = sweep(H, grid, out=cut, resume=True, workers=1, keep=False, t_end=5.0)
    assert result.runs == () and result.resumed + result.computed == 80 == len(result)
    assert sorted(cut.read_text().splitlines()) == sorted(whole.read_text().splitlines())
    assert len(kept) == 80 and kept.runs[0]["index"] == 0


def test_samples_on_a_dask_cluster_give_the_same_lines(tmp_path):
    pytest.importorskip("distributed")
    from hybrid.sweeps import dask_executor
    H = load_model("bouncing_ball")
    samples = parse_samples(H, BALL, runs=60, seed=9)
    one, dask = tmp_path / "one.jsonl", tmp_path / "dask.jsonl"
    sweep(H, samples, out=one, workers=1, fields="metrics", keep=False, t_end=5.0)
    with dask_executor("local", workers=2) as executor:
        sweep("bouncing_ball", samples, out=dask, executor=executor, batch_size=8,
              fields="metrics", keep=False, t_end=5.0)
    assert sorted(one.read_text().splitlines()) == sorted(dask.read_text().splitlines())


@pytest.mark.parametrize("args, says", [
    (["sweep", "bouncing_ball", "--sample", "e=uniform:0.9:0.5", "--runs", "5"], "LO must"),
    (["sweep", "bouncing_ball", "--sample", "e=uniform:0.5:0.9", "--runs", "0"], "--runs"),
    (["sweep", "bouncing_ball", "--sample", "e=uniform:0.5:0.9", "--runs", "5", "--seed",
      "-1"], "--seed"),
    (["sweep", "bouncing_ball", "--sample", "e=uniform:0.5:0.9", "--grid", "e=1:2:3",
      "--runs", "3"], "not both"),
    (["sweep", "bouncing_ball", "--sample", "zz=uniform:0:1", "--runs", "3"], "'zz'"),
    (["sweep", "bouncing_ball", "--grid", "e=0.5:0.7:3", "--runs", "3"], "--runs"),
    (["summary", "garbage.jsonl"], "not JSON"),
    (["summary", "NOFILE.jsonl"], "NOFILE.jsonl"),
    (["summary", "."], "directory"),
])
def test_bad_monte_carlo_input_is_one_line_and_exit_2(args, says, tmp_path):
    (tmp_path / "garbage.jsonl").write_text("hello\n")
    run = subprocess.run([sys.executable, "-m", "reports.cli", *args], capture_output=True,
                         text=True, check=False, cwd=tmp_path)
    assert run.returncode == 2 and run.stderr.count("\n") == 1, run.stderr
    assert says in run.stderr and "Traceback" not in run.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["garbage.jsonl"]  # nothing written
