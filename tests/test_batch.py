"""The batch exact engine: the same traces as one run at a time, bit for bit.

``simulate_batch`` and ``sweep(engine="exact")`` advance many runs together as arrays;
every trace (events, states, statuses, messages, metrics) must be the one ``simulate``
returns, on the paper's 21 x 100 study and on random automata (linear, quadratic and
cubic guard polynomials, priorities, ties, Zeno, blocking, terminal modes).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid.batch import simulate_batch
from hybrid.builder import ModelBuilder
from hybrid.compiled import compile_automaton
from hybrid.engines import ExactEngine, Tolerances
from hybrid.engines.batch import BatchExactEngine
from hybrid.grid import parse_grid
from hybrid.registry import load_model
from hybrid.simulation import simulate
from hybrid.sweeps import read_results, sweep


def _same(H, runs, *, t_end, min_group=1, **kw):
    batch = simulate_batch(H, runs, t_end=t_end, min_group=min_group, **kw)
    for q, got in zip(runs, batch):
        want = simulate(H, parameters=q, t_end=t_end, **kw)
        assert got.to_json() == want.to_json(), q
        assert [s.t1 for s in got.segments] == [s.t1 for s in want.segments]
    return batch


@pytest.mark.slow
def test_the_21_x_100_study_is_line_for_line_the_scalar_one(tmp_path):
    H = load_model("amt_synchronizer")
    grid = parse_grid(H, ["dtheta0=-pi/N:pi/N:100", "Fs=100:200:21"])
    a = sweep(H, grid, workers=1, engine="exact", out=tmp_path / "batch.jsonl", keep=False)
    b = sweep(H, grid, workers=1, engine="exact-scalar", out=tmp_path / "scalar.jsonl",
              keep=False)
    assert a.statuses() == b.statuses() and sum(a.statuses().values()) == 2100
    rows_a = sorted(read_results(tmp_path / "batch.jsonl"), key=lambda r: r["index"])
    rows_b = sorted(read_results(tmp_path / "scalar.jsonl"), key=lambda r: r["index"])
    assert rows_a == rows_b
    events = sum(len(r["events"]) for r in rows_a)
    assert events > 15 * 2100  # about 17 events per engagement, each one compared


def test_the_synchronizer_from_random_tooth_positions_and_forces():
    H = load_model("amt_synchronizer")
    rng = np.random.default_rng(7)
    half = math.pi / H.parameter_values["N"]
    runs = [{"dtheta0": float(rng.uniform(-half, half)), "Fs": float(rng.normal(150, 10))}
            for _ in range(60)]
    batch = _same(H, runs, t_end=1.0, min_group=8)
    assert {tr.metrics["clutch_case"] for tr in batch} >= {2, 4}


@pytest.mark.parametrize("name, values", [
    ("bouncing_ball", {"e": (0.3, 0.95), "h0": (0.5, 20.0)}),
    ("water_tank", {}),
    ("thermostat", {}),
])
def test_the_registered_models(name, values):
    H = load_model(name)
    rng = np.random.default_rng(3)
    runs = [{k: float(rng.uniform(*lim)) for k, lim in values.items()} for _ in range(12)]
    _same(H, runs, t_end=8.0)


def _puck(accel, decel, e, wall, k, prio, tie, horizon=4.0):
    """A puck between two walls with different accelerations in two modes, a cubic guard
    ``x*v >= k`` into a terminal mode, an optional tie of two edges, and a clock ``y``
    whose bound blocks the run in mode ``push``."""
    b = ModelBuilder("puck")
    x, v, y = b.variable("x"), b.variable("v"), b.variable("y")
    a = b.parameter("a", accel)
    d = b.parameter("d", decel)
    r = b.parameter("e", e)
    w = b.parameter("w", wall)
    kk = b.parameter("k", k)
    T = b.parameter("T", horizon)
    b.mode("push", flow={x: v, v: a, y: 1}, invariant=(x <= w) & (y <= T))
    b.mode("back", flow={x: v, v: -d, y: 1}, invariant=x >= -w)
    b.mode("done", flow={x: 0, v: 0, y: 0}, terminal=True)
    b.edge("hit", "push", "back", guard=(x >= w) & (v > 0), reset={v: -r * v},
           priority=2 if prio else None)
    b.edge("far", "push", "done", guard=x * v >= kk, priority=1 if prio else None)
    b.edge("wall", "back", "push", guard=(x <= -w) & (v < 0), reset={v: -r * v})
    b.edge("turn", "back", "push", guard=v <= 0 if tie else (v <= 0) & (x > 0))
    b.initial("push", {x: 0, v: 0, y: 0})
    return b.build()


@settings(max_examples=12)
@given(accel=st.floats(0.2, 5.0), decel=st.floats(0.2, 5.0), e=st.floats(0.1, 1.0),
       wall=st.floats(0.2, 3.0), k=st.floats(0.5, 40.0), prio=st.booleans(),
       tie=st.booleans(), seed=st.integers(0, 2**16))
def test_random_automata(accel, decel, e, wall, k, prio, tie, seed):
    H = _puck(accel, decel, e, wall, k, prio, tie)
    rng = np.random.default_rng(seed)
    runs = [{"a": float(accel * rng.uniform(0.5, 1.5)), "e": float(rng.uniform(0.1, 1.0)),
             "k": float(k * rng.uniform(0.5, 1.5)), "T": float(rng.uniform(1.0, 8.0))}
            for _ in range(10)]
    runs.append({})  # the defaults: parameter columns that do not differ stay floats
    _same(H, runs, t_end=6.0, max_events=60)


def test_the_engine_gives_each_run_the_scalar_segment():
    H = _puck(1.5, 2.0, 0.8, 1.0, 5.0, prio=True, tie=False)
    C = compile_automaton(H)
    tol = Tolerances()
    scalar, batch = ExactEngine(C, tol), BatchExactEngine(C, tol)
    rng = np.random.default_rng(11)
    X = np.column_stack([rng.uniform(-1, 1, 50), rng.uniform(-3, 3, 50), rng.uniform(0, 4, 50)])
    t0 = rng.uniform(0, 2, 50)
    for mode in C.modes[:2]:
        assert batch.supports(mode)
        outs = batch.segments(mode, t0, X, list(C.defaults), 6.0)
        kinds = set()
        for i, out in enumerate(outs):
            want = scalar.segment(mode, float(t0[i]), tuple(X[i]), C.defaults, 6.0)
            assert out is not None
            assert out[:5] == want[:5] and out.message == want.message
            assert [(s.t0, s.t1) for s in out.segments] == [(s.t0, s.t1) for s in want.segments]
            kinds.add(out.kind)
        assert kinds >= ({"event", "blocked"} if mode.id == "push" else {"event"})


def test_a_bad_parameter_is_the_error_simulate_raises():
    H = load_model("bouncing_ball")
    with pytest.raises(Exception) as batch_error:
        simulate_batch(H, [{"e": 0.5}, {"nope": 1.0}])
    with pytest.raises(type(batch_error.value)) as single_error:
        simulate(H, parameters={"nope": 1.0})
    assert str(batch_error.value) == str(single_error.value)


def test_a_sweep_with_a_bad_point_keeps_the_good_runs(tmp_path):
    H = load_model("bouncing_ball")
    points = [{"e": 0.5}, {"e": "x"}, {"e": 0.7}]
    result = sweep(H, points, workers=1, engine="exact")
    statuses = [r["status"] for r in result.runs]
    assert statuses[1] == "error" and statuses[0] == statuses[2] == "zeno"
