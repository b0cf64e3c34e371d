"""Figures of traces and sweeps: what is drawn, and reproducible files."""
import math

import pytest
from matplotlib.patches import Polygon, Rectangle

from hybrid.grid import parse_grid
from hybrid.registry import load_model
from hybrid.simulation import simulate
from hybrid.sweeps import sweep
from reports.figures import (figure_bytes, format_of, mode_intervals, plot_sweep, plot_trace,
                             sweep_series)


def spans(ax):
    return [p for p in ax.patches if isinstance(p, (Rectangle, Polygon))]


def test_trace_figure_has_one_axis_per_variable_events_and_mode_shading():
    tr = simulate(load_model("thermostat"), t_end=6.0)
    fig = plot_trace(tr)
    assert [ax.get_ylabel() for ax in fig.axes] == ["x [degC]"]
    ax = fig.axes[0]
    vertical = [line for line in ax.lines if list(line.get_xdata()) ==
                [line.get_xdata()[0]] * 2 and len(line.get_xdata()) == 2]
    assert sorted(line.get_xdata()[0] for line in vertical) == \
        pytest.approx([e.t for e in tr.events])
    intervals = mode_intervals(tr)
    assert [m for m, _, _ in intervals] == ["off"] + [e.target for e in tr.events]
    assert len(intervals) == 5
    assert len(spans(ax)) == len(intervals)
    labels = {t.get_text() for t in ax.texts}
    assert labels == {"heater off", "heater on"}


def test_trace_figure_draws_the_exact_trajectory():
    tr = simulate(load_model("bouncing_ball"), t_end=1.0)
    fig = plot_trace(tr, variables=["h"], points_per_segment=11)
    (curve,) = [line for line in fig.axes[0].lines if len(line.get_xdata()) == 11]
    t, h = curve.get_xdata(), curve.get_ydata()
    assert h == pytest.approx(10 - 9.81 * t**2 / 2, abs=1e-12)
    with pytest.raises(ValueError, match="known: h, v"):
        plot_trace(tr, variables=["z"])


def test_svg_is_reproducible_and_png_is_png():
    tr = simulate(load_model("bouncing_ball"), t_end=3.0)
    assert figure_bytes(plot_trace(tr), "svg") == figure_bytes(plot_trace(tr), "svg")
    assert figure_bytes(plot_trace(tr), "png").startswith(b"\x89PNG")
    assert format_of("a/b.SVG") == "svg"
    with pytest.raises(ValueError, match=".svg or .png"):
        format_of("x.pdf")


def test_sweep_series_of_one_axis_is_the_metric_per_value():
    H = load_model("bouncing_ball")
    result = sweep(H, parse_grid(H, ["h0=1:10:4"]), workers=1, t_end=3.0)
    data = sweep_series(result, x="h0", metric="impacts")
    assert data["x"] == [1.0, 4.0, 7.0, 10.0]
    assert data["y"] == [r["metrics"]["impacts"] for r in result.runs]
    fig = plot_sweep(result, x="h0", metric="impacts")
    assert list(fig.axes[0].lines[0].get_ydata()) == data["y"]


def test_sweep_series_over_two_axes_summarises_the_other_axis():
    H = load_model("bouncing_ball")
    result = sweep(H, parse_grid(H, ["e=0.5:0.8:2", "h0=1:10:3"]), workers=1, t_end=3.0)
    data = sweep_series(result, x="e", metric="impacts")
    for k, e in enumerate(data["x"]):
        values = [r["metrics"]["impacts"] for r in result.runs if r["point"]["e"] == e]
        assert data["max"][k] == max(values) and data["min"][k] == min(values)
        assert data["mean"][k] == pytest.approx(sum(values) / len(values))
    fig = plot_sweep(result, x="e", metric="impacts", title="Fig. 15-like")
    assert {line.get_label() for line in fig.axes[0].lines} == {"max", "mean", "min"}


def test_string_metrics_are_drawn_as_categories():
    rows = [{"point": {"a": float(i)}, "metrics": {"case": "UL"[i % 2]}} for i in range(6)]
    rows.append({"point": {"a": 9.0}, "metrics": {"case": None}})
    data = sweep_series(rows, x="a", metric="case")
    assert data["x"] == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    fig = plot_sweep(rows, x="a", metric="case")
    assert [t.get_text() for t in fig.axes[0].get_yticklabels()] == ["L", "U"]
    assert not math.isnan(fig.axes[0].collections[0].get_offsets()[0][1])
