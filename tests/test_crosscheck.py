"""Cross-validation: passes on the models, fails on a deliberately broken copy."""
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from hybrid import load_model
from hybrid.automaton import HybridAutomaton
from hybrid.grid import parse_grid
from hybrid.sweeps import sweep
from verify.crosscheck import crosscheck

HYBRID = [sys.executable, "-m", "reports.cli"]
REPO = Path(__file__).resolve().parents[1]
TANK = {"depth": 3, "targets": ("fill1",)}

BROKEN_TANK = '''
"""The water tank with a broken reset: switching to tank 2 empties tank 1 below zero."""
from models.water_tank import build as original
from hybrid.automaton import HybridAutomaton


def build(variant=None):
    H = original()
    x1 = H.names["x1"]
    edges = tuple(e.__class__(e.id, e.source, e.target, e.guard,
                              {x1: x1 - 2} if e.id == "to_tank2" else e.reset, e.priority,
                              e.description, e.impulse) for e in H.edges)
    return HybridAutomaton(name="broken_tank", variables=H.variables,
                           parameters=H.parameters, modes=H.modes, edges=edges,
                           initial_mode=H.initial_mode, initial=H.initial)
'''


def _broken_tank() -> HybridAutomaton:
    """The water tank with the reset of 'to_tank2' changed to x1 := x1 - 2."""
    H = load_model("water_tank")
    x1 = H.names["x1"]
    edges = tuple(replace(e, reset={x1: x1 - 2}) if e.id == "to_tank2" else e
                  for e in H.edges)
    return HybridAutomaton(name="broken_tank", variables=H.variables,
                           parameters=H.parameters, modes=H.modes, edges=edges,
                           initial_mode=H.initial_mode, initial=H.initial)


def test_water_tank_crosscheck_is_clean():
    r = crosscheck(load_model("water_tank"), grid=["w=0.6:0.7:3"], workers=1,
                   reach_options=TANK)
    assert r.ok and r.runs == 3 and r.engines_compared == 3
    assert r.coverage.percent()["edges"] == 100.0


def test_runs_given_are_used_instead_of_a_sweep_and_give_the_same_result(monkeypatch):
    H = _broken_tank()
    grid = ["w=0.6:0.7:3"]
    want = crosscheck(H, grid=grid, workers=1, reach_options=TANK).to_dict()
    G = parse_grid(H, grid)
    runs = [dict(r, point={**r["point"], "v1": H.parameter_values["v1"]})  # more names
            for r in sweep(H, G, workers=1).runs]
    import verify.crosscheck as module
    engines = []  # the engine of every sweep the cross-check runs
    monkeypatch.setattr(module, "sweep", lambda *a, **k: engines.append(k["engine"])
                        or sweep(*a, **k))
    got = crosscheck(H, grid=grid, workers=1, reach_options=TANK, runs=runs)
    assert got.to_dict() == want and not got.ok
    assert engines == ["numeric"]  # the comparison's runs only: the exact ones were given
    monkeypatch.undo()
    other = [dict(r, point={"w": 0.5}) for r in runs]  # not the grid's points: swept again
    assert crosscheck(H, grid=grid, workers=1, reach_options=TANK,
                      runs=other).to_dict() == want


def test_broken_reset_is_a_contradiction_of_the_jump_and_of_the_proof():
    r = crosscheck(_broken_tank(), grid=["w=0.6:0.7:2"], workers=1, reach_options=TANK)
    assert not r.ok
    kinds = {c["kind"] for c in r.contradictions}
    assert {"target_invariant", "infeasible_sequence"} <= kinds
    proof = next(c for c in r.contradictions if c["kind"] == "infeasible_sequence")
    assert proof["edges"][:2] == ["to_tank2", "to_tank1"] and proof["step"] == 2
    assert proof["point"] in ({"w": 0.6}, {"w": 0.7})
    jump = next(c for c in r.contradictions if c["kind"] == "target_invariant")
    w = jump["point"]["w"]   # tank 2 empties at t = 2; x1(2) = 1 + 2 (w - v1), then - 2
    assert jump["edge"] == "to_tank2" and jump["state"]["x1"] == pytest.approx(2 * w - 2)


@pytest.fixture(scope="module")
def synchronizer_check():
    H = load_model("amt_synchronizer")
    return crosscheck(H, grid=["dtheta0=-pi/N:pi/N:4", "Fs=100:300:2"],
                      reach_options={"proof_depth": 2, "witness_grid": 2})


@pytest.mark.slow
def test_synchronizer_small_grid_has_no_contradiction_and_engines_agree(synchronizer_check):
    r = synchronizer_check
    assert r.ok and r.runs == 8 and r.engines_compared == 8
    assert not r.contradictions and not r.engine_disagreements
    assert sum(s["runs"] for s in r.simulated_sequences) == 8
    # every simulated sequence within the enumeration's 12 transitions is proved feasible; at
    # 300 N the sleeve goes back behind the ring once (D19) and its 13 transitions are
    # beyond the enumeration: unknown, never infeasible
    for s in r.simulated_sequences:
        short = len(s["edges"]) <= 12
        assert s["status"] == ("feasible" if short else "unknown"), s
        assert short or "back_S7" in s["edges"]
    assert not r.feasible_not_simulated and len(r.confirmed_witnesses) >= 2


@pytest.mark.slow
def test_synchronizer_coverage_explains_every_edge_no_run_fired(synchronizer_check):
    cov = synchronizer_check.coverage
    H = load_model("amt_synchronizer")
    assert set(cov.edges) == {e.id for e in H.edges}
    assert set(cov.unexercised) == set(cov.explanations)
    # g3 (cone contact with the sleeve faster) is refuted on the first approach, but after a
    # retreat (D19) the sleeve meets the ring again with the gear braked: not refuted there
    assert cov.explanations["g3"]["kind"] == "undecided"
    assert all(x["kind"] in ("witness", "unreachable", "dead", "undecided")
               for x in cov.explanations.values())
    retreats = sum(s["runs"] for s in synchronizer_check.simulated_sequences
                   if "back_S7" in s["edges"])
    assert retreats > 0 and cov.edges["g1"] == 8 + retreats and cov.edges["g48"] == 8


@pytest.mark.slow
def test_json_has_the_contract_keys(synchronizer_check):
    d = synchronizer_check.to_dict()
    assert {"runs", "contradictions", "engine_disagreements", "simulated_sequences",
            "feasible_not_simulated", "coverage"} <= set(d)
    json.dumps(d, allow_nan=False)


def test_cli_crosscheck_exits_1_on_the_broken_copy(tmp_path):
    path = tmp_path / "broken_tank.py"
    path.write_text(BROKEN_TANK)
    out = subprocess.run(HYBRID + ["crosscheck", str(path), "--grid", "w=0.6:0.7:2",
                                   "--workers", "1", "--depth", "3", "--json"],
                         capture_output=True, text=True, cwd=REPO)
    assert out.returncode == 1, out.stderr
    assert json.loads(out.stdout)["contradictions"]
    good = subprocess.run(HYBRID + ["crosscheck", "water_tank", "--grid", "w=0.6:0.7:2",
                                    "--workers", "1"], capture_output=True, text=True,
                          cwd=REPO)
    assert good.returncode == 0 and "ok" in good.stdout.splitlines()[0]
    bad = subprocess.run(HYBRID + ["crosscheck", "water_tank"], capture_output=True,
                         text=True, cwd=REPO)
    assert bad.returncode == 2 and "declares no analysis" in bad.stderr
