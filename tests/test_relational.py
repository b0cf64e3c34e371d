"""Zonotope jump sets (verify.reachsets.relational): the set operations keep every state
they must, and the flowpipes contain 1,000 simulated runs."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from hybrid.builder import ModelBuilder
from hybrid.registry import load_model
from verify.reachsets import parse_forbidden, verify_safety
from verify.reachsets.relational import hull, relational_flowpipe, tighten
from verify.reachsets.start import starts
from verify.reachsets.zonotope import Zonotope

from test_reachsets import RUNS, assert_inside, cubic_decay, simulate_from


def member(Z: Zonotope, x: np.ndarray) -> bool:
    """Whether ``x`` lies in ``Z``: the LP distance (infinity norm) from ``x`` to the
    set, over the noise symbols and the remainder, is within a relative 1e-9 (the LP's own
    rounding)."""
    n, p = Z.G.shape
    A = np.hstack([Z.G, np.eye(n), -np.ones((n, 1))])
    B = np.hstack([-Z.G, -np.eye(n), -np.ones((n, 1))])
    bounds = [(-1.0, 1.0)] * p + [(-r, r) for r in Z.rad] + [(0.0, None)]
    cost = np.zeros(p + n + 1)
    cost[-1] = 1.0
    res = linprog(cost, A_ub=np.vstack([A, B]), b_ub=np.concatenate([x - Z.c, Z.c - x]),
                  bounds=bounds, method="highs")
    return res.status == 0 and res.fun <= 1e-9 * (1 + np.abs(x).max())


zonotopes = st.integers(2, 3).flatmap(lambda n: st.integers(1, 4).flatmap(lambda p: st.tuples(
    st.lists(st.floats(-5, 5), min_size=n, max_size=n),
    st.lists(st.lists(st.floats(-2, 2), min_size=p, max_size=p), min_size=n, max_size=n),
    st.lists(st.floats(0, 0.5), min_size=n, max_size=n),
    st.lists(st.floats(-1, 1), min_size=n, max_size=n),
    st.floats(-3, 3), st.integers(0, 2 ** 31))))


@settings(max_examples=60, deadline=None)
@given(zonotopes)
def test_tighten_keeps_every_state_that_satisfies_the_row(case):
    c, G, rad, a, b, seed = case
    Z = Zonotope(np.array(c), np.array(G), np.array(rad))
    a = np.array(a)
    T = tighten(Z, [(a, b)])
    rng = np.random.default_rng(seed)
    for _ in range(40):
        x = Z.c + Z.G @ rng.uniform(-1, 1, Z.G.shape[1]) + Z.rad * rng.uniform(-1, 1, Z.n)
        if a @ x <= b:
            assert T is not None and member(T, x)


@settings(max_examples=40, deadline=None)
@given(zonotopes, zonotopes)
def test_hull_contains_both_sets(one, two):
    A = Zonotope(np.array(one[0]), np.array(one[1]), np.array(one[2]))
    n = A.n
    B = Zonotope(np.resize(np.array(two[0]), n), np.resize(np.array(two[1]), (n, 2)),
                 np.resize(np.array(two[2]), n))
    H = hull(A, B)
    rng = np.random.default_rng(one[5])
    for Z in (A, B):
        for _ in range(10):
            x = Z.c + Z.G @ rng.uniform(-1, 1, Z.G.shape[1]) + Z.rad * rng.uniform(-1, 1, n)
            assert member(H, x)


@pytest.mark.parametrize("model, init, horizon", [
    ("thermostat", {"x": (19.5, 20.5)}, 20.0),
    ("water_tank", {"x1": (0.9, 1.1), "x2": (0.9, 1.1)}, 6.0),
    ("bouncing_ball", {"h": (9.9, 10.1), "v": (-0.1, 0.1)}, 6.0),
])
def test_runs_stay_inside_the_zonotope_jump_flowpipe(model, init, horizon):
    H = load_model(model)
    start = starts(H, init)[0]
    pipe, runs, fired = relational_flowpipe(H, start, horizon=horizon)
    assert runs.complete and len(fired) >= 1
    traces = simulate_from(H, start, RUNS, horizon)
    assert sum(len(tr.events) for tr in traces) >= RUNS
    assert_inside(pipe, traces)



def _two_modes(flow_a, flow_b, reset=None, guard=lambda x: x >= 5):
    b = ModelBuilder("entry")
    x = b.variable("x")
    b.mode("a", flow={x: flow_a(x)})
    b.mode("b", flow={x: flow_b(x)})
    b.edge("go", "a", "b", guard=guard(x), reset=reset(x) if reset else {})
    b.initial("a", {x: 4})
    return b.build(), x


def test_runs_that_enter_inside_a_guard_jump_at_once():
    """Review finding: the entry instant's jumps were dropped unless every run left."""
    H, _ = _two_modes(lambda x: 1 - x / 10, lambda x: -x / 100)
    start = starts(H, {"x": (4.0, 6.0)})[0]
    pipe, runs, _ = relational_flowpipe(H, start, horizon=3.0)
    assert runs.complete
    traces = simulate_from(H, start, RUNS, 3.0)
    assert any(tr.events and tr.events[0].t == 0.0 for tr in traces)
    assert_inside(pipe, traces)
    forbidden = parse_forbidden("loc() == b & x >= 5.3 & x <= 5.7", H.names, ["a", "b"])
    assert verify_safety(H, init={"x": (4.0, 6.0)}, forbidden=forbidden,
                         horizon=3.0).verdict == "unsafe"


def test_the_entry_instant_is_kept_when_every_run_leaves_at_once():
    H, x = _two_modes(lambda x: 1 - x / 10, lambda x: -x / 10, reset=lambda x: {x: x - 5})
    start = starts(H, {"x": (6.0, 7.0)})[0]
    pipe, _, _ = relational_flowpipe(H, start, horizon=3.0)
    assert pipe.modes() == ["a", "b"]
    assert pipe.contains("a", 0.0, [6.25])
    forbidden = parse_forbidden("loc() == a & x >= 6.2 & x <= 6.3", H.names, ["a", "b"])
    assert verify_safety(H, init={"x": (6.0, 7.0)}, forbidden=forbidden,
                         horizon=3.0).verdict == "unsafe"


def test_may_runs_inside_a_guard_may_stay():
    H, _ = _two_modes(lambda x: -x / 2 + 2, lambda x: -x / 10, guard=lambda x: x >= 0)
    start = starts(H, {"x": (1.0, 3.0)})[0]
    pipe, _, _ = relational_flowpipe(H, start, horizon=3.0, semantics="may")
    assert "a" in pipe.modes() and pipe.bounds("a")["x"][1] >= 3.3


def test_an_overflowing_linearised_flow_is_unknown_not_a_crash():
    H = cubic_decay(1000, "fast")
    forbidden = parse_forbidden("x >= 2000", H.names, ["m"])
    result = verify_safety(H, init={"x": (1000.0, 1001.0)}, forbidden=forbidden,
                           horizon=1.0, max_sets=2, falsify=2)
    assert result.verdict == "unknown"
