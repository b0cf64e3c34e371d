"""Check ``graph``: dead edges, unreachable modes, sink modes not marked terminal.

* ``dead-edge`` (warning): no state of the source mode (bounds and invariant) where the
  edge is taken (its guard holds in the simulator's just-after sense and no edge of
  better priority fires): z3 proves it unsatisfiable.
  There is no witness state, since none exists.
* ``unreachable-mode`` (warning): no path of live edges (edges not proved dead) leads
  from the initial mode to it. This is graph reachability, an over-approximation: a
  mode reported reachable may still be unreachable by any run (see ``hybrid reach``).
* ``sink`` (warning): a mode that is not terminal and has no live edge out: a run that
  enters it can never leave.

Example
-------
>>> from hybrid import ModelBuilder
>>> from verify.checks._base import CheckContext
>>> b = ModelBuilder("chain")
>>> x = b.variable("x")
>>> b.mode("a", flow={x: 1}, invariant=x <= 1)
>>> b.mode("b", flow={x: 0})
>>> b.mode("c", flow={x: 0}, terminal=True)
>>> b.edge("ab", "a", "b", guard=x >= 1)
>>> b.edge("ac", "a", "c", guard=x >= 2)
>>> b.initial("a", {x: 0})
>>> [(f.kind, f.mode, f.edges) for f in run(CheckContext(b.build(), timeout=2.0))]
[('dead-edge', 'a', ('ac',)), ('unreachable-mode', 'c', ()), ('sink', 'b', ())]
"""
from __future__ import annotations

import networkx as nx

from ..findings import Finding, Verdict
from ._base import CheckContext

__all__ = ["NAME", "run", "dead_edges"]

NAME = "graph"


def dead_edges(ctx: CheckContext) -> tuple[list[str], list[Finding]]:
    """Ids of the edges proved dead, and the findings (dead edges, unknowns)."""
    dead, out = [], []
    for e in ctx.model.edges:
        verdict, _, _, reason = ctx.search([ctx.domain(e.source), ctx.taken(e.id)], witness=False)
        if verdict is Verdict.HOLDS:
            dead.append(e.id)
            out.append(Finding(NAME, "warning", "dead-edge", e.source, (e.id,),
                               f"edge '{e.id}' ({e.source} -> {e.target}) can never fire: "
                               f"its guard never holds inside mode '{e.source}', or an edge of "
                               "better priority always fires there first"))
        elif verdict is Verdict.UNKNOWN:
            out.append(Finding(NAME, "warning", "unknown", e.source, (e.id,),
                               f"could not decide whether edge '{e.id}' can fire: {reason}"))
    return dead, out


def run(ctx: CheckContext) -> list[Finding]:
    """Dead edges, then unreachable modes, then sinks, in model order."""
    H = ctx.model
    dead, out = dead_edges(ctx)
    live = nx.DiGraph()
    live.add_nodes_from(m.id for m in H.modes)
    live.add_edges_from((e.source, e.target) for e in H.edges if e.id not in dead)
    reachable = nx.descendants(live, H.initial_mode) | {H.initial_mode}
    for m in H.modes:
        if m.id not in reachable:
            out.append(Finding(NAME, "warning", "unreachable-mode", m.id, (),
                               f"mode '{m.id}' cannot be reached from the initial mode "
                               f"'{H.initial_mode}' along edges that can fire"))
    for m in H.modes:
        if m.terminal:
            continue
        out_edges = H.out_edges(m.id)
        if not any(e.id not in dead for e in out_edges):
            why = ("has no outgoing edge" if not out_edges else
                   f"has only dead outgoing edges ({', '.join(e.id for e in out_edges)})")
            out.append(Finding(NAME, "warning", "sink", m.id, tuple(e.id for e in out_edges),
                               f"mode '{m.id}' {why} but is not marked terminal: a run "
                               "that enters it never leaves"))
    return out
