"""Closed forms of nilpotent flows and Lie series."""
import math

import pytest
import sympy as sp

from hybrid.closed_form import (TAU, closed_form, is_nilpotent, lie_derivative, lie_series,
                                linear_not_nilpotent, mode_closed_form)
from hybrid.errors import ModelError
from hybrid.registry import load_model

x, v, a, g, k = sp.symbols("x v a g k", real=True)


def test_lie_derivative_is_the_directional_derivative_along_the_flow():
    assert sp.expand(lie_derivative(x * v, {x: v, v: a}) - (v**2 + x * a)) == 0


def test_constant_acceleration_gives_the_kinematic_polynomial():
    cf = closed_form({x: v, v: a})
    assert sp.expand(cf.solution[x] - (x + v * TAU + a * TAU**2 / 2)) == 0
    assert cf.coefficients[v] == (v, a)
    assert cf.degree == 2


def test_closed_form_solves_the_flow_exactly():
    cf = closed_form({x: v, v: a})
    for var, rhs in ((x, v), (v, a)):
        dx = sp.diff(cf.solution[var], TAU)
        assert sp.expand(dx - rhs.xreplace(dict(cf.solution))) == 0


def test_triangular_polynomial_flow_is_nilpotent():
    cf = closed_form({x: v**2, v: 1})
    assert sp.expand(cf.solution[x] - (x + v**2 * TAU + v * TAU**2 + TAU**3 / 3)) == 0


def test_linear_decay_is_not_nilpotent_and_the_error_names_the_variable():
    assert not is_nilpotent({x: -k * x})
    with pytest.raises(ModelError, match="'x'"):
        closed_form({x: -k * x}, where="mode 'off'")


def test_lie_series_of_an_atom_along_the_flow():
    # f = x - 1 along x' = v, v' = -g: f(tau) = x - 1 + v tau - g tau^2 / 2
    assert lie_series(x - 1, {x: v, v: -g}) == (x - 1, v, -g / 2)
    assert lie_series(sp.Integer(0), {x: v, v: -g}) == ()
    assert lie_series(sp.sin(x), {x: v, v: 0}) is None


def test_mode_closed_form_of_the_bouncing_ball():
    H = load_model("bouncing_ball")
    h, vv, gg = H.names["h"], H.names["v"], H.names["g"]
    cf = mode_closed_form(H, "fall")
    assert sp.expand(cf.solution[h] - (h + vv * TAU - gg * TAU**2 / 2)) == 0
    assert sp.expand(cf.along(h) - cf.solution[h]) == 0


def test_mode_closed_form_of_a_linear_mode_raises_naming_the_mode():
    with pytest.raises(ModelError, match="mode 'off'"):
        mode_closed_form(load_model("thermostat"), "off")


def test_a_linear_flow_is_told_apart_from_a_nilpotent_one_without_lie_series():
    x, v, w = sp.symbols("x v w", real=True)
    assert linear_not_nilpotent({x: v, v: -x})                   # rotation: not nilpotent
    assert not linear_not_nilpotent({x: v, v: w, w: 3})          # a chain: nilpotent
    assert not linear_not_nilpotent({x: v * v, v: 1})            # not affine: the series decide
    assert not linear_not_nilpotent({x: sp.Symbol("k") * x})     # a parameter in A: the same
    # agreement with the Lie series on the flows they both decide
    for flow in ({x: v, v: -x}, {x: v, v: w, w: 3}, {x: -x + v, v: 0}):
        assert linear_not_nilpotent(flow) == (not is_nilpotent(flow))


def test_a_28_variable_linear_mode_compiles_for_numeric_integration_and_says_why():
    from hybrid import ModelBuilder
    from hybrid.compiled import compile_automaton
    from hybrid.simulation import simulate
    b = ModelBuilder("chain28")
    xs = [b.variable(f"x{i}") for i in range(28)]
    flow = {x: -x + (xs[i + 1] / 2 if i + 1 < len(xs) else 0) for i, x in enumerate(xs)}
    b.mode("run", flow=flow, invariant=xs[0] <= 10)
    b.initial("run", {x: 1 for x in xs})
    H = b.build()
    mode = compile_automaton(H).modes[0]
    assert mode.exact is None and "linear and not nilpotent" in mode.numeric_reason
    trace = simulate(H, t_end=1.0)
    assert trace.status == "t_end" and trace.numeric_modes == ("run",)
    assert trace.final["x27"] == pytest.approx(math.exp(-1.0), rel=1e-6)  # x27' = -x27


def test_a_series_that_grows_past_the_term_budget_is_given_up_for_numeric_integration():
    from hybrid.closed_form import MAX_SERIES_TERMS
    xs = sp.symbols("x1:8", real=True)
    # a quadratic, cyclic 7-variable flow (in the manner of ARCH's Laub-Loomis): every
    # Lie derivative has more terms than the last, none is zero
    flow = {x: xs[(i + 1) % 7] * xs[(i + 3) % 7] - xs[i] for i, x in enumerate(xs)}
    assert lie_series(xs[0], flow) is None
    grown, current = [], xs[0]
    for _ in range(4):
        current = sp.expand(lie_derivative(current, flow))
        grown.append(len(sp.Add.make_args(current)))
    assert grown == sorted(grown) and grown[-1] > 10   # growing, towards the budget
    assert MAX_SERIES_TERMS >= 100                     # short closed forms stay inside it
    # a nilpotent flow of the same size keeps its closed form
    chain = {x: (xs[i + 1] ** 2 if i < 6 else sp.Integer(1)) for i, x in enumerate(xs)}
    assert lie_series(xs[5], chain) == (xs[5], xs[6] ** 2, xs[6], sp.Rational(1, 3))
