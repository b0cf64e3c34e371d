"""Canonical witnesses (verify.smt.solve): the same query gives the same state whatever
first model z3 finds, and the state is the simplest one the rules of docs/checks.md
give."""
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid.registry import load_model
from verify.check import check
from verify.smt import Encoder, rationalize, solve

X, Y, Z = sp.symbols("x y z", real=True)


def _solve(condition, symbols=(X, Y, Z), hint=None):
    enc = Encoder(list(symbols))
    constraints = enc.constraint(condition)
    hints = [] if hint is None else enc.constraint(hint)
    result = solve(enc, constraints, timeout=5.0, hint=hints)
    assert result.status == "sat"
    return result, dict(result.model)


def test_the_simplest_values_follow_the_documented_rules():
    assert _solve((X > 5) & (Y >= X))[1] == {X: 10, Y: 10, Z: 0}
    assert _solve((X > 5) & (X < 7))[1][X] == 6
    assert _solve((X > sp.Rational(3, 10)) & (X < sp.Rational(31, 100)))[1][X] == \
        sp.Rational(301, 1000)
    assert _solve((X < -2) & (X > -3))[1][X] == sp.Rational(-21, 10)    # the negative side
    assert _solve(sp.Abs(X - sp.Rational(1, 2)) < 2)[1][X] == 0
    assert _solve(sp.Eq(Y, 3 * X + sp.Rational(1, 7)) & (X > 1))[1] == {
        X: 10, Y: sp.Rational(211, 7), Z: 0}                             # Y forced by X


def test_an_irrational_value_is_approximated_and_said_to_be_inexact():
    result, state = _solve(sp.Eq(X**2, 2) & (X > 0))
    assert not result.exact and abs(float(state[X]) - 2**0.5) < 1e-25


_coefficient = st.integers(-4, 4).map(sp.Integer)
_bound = st.fractions(min_value=-20, max_value=20, max_denominator=8).map(sp.Rational)


@st.composite
def _systems(draw):
    """A satisfiable system of two to four polynomial constraints in x, y, z."""
    parts = []
    for _ in range(draw(st.integers(2, 4))):
        a, b, c = draw(_coefficient), draw(_coefficient), draw(_coefficient)
        term = a * X + b * Y * X + c * Z**2 + draw(_coefficient) * Y
        parts.append(draw(st.sampled_from([sp.Le, sp.Lt, sp.Ge]))(term, draw(_bound)))
    return sp.And(*parts)


@settings(max_examples=60)
@given(_systems(), st.lists(_bound, min_size=3, max_size=3))
def test_other_first_models_give_the_same_canonical_state(system, corner):
    enc = Encoder([X, Y, Z])
    constraints = enc.constraint(system)
    plain = solve(enc, constraints, timeout=5.0)
    if plain.status != "sat" or not plain.exact:
        return  # irrational values (z**2 == 1/2) are z3's, as documented
    steer = [v >= c for v, c in zip(enc.vars.values(), corner)]
    steered = solve(enc, constraints, timeout=5.0, hint=steer)
    far = solve(enc, constraints, timeout=5.0, hint=[v <= -c for v, c in
                                                     zip(enc.vars.values(), corner)])
    assert dict(plain.model) == dict(steered.model) == dict(far.model)
    assert bool(system.xreplace(dict(plain.model)))      # and it satisfies the system
    assert all(isinstance(v, sp.Rational) for v in plain.model.values())


@pytest.mark.slow
def test_the_printed_synchronizer_witnesses_do_not_depend_on_the_solver_seed(monkeypatch):
    """The finding that changed with z3 5.5 (g4's reset) and all the others: z3 with
    another random seed finds other first models (shown first), the report is the same."""
    import verify.smt as smt
    H = load_model("amt_synchronizer:as_published")
    C = H.concrete(exact=True)
    enc = Encoder(list(C.state_symbols))
    g12 = C.edge("g12")
    query = enc.constraint(rationalize(sp.And(C.mode(g12.source).invariant, g12.guard)))
    first = {}
    for seed in (0, 1):
        monkeypatch.setattr(smt, "SEED", seed)
        first[seed] = dict(solve(enc, query, timeout=5.0, canonical=False).model)
        report = check(H, checks=("resets", "determinism"))
        first[f"report{seed}"] = [f.to_dict() for f in report.findings]
    assert first[0] != first[1]              # the seed does change z3's first model
    assert first["report0"] == first["report1"]
    g4 = next(f for f in first["report0"] if f["edges"] == ["g4"])
    assert g4["witness"]["exact"] and g4["witness"]["state"]["x_syn"] == "1"
