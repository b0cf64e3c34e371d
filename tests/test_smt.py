"""The sympy -> z3 translator and the solver wrapper (verify/smt.py)."""
from __future__ import annotations

from fractions import Fraction

import pytest
import sympy as sp
import z3
from hypothesis import given
from hypothesis import strategies as st

from hybrid.errors import ModelError
from verify.smt import DIGITS, Encoder, UnsupportedExpression, out_of_budget, rationalize, solve

x, y = sp.symbols("x y", real=True)


def z3_value(enc: Encoder, term, values: dict) -> Fraction:
    """Evaluate an encoded term at exact values, in z3."""
    subs = [(enc.vars[s], z3.RealVal(Fraction(int(v.p), int(v.q)), enc.ctx))
            for s, v in values.items()]
    out = z3.simplify(z3.substitute(term, *subs))
    if z3.is_true(out) or z3.is_false(out):
        return z3.is_true(out)
    return Fraction(out.numerator_as_long(), out.denominator_as_long())


def sympy_value(expr, values: dict):
    out = expr.xreplace(values)
    if out in (sp.true, sp.false):
        return out is sp.true
    return Fraction(int(out.p), int(out.q))


rationals = st.fractions(min_value=-20, max_value=20, max_denominator=50).map(
    lambda f: sp.Rational(f.numerator, f.denominator))

EXPRESSIONS = [
    x**3 - 2 * x * y + sp.Rational(1, 3),
    sp.Abs(x - y) + sp.Max(x, 2 * y, -1) - sp.Min(x, y),
    sp.Piecewise((x, x > y), (y**2, x > 0), (x + y, True)),
    (x**2 <= y) | ~(sp.Abs(y) > 3) & sp.Implies(x > 0, y < 1),
    sp.Xor(x > 1, y > 1),
    sp.Eq(x, y) | sp.Ne(x, 2 * y),
    (x + 1) / (y**2 + 1),
]


@pytest.mark.parametrize("expr", EXPRESSIONS, ids=str)
@given(a=rationals, b=rationals)
def test_encoding_agrees_with_sympy_at_exact_points(expr, a, b):
    enc = Encoder([x, y])
    term, _ = enc.encode(expr)
    values = {x: a, y: b}
    assert z3_value(enc, term, values) == sympy_value(expr, values)


def test_division_adds_divisor_nonzero_side_condition():
    enc = Encoder([x])
    term, side = enc.encode(sp.Eq(1 / x, 5))
    assert [str(c) for c in side] == ["x != 0"]
    at_zero = enc.vars[x] == 0
    # z3 alone makes 1/0 an arbitrary number, so without the side condition x = 0 passes
    assert solve(enc, [term, at_zero], timeout=2.0).status == "sat"
    assert solve(enc, [term, *side, at_zero], timeout=2.0).status == "unsat"


def test_negative_power_is_a_division():
    enc = Encoder([x])
    term, side = enc.encode(x**-2 > 4)
    r = solve(enc, [term, *side], timeout=2.0)
    assert r.status == "sat" and r.model[x] != 0 and r.model[x] ** -2 > 4


@pytest.mark.parametrize("expr, culprit", [
    (sp.sin(x) > 0, sp.sin(x)),
    (sp.sqrt(x) + y <= 1, sp.sqrt(x)),
    (sp.exp(x * y) >= 2, sp.exp(x * y)),
    (x**y > 1, x**y),
])
def test_non_polynomial_function_of_state_is_named(expr, culprit):
    with pytest.raises(UnsupportedExpression) as info:
        Encoder([x, y]).encode(expr)
    assert info.value.expr == culprit
    assert str(culprit) in str(info.value)


def test_constant_functions_are_rationalised_not_refused():
    enc = Encoder([x])
    term, side = enc.encode(sp.Eq(x, sp.sqrt(2) * sp.tan(sp.Rational(1, 3))))
    r = solve(enc, [term], timeout=2.0)
    assert r.status == "sat" and side == ()
    assert abs(r.model[x] - sp.sqrt(2) * sp.tan(sp.Rational(1, 3))) < sp.Rational(1, 10**28)


def test_rationalize_pi_to_thirty_significant_digits():
    r = rationalize(sp.pi)
    assert DIGITS == 30
    assert r == sp.Rational("3.14159265358979323846264338328")
    assert abs(r - sp.pi) < sp.Rational(1, 10**29)


def test_rationalize_float_becomes_the_decimal_it_prints_as():
    assert rationalize(sp.Float(0.1) * x + sp.Rational(1, 3)) == x / 10 + sp.Rational(1, 3)


def test_symbol_outside_the_state_is_refused():
    with pytest.raises(ModelError, match="'y' is not a state variable"):
        Encoder([x]).encode(y > 0)


def test_irrational_model_is_marked_inexact():
    enc = Encoder([x])
    r = solve(enc, enc.constraint(sp.Eq(x**2, 2)), timeout=2.0)
    assert r.status == "sat" and not r.exact
    assert abs(r.model[x] ** 2 - 2) < sp.Rational(1, 10**20)


def test_nonlinear_model_is_exact_and_satisfies_the_condition():
    enc = Encoder([x, y])
    cond = (x * y >= 2) & (x**2 + y**2 <= sp.Rational(401, 100))
    r = solve(enc, enc.constraint(cond), timeout=2.0)
    assert r.status == "sat" and r.exact
    assert cond.xreplace(dict(r.model)) is sp.true


def test_same_query_gives_same_model():
    cond = (x**2 + y**2 < 4) & (x * y > 1)
    models = []
    for _ in range(3):
        enc = Encoder([x, y])
        models.append(dict(solve(enc, enc.constraint(cond), timeout=2.0).model))
    assert models[0] == models[1] == models[2]


def test_time_out_is_unknown_never_a_pass():
    enc, constraints = _hard_query()
    r = solve(enc, constraints, timeout=0.001)
    assert r.status == "unknown" and r.model is None
    assert out_of_budget(r.reason)


def _hard_query():
    a, b, c, d, e, f = xs = sp.symbols("a b c d e f", real=True)
    hard = sp.And(sp.Eq(a**2 * b**2 + c**2 * d**2 + e**2 * f**2, 1),
                  a * b * c * d * e * f > sp.Rational(1, 30),
                  sp.Eq(a * c + b * d + e * f, sp.Rational(3, 2)),
                  a**3 + b**3 + c**3 + d**3 + e**3 + f**3 < 1)
    enc = Encoder(xs)
    return enc, enc.constraint(hard)


def _pigeons(n: int, ctx: z3.Context) -> list:
    """n pigeons in n - 1 holes: unsatisfiable, and a lot of work for a SAT solver."""
    p = [[z3.Bool(f"p{i}_{j}", ctx) for j in range(n - 1)] for i in range(n)]
    out = [z3.Or(row) for row in p]
    for j in range(n - 1):
        out += [z3.Or(z3.Not(p[a][j]), z3.Not(p[b][j]))
                for a in range(n) for b in range(a + 1, n)]
    return out


def test_a_budget_is_counted_in_resource_units_not_in_seconds():
    """A query that runs out of its budget stops at the same count of z3 resource units
    every time (the work, not the machine's speed, ends it), a little past the budget."""
    import verify.smt as smt
    counts = []
    for _ in range(2):
        ctx = z3.Context()
        solver = z3.Solver(ctx=ctx)
        units = smt.budget(solver, 0.05)
        solver.add(*_pigeons(10, ctx))
        assert solver.check() == z3.unknown and out_of_budget(solver.reason_unknown())
        counts.append(smt._spent(solver))
    assert units == round(0.05 * smt.RLIMIT_PER_SECOND)
    assert counts[0] == counts[1] and units <= counts[0] <= 1.1 * units


def test_timeout_must_be_positive():
    enc = Encoder([x])
    with pytest.raises(ModelError, match="timeout"):
        solve(enc, [], timeout=0)


def test_trigonometric_constants_keep_their_identities_exactly():
    a = sp.Rational(959064, 10**6)
    cache = {}
    s, c, t = (rationalize(f(a), cache=cache) for f in (sp.sin, sp.cos, sp.tan))
    assert s**2 + c**2 == 1 and t == s / c
    assert abs(s - sp.sin(a)) < sp.Rational(1, 10**29) and abs(t - sp.tan(a)) < sp.Rational(1, 10**28)


def test_pi_is_one_rational_everywhere_so_multiples_stay_consistent():
    cache = {}
    assert 2 * rationalize(sp.pi / 18, cache=cache) == rationalize(sp.pi / 9, cache=cache)
