"""Closed forms of nilpotent flows and Lie series."""
import pytest
import sympy as sp

from hybrid.closed_form import (TAU, closed_form, is_nilpotent, lie_derivative, lie_series,
                                mode_closed_form)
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
