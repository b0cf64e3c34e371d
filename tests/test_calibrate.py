"""Calibration: least squares over event targets reproduces known values."""
import math
from pathlib import Path

import pytest

from hybrid.calibrate import CalibrationSpec, Target, calibrate, load_targets, observe
from hybrid.errors import ModelError
from hybrid.registry import load_model
from hybrid.simulation import simulate

TARGETS = Path(__file__).resolve().parents[1] / "models" / "amt_synchronizer" / "targets.toml"


def test_bouncing_ball_height_is_recovered_from_the_first_bounce_time():
    H = load_model("bouncing_ball")
    g = H.parameter("g").value
    spec = CalibrationSpec((Target("first bounce", ("bounce",), 1, "t", 1.5, 1e-6),),
                           fit={"h0": (1.0, 30.0)}, start={"h0": 3.0}, t_end=5.0)
    result = calibrate(H, spec)
    assert result.values["h0"] == pytest.approx(g * 1.5 ** 2 / 2, rel=1e-5)
    assert abs(result.rows[0]["residual"]) < 1.0


def test_missing_event_is_reported_as_none():
    H = load_model("bouncing_ball")
    trace = simulate(H, t_end=0.5)
    assert observe(trace, Target("never", ("bounce",), 1, "t", 1.0, 1.0)) is None


def test_targets_file_errors_name_the_file(tmp_path):
    with pytest.raises(ModelError, match="no such file"):
        load_targets(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[fit.h0]\nlow = 1\nhigh = 2\nstart = 5\n[[target]]\nname='x'\n"
                   "edges=['bounce']\nquantity='t'\nvalue=1\nscale=1\n")
    with pytest.raises(ModelError, match=r"bad.toml: fit.h0: start 5.0 outside"):
        load_targets(bad)


def test_unknown_fit_name_is_refused():
    H = load_model("amt_synchronizer")
    spec = load_targets(TARGETS)
    with pytest.raises(ModelError, match="no \\[fit.nope\\] bounds"):
        calibrate(H, spec, fit=["nope"])


def test_calibration_reproduces_the_shipped_synchronizer_parameters():
    H = load_model("amt_synchronizer")
    spec = load_targets(TARGETS)
    result = calibrate(H, spec)
    for name, fitted in result.values.items():
        shipped = H.parameter(name).value
        assert math.isclose(fitted, shipped, rel_tol=1e-4), (name, fitted, shipped)
    # the start values differ from the shipped ones: the fit did work
    assert any(not math.isclose(spec.start[n], H.parameter(n).value, rel_tol=1e-3)
               for n in result.values)


def test_a_constraint_holds_the_fit_where_a_box_cannot(tmp_path):
    """The first bounce at 1 s wants h0 = g/2 = 4.905 m; a constraint h0 - 2*v0 <= 4 with
    v0 = 0 keeps it near 4 (the hinge residual grows with the violation)."""
    path = tmp_path / "t.toml"
    path.write_text('[calibration]\nt_end = 3.0\n[fit.h0]\nlow = 1.0\nhigh = 30.0\nstart = 2.0\n'
                    '[[target]]\nname = "first bounce"\nedges = ["bounce"]\nquantity = "t"\n'
                    'value = 1.0\nscale = 0.01\n'
                    '[[constraint]]\nname = "not above 4 m"\nexpr = "h0 - 2*v0"\nhigh = 4.0\n'
                    'scale = 0.001\n')
    result = calibrate(load_model("bouncing_ball"), load_targets(path))
    assert 4.0 < result.values["h0"] < 4.01
    row = result.rows[-1]
    assert row["simulated"] == pytest.approx(result.values["h0"]) and row["residual"] > 0


@pytest.mark.parametrize("body, message", [
    ('[[constraint]]\nname = "x"\nexpr = "h0"\nscale = 1\n', "needs low, high or both"),
    ('[[constraint]]\nname = "x"\nexpr = "h0"\nlow = 2\nhigh = 1\nscale = 1\n',
     "low 2 must not exceed high 1"),
    ('[[constraint]]\nname = "x"\nexpr = "__import__(1)"\nlow = 0\nscale = 1\n', "constraint 'x'"),
])
def test_bad_constraints_are_refused_before_anything_runs(tmp_path, body, message):
    path = tmp_path / "t.toml"
    path.write_text('[[target]]\nname = "b"\nedges = ["bounce"]\nquantity = "t"\nvalue = 1\n'
                    'scale = 1\n' + body)
    with pytest.raises(ModelError, match=message):
        calibrate(load_model("bouncing_ball"), load_targets(path))
