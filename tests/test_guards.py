"""Atom decomposition and the instantaneous (just-after) semantics of guards."""
import itertools

import pytest
import sympy as sp

from hybrid.errors import ModelError
from hybrid.guards import AtomTable, decompose, evaluate, lie_jet, polarities, term_scale
from hybrid.semantics import atom_truth, classify_jet, resolve_priority

x, y, v, g = sp.symbols("x y v g", real=True)


def truth_at(tree, table, point):
    """Pointwise truth of a decomposed condition at a state (all atoms pointwise)."""
    ops = {"<": lambda f: f < 0, "<=": lambda f: f <= 0, "==": lambda f: f == 0,
           "!=": lambda f: f != 0, ">=": lambda f: f >= 0, ">": lambda f: f > 0}
    values = [float(fn.subs(point)) for fn in table.functions]
    return evaluate(tree, [ops[a.op](values[a.function]) for a in table.atoms])


@pytest.mark.parametrize("cond", [
    sp.Abs(x) <= 1,
    sp.Abs(x - y) > 0.5,
    sp.Max(x, y) >= 1,
    sp.Min(x, y, 2 * x) < 0,
    (sp.Abs(x) + sp.Abs(y) <= 1) | (x > 2),
    sp.Not(sp.Max(x, -y) <= 0.25),
    sp.Implies(x > 0, y > 0),
])
def test_piecewise_elimination_preserves_the_condition_everywhere(cond):
    tree, table = decompose(cond, [x, y])
    for fn in table.functions:
        assert not fn.has(sp.Abs, sp.Min, sp.Max)
    grid = [-2.5, -1.0, -0.6, -0.25, 0.0, 0.25, 0.6, 1.0, 2.5]
    for px, py in itertools.product(grid, grid):
        point = {x: px, y: py}
        assert truth_at(tree, table, point) == bool(cond.subs(point)), point


def test_abs_of_a_parameter_is_not_split():
    tree, table = decompose(sp.Abs(g) * x <= 1, [x])
    assert len(table.atoms) == 1 and table.functions[0].has(sp.Abs)


def test_atoms_share_a_function_with_its_negation():
    table = AtomTable([x])
    table.add(x - 1 <= 0)
    table.add(1 - x < 0)
    assert len(table.functions) == 1
    assert [a.op for a in table.atoms] == ["<=", ">"]


def test_unsupported_condition_is_refused_naming_the_place():
    with pytest.raises(ModelError, match="edge 'g1'"):
        AtomTable([x]).add(sp.Xor(x > 0, x < 1), where="edge 'g1'")


def test_just_after_rule_on_the_floor_after_a_bounce():
    # h = 0, v = +3: h <= 0 is false just after, h >= 0 true
    z, s = classify_jet([0.0, 3.0, -9.81], [0.0, 3.0])
    assert (z, s) == (True, 1)
    assert not atom_truth("<=", z, s) and atom_truth(">=", z, s)


def test_just_after_rule_when_a_strict_guard_is_reached_on_its_boundary():
    # f = omega - omega_gr + eps reaches 0 going down: f < 0 holds just after
    z, s = classify_jet([1e-17, -2.0, 0.0], [20.0, 2.0])
    assert z and s == -1 and atom_truth("<", z, s)


def test_tangential_touch_from_outside_does_not_fire():
    # f = 0, f' = 0, f'' > 0: f <= 0 false just after; f == 0 holds pointwise
    z, s = classify_jet([0.0, 0.0, 2.0, 0.0], [1.0, 1.0, 2.0])
    assert z and s == 1
    assert not atom_truth("<=", z, s) and atom_truth("==", z, s)


def test_identically_zero_function_has_sign_zero():
    z, s = classify_jet([0.0, 0.0, 0.0], [0.0, 0.0])
    assert (z, s) == (True, 0)
    assert atom_truth("<=", z, s) and not atom_truth("<", z, s) and not atom_truth("!=", z, s)


def test_value_within_the_time_resolution_counts_as_zero():
    # |f| = 1e-14 with slope 100: reached in 1e-16 s < time_tol
    assert classify_jet([1e-14, 100.0, 0.0], [1e-14, 100.0])[0]
    # the same value with no motion is a real (if tiny) distance
    assert not classify_jet([1e-14, 0.0, 0.0], [1e-14, 0.0])[0]


def test_relative_tolerance_uses_the_scale_of_cancelling_terms():
    # f = a - b with a, b ~ 1e3 and f = 1e-7: zero relative to 2e3 at zero_rtol 1e-9
    assert classify_jet([1e-7, 0.0, 0.0], [2e3, 0.0])[0]
    assert not classify_jet([1e-5, 0.0, 0.0], [2e3, 0.0])[0]


def test_lie_jet_and_term_scale_of_the_ball_height():
    derivs, scales = lie_jet(x, {x: v, v: -g}, order=2)
    assert derivs == (x, v, -g, 0)
    assert scales == (sp.Abs(x), sp.Abs(v), sp.Abs(g))
    assert term_scale(x - 2 * y + 3) == sp.Abs(x) + 2 * sp.Abs(y) + 3


def test_polarities_track_negation():
    tree = ("or", (("not", ("and", (("atom", 0), ("atom", 1)))), ("atom", 2)))
    assert polarities(tree) == {0: {-1}, 1: {-1}, 2: {1}}
    assert polarities(("and", (("atom", 0), ("not", ("atom", 0))))) == {0: {1, -1}}


def test_priority_resolution():
    from types import SimpleNamespace as E
    a, b, c = E(id="a", priority=2), E(id="b", priority=1), E(id="c", priority=None)
    assert resolve_priority([a, b, c]) == (b,)
    assert resolve_priority([a, c]) == (a,)
    d = E(id="d", priority=1)
    assert resolve_priority([b, d]) == (b, d)
    assert resolve_priority([]) == ()
