"""May-transitions (edges that are not urgent, SpaceEx's default): the model flag, the
import and export, the simulator's policies, time horizons in invariants, and what
``check`` and ``verify`` make of them (fixture may_window written for the suite)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from hybrid import ModelBuilder
from hybrid.errors import OptionError
from hybrid.model_json import from_dict, to_dict
from hybrid.policies import parse_policy
from hybrid.simulation import simulate
from hybrid.spaceex import load, loads, to_spaceex_files
from verify.check import check as check_model
from verify.reachsets import verify_safety

DATA = Path(__file__).parent / "data" / "spaceex"
WINDOW = DATA / "may_window.xml"


def _two_windows(*, clock_bound: bool = True):
    """Mode a (x' = t' = 1, invariant t <= 5 or x <= 5): 'go' may fire for t in [1, 3],
    'late' for t >= 4."""
    b = ModelBuilder("windows")
    x, t = b.variable("x"), b.variable("t")
    b.mode("a", flow={x: 1, t: 1}, invariant=(t <= 5) if clock_bound else (x <= 5))
    b.mode("b", flow={x: -1, t: 1})
    b.edge("go", "a", "b", guard=(t >= 1) & (t <= 3), urgent=False)
    b.edge("late", "a", "b", guard=t >= 4, urgent=False)
    b.initial("a", {x: 0, t: 0})
    return b.build()


def _events(trace):
    return [(round(e.t, 9), e.edge) for e in trace.events]


# -- the model -------------------------------------------------------------------------------
def test_the_flag_is_part_of_the_model_its_json_and_its_equality():
    H = _two_windows()
    assert [e.urgent for e in H.edges] == [False, False] and len(H.may_edges) == 2
    data = to_dict(H)
    assert [e["urgent"] for e in data["edges"]] == [False, False]
    assert from_dict(json.loads(json.dumps(data))) == H
    urgent = from_dict({**data, "edges": [{**e, "urgent": True} for e in data["edges"]]})
    assert urgent != H and not urgent.may_edges
    with pytest.raises(Exception, match="urgent"):
        from_dict({**data, "edges": [{**data["edges"][0], "urgent": "no"}]})


def test_spacex_transitions_without_asap_import_as_may_and_export_back_the_same():
    H = load(WINDOW)
    assert [(e.id, e.urgent) for e in H.edges] == [("off", False), ("on", False)]
    files = to_spaceex_files(H)
    assert "asap" not in files.xml
    assert loads(files.xml, cfg=files.cfg, source="again.xml") == H
    U = load(WINDOW, may="urgent")
    assert not U.may_edges and 'asap="true"' in to_spaceex_files(U).xml


# -- the policies ----------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ["exact", "numeric"])
def test_urgent_and_latest_policies_take_the_first_and_the_last_instant(engine):
    H = _two_windows()
    first = simulate(H, t_end=10, policy="urgent", engine=engine)
    assert _events(first) == [(1.0, "go")]
    assert (first.policy, first.choices) == ("urgent", 1)
    last = simulate(H, t_end=10, policy="latest", engine=engine)
    # the invariant t <= 5 ends mode a: 'late' is enabled there, 'go' closed at t = 3
    assert _events(last) == [(5.0, "late")] and last.choices == 1
    assert last.to_json()["policy"] == "latest" and last.to_json()["choices"] == 1


def test_latest_passes_a_window_that_closes_and_is_then_blocked():
    b = ModelBuilder("closing")
    x = b.variable("x")
    b.mode("a", flow={x: 1}, invariant=x <= 5)
    b.mode("b", flow={x: 0})
    b.edge("go", "a", "b", guard=(x >= 1) & (x <= 3), urgent=False)
    b.initial("a", {x: 0})
    H = b.build()
    assert _events(simulate(H, t_end=10, policy="urgent")) == [(1.0, "go")]
    late = simulate(H, t_end=10, policy="latest")
    assert late.status == "blocked" and late.t_end == pytest.approx(5.0) and not late.events


def test_random_policy_instants_lie_in_the_guard_windows_and_repeat_with_the_seed():
    H = _two_windows()
    times = {"go": [], "late": []}
    for seed in range(60):
        tr = simulate(H, t_end=10, policy=f"random:{seed}")
        assert tr.status == "t_end" and len(tr.events) == 1
        e = tr.events[0]
        times[e.edge].append(e.t)
        assert _events(simulate(H, t_end=10, policy=f"random:{seed}")) == _events(tr)
    assert all(1.0 <= t <= 3.0 for t in times["go"])
    assert all(4.0 <= t <= 5.0 for t in times["late"])
    # a uniform instant in [1, 5]: about half of the runs take 'go', and they spread out
    assert 15 <= len(times["go"]) <= 45 and np.ptp(times["go"]) > 1.0


def test_tied_may_transitions_are_a_choice_not_a_defect():
    b = ModelBuilder("tie")
    x = b.variable("x")
    b.mode("a", flow={x: 1}, invariant=x <= 2)
    b.mode("left", flow={x: 0})
    b.mode("right", flow={x: 0})
    b.edge("l", "a", "left", guard=x >= 1, urgent=False)
    b.edge("r", "a", "right", guard=x >= 1, urgent=False)
    b.initial("a", {x: 0})
    H = b.build()
    tr = simulate(H, t_end=5)
    assert tr.status == "t_end" and _events(tr) == [(1.0, "l")]  # the first declared
    drawn = {simulate(H, t_end=5, policy=f"random:{s}").events[0].edge for s in range(20)}
    assert drawn == {"l", "r"}
    overlap = [f for f in check_model(H).findings if f.kind == "overlap"]
    assert [f.severity for f in overlap] == ["info"] and "may-transitions" in overlap[0].message
    w = overlap[0].witness.state
    assert 1 <= w["x"] <= 2  # both guards hold there, inside the invariant


def test_a_bad_policy_is_one_line_and_exit_2():
    with pytest.raises(OptionError, match="latest"):
        parse_policy("soon")
    proc = subprocess.run([sys.executable, "-m", "reports.cli", "simulate", str(WINDOW),
                           "--policy", "random:x"], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "--policy" in proc.stderr


# -- time horizons in invariants -------------------------------------------------------------
def test_a_run_that_reaches_the_invariants_time_horizon_ends_at_t_end():
    H = load(WINDOW)
    tr = simulate(H, t_end=30, policy="latest")
    assert tr.status == "t_end" and tr.t_end == pytest.approx(20.0)
    assert "time horizon t <= 20" in tr.message
    # heat to the invariant's end x = 10, cool to x = 0, heat until the horizon
    assert _events(tr) == [(5.0, "off"), (15.0, "on")]
    assert tr.final["x"] == pytest.approx(5.0)


def test_check_reports_the_horizon_not_a_blocked_mode():
    H = load(WINDOW)
    report = check_model(H)
    kinds = [(f.kind, f.severity, f.mode) for f in report.findings]
    assert ("horizon", "info", "heat") in kinds and ("horizon", "info", "cool") in kinds
    assert not [f for f in report.findings if f.severity == "error"]
    x, t = sp.symbols("x t", real=True)
    for f in report.findings:
        w = {x: sp.nsimplify(f.witness.state["x"]), t: sp.nsimplify(f.witness.state["t"])}
        inv = H.mode(f.mode).invariant.xreplace({sp.Symbol("Tmax", real=True): 20})
        assert w[t] == 20 and bool(inv.xreplace(w))  # at the horizon, inside the invariant
    # the same model with an exit no edge covers before the horizon is still an error
    b = ModelBuilder("stuck")
    y, c = b.variable("y"), b.variable("c")
    b.mode("m", flow={y: 2, c: 1}, invariant=(y <= 3) & (c <= 20))
    b.initial("m", {y: 0, c: 0})
    stuck = check_model(b.build())
    blocked = [f for f in stuck.findings if f.kind == "blocked"]
    assert blocked and blocked[0].witness.state["y"] == 3 and blocked[0].witness.state["c"] < 20


# -- verify: SpaceEx's reading by default, and the proof holds for the policies' runs ---------
def test_verify_reads_may_transitions_as_spaceex_does_and_random_runs_stay_inside():
    H = load(WINDOW)
    result = verify_safety(H)
    assert result.semantics == "may" and result.verdict == "safe"
    bounds = result.bounds()
    rng_runs = [simulate(H, t_end=20, policy=f"random:{s}") for s in range(200)]
    rng_runs += [simulate(H, t_end=20, policy=p) for p in ("urgent", "latest")]
    tol = 1e-9
    for tr in rng_runs:
        assert tr.status == "t_end"
        for name in ("x", "t"):
            lo, hi = bounds[name]
            values = tr.variable(name)
            assert values.min() >= lo - tol and values.max() <= hi + tol


# -- --cfg on the commands that run worker processes ------------------------------------------
def test_sweep_and_crosscheck_take_the_cfg_into_their_workers(tmp_path):
    import pickle
    other = tmp_path / "other.cfg"
    other.write_text('system = "system"\ninitially = "loc(h)==heat & x == 2 & t == 0"\n')
    H = load(WINDOW, cfg=other)
    assert pickle.loads(pickle.dumps(H)) == H   # what the workers receive
    out = tmp_path / "runs.jsonl"
    proc = subprocess.run([sys.executable, "-m", "reports.cli", "sweep", str(WINDOW),
                           "--cfg", str(other), "--grid", "Tmax=10:20:2", "--workers", "2",
                           "--t-end", "40", "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    from hybrid.sweeps import read_results
    runs = sorted(read_results(out), key=lambda r: r["index"])
    assert [r["initial"]["x"] for r in runs] == [2.0, 2.0]
    # heat from x = 2 to 8 (t = 6), then cool: the horizon t <= 10 ends the first run
    assert runs[0]["events"][0]["t"] == 6.0 and runs[0]["t_end"] == 10.0
    proc = subprocess.run([sys.executable, "-m", "reports.cli", "crosscheck", str(WINDOW),
                           "--cfg", str(other), "--grid", "Tmax=10:20:2", "--workers", "2",
                           "--json"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    sequences = json.loads(proc.stdout)["simulated_sequences"]
    assert sequences[0]["modes"] == ["heat", "cool"]


def test_the_urgent_and_the_may_reading_of_one_file_compile_apart():
    from hybrid.compiled import clear_compiled
    clear_compiled()
    H, U = load(WINDOW), load(WINDOW, may="urgent")
    latest_urgent = simulate(U, t_end=30, policy="latest")   # urgent edges: no choice
    latest_may = simulate(H, t_end=30, policy="latest")      # compiled after U
    assert _events(latest_may)[0] == (5.0, "off")
    assert _events(latest_urgent)[0] == (3.0, "off") and latest_urgent.policy == ""
    assert _events(simulate(H, t_end=30, policy="latest")) == _events(latest_may)


def test_reach_says_it_reads_may_transitions_as_urgent():
    from verify.reach import reach
    result = reach(load(WINDOW), targets=["cool"], depth=3)
    assert result.approximations[0].startswith("may-transitions (off, on) are read as urgent")
    assert "not about runs that wait" in result.approximations[0]
    plain = reach(_two_windows(), targets=["b"], depth=2)
    assert plain.approximations[0].startswith("may-transitions (go, late)")
    from hybrid.registry import load_model
    assert not reach(load_model("thermostat"), depth=2).approximations[0].startswith("may")
