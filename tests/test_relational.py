"""Zonotope jump sets (verify.reachsets.relational): the set operations keep every state
they must, and the flowpipes contain 1,000 simulated runs."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from hybrid.registry import load_model
from verify.reachsets.relational import hull, relational_flowpipe, tighten
from verify.reachsets.start import starts
from verify.reachsets.zonotope import Zonotope

from test_reachsets import RUNS, assert_inside, simulate_from


def member(Z: Zonotope, x: np.ndarray) -> bool:
    """Whether ``x`` lies in ``Z`` (a feasibility LP over the noise symbols and the
    remainder, with a relative tolerance for the LP's own rounding)."""
    n, p = Z.G.shape
    A = np.hstack([Z.G, np.eye(n)])
    bounds = [(-1.0, 1.0)] * p + [(-r, r) for r in Z.rad]
    tol = 1e-9 * (1 + np.abs(x).max())
    res = linprog(np.zeros(p + n), A_ub=np.vstack([A, -A]),
                  b_ub=np.concatenate([x - Z.c + tol, Z.c - x + tol]), bounds=bounds,
                  method="highs")
    return res.status == 0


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
