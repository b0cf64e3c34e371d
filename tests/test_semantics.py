"""The guard semantics contract (hybrid.semantics): each rule stated once, and each of its
users shown to follow it (the simulator's engines, the checks' exact conditions, the relaxed
encoding of bounded model checking, the validated runs' three-valued logic)."""
import itertools
from types import SimpleNamespace

import pytest
import sympy as sp
import z3
from hypothesis import given
from hypothesis import strategies as st

from hybrid import ModelBuilder, simulate
from hybrid.semantics import (OPS, POINTWISE, TRUTH_TABLE, Truth, atom_truth, classify_jet,
                              holds_just_after, is_zero, kleene, resolve_priority)
from verify.relaxed import float_truth, relax
from verify.smt import Encoder

H, V = sp.symbols("h v", real=True)


# -- the rules, once each --------------------------------------------------------------------
def test_rule_1_an_equality_is_judged_at_the_instant():
    assert POINTWISE == {"=="}
    for sign in (-1, 0, 1):
        assert atom_truth("==", at_zero=True, sign=sign) is True
        assert atom_truth("==", at_zero=False, sign=sign) is False


def test_rule_2_every_other_atom_is_judged_by_its_sign_just_after():
    expected = {"<": {-1}, "<=": {-1, 0}, ">": {1}, ">=": {0, 1}, "!=": {-1, 1}}
    for op, signs in expected.items():
        for sign in (-1, 0, 1):
            assert holds_just_after(op, sign) is (sign in signs)
            assert atom_truth(op, True, sign) is atom_truth(op, False, sign) is (sign in signs)
    assert TRUTH_TABLE == {op: tuple(tuple(atom_truth(op, z, s) for s in (-1, 0, 1))
                                     for z in (False, True)) for op in OPS}


def test_rule_2_the_sign_just_after_is_the_first_derivative_not_at_zero():
    assert classify_jet([0.5, -1.0, 0.0], [0.5, 1.0]) == (False, 1)      # not at zero
    assert classify_jet([0.0, -3.0, 1.0], [0.0, 3.0]) == (True, -1)      # entering
    assert classify_jet([0.0, 0.0, 2.0, 0.0], [0.0, 0.0, 2.0]) == (True, 1)  # a touch
    assert classify_jet([0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0]) == (True, 0)  # stays


def test_rule_3_at_zero_is_a_band_of_term_scale_and_time_resolution():
    assert is_zero(1e-10, scale=1.0, slope=0.0, zero_rtol=1e-9, time_tol=1e-12)
    assert not is_zero(1e-8, scale=1.0, slope=0.0, zero_rtol=1e-9, time_tol=1e-12)
    assert is_zero(1e-8, scale=1.0, slope=1e5, zero_rtol=1e-9, time_tol=1e-12)  # moving fast


def test_rule_4_the_lowest_priority_number_wins_and_none_ranks_last():
    a, b, c, d = (SimpleNamespace(id=k, priority=p)
                  for k, p in (("a", 2), ("b", 1), ("c", None), ("d", 1)))
    assert resolve_priority([a, b, c]) == (b,)
    assert resolve_priority([a, c]) == (a,)
    assert resolve_priority([b, d]) == (b, d)        # a tie: nondeterministic
    assert resolve_priority([]) == ()


def test_rule_5_three_values_combine_in_kleene_logic():
    T, F, U = Truth.TRUE, Truth.FALSE, Truth.UNKNOWN
    for x, y in itertools.product((T, F, U), repeat=2):
        both = kleene(("and", (("atom", 0), ("atom", 1))), [x, y])
        either = kleene(("or", (("atom", 0), ("atom", 1))), [x, y])
        assert both == (F if F in (x, y) else U if U in (x, y) else T)
        assert either == (T if T in (x, y) else U if U in (x, y) else F)
    assert [kleene(("not", ("atom", 0)), [v]) for v in (T, F, U)] == [F, T, U]


# -- its users follow it ---------------------------------------------------------------------
_jets = st.tuples(st.sampled_from([0.0, 0.0, 1.0, -1.0]), st.sampled_from([0.0, 2.0, -2.0]),
                  st.sampled_from([0.0, 9.81, -9.81]))


@pytest.mark.parametrize("op", OPS)
@given(jet=_jets)
def test_the_checks_exact_condition_is_the_contract(op, jet):
    """verify.checks' just-after condition, evaluated at a state, agrees with the rule."""
    from verify.checks import just_after
    x0, v0, a = jet
    flow = {H: V, V: sp.Float(a)}
    condition = just_after(sp.Lt(H, 0) if op == "<" else getattr(sp, {
        "<=": "Le", "==": "Eq", "!=": "Ne", ">=": "Ge", ">": "Gt"}[op])(H, 0), flow, [H, V])
    at_zero, sign = classify_jet([x0, v0, a, 0.0], [abs(x0), abs(v0), abs(a)],
                                 zero_rtol=0.0, time_tol=0.0)
    assert bool(condition.xreplace({H: sp.Float(x0), V: sp.Float(v0)})) is \
        atom_truth(op, at_zero, sign)


@pytest.mark.parametrize("op", OPS)
@pytest.mark.parametrize("value", [-1.0, -1e-7, 0.0, 1e-7, 1.0])
def test_the_relaxed_band_holds_the_contract_outside_and_both_answers_inside(op, value):
    band = 1e-6
    holds, fails = float_truth(op, value, band)
    inside = abs(value) <= band
    assert not (holds and fails)
    if not inside:   # outside the band the sign of f decides, as in rule 2 (and 1)
        sign = 1 if value > 0 else -1
        assert holds is atom_truth(op, False, sign) and fails is not holds
    enc = Encoder([H])
    may, must = relax(enc, {"<": sp.Lt, "<=": sp.Le, "==": sp.Eq, "!=": sp.Ne, ">=": sp.Ge,
                            ">": sp.Gt}[op](H, 0), [H], rtol=band)
    point = (enc.vars[H], z3.RealVal(repr(value), enc.ctx))
    may_v, must_v = (z3.is_true(z3.simplify(z3.substitute(t, point))) for t in (may, must))
    exact = {atom_truth(op, value == 0, s) for s in ((0, 1, -1) if value == 0 else
                                                    (1 if value > 0 else -1,))}
    assert may_v or not any(exact)           # may covers every answer the rules allow
    assert not must_v or all(exact)          # must only where every one holds


@pytest.mark.parametrize("engine", ["exact", "numeric"])
def test_the_engines_fire_on_entry_as_the_contract_says(engine):
    """h = 0 at entry: with v < 0 the guard h <= 0 holds just after and fires at once;
    with v > 0 it does not (the ball leaves the floor), as rule 2 says."""
    for v0, fires in ((-1.0, True), (1.0, False)):
        b = ModelBuilder("floor")
        h, v = b.variable("h"), b.variable("v")
        b.mode("m", flow={h: v, v: -10})
        b.mode("hit", flow={h: 0, v: 0}, terminal=True)
        b.edge("e", "m", "hit", guard=h <= 0)
        b.initial("m", {h: 0, v: v0})
        tr = simulate(b.build(), engine=engine, t_end=0.1)
        assert (tr.status == "terminal" and tr.events[0].t == 0.0) is fires
