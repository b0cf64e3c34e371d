"""Nondeterministic resets (``Edge.choose``) in the analyses: check, reach, verify, crosscheck.

A jump that sets a variable to any value of an interval has many successors; each
analysis must range over all of them (a defect for one value is a defect, a proof holds
for every value), while the simulator runs one of them (the middle, or a drawn value).
"""
from __future__ import annotations

import pytest
import sympy as sp

from hybrid.builder import ModelBuilder
from hybrid.simulation import simulate
from reports.cli import main
from verify.check import check
from verify.crosscheck import crosscheck
from verify.reach import reach
from verify.reachsets import parse_forbidden, verify_safety

from test_reachsets import RUNS, assert_inside, random_points

HALF = sp.Rational(1, 2)


def _landing(high, limit):
    """``a`` counts x up to 2, then jumps to ``b`` with x anywhere in [0, high]; ``b``
    allows x <= limit."""
    b = ModelBuilder("landing")
    x, n = b.variable("x"), b.variable("n")
    b.mode("a", flow={x: 1, n: 0}, invariant=x <= 2)
    b.mode("b", flow={x: 0, n: 0}, invariant=x <= limit, terminal=True)
    b.edge("go", "a", "b", guard=x >= 2, choose={x: (0, high)}, reset={n: n + 1})
    b.initial("a", {x: 0, n: 0})
    return b.build()


def test_check_finds_the_value_of_a_choice_that_lands_outside_the_target():
    H = _landing(3, sp.Rational(5, 2))
    found = [f for f in check(H, timeout=5.0).findings if f.check == "resets"]
    assert [(f.kind, f.edges) for f in found] == [("reset-outside-invariant", ("go",))]
    w = found[0].witness
    x, n = (H.variable(k).symbol for k in ("x", "n"))
    pre = {x: w.state["x"], n: w.state["n"]}
    # the witness: the edge is taken there, the value is one the jump may pick, and the
    # post-state it gives violates the target's invariant
    assert H.mode("a").invariant.xreplace(pre) and H.edge("go").guard.xreplace(pre)
    assert 0 <= w.post["x"] <= 3 and w.post["n"] == w.state["n"] + 1
    assert not H.mode("b").invariant.xreplace({x: w.post["x"], n: w.post["n"]})


def test_check_proves_a_choice_that_always_lands_inside():
    H = _landing(2, sp.Rational(5, 2))
    assert not [f for f in check(H, timeout=5.0).findings if f.check == "resets"]


def _near(low, high):
    """x counts to 4; the jump to ``b`` picks y in [low, high] (expressions of x)."""
    b = ModelBuilder("near")
    x, y = b.variable("x"), b.variable("y")
    b.mode("a", flow={x: 1, y: 0}, invariant=x <= 4)
    b.mode("b", flow={x: 0, y: 0}, invariant=y <= sp.Rational(9, 2), terminal=True)
    b.edge("go", "a", "b", guard=x >= 4, choose={y: (low(x), high(x))})
    b.initial("a", {x: 0, y: 0})
    return b.build()


def test_bounds_of_the_state_before_the_jump_in_check_and_simulation():
    H = _near(lambda x: x - 1, lambda x: x + 1)
    found = [f for f in check(H, timeout=5.0).findings if f.check == "resets"]
    w = found[0].witness
    assert [f.kind for f in found] == ["reset-outside-invariant"]
    assert w.state["x"] - 1 <= w.post["y"] <= w.state["x"] + 1 and w.post["y"] > 4.5
    assert simulate(H, t_end=5.0).events[0].post["y"] == 4.0   # the middle of [3, 5]
    # an interval that is empty where the jump happens: the run stops, saying so
    tr = simulate(_near(lambda x: x + 1, lambda x: x - 1), t_end=5.0)
    assert tr.status == "error" and "empty interval" in tr.message
    assert "no successor" in tr.message


def _instant_loop(low, high, guard):
    """A self-loop of mode ``a`` (no time passes: ``x`` frozen) choosing x in [low, high]."""
    b = ModelBuilder("instant_loop")
    x = b.variable("x")
    b.mode("a", flow={x: 0}, invariant=(x > 0) & (x <= 1))
    b.edge("e", "a", "a", guard=guard(x), choose={x: (low(x), high(x))})
    b.initial("a", {x: 1})
    return b.build()


def test_a_cycle_whose_next_round_may_choose_again_is_never_called_finite():
    """x := any value in [x/4, x/2] while x > 0: it fires forever at t = 0 (the simulator
    stops it as zeno); with the choices held fixed the check cannot show "not forever",
    so it says it could not decide (before: an info finding "instant-chain", not forever)."""
    H = _instant_loop(lambda x: x / 4, lambda x: x / 2, lambda x: x > 0)
    found = [f for f in check(H, timeout=5.0).findings if f.check == "zeno"]
    assert [(f.kind, f.severity) for f in found] == [("unknown", "warning")]
    assert "choose other values in the next round" in found[0].message
    w = found[0].witness
    assert w.state["x"] / 4 <= w.post["x"] <= w.state["x"] / 2   # the witness's choice
    tr = simulate(H, t_end=1.0)
    assert tr.status == "zeno" and tr.events[-1].t == 0.0


def test_choice_bounds_of_the_state_hold_at_each_edge_s_own_pre_state():
    """e1 adds 10 to x, then e2 picks y in [x - 1, x] with the x after e1: the cycle fires
    at once forever. With the bounds at the cycle's first state (x before e1) the question
    was contradictory and no finding came out."""
    b = ModelBuilder("two_edges")
    x, y = b.variable("x"), b.variable("y")
    b.mode("a", flow={x: 0, y: 0})
    b.mode("b", flow={x: 0, y: 0})
    b.edge("e1", "a", "b", guard=x >= 0, reset={x: x + 10})
    b.edge("e2", "b", "a", guard=x >= 0, choose={y: (x - 1, x)})
    b.initial("a", {x: 0, y: 0})
    H = b.build()
    found = [f for f in check(H, timeout=5.0).findings if f.check == "zeno"]
    assert [f.kind for f in found] == ["unknown"]
    assert simulate(H, t_end=1.0).status == "zeno"


def _two_steps(state_bounds=False):
    """``a`` -> ``b`` picks x in [0, 1] (or [t - 1, t] at t = 1); from ``b`` (x frozen)
    ``low`` needs x <= 1, ``high`` needs x >= 5: no value the jump may pick fires it."""
    b = ModelBuilder("two_steps")
    x, t = b.variable("x"), b.variable("t")
    b.mode("a", flow={x: 0, t: 1}, invariant=t <= 1)
    b.mode("b", flow={x: 0, t: 1}, invariant=t <= 2)
    b.mode("low", flow={x: 0, t: 0}, terminal=True)
    b.mode("high", flow={x: 0, t: 0}, terminal=True)
    b.edge("go", "a", "b", guard=t >= 1, choose={x: (t - 1, t) if state_bounds else (0, 1)})
    b.edge("to_low", "b", "low", guard=(t >= 2) & (x <= 1))
    b.edge("to_high", "b", "high", guard=(t >= 2) & (x >= 5))
    b.initial("a", {x: 7, t: 0})
    return b.build()


@pytest.mark.parametrize("state_bounds", [False, True])
def test_reach_refutes_a_sequence_no_choice_allows_and_witnesses_the_others(state_bounds):
    R = reach(_two_steps(state_bounds), timeout=5.0)
    status = {q.edges: q.status for q in R.sequences}
    assert status == {("go", "to_low"): "feasible", ("go", "to_high"): "infeasible"}
    # the witness run takes the middle of the interval, as the simulator does (canonical,
    # whatever value z3 would pick); x starts at 7: without the choice, to_high would fire
    go = R.sequence(("go", "to_low")).witness.jumps[0]
    assert go.post["x"] == (go.pre["t"] - HALF if state_bounds else HALF)
    assert any("nondeterministic resets (go)" in a for a in R.approximations)


def _restarts(low=0, high=1):
    """A timer restarted anywhere in [low, high] when it reaches 2, and a decaying y that
    each restart raises by 1: with [0, 1], y stays below 1 / (1 - exp(-1)) ~ 1.582 (plus
    its decayed start)."""
    b = ModelBuilder("restarts")
    x, y = b.variable("x"), b.variable("y")
    b.mode("run", flow={x: 1, y: -y}, invariant=x <= 2)
    b.edge("restart", "run", "run", guard=x >= 2, choose={x: (low, high)}, reset={y: y + 1})
    b.initial("run", {x: 0, y: 0})
    return b.build()


INIT = {"x": (0.0, 0.5), "y": (0.0, 0.5)}


@pytest.mark.parametrize("bounds, y_max", [((0, 1), (1.55, 1.7)),
                                           # bounds of the state before the jump: x in
                                           # [0, y / 2], y before the reset (below 0.4
                                           # after a dwell of 1.6 s or more): y below
                                           # 1 / (1 - exp(-1.6)) ~ 1.25
                                           ("state", (1.1, 1.3))])
def test_verify_proves_safety_over_every_choice_and_random_choices_stay_inside(bounds,
                                                                               y_max):
    if bounds == "state":
        bounds = (0, sp.Symbol("y", real=True) / 2)
    H = _restarts(*bounds)
    result = verify_safety(H, init=INIT, horizon=10.0,
                           forbidden=parse_forbidden("y >= 2", H.names, ["run"]))
    assert result.verdict == "safe" and result.methods == ("affine",)
    assert y_max[0] < result.bounds()["y"][1] < y_max[1]
    traces = [simulate(H, initial=p, mode="run", t_end=10.0, max_events=400,
                       policy=f"random:{k}")
              for k, p in enumerate(random_points(result.starts[0], RUNS))]
    assert min(len(tr.events) for tr in traces) >= 4
    assert len({tr.events[0].post["x"] for tr in traces}) == RUNS   # the values differ
    assert_inside(result.pipe, traces)


def test_verify_replays_a_counterexample_through_the_middle_choice():
    H = _restarts()
    result = verify_safety(H, init=INIT, horizon=10.0,
                           forbidden=parse_forbidden("y >= 1.1", H.names, ["run"]))
    assert result.verdict == "unsafe"
    cex = result.counterexample
    assert cex["hit"]["state"]["y"] >= 1.1 and sorted(cex["replays"]) == ["exact", "numeric"]
    trace = simulate(H, initial=cex["initial"], mode="run", t_end=cex["hit"]["t"] + 1e-6)
    assert trace.events[0].post["x"] == 0.5   # the middle of [0, 1]
    assert max(ev.post["y"] for ev in trace.events) >= 1.1


def test_crosscheck_runs_and_says_why_validated_runs_are_skipped():
    b = ModelBuilder("landing_rate")
    x, k = b.variable("x"), b.parameter("k", 1.0)
    b.mode("a", flow={x: k}, invariant=x <= 2)
    b.mode("b", flow={x: 0}, terminal=True)
    b.edge("go", "a", "b", guard=x >= 2, choose={x: (0, HALF)})
    b.initial("a", {x: 0})
    result = crosscheck(b.build(), grid=["k=1:2:3"], t_end=5.0, prove=True)
    assert result.ok and "nondeterministic reset" in result.settings["prove_skipped"]


def test_check_and_verify_commands_take_the_spaceex_fixture(capsys):
    model = "tests/data/spaceex/havoc_reset.xml"
    assert main(["check", model]) == 0
    assert main(["verify", model, "--forbidden", "x >= 2.5", "--horizon", "10"]) == 0
    out = capsys.readouterr().out
    assert "SAFE" in out and "n          [" in out
