"""The case map of a sweep, and calibration to it (the synchronizer's Sect. 4.2 targets)."""
import math

import pytest

from hybrid.calibrate import calibrate, load_targets
from hybrid.case_map import case_map
from hybrid.errors import ModelError
from hybrid.registry import load_model


def _second_bounce_at(h0: float, e: float, g: float = 9.81) -> float:
    """Time of the ball's second impact: the first at sqrt(2*h0/g), then 2*e times it."""
    return math.sqrt(2 * h0 / g) * (1 + 2 * e)


def test_boundaries_are_refined_to_the_analytic_drop_height():
    H = load_model("bouncing_ball")
    m = case_map(H, "h0=1:20:20", "impacts", t_end=3.0, refine=30)
    e = H.parameter("e").value
    # one impact within 3 s exactly when the second one comes at or after 3 s
    assert _second_bounce_at(m.low(1), e) == pytest.approx(3.0, abs=1e-6)
    assert m.high(1) == 20.0 and m.low(5) == 1.0
    assert sum(m.share(c) for c in m.cases()) == pytest.approx(1.0)
    assert m.share(1) == pytest.approx((20.0 - m.low(1)) / 19.0)


def test_a_grid_too_coarse_to_see_a_case_reports_it_missing():
    H = load_model("bouncing_ball")
    m = case_map(H, "h0=1:20:3", "impacts", t_end=3.0, refine=0)
    assert m.low(7) is None and m.share(7) == 0.0


def test_unknown_case_metric_is_refused():
    with pytest.raises(ModelError, match="no metric 'nope'"):
        case_map(load_model("bouncing_ball"), "h0=1:2:3", "nope")


def _targets(tmp_path, body: str):
    path = tmp_path / "t.toml"
    path.write_text("[calibration]\nt_end = 3.0\n" + body)
    return path


SWEEP = '[sweep]\ngrid = "h0=4:12:9"\ncase = "impacts"\nrefine = 12\n'


def test_calibration_fits_a_case_boundary(tmp_path):
    """Fit e so that one impact in 3 s starts at h0 = 8 m: (1 + 2e)·sqrt(2·8/g) = 3."""
    path = _targets(tmp_path, "[fit.e]\nlow = 0.3\nhigh = 0.95\nstart = 0.8\n" + SWEEP +
                    '[[sweep_target]]\nname = "one impact from 8 m"\ncase = 1\n'
                    'quantity = "low"\nvalue = 8.0\nscale = 0.01\n')
    H = load_model("bouncing_ball")
    result = calibrate(H, load_targets(path))
    expected = (3.0 / math.sqrt(2 * 8.0 / H.parameter("g").value) - 1) / 2
    assert result.values["e"] == pytest.approx(expected, abs=2e-3)
    assert abs(result.rows[-1]["residual"]) < 1.0


def test_an_ordering_target_is_zero_when_the_order_holds(tmp_path):
    path = _targets(tmp_path, SWEEP + '[[sweep_target]]\nname = "fewer bounces, later end"\n'
                    'case = 1\nquantity = "mean.impacts"\nabove = [2]\nscale = 1\n')
    H = load_model("bouncing_ball")
    rows = calibrate(H, load_targets(path)).rows
    # the mean impact count of case 2 is 2, of case 1 is 1: 2 - 1 = 1 above the goal 0
    assert rows[-1]["simulated"] == pytest.approx(1.0)


@pytest.mark.parametrize("body, message", [
    ('[[sweep_target]]\nname="x"\ncase=1\nquantity="low"\nvalue=1\nscale=1\n',
     "needs a \\[sweep\\] table"),
    (SWEEP + '[[sweep_target]]\nname="x"\ncase=1\nquantity="low"\nabove=[2]\nscale=1\n',
     "an ordering needs quantity"),
    (SWEEP + '[[sweep_target]]\nname="x"\ncase=1\nquantity="width"\nvalue=1\nscale=1\n',
     "unknown quantity 'width'"),
    (SWEEP + '[[sweep_target]]\nname="x"\ncase=true\nquantity="low"\nvalue=1\nscale=1\n',
     "expected a case"),
    ('[sweep]\ngrid = "h0=1:2:3"\ncase = "impacts"\nrefine = 99\n', "at most 40"),
])
def test_bad_sweep_targets_name_the_key(tmp_path, body, message):
    with pytest.raises(ModelError, match=message):
        load_targets(_targets(tmp_path, body))
