"""The figures of a report, drawn from its data: the mode graph, the default run's
trajectory, one figure per declared analysis, and the coverage.

Example
-------
>>> list(FIGURES)
['mode_graph', 'trajectory', 'analysis-NAME', 'coverage']
"""
from __future__ import annotations

from typing import TYPE_CHECKING

__all__ = ["report_figures", "FIGURES"]

if TYPE_CHECKING:  # pragma: no cover
    from .data import ReportData

FIGURES = ("mode_graph", "trajectory", "analysis-NAME", "coverage")
"""The figures of a report, in the order its pages show them."""


def report_figures(data: "ReportData") -> dict[str, tuple[str, str]]:
    """The report's figures: name -> (caption, SVG text), in the order the pages show them.

    ``mode_graph`` (arrows no run took dashed), ``trajectory`` (the default run, Fig. 12),
    ``analysis-NAME`` for each declared analysis (Figs. 14 and 15), ``coverage`` and, for
    a model with a specification, ``reachset`` (the flowpipe).
    """
    from .analysis_figures import plot_analysis, plot_coverage
    from .figures import figure_bytes, plot_trace
    from .graph_layout import mode_graph_svg
    H = data.model

    def svg(fig) -> str:
        return figure_bytes(fig, "svg").decode("utf-8")

    taken = {e for e, cell in data.coverage["edges"].items() if any(cell.values())}
    unused = {e.id: "unused" for e in H.edges if e.id not in taken}
    out = {"mode_graph": (f"Mode graph of {H.name}: edges labelled by id, self-loops above "
                          "their mode; dashed: no simulated run took it",
                          mode_graph_svg(H, edge_classes=unused,
                                         engine=data.options.graph_engine))}
    tr = data.default_run
    out["trajectory"] = (f"Default run ({tr.engine} engine): every state variable, the modes "
                         "shaded and labelled, events dotted",
                         svg(plot_trace(tr, variables=data.options.variables,
                                        points_per_segment=60)))
    for item in data.analyses:
        a = item.analysis
        fig = plot_analysis(data.analysis_rows(item), x=a.x, metrics=a.metrics, group=a.group,
                            case=item.case, title=a.title)
        out[f"analysis-{a.name}"] = (f"{a.title}: {a.description}" if a.description
                                     else a.title, svg(fig))
    out["coverage"] = ("Coverage: runs of each source that entered each mode and took each "
                       "edge", svg(plot_coverage(data.coverage)))
    if data.safety is not None and len(data.safety.pipe):
        from .reachset_figures import plot_flowpipe, plot_variables
        pair = plot_variables(H, data.safety)
        out["reachset"] = (f"Reachable set ({data.safety.verdict}): the flowpipe's boxes in "
                           f"the plane ({pair[0]}, {pair[1]}), simulated runs from the initial "
                           "set over them", svg(plot_flowpipe(H, data.safety, pair)))
    return out
