"""Figures of simulations and sweeps (matplotlib, no display, no global pyplot state).

* :func:`plot_trace`: every state variable against time in subplots sharing the time
  axis, events marked, the mode intervals shaded and labelled with the mode labels (the
  paper's Fig. 12);
* :func:`plot_sweep`: a metric against a swept parameter: a line (numbers) or a
  categorical scatter (strings, such as an interaction case), Fig. 14; when other axes
  were swept too, the maximum, minimum and mean over them at each value, Fig. 15;
* :func:`plot_summary`: the histograms of a Monte-Carlo sweep's metrics and the
  probability of each case with its 95 % interval (:func:`hybrid.summary.summarize`).

Figures are :class:`matplotlib.figure.Figure` objects built without pyplot, so they never
open a window; :func:`figure_bytes` renders SVG (reproducible: no date, fixed ids) or PNG.

Example
-------
>>> from hybrid import load_model, simulate
>>> fig = plot_trace(simulate(load_model("bouncing_ball"), t_end=3.0))
>>> [ax.get_ylabel() for ax in fig.axes]
['h [m]', 'v [m/s]']
>>> figure_bytes(fig, "svg")[:5]
b'<?xml'
"""
from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib
from matplotlib.figure import Figure

from hybrid.trace import Trace

__all__ = ["plot_trace", "plot_sweep", "plot_summary", "figure_bytes", "save_figure",
           "format_of", "FORMATS", "mode_intervals", "sweep_series"]

FORMATS = ("svg", "png")
"""Output formats, chosen by file suffix."""

_SHADES = ("#dbe9f6", "#fde9d4", "#e2f0d9", "#efe1f3", "#fbf3c9", "#e5e5e5")


def mode_intervals(trace: Trace) -> list[tuple[str, float, float]]:
    """``(mode, start, end)`` of each stay in a mode, consecutive segments merged."""
    out: list[list] = []
    for seg in trace.segments:
        if out and out[-1][0] == seg.mode and abs(out[-1][2] - seg.t0) <= 1e-12:
            out[-1][2] = seg.t1
        else:
            out.append([seg.mode, seg.t0, seg.t1])
    return [tuple(item) for item in out]


def plot_trace(trace: Trace, *, variables: Sequence[str] | None = None,
               points_per_segment: int = 200, title: str | None = None) -> Figure:
    """Trajectories of ``trace`` against time (one subplot per variable).

    Parameters
    ----------
    trace : Trace
    variables : sequence of str, optional
        Which variables to draw (default: all, in model order).
    points_per_segment : int
        Samples of each segment's dense output.
    title : str, optional
        Default: model, engine and status.
    """
    names = list(variables) if variables is not None else list(trace.variables)
    unknown = [n for n in names if n not in trace.variables]
    if unknown:
        raise ValueError(f"unknown variable(s) {', '.join(unknown)} (known: "
                         f"{', '.join(trace.variables)})")
    fig = Figure(figsize=(8.0, 1.2 + 1.5 * max(1, len(names))), layout="constrained")
    axes = fig.subplots(max(1, len(names)), 1, sharex=True, squeeze=False)[:, 0]
    intervals = mode_intervals(trace)
    span = (intervals[-1][2] - intervals[0][1]) if intervals else 0.0
    shade = {m: _SHADES[i % len(_SHADES)] for i, m in enumerate(dict.fromkeys(trace.modes))}
    for ax, name in zip(axes, names):
        col = trace.variables.index(name)
        for mode, a, b in intervals:
            ax.axvspan(a, b, color=shade[mode], linewidth=0, zorder=0)
        for seg in trace.segments:
            t, y = seg.sample(points_per_segment)
            ax.plot(t, y[:, col], color="C0", linewidth=1.2, zorder=2)
        for ev in trace.events:
            ax.axvline(ev.t, color="0.45", linewidth=0.6, linestyle=":", zorder=1)
        unit = trace.units[col] if col < len(trace.units) else ""
        ax.set_ylabel(f"{name} [{unit}]" if unit else name)
        ax.margins(x=0)
    top = axes[0]
    for mode, a, b in intervals:
        if span > 0 and (b - a) >= 0.04 * span:
            top.text((a + b) / 2, 1.02, trace.labels.get(mode, mode), ha="center",
                     va="bottom", fontsize=8, transform=top.get_xaxis_transform())
    axes[-1].set_xlabel("t")
    fig.suptitle(title if title is not None else
                 f"{trace.model} ({trace.engine}): {trace.status} at t = {trace.t_end:.6g}",
                 fontsize=10)
    return fig


def _rows(results: Any) -> list[Mapping[str, Any]]:
    return list(results.runs) if hasattr(results, "runs") else list(results)


def _value(row: Mapping[str, Any], name: str) -> Any:
    point = row.get("point") or {}
    return point[name] if name in point else (row.get("parameters") or {}).get(name)


def sweep_series(results: Any, *, x: str, metric: str) -> dict[str, Any]:
    """The data :func:`plot_sweep` draws: ``x`` values and the metric per run or summary.

    Returns ``{"x": [...], "y": [...]}`` for one swept axis, or ``{"x": [...], "max":
    [...], "min": [...], "mean": [...]}`` when other parameters vary too (numbers only).
    Runs whose metric is ``None`` are left out.
    """
    rows = _rows(results)
    pairs = [(_value(r, x), (r.get("metrics") or {}).get(metric)) for r in rows]
    pairs = [(a, b) for a, b in pairs if a is not None and b is not None]
    others = {k for r in rows for k in (r.get("point") or {}) if k != x}
    varied = [k for k in sorted(others) if len({repr(_value(r, k)) for r in rows}) > 1]
    if not varied or any(isinstance(b, str) for _, b in pairs):
        pairs.sort(key=lambda p: p[0])
        return {"x": [a for a, _ in pairs], "y": [b for _, b in pairs]}
    groups: dict[float, list[float]] = {}
    for a, b in pairs:
        groups.setdefault(a, []).append(float(b))
    xs = sorted(groups)
    return {"x": xs, "max": [max(groups[a]) for a in xs], "min": [min(groups[a]) for a in xs],
            "mean": [math.fsum(groups[a]) / len(groups[a]) for a in xs]}


def plot_sweep(results: Any, *, x: str, metric: str, title: str | None = None) -> Figure:
    """A metric of a sweep against the swept parameter ``x``.

    Parameters
    ----------
    results : SweepResult or iterable of sweep lines (dicts)
    x : str
        The parameter on the horizontal axis.
    metric : str
        The metric on the vertical axis (numbers, or strings drawn as categories).
    """
    data = sweep_series(results, x=x, metric=metric)
    fig = Figure(figsize=(7.0, 4.0), layout="constrained")
    ax = fig.subplots()
    if "mean" in data:
        ax.fill_between(data["x"], data["min"], data["max"], color="C0", alpha=0.2,
                        linewidth=0, label="min-max")
        ax.plot(data["x"], data["max"], color="C3", linewidth=1, label="max")
        ax.plot(data["x"], data["mean"], color="C0", marker="o", markersize=3, label="mean")
        ax.plot(data["x"], data["min"], color="C2", linewidth=1, label="min")
        ax.legend(fontsize=8)
    elif any(isinstance(v, str) for v in data["y"]):
        categories = sorted({str(v) for v in data["y"]})
        ax.scatter(data["x"], [categories.index(str(v)) for v in data["y"]], s=12, color="C0")
        ax.set_yticks(range(len(categories)), categories)
    else:
        ax.plot(data["x"], [float(v) for v in data["y"]], color="C0", marker="o",
                markersize=3, linewidth=1)
    ax.set_xlabel(x)
    ax.set_ylabel(metric)
    ax.grid(True, linewidth=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_summary(summary: Any, *, title: str | None = None) -> Figure:
    """One panel per numeric metric (its histogram, the mean and the 5 and 95 % quantiles
    marked) and per categorical metric (the probability of each value, with its 95 %
    Wilson interval) of a :class:`hybrid.summary.Summary`."""
    panels = [("numeric", m) for m in summary.numeric.values() if m.n] + \
             [("case", c) for c in summary.cases.values()]
    if not panels:
        raise ValueError("the summary has no metric to draw")
    cols = min(3, len(panels))
    rows = -(-len(panels) // cols)
    fig = Figure(figsize=(4.2 * cols, 3.2 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, (kind, item) in zip(axes, panels):
        if kind == "numeric":
            widths = [b - a for a, b in zip(item.edges, item.edges[1:])]
            ax.bar(item.edges[:-1], item.counts, width=widths, align="edge", color="C0",
                   linewidth=0)
            ax.axvline(item.mean, color="C3", linewidth=1, label=f"mean {item.mean:.4g}")
            for q in ("5%", "95%"):
                ax.axvline(item.quantiles[q], color="C2", linewidth=0.8, linestyle="--")
            ax.set_xlabel(item.name)
            ax.set_ylabel(f"runs (of {item.n:,})")
            ax.legend(fontsize=7)
        else:
            names = list(item.values)
            p = [item.values[v][1] for v in names]
            err = [[item.values[v][1] - item.values[v][2] for v in names],
                   [item.values[v][3] - item.values[v][1] for v in names]]
            ax.bar(range(len(names)), p, yerr=err, color="C1", capsize=3, linewidth=0)
            ax.set_xticks(range(len(names)), names)
            ax.set_xlabel(item.name)
            ax.set_ylabel(f"probability (of {item.n:,})")
        ax.grid(True, linewidth=0.3)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def figure_bytes(fig: Figure, fmt: str, *, dpi: int = 150) -> bytes:
    """The figure rendered as ``"svg"`` (reproducible) or ``"png"``."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown figure format {fmt!r} (known: {', '.join(FORMATS)})")
    buf = io.BytesIO()
    if fmt == "svg":
        with matplotlib.rc_context({"svg.hashsalt": "hybrid", "svg.fonttype": "none"}):
            fig.savefig(buf, format="svg", metadata={"Date": None})
    else:
        fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()


def format_of(path: str | Path) -> str:
    """``"svg"`` or ``"png"`` from a file name; ``ValueError`` otherwise."""
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in FORMATS:
        raise ValueError(f"{path}: figure files must end in .svg or .png")
    return suffix


def save_figure(fig: Figure, path: str | Path) -> None:
    """Write the figure to ``path`` in the format its suffix names."""
    Path(path).write_bytes(figure_bytes(fig, format_of(path)))
