"""Figures of a model's declared analyses (the paper's Figs. 14 and 15) and of coverage.

* :func:`plot_analysis`: for an analysis over one axis (Fig. 14), each numeric metric
  against the axis, every run a dot coloured by its *case*, and the case itself on a
  strip below; for an analysis with a ``group`` axis (Fig. 15), the minimum, mean and
  maximum over the group at each value, the maximum marked in the colour of the case of
  the run that attains it, and the share of each case at each value.
* :func:`coverage_counts` and :func:`plot_coverage`: how many runs of each sweep entered
  each mode and took each edge, as a heat map (never-exercised ones marked).

The *case* of a run is the first categorical metric of the analysis (strings, or
integers with few values, such as the paper's interaction case); without one it is the
run's status. Runs whose metric has no value (the synchronizer's ``t_sum`` of a run that
never engages) are counted in the axis title rather than silently dropped.

Example
-------
>>> from hybrid import load_model
>>> from hybrid.grid import parse_grid
>>> from hybrid.sweeps import sweep
>>> H = load_model("bouncing_ball")
>>> rows = sweep(H, parse_grid(H, ["e=0.5:0.9:5"]), workers=1, t_end=3.0).runs
>>> case_metric(rows, ["impacts"])
'impacts'
>>> fig = plot_analysis(rows, x="e", metrics=["impacts"])
>>> [ax.get_ylabel() for ax in fig.axes]
['impacts']
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from hybrid.automaton import HybridAutomaton

from .figures import sweep_series

__all__ = ["case_metric", "case_values", "plot_analysis", "coverage_counts", "plot_coverage",
           "CASE_COLORS"]

CASE_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
               "#7f7f7f", "#bcbd22", "#17becf")
"""Colours of the cases, in the order of :func:`case_values`."""

_MAX_CATEGORIES = 10


def _metric(row: Mapping[str, Any], name: str) -> Any:
    if name == "status":
        return row.get("status")
    return (row.get("metrics") or {}).get(name)


def _x(row: Mapping[str, Any], name: str) -> Any:
    point = row.get("point") or {}
    return point[name] if name in point else (row.get("parameters") or {}).get(name)


def _is_categorical(values: Sequence[Any]) -> bool:
    present = [v for v in values if v is not None]
    if not present:
        return False
    if all(isinstance(v, str) for v in present):
        return True
    return (all(isinstance(v, int) and not isinstance(v, bool) for v in present)
            and len(set(present)) <= _MAX_CATEGORIES)


def case_metric(rows: Sequence[Mapping[str, Any]], metrics: Iterable[str]) -> str:
    """The metric that gives each run its case: the first categorical one, else ``status``."""
    for name in metrics:
        if _is_categorical([_metric(r, name) for r in rows]):
            return name
    return "status"


def case_values(rows: Sequence[Mapping[str, Any]], case: str) -> list[Any]:
    """The distinct cases in display order (numbers ascending, then text, ``None`` last)."""
    values = {_metric(r, case) for r in rows}
    known = sorted((v for v in values if v is not None),
                   key=lambda v: (isinstance(v, str), v if not isinstance(v, str) else 0,
                                  str(v)))
    return known + ([None] if None in values else [])


def _colour(values: list[Any], value: Any) -> str:
    if value is None:
        return "#bbbbbb"
    return CASE_COLORS[values.index(value) % len(CASE_COLORS)]


def _case_label(case: str, value: Any) -> str:
    return f"{case} = {'none' if value is None else value}"


def _numeric(rows, name) -> bool:
    values = [_metric(r, name) for r in rows]
    return any(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values) \
        and not _is_categorical(values)


def plot_analysis(rows: Sequence[Mapping[str, Any]], *, x: str, metrics: Sequence[str],
                  group: str | None = None, case: str | None = None,
                  title: str | None = None) -> Figure:
    """The figure of one declared analysis: Fig. 14 without ``group``, Fig. 15 with it.

    Parameters
    ----------
    rows : sequence of sweep lines (dicts with ``point``, ``metrics``, ``status``)
    x : str
        The parameter on the horizontal axis.
    metrics : sequence of str
        The analysis's metrics; the numeric ones get a panel each.
    group : str, optional
        A parameter summarised (min, mean, max) at each ``x``.
    case : str, optional
        The metric that colours the points (default :func:`case_metric`).
    title : str, optional
    """
    rows = list(rows)
    case = case or case_metric(rows, metrics)
    numeric = [m for m in metrics if m != case and _numeric(rows, m)]
    cases = case_values(rows, case)
    panels = len(numeric) + 1
    fig = Figure(figsize=(7.5, 1.0 + 2.1 * panels), layout="constrained")
    axes = fig.subplots(panels, 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, numeric):
        if group is None:
            _dots(ax, rows, x, name, case, cases)
        else:
            _band(ax, rows, x, name, case, cases)
    if group is None:
        _strip(axes[-1], rows, x, case, cases)
    else:
        _shares(axes[-1], rows, x, case, cases)
    axes[-1].set_xlabel(x)
    handles = [axes[-1].scatter([], [], s=18, color=_colour(cases, v), label=_case_label(case, v))
               for v in cases]
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(cases), 6),
               fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def _missing_note(ax, rows, name: str) -> None:
    missing = [r for r in rows if _metric(r, name) is None]
    if missing:
        statuses = sorted({str(r.get("status")) for r in missing})
        ax.set_title(f"{len(missing)} of {len(rows)} runs have no {name} "
                     f"(status {', '.join(statuses)})", fontsize=8, loc="right", color="0.35")


def _dots(ax, rows, x: str, name: str, case: str, cases: list) -> None:
    pts = sorted(((_x(r, x), _metric(r, name), _metric(r, case)) for r in rows
                  if _metric(r, name) is not None and _x(r, x) is not None),
                 key=lambda p: p[0])
    if pts:
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color="0.75", linewidth=0.7, zorder=1)
        ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=11, zorder=2,
                   c=[_colour(cases, p[2]) for p in pts])
    ax.set_ylabel(name)
    ax.grid(True, linewidth=0.3)
    _missing_note(ax, rows, name)


def _strip(ax, rows, x: str, case: str, cases: list) -> None:
    pts = [(_x(r, x), _metric(r, case)) for r in rows if _x(r, x) is not None]
    ax.scatter([p[0] for p in pts], [cases.index(p[1]) for p in pts], s=14,
               c=[_colour(cases, p[1]) for p in pts])
    ax.set_yticks(range(len(cases)), ["none" if v is None else str(v) for v in cases])
    ax.set_ylim(-0.6, len(cases) - 0.4)
    ax.set_ylabel(case)
    ax.grid(True, axis="x", linewidth=0.3)


def _band(ax, rows, x: str, name: str, case: str, cases: list) -> None:
    data = sweep_series(rows, x=x, metric=name)
    if "mean" not in data:  # nothing else varies: one run per value
        return _dots(ax, rows, x, name, case, cases)
    ax.fill_between(data["x"], data["min"], data["max"], color="C0", alpha=0.15, linewidth=0,
                    label="min–max")
    ax.plot(data["x"], data["mean"], color="C0", linewidth=1.2, label="mean")
    ax.plot(data["x"], data["min"], color="0.5", linewidth=0.8, linestyle="--", label="min")
    best: dict[Any, tuple[float, Any]] = {}
    for r in rows:
        value, xv = _metric(r, name), _x(r, x)
        if value is None or xv is None:
            continue
        if xv not in best or value > best[xv][0]:
            best[xv] = (float(value), _metric(r, case))
    xs = sorted(best)
    ax.plot(xs, [best[v][0] for v in xs], color="0.3", linewidth=0.8, label="max")
    ax.scatter(xs, [best[v][0] for v in xs], s=22, zorder=3, edgecolors="0.2", linewidths=0.4,
               c=[_colour(cases, best[v][1]) for v in xs])
    ax.set_ylabel(name)
    ax.grid(True, linewidth=0.3)
    ax.legend(fontsize=7, loc="best", title="max marked by case", title_fontsize=7)
    _missing_note(ax, rows, name)


def _shares(ax, rows, x: str, case: str, cases: list) -> None:
    xs = sorted({_x(r, x) for r in rows if _x(r, x) is not None})
    counts = {v: np.zeros(len(xs)) for v in cases}
    index = {v: k for k, v in enumerate(xs)}
    for r in rows:
        if _x(r, x) is not None:
            counts[_metric(r, case)][index[_x(r, x)]] += 1
    totals = sum(counts.values())
    width = 0.8 * (min(np.diff(xs)) if len(xs) > 1 else 1.0)
    bottom = np.zeros(len(xs))
    for v in cases:
        share = np.divide(counts[v], totals, out=np.zeros(len(xs)), where=totals > 0)
        ax.bar(xs, share, width=width, bottom=bottom, color=_colour(cases, v), linewidth=0)
        bottom += share
    ax.set_ylim(0, 1)
    ax.set_ylabel(f"share of {case}")
    ax.grid(True, axis="y", linewidth=0.3)


# -- coverage -----------------------------------------------------------------------------
def coverage_counts(H: HybridAutomaton, sources: Mapping[str, Sequence[Mapping[str, Any]]]
                    ) -> dict[str, Any]:
    """Runs per source that entered each mode and took each edge.

    Parameters
    ----------
    H : HybridAutomaton
    sources : mapping of name to run lines
        Each run needs ``modes`` and ``events`` (with ``edge``), as a sweep line has.

    Returns
    -------
    dict
        ``{"sources": [...], "runs": {source: n}, "modes": {mode: {source: count}},
        "edges": {edge: {source: count}}}``, modes and edges in model order.

    Example
    -------
    >>> from hybrid import load_model, simulate
    >>> H = load_model("thermostat")
    >>> c = coverage_counts(H, {"default": [simulate(H, t_end=30).to_json()]})
    >>> c["edges"]["turn_on"], c["modes"]["on"]
    ({'default': 1}, {'default': 1})
    """
    names = list(sources)
    modes = {m.id: dict.fromkeys(names, 0) for m in H.modes}
    edges = {e.id: dict.fromkeys(names, 0) for e in H.edges}
    for name, rows in sources.items():
        for row in rows:
            for m in set(row.get("modes") or ()):
                if m in modes:
                    modes[m][name] += 1
            for e in {ev["edge"] for ev in row.get("events") or ()}:
                if e in edges:
                    edges[e][name] += 1
    return {"sources": names, "runs": {n: len(sources[n]) for n in names},
            "modes": modes, "edges": edges}


def plot_coverage(counts: Mapping[str, Any], *, title: str | None = None) -> Figure:
    """Heat map of :func:`coverage_counts`: runs per mode and per edge, for each source.

    Cells show the number of runs (colour on a log scale); a cell no run reached is white
    with a dot, and a mode or edge that no source exercised has its name in red.
    """
    sources = list(counts["sources"])
    fig = Figure(figsize=(max(7.0, 0.17 * len(counts["edges"]) + 2.5),
                          2.2 + 0.7 * len(sources)), layout="constrained")
    axes = fig.subplots(2, 1, squeeze=False)[:, 0]
    peak = max([1] + [c for kind in ("modes", "edges") for cell in counts[kind].values()
                      for c in cell.values()])
    image = None
    for ax, kind in zip(axes, ("modes", "edges")):
        names = list(counts[kind])
        grid = np.array([[counts[kind][n][s] for n in names] for s in sources], dtype=float)
        masked = np.ma.masked_less(grid, 1)
        image = ax.imshow(masked, aspect="auto", cmap="viridis",
                          norm=LogNorm(vmin=1, vmax=max(peak, 2)), interpolation="nearest")
        ax.set_facecolor("#ffffff")
        zero_r, zero_c = np.nonzero(grid < 1)
        ax.scatter(zero_c, zero_r, s=5, color="#d62728", marker="o", linewidths=0)
        ax.set_yticks(range(len(sources)), [f"{s} ({counts['runs'][s]})" for s in sources],
                      fontsize=7)
        ax.set_xticks(range(len(names)), names, rotation=90, fontsize=7)
        for label, col in zip(ax.get_xticklabels(), grid.T):
            if not col.any():
                label.set_color("#d62728")
        ax.set_title(f"{kind}: runs that {'entered' if kind == 'modes' else 'took'} each "
                     "(red: none)", fontsize=8, loc="left")
    if image is not None:
        fig.colorbar(image, ax=list(axes), label="runs", shrink=0.8)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig

