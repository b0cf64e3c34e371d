"""Check ``zeno``: cycles of edges that can fire without time passing.

A cycle of edges ``e1 -> e2 -> ... -> en -> e1`` is *instantaneous* at a state ``x`` when
``e1`` fires at ``x`` and, after each reset, the next edge fires at once on the post-state
(in the simulator's just-after sense: a guard on its boundary with the flow leaving it
does not fire), ``e1`` again after ``en``. The check first links each edge to the edges
that can fire right after it (one query per pair), then examines each cycle of that
graph up to :data:`MAX_LENGTH` edges: ``S`` is the set of states from which the whole
cycle fires instantly.

Classification, when ``S`` is not empty:

* ``zeno`` (warning): ``S`` is a thin part of the states where ``e1`` fires, namely it lies
  where an atom function of a guard along the cycle, or a component of the cycle's
  displacement, is zero, while the firing set does not. Such states are only reached
  as the limit of ever shorter dwell times: the bouncing ball at ``h = v = 0``, the
  water tanks at ``x1 = x2 = 0``. Simulations end with status ``zeno``.
* ``livelock`` (error): otherwise. From the witness the cycle fires again immediately,
  forever, at one instant (a self-loop whose guard still holds after its own reset).

Example
-------
>>> from hybrid.registry import load_model
>>> from verify.checks._base import CheckContext
>>> [(f.kind, f.severity, f.witness.state) for f in run(CheckContext(
...     load_model("bouncing_ball"), timeout=2.0))]
[('zeno', 'warning', mappingproxy({'h': 0, 'v': 0}))]
"""
from __future__ import annotations

import networkx as nx
import sympy as sp

from hybrid.automaton import Edge

from ..findings import Finding, Verdict
from ._base import CheckContext
from ._semantics import after_reset, atom_functions

__all__ = ["NAME", "run", "instant_successors", "MAX_LENGTH", "MAX_CYCLES"]

NAME = "zeno"
MAX_LENGTH = 4
"""Longest cycle examined, in edges."""
MAX_CYCLES = 200
"""Most cycles examined; beyond, an info finding says the search was cut short."""


def _pair(ctx: CheckContext, e: Edge, f: Edge) -> sp.Basic:
    after = sp.And(ctx.domain(e.target), ctx.fires(f.id))
    return sp.And(ctx.domain(e.source), ctx.fires(e.id), after_reset(after, e.reset))


def instant_successors(ctx: CheckContext) -> nx.DiGraph:
    """Edge ids, linked ``e -> f`` when ``f`` may fire right after ``e`` (not proved not to)."""
    g = nx.DiGraph()
    g.add_nodes_from(e.id for e in ctx.model.edges)
    for e in ctx.model.edges:
        for f in ctx.model.out_edges(e.target):
            if ctx.search(_pair(ctx, e, f))[0] is not Verdict.HOLDS:
                g.add_edge(e.id, f.id)
    return g


def _cycles(ctx: CheckContext, g: nx.DiGraph) -> list[tuple[Edge, ...]]:
    order = {e.id: i for i, e in enumerate(ctx.model.edges)}
    out = set()
    for cycle in nx.simple_cycles(g, length_bound=MAX_LENGTH):
        k = min(range(len(cycle)), key=lambda i: order[cycle[i]])
        out.add(tuple(cycle[k:] + cycle[:k]))
    ranked = sorted(out, key=lambda c: (len(c), [order[i] for i in c]))
    return [tuple(ctx.model.edge(i) for i in c) for c in ranked]


def _unroll(ctx: CheckContext, cycle: tuple[Edge, ...]) -> tuple[sp.Basic, list, dict]:
    """``S``, the pre-state map of each edge, and the map after the whole cycle."""
    y = {s: s for s in ctx.model.state_symbols}
    parts = [ctx.domain(cycle[0].source), ctx.fires(cycle[0].id)]
    pre = []
    for i, e in enumerate(cycle):
        pre.append(y)
        y = {s: e.reset.get(s, s).xreplace(y) for s in ctx.model.state_symbols}
        nxt = cycle[(i + 1) % len(cycle)]
        parts.append(after_reset(sp.And(ctx.domain(e.target), ctx.fires(nxt.id)), y))
    return sp.And(*parts), pre, y


def _thin(ctx: CheckContext, cycle, S, pre, total) -> tuple[sp.Expr | None, bool]:
    """An expression that is zero on ``S`` but not on the firing set; and whether undecided."""
    state = ctx.model.state_symbols
    candidates = []
    for e, y in zip(cycle, pre):
        candidates += [sp.expand(after_reset(f, y)) for f in atom_functions(e.guard, state)]
    candidates += [sp.expand(total[s] - s) for s in state]
    firing = sp.And(ctx.domain(cycle[0].source), ctx.fires(cycle[0].id))
    undecided = False
    for q in dict.fromkeys(candidates):
        if q.is_number:
            continue
        on_s = ctx.search(sp.And(S, sp.Ne(q, 0)))[0]
        if on_s is Verdict.HOLDS:
            off_f = ctx.search(sp.And(firing, sp.Ne(q, 0)))[0]
            if off_f is Verdict.FAILS:
                return q, False
            undecided |= off_f is Verdict.UNKNOWN
        undecided |= on_s is Verdict.UNKNOWN
    return None, undecided


def _examine(ctx: CheckContext, cycle: tuple[Edge, ...]) -> list[Finding]:
    ids = tuple(e.id for e in cycle)
    names = " -> ".join(ids + (ids[0],))
    mode = cycle[0].source
    S, pre, total = _unroll(ctx, cycle)
    verdict, state, exact, reason = ctx.search(S)
    if verdict is Verdict.HOLDS:
        return []
    if verdict is Verdict.UNKNOWN:
        return [Finding(NAME, "warning", "unknown", mode, ids,
                        f"could not decide whether {names} can fire without time "
                        f"passing: {reason}")]
    witness = ctx.witness(S, state, exact=exact, mode=mode, edge=ids[0], reset=total)
    q, undecided = _thin(ctx, cycle, S, pre, total)
    if q is not None:
        return [Finding(NAME, "warning", "zeno", mode, ids,
                        f"the cycle {names} can fire again without time passing only where "
                        f"{q} = 0, a thin part of the states where '{ids[0]}' fires: such "
                        "states are reached only as the limit of ever shorter dwell times "
                        "(Zeno behaviour)", witness)]
    if undecided:
        return [Finding(NAME, "warning", "unknown", mode, ids,
                        f"the cycle {names} can fire without time passing; could not "
                        "decide whether only in the limit (Zeno) or at once (livelock)",
                        witness)]
    return [Finding(NAME, "error", "livelock", mode, ids,
                    f"the cycle {names} can fire again at once after its own resets: from "
                    "the witness state the run jumps forever without time passing "
                    "(livelock)", witness)]


def run(ctx: CheckContext) -> list[Finding]:
    """Instantaneous cycles, shortest first."""
    cycles = _cycles(ctx, instant_successors(ctx))
    out: list[Finding] = []
    for cycle in cycles[:MAX_CYCLES]:
        out += _examine(ctx, cycle)
    if len(cycles) > MAX_CYCLES:
        out.append(Finding(NAME, "info", "truncated", None, (),
                           f"{len(cycles)} candidate cycles; only the first {MAX_CYCLES} "
                           "were examined"))
    return out
