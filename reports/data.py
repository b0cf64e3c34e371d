"""The records of a report: its options, what its analyses computed, what it wrote.

:func:`reports.pipeline.collect` fills a :class:`ReportData`; the renderers
(:mod:`reports.html`, :mod:`reports.report_md`, :mod:`reports.report_json`) read it;
:func:`reports.report.render_report` returns a :class:`ReportResult`.

Example
-------
>>> ReportOptions().to_dict()["engines_compared"]
100
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hybrid.automaton import Analysis, HybridAutomaton
from hybrid.trace import Trace
from verify.check import DEFAULT_TIMEOUT

__all__ = ["ReportOptions", "AnalysisRuns", "ReportData", "ReportResult", "DEFAULT_COMPARE"]

DEFAULT_COMPARE = 100
"""Runs of the cross-check's sweep that the second engine reruns, evenly spread."""


@dataclass(frozen=True)
class ReportOptions:
    """How the report's analyses run (all keyword-only in :func:`render_report`)."""

    engine: str = "exact"
    timeout: float = DEFAULT_TIMEOUT
    depth: int | None = None
    loops: int | None = None
    t_end: float = 100.0
    max_events: int = 10_000
    graph_engine: str = "auto"
    variables: tuple[str, ...] | None = None
    """The variables the trajectory figure draws (default: all)."""
    compare: int | None = DEFAULT_COMPARE
    """Runs of the cross-check that the second engine reruns (``None``: all)."""

    def to_dict(self) -> dict[str, Any]:
        return {"engine": self.engine, "check_timeout": self.timeout, "reach_depth": self.depth,
                "reach_loops": self.loops, "t_end": self.t_end,
                "max_events": self.max_events,
                "trajectory_variables": None if self.variables is None else list(self.variables),
                "engines_compared": self.compare}


@dataclass(frozen=True)
class AnalysisRuns:
    """A declared analysis and the indices of its runs in the report's sweep."""

    analysis: Analysis
    indices: tuple[int, ...]
    case: str


@dataclass(frozen=True)
class ReportData:
    """Everything a report shows, as computed by :func:`reports.pipeline.collect`.

    The checks, reachability and cross-check results are their ``to_dict()`` documents
    (``None`` with a reason in ``unavailable`` when that part of the toolkit is missing).
    """

    model: HybridAutomaton
    options: ReportOptions
    checks: dict[str, Any]
    reach: dict[str, Any] | None
    crosscheck: dict[str, Any] | None
    default_run: Trace
    runs: tuple[dict[str, Any], ...] = field(repr=False)
    analyses: tuple[AnalysisRuns, ...]
    coverage: dict[str, Any]
    unavailable: dict[str, str]
    timings: dict[str, float]
    figures: dict[str, tuple[str, str]] | None = field(default=None, repr=False)
    """:func:`reports.report_figures.report_figures` of this data, when already drawn."""
    failed: tuple[str, ...] = ()
    """Parts that raised an error (their reason in ``unavailable``), as opposed to parts
    missing from the installation."""
    safety: Any = None
    """The :class:`verify.reachsets.SafetyResult` of the model's specification (None when
    the model has none)."""

    def analysis_rows(self, item: AnalysisRuns) -> list[dict[str, Any]]:
        """The sweep lines of one analysis, in its grid order."""
        return [self.runs[i] for i in item.indices]


@dataclass(frozen=True)
class ReportResult:
    """What :func:`reports.report.render_report` wrote: the directory, its files, the
    summary, timings."""

    out_dir: str
    files: tuple[str, ...]
    summary: dict[str, Any]
    timings: dict[str, float]
