"""reach(): counts, verdicts, witnesses the simulator follows, the JSON contract, the CLI."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from hybrid import load_model, simulate
from hybrid.errors import ModelError, OptionError
from verify.paths import split_self_loops
from verify.reach import ReachResult, parse_free, reach, witness_points

HYBRID = [sys.executable, "-m", "reports.cli"]
REPO = Path(__file__).resolve().parents[1]
SECT_41 = ("g1", "g2", "g11", "g25", "g34", "g38", "g40", "g43s", "g47u", "g48")
SECT_41_EDGES = ("g1", "g2", "g11", "g25", "g34", "g38", "g40", "g43", "g43", "g43", "g43",
                 "g43s", "g47u", "g48")


@pytest.fixture(scope="module")
def synchronizer_reach() -> ReachResult:
    # proof depth 2: the depth-3 queries of this model only time out (see docs)
    return reach(load_model("amt_synchronizer"), proof_depth=2)


def test_water_tank_has_one_sequence_and_its_witness_has_the_analytic_times():
    r = reach(load_model("water_tank"), depth=3, targets=("fill1",))
    assert r.counts == {"graph": 1, "feasible": 1, "infeasible": 0, "unknown": 0}
    (s,) = r.sequences
    assert [float(j.t) for j in s.witness.jumps] == pytest.approx([2.0, 5.0], abs=1e-8)


@pytest.mark.slow
def test_sect_41_sequence_is_feasible_and_its_witness_replays(synchronizer_reach):
    r = synchronizer_reach
    s = r.sequence(SECT_41)
    assert s.status == "feasible"
    assert s.modes == ("S1", "S2", "S3", "S5", "S7", "S9", "S11", "S13", "slide_upper",
                       "S14", "S15")
    w = s.witness
    assert w.edges == SECT_41_EDGES
    H = load_model("amt_synchronizer")
    trace = simulate(H, initial={k: float(v) for k, v in w.initial.items()},
                     mode=w.initial_mode)
    assert tuple(e.edge for e in trace.events) == SECT_41_EDGES
    assert [e.t for e in trace.events] == pytest.approx([float(j.t) for j in w.jumps],
                                                        abs=1e-7)


@pytest.mark.slow
def test_synchronizer_counts_add_up_and_the_wrong_ring_direction_is_refuted(synchronizer_reach):
    c = synchronizer_reach.counts
    assert c["graph"] == 35247 == c["feasible"] + c["infeasible"] + c["unknown"]   # D19 retreats
    assert synchronizer_reach.refuted() == [("g1", "g3"), ("g1", "g4")]
    assert synchronizer_reach.verdict(("g1", "g3", "g20"))[:2] == ("infeasible", 2)
    infeasible = [s for s in synchronizer_reach.sequences if s.status == "infeasible"]
    assert len(infeasible) == c["infeasible"] and all(s.edge in ("g3", "g4")
                                                      for s in infeasible)


@pytest.mark.slow
def test_free_parameters_give_witnesses_inside_the_interval():
    H = load_model("amt_synchronizer")
    free = parse_free(H, ["dtheta0=-pi/N:pi/N", "Fs=100:300"])
    r = reach(H, free=free, proof_depth=0, witness_grid=3, depth=10, loops=0)
    feasible = [s for s in r.sequences if s.status == "feasible"]
    # the runs that go back behind the ring (Fs >= 140 N) take more than 10 transitions
    assert len(feasible) >= 2
    for s in feasible:
        p = s.witness.parameters
        assert -free[0].high <= p["dtheta0"] <= free[0].high and 100 <= p["Fs"] <= 300
        trace = simulate(H, parameters={k: float(v) for k, v in p.items()})
        assert split_self_loops(H.graph, [e.edge for e in trace.events])[0] == s.edges


def test_witness_points_are_the_defaults_then_a_grid():
    H = load_model("amt_synchronizer")
    free = parse_free(H, ["Fs=100:300"])
    assert witness_points(H, free, grid=3) == [{"Fs": 100.0}, {"Fs": 200.0}, {"Fs": 300.0}]


def test_bad_free_texts_name_the_problem():
    H = load_model("amt_synchronizer")
    with pytest.raises(OptionError, match="expected NAME=LO:HI"):
        parse_free(H, ["Fs=100"])
    with pytest.raises(OptionError, match="lower bound 300 above upper bound 100"):
        parse_free(H, ["Fs=300:100"])
    with pytest.raises(ModelError, match="unknown parameter 'Q'"):
        parse_free(H, ["Q=1:2"])
    with pytest.raises(OptionError, match="depth must be an integer"):
        reach(H, depth=-1)


def test_json_has_the_contract_keys_and_is_deterministic():
    a = reach(load_model("water_tank"), depth=3, targets=("fill1",)).to_dict()
    b = reach(load_model("water_tank"), depth=3, targets=("fill1",)).to_dict()
    assert a == b
    seq = a["sequences"][0]
    assert {"modes", "edges", "status", "witness"} <= set(seq)
    assert set(a["counts"]) == {"graph", "feasible", "infeasible", "unknown"}
    assert seq["witness"]["dwell_times"] == pytest.approx([2.0, 3.0], abs=1e-8)


def test_cli_reach_prints_json_and_refuses_bad_input_with_exit_2():
    out = subprocess.run(HYBRID + ["reach", "water_tank", "--json", "--depth", "3",
                                   "--target", "fill1"], capture_output=True, text=True,
                         cwd=REPO)
    assert out.returncode == 0
    data = json.loads(out.stdout)
    assert data["counts"]["graph"] >= 1 and data["settings"]["targets"] == ["fill1"]
    none = subprocess.run(HYBRID + ["reach", "water_tank", "--json", "--depth", "2"],
                          capture_output=True, text=True, cwd=REPO)
    assert none.returncode == 2 and none.stdout == ""  # no terminal mode: said, not 0 paths
    assert "has no terminal mode" in none.stderr and "--target MODE" in none.stderr
    bad = subprocess.run(HYBRID + ["reach", "amt_synchronizer", "--free", "Fs=1"],
                         capture_output=True, text=True, cwd=REPO)
    assert bad.returncode == 2 and "expected NAME=LO:HI" in bad.stderr
    assert "Traceback" not in bad.stderr and len(bad.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_reach_of_the_printed_synchronizer_treats_its_tan_theta_guards_as_unknown():
    """Regression: tan(theta_gr) in the printed guards made the witness scan raise."""
    from hybrid.registry import load_model
    from verify.reach import reach
    result = reach(load_model("amt_synchronizer:as_published")).to_dict()
    counts = result["counts"]
    assert counts["graph"] == counts["feasible"] + counts["infeasible"] + counts["unknown"]
    assert counts["unknown"] > 0
