"""Roots of low-degree polynomials against exact roots."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid.roots import derivative, polyval, real_roots, smallest_root

INF = float("inf")


def poly_from_roots(roots, lead=1.0):
    """Coefficients (lowest first) of lead * prod (t - r)."""
    c = np.poly(roots)[::-1] * lead
    return [float(v) for v in c]


def test_linear_root_is_exact():
    assert real_roots([-3.0, 2.0], 0.0, 10.0) == [1.5]


def test_quadratic_roots_of_a_falling_ball_match_the_analytic_time():
    h0, g = 10.0, 9.81
    (t1,) = real_roots([h0, 0.0, -g / 2], 0.0, INF)
    assert t1 == pytest.approx(math.sqrt(2 * h0 / g), rel=1e-15)


def test_quadratic_with_cancelling_coefficients_keeps_the_small_root_accurate():
    # roots 1e-8 and 1e8: the naive formula loses the small one entirely
    roots = real_roots(poly_from_roots([1e-8, 1e8]), 0.0, INF)
    assert roots[0] == pytest.approx(1e-8, rel=1e-12)
    assert roots[1] == pytest.approx(1e8, rel=1e-12)


def test_vanishing_leading_coefficient_degrades_to_linear():
    assert real_roots([-1.0, 2.0, 0.0], 0.0, 10.0) == [0.5]
    assert real_roots([-1.0, 2.0, 0.0, 0.0], 0.0, 10.0) == [0.5]


def test_tiny_leading_coefficient_keeps_the_near_linear_root():
    (r,) = real_roots([-1.0, 2.0, 1e-300], 0.0, 10.0)
    assert r == pytest.approx(0.5, rel=1e-15)


def test_double_root_is_reported_once_as_a_touch():
    assert real_roots([4.0, -4.0, 1.0], 0.0, 10.0) == [2.0]
    (r,) = real_roots(poly_from_roots([0.3, 0.3]), 0.0, 1.0)
    assert r == pytest.approx(0.3, rel=1e-12)


def test_no_real_roots_and_constants():
    assert real_roots([1.0, 0.0, 1.0], -10.0, 10.0) == []
    assert real_roots([5.0], 0.0, 1.0) == []
    assert real_roots([0.0, 0.0], 0.0, 1.0) == []


def test_interval_is_open_at_lo_and_closed_at_hi():
    c = [-1.0, 1.0]  # root at 1
    assert real_roots(c, 1.0, 2.0) == []
    assert real_roots(c, 0.0, 1.0) == [1.0]
    assert smallest_root(c, 0.0, 0.5) is None


def test_cubic_and_quartic_roots_are_polished_to_machine_precision():
    for roots in ([0.5, 1.5, 2.5], [0.1, 0.2, 3.0, 7.0]):
        found = real_roots(poly_from_roots(roots, lead=-2.0), 0.0, 10.0)
        assert found == pytest.approx(roots, rel=1e-13)


def test_cubic_touch_at_a_double_root_is_found():
    found = real_roots(poly_from_roots([1.0, 1.0, 3.0]), 0.0, 10.0)
    assert found == pytest.approx([1.0, 3.0], rel=1e-7)


def test_quartic_on_unbounded_interval_uses_the_cauchy_bound():
    assert real_roots(poly_from_roots([2.0, 5.0, -1.0, -4.0]), 0.0, INF) == \
        pytest.approx([2.0, 5.0], rel=1e-13)


def test_polyval_and_derivative():
    assert polyval([1.0, -3.0, 2.0], 3.0) == 10.0
    assert derivative([1.0, -3.0, 2.0]) == [-3.0, 4.0]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.01, 50.0), min_size=1, max_size=4, unique=True),
       st.floats(0.1, 10.0))
def test_random_polynomials_with_known_roots(roots, lead):
    roots = sorted(roots)
    if any(b - a < 1e-3 for a, b in zip(roots, roots[1:])):
        return
    found = real_roots(poly_from_roots(roots, lead), 0.0, 100.0)
    assert found == pytest.approx(roots, rel=1e-7, abs=1e-9)
