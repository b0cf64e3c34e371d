"""The z3 encoding: relaxed conditions, witnesses that satisfy the model, proofs."""
import pytest
import sympy as sp
import z3
from hypothesis import given, strategies as st

from hybrid import load_model
from hybrid.builder import ModelBuilder
from hybrid.closed_form import closed_form
from hybrid.errors import ModelError
from verify.bmc import BoundedModelChecker
from verify.initial_set import FreeParameter
from verify.relaxed import band_expr, relax
from verify.paths import mode_paths, prefix_tree
from verify.smt import Encoder

x, y = sp.symbols("x y", real=True)
CONDITION = ((x >= 1) & sp.Eq(y, 2)) | (x < 0) | ~(y <= 5)


def _value(enc, term, point):
    pairs = [(enc.vars[s], z3.RealVal(str(v), enc.ctx)) for s, v in point.items()]
    return z3.is_true(z3.simplify(z3.substitute(term, *pairs)))


@given(st.fractions(-10, 10, max_denominator=64), st.fractions(-10, 10, max_denominator=64))
def test_may_contains_and_must_is_contained_in_the_exact_truth(a, b):
    enc = Encoder([x, y])
    point = {x: sp.Rational(a.numerator, a.denominator), y: sp.Rational(b.numerator,
                                                                       b.denominator)}
    exact = bool(CONDITION.xreplace(point))
    may, must = relax(enc, CONDITION, [x, y], rtol=1e-3)
    holds, fails = relax(enc, CONDITION, [x, y], rtol=1e-3, robust=True)
    assert _value(enc, may, point) or not exact
    assert exact or not _value(enc, must, point)
    assert exact or not _value(enc, holds, point)
    assert not exact or not _value(enc, fails, point)


def test_equalities_may_hold_in_their_band_relative_to_the_terms():
    enc = Encoder([x, y])
    may, must = relax(enc, sp.Eq(x, y), [x, y], rtol=1e-6)
    assert _value(enc, may, {x: sp.Rational(1000001, 1000), y: sp.Integer(1000)})
    assert not _value(enc, may, {x: sp.Rational(10001, 10000), y: sp.Integer(1)})
    assert not _value(enc, must, {x: sp.Rational(1000001, 1000), y: sp.Integer(1000)})
    assert _value(enc, must, {x: sp.Integer(3), y: sp.Integer(3)})


def test_band_is_relative_scale_plus_time_resolution_times_rate():
    v = sp.Symbol("v", real=True)
    band = band_expr(x - 2 * y, {x: v, y: sp.Integer(1), v: sp.Integer(0)}, rtol=1e-3,
                     time_tol=1e-2)
    assert band.xreplace({x: 3, y: -1, v: 5}) == pytest.approx(1e-3 * 5 + 1e-2 * 3)


def _line(k=1.0):
    """x' = k from 0: 'up' at x >= 1 into U, 'down' at x <= -1 into D (both terminal)."""
    b = ModelBuilder("line")
    x_ = b.variable("x")
    k_ = b.parameter("k", k)
    b.mode("run", flow={x_: k_}, invariant=(x_ >= -2) & (x_ <= 2))
    b.mode("U", flow={x_: 0}, terminal=True)
    b.mode("D", flow={x_: 0}, terminal=True)
    b.edge("up", "run", "U", guard=x_ >= 1, reset={x_: 10 * x_})
    b.edge("down", "run", "D", guard=x_ <= -1)
    b.initial("run", {x_: 0})
    return b.build()


def _tree(H):
    return prefix_tree(mode_paths(H.graph, H.initial_mode, depth=1, loops=0))


def test_line_reaches_up_at_time_one_and_down_is_refuted():
    H = _line()
    out = BoundedModelChecker(H, timeout=5.0).explore(_tree(H))
    up, down = out[("up",)], out[("down",)]
    assert up.status == "feasible" and down.status == "infeasible"
    (jump,) = up.witness.jumps
    assert float(jump.t) == pytest.approx(1.0, abs=1e-8)  # 3 robust bands past the root
    assert jump.post["x"] == 10 * jump.pre["x"]          # the reset, exactly
    assert jump.pre["x"] >= 1                             # the guard holds (robustly)


def test_free_parameter_interval_decides_both_directions():
    H = _line()
    only_up = BoundedModelChecker(H, free=[FreeParameter("k", 1, 2)], timeout=5.0)
    out = only_up.explore(_tree(H), [{"k": 1.0}, {"k": 2.0}])
    assert out[("down",)].status == "infeasible"
    assert float(out[("up",)].witness.parameters["k"]) in (1.0, 2.0)
    both = BoundedModelChecker(H, free=[FreeParameter("k", -1, 1)], timeout=5.0)
    out = both.explore(_tree(H), [{"k": -1.0}, {"k": 1.0}])
    assert out[("up",)].status == out[("down",)].status == "feasible"
    w = out[("down",)].witness
    assert float(w.parameters["k"]) == -1.0 and float(w.jumps[0].t) == pytest.approx(1.0)


def test_water_tank_witness_follows_the_closed_form_and_the_resets():
    H = load_model("water_tank")
    tree = prefix_tree(mode_paths(H.graph, "fill1", targets={"fill1"}, depth=2, loops=1))
    w = BoundedModelChecker(H, timeout=5.0).explore(tree)[("to_tank2", "to_tank1")].witness
    assert [float(j.t) for j in w.jumps] == pytest.approx([2.0, 5.0], abs=1e-8)
    C = H.concrete(exact=True)
    state = dict(w.initial)
    for j in w.jumps:
        cf = closed_form(C.mode(j.source).flow)
        for v in C.variables:   # pre-state = exact closed form from the entry state
            value = cf.solution[v.symbol].xreplace(
                {**{u.symbol: state[u.name] for u in C.variables}, cf.tau: j.dwell})
            assert value == j.pre[v.name]
        assert j.post == j.pre  # no resets in the water tank
        state = dict(j.post)


def test_options_are_checked():
    H = _line()
    with pytest.raises(ModelError, match="timeout must be a positive"):
        BoundedModelChecker(H, timeout=0)
    with pytest.raises(ModelError, match="self_loops must be an integer"):
        BoundedModelChecker(H, self_loops=-1)
    with pytest.raises(ModelError, match="unknown parameter 'q'"):
        BoundedModelChecker(H, free=[FreeParameter("q", 0, 1)])
    with pytest.raises(ModelError, match="lower bound 2 above upper bound 1"):
        FreeParameter("k", 2, 1)
