"""The figure of a safety verdict: the flowpipe's 2-D projection with simulated runs over it.

Each box of the flowpipe (:class:`verify.reachsets.Flowpipe`) is drawn as a rectangle in
the plane of two variables (``t`` may be one), coloured by mode; over it, runs simulated
from the corners, the centre and seeded random points of the initial set, and the
counterexample of an ``unsafe`` verdict in red. Every run must stay inside the boxes: the
picture shows the enclosure's tightness and its soundness at a glance.

Example
-------
>>> from hybrid.registry import load_model
>>> from verify.reachsets import verify_safety
>>> H = load_model("gearbox")
>>> fig = plot_flowpipe(H, verify_safety(H), ("px", "py"), runs=4)
>>> fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()
('px [m]', 'py [m]')
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import sympy as sp
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from hybrid.automaton import HybridAutomaton
from hybrid.io import write_atomic
from hybrid.printing import pretty
from hybrid.sets import region_box
from hybrid.simulation import simulate
from verify.reachsets.falsify import candidates

from .figures import figure_bytes, format_of

__all__ = ["plot_flowpipe", "flowpipe_figure", "plot_variables", "DEFAULT_RUNS"]

DEFAULT_RUNS = 20
"""Simulated runs drawn over the flowpipe."""

_COLOURS = ("#9ecae1", "#fdae6b", "#a1d99b", "#bcbddc", "#fdd0a2", "#c7e9c0")


def plot_flowpipe(H: HybridAutomaton, result, variables: Sequence[str], *,
                  runs: int = DEFAULT_RUNS) -> Figure:
    """The projection of ``result.pipe`` on ``variables`` (two names) with ``runs``
    simulated runs (see the module docstring)."""
    pipe = result.pipe
    names = list(pipe.variables)
    units = {v.name: v.unit for v in H.variables}
    fig = Figure(figsize=(7.0, 5.0))
    ax = fig.add_subplot(1, 1, 1)
    modes = pipe.modes()
    colour = {m: _COLOURS[k % len(_COLOURS)] for k, m in enumerate(modes)}

    def column(seg, name):
        return seg.times if name == "t" and "t" not in names else \
            seg.boxes[:, names.index(name), :]
    for mode in modes:
        rects = []
        for seg in pipe.segments:
            if seg.mode != mode:
                continue
            xs, ys = column(seg, variables[0]), column(seg, variables[1])
            rects += [Rectangle((x[0], y[0]), x[1] - x[0], y[1] - y[0])
                      for x, y in zip(xs, ys)]
        ax.add_collection(PatchCollection(rects, facecolor=colour[mode], edgecolor="#4a6fa5",
                                          linewidth=0.4, alpha=0.6, label=mode))
    for k, (mode, state, params) in enumerate(candidates(result.starts, result.starts, runs)):
        tr = simulate(H, parameters=params, initial=state, mode=mode, t_end=result.horizon,
                      max_events=result.max_jumps)
        _draw_run(ax, tr, variables, "#222222", 0.6, "simulated runs" if k == 0 else None)
    ce = result.counterexample
    if ce:
        tr = simulate(H, parameters=ce["parameters"], initial=ce["initial"], mode=ce["mode"],
                      t_end=result.horizon, max_events=result.max_jumps)
        _draw_run(ax, tr, variables, "#d62728", 1.4, "counterexample")
        hit = ce["hit"]
        point = [hit["t"] if v == "t" and "t" not in names else hit["state"][v]
                 for v in variables]
        ax.plot(*point, "o", color="#d62728", markersize=5)
    ax.autoscale_view()
    _forbidden(ax, H, result, variables)
    ax.set_xlabel(_label(variables[0], units))
    ax.set_ylabel(_label(variables[1], units))
    ax.set_title(f"{result.model}: {result.verdict} ({pipe.pieces} sets)", fontsize=10)
    ax.grid(True, linewidth=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig


def plot_variables(H: HybridAutomaton, result) -> tuple[str, str]:
    """The plane a report draws: two variables the forbidden set names (``t`` first when
    it names one only), else the first two state variables."""
    names = [v.name for v in H.variables]
    used = [n for n in names if any(n in {s.name for s in r.condition.free_symbols}
                                    for r in result.regions)]
    used = [n for n in used if n != "t"]
    if len(used) >= 2:
        return used[0], used[1]
    if used:
        return "t", used[0]
    return (names[0], names[1]) if len(names) > 1 else ("t", names[0])


def _forbidden(ax, H: HybridAutomaton, result, variables) -> None:
    """Shade the forbidden set where it is a bound on one of the plotted variables (its
    other conjuncts are not drawn), widening the view to show it beside the flowpipe."""
    symbols = {v.name: v.symbol for v in H.variables}
    t = symbols.get("t", sp.Symbol("t", real=True))
    values = H.parameter_substitution()
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    limits = [[x0, x1], [y0, y1]]
    for region in result.regions:
        names = {s.name for s in region.condition.free_symbols}
        for axis, name in enumerate(variables):
            if names != {name}:
                continue
            sym = symbols.get(name, t)
            lo, hi = region_box(region, (sym,), values)[sym]
            lim = (x0, x1) if axis == 0 else (y0, y1)
            span = lim[1] - lim[0]
            a = max(lo, lim[0] - 0.5 * span)
            b = min(hi, lim[1] + 0.5 * span)
            if a >= b:
                continue
            shade = ax.axvspan if axis == 0 else ax.axhspan
            where = f" (in {region.mode})" if region.mode else ""
            shade(a, b, color="#d62728", alpha=0.12, linewidth=0,
                  label=f"forbidden: {pretty(region.condition)}{where}")
            limits[axis] = [min(limits[axis][0], a), max(limits[axis][1], b)]
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])


def _label(name: str, units) -> str:
    unit = units.get(name, "s" if name == "t" else "")
    return f"{name} [{unit}]" if unit else name


def _draw_run(ax, trace, variables, colour: str, width: float, label) -> None:
    names = list(trace.variables)
    for seg in trace.segments:
        t, X = seg.sample(64)
        cols = [t if v == "t" and v not in names else X[:, names.index(v)] for v in variables]
        ax.plot(np.asarray(cols[0]), np.asarray(cols[1]), color=colour, linewidth=width,
                label=label)
        label = None


def flowpipe_figure(H: HybridAutomaton, result, variables: Sequence[str],
                    path: str | Path) -> None:
    """Draw :func:`plot_flowpipe` to ``path`` (.svg or .png), written atomically."""
    fmt = format_of(path)
    write_atomic(path, figure_bytes(plot_flowpipe(H, result, variables), fmt))
