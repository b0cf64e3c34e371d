"""Check ``zeno``: cycles of edges that can fire without time passing.

A cycle of edges ``e1 -> e2 -> ... -> en -> e1`` is *instantaneous* at a state ``x`` when
``e1`` is taken at ``x`` and, after each reset, the next edge is taken at once on the
post-state (its guard holds in the simulator's just-after sense, so a guard on its
boundary with the flow leaving it does not fire, and no edge of better priority fires),
``e1`` again after ``en``. The check first links each edge to the edges
that can fire right after it (one query per pair), then examines each cycle of that
graph up to :data:`MAX_LENGTH` edges: ``S`` is the set of states from which the whole
cycle fires instantly.

Classification, when ``S`` is not empty (``R`` is the cycle's composed reset):

* ``livelock`` (error): every state of ``S`` that ``R`` moves is mapped into ``S`` again,
  so the cycle fires forever at one instant (a self-loop ``x >= 0 -> x := x + 1``); or
  ``S`` has fixed points of ``R`` that are not thin (below): the state does not change and
  the cycle fires forever (thermostat thresholds that overlap).
* ``zeno`` (warning): the fixed points of ``R`` in ``S`` lie where an atom function of a
  guard along the cycle, or a component of ``R(x) - x``, is zero, while the firing set of
  ``e1`` does not: a thin set, reached only as the limit of ever shorter dwell times (the
  bouncing ball at ``h = v = 0``, the water tanks at ``x1 = x2 = 0``). Simulations end
  with status ``zeno``.
* ``instant-chain`` (info): ``S`` has no fixed point and some states of ``S`` leave it
  after one round: the cycle can fire a few times in a row without time passing (an
  angle shifted by one pitch until it lies in range) but not forever.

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
from ._base import CheckContext, show
from ._conditions import AllOf, Negation, at
from ._semantics import after_reset, atom_functions

__all__ = ["NAME", "run", "instant_successors", "MAX_LENGTH", "MAX_CYCLES"]

NAME = "zeno"
MAX_LENGTH = 4
"""Longest cycle examined, in edges."""
MAX_CYCLES = 200
"""Most cycles examined; beyond, an info finding says the search was cut short."""


def _pair(ctx: CheckContext, e: Edge, f: Edge) -> list:
    after = AllOf((ctx.domain(e.target), ctx.taken(f.id)))
    return [ctx.domain(e.source), ctx.taken(e.id), *ctx.choice_bounds(e),
            at(after, ctx.reset(e))]


def _on_short_cycles(ctx: CheckContext) -> set[tuple[str, str]]:
    """Pairs ``(e, f)`` of consecutive edges that lie on a cycle of at most MAX_LENGTH edges."""
    line = nx.DiGraph()
    line.add_nodes_from(e.id for e in ctx.model.edges)
    line.add_edges_from((e.id, f.id) for e in ctx.model.edges
                        for f in ctx.model.out_edges(e.target))
    back = {e: nx.single_source_shortest_path_length(line, e, cutoff=MAX_LENGTH - 1)
            for e in line}
    return {(e, f) for e, f in line.edges if e in back[f]}


def instant_successors(ctx: CheckContext) -> nx.DiGraph:
    """Edge ids, linked ``e -> f`` when ``f`` may be taken right after ``e``.

    Only pairs on a cycle of at most :data:`MAX_LENGTH` edges are asked about; a pair is
    linked unless z3 proves that ``f`` cannot be taken right after ``e``.
    """
    g = nx.DiGraph()
    g.add_nodes_from(e.id for e in ctx.model.edges)
    wanted = _on_short_cycles(ctx)
    for e in ctx.model.edges:
        for f in ctx.model.out_edges(e.target):
            if (e.id, f.id) in wanted and \
                    ctx.search(_pair(ctx, e, f), witness=False)[0] is not Verdict.HOLDS:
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


def _unroll(ctx: CheckContext, cycle: tuple[Edge, ...]) -> tuple[AllOf, list, dict]:
    """``S``, the pre-state map of each edge, and the map after the whole cycle."""
    y = {s: s for s in ctx.model.state_symbols}
    parts = [ctx.domain(cycle[0].source), ctx.taken(cycle[0].id)]
    pre = []
    for i, e in enumerate(cycle):
        pre.append(y)
        reset = ctx.reset(e)
        # the bounds of what the edge chooses, at its pre-state: part of S, so that S at
        # the cycle's post-state asks for values the next round may choose again
        parts += [at(b, y) for b in ctx.choice_bounds(e)]
        y = {s: reset.get(s, s).xreplace(y) for s in ctx.model.state_symbols}
        nxt = cycle[(i + 1) % len(cycle)]
        parts.append(at(AllOf((ctx.domain(e.target), ctx.taken(nxt.id))), y))
    return AllOf(tuple(parts)), pre, y


def _thin(ctx: CheckContext, cycle, fixed, pre, total) -> tuple[sp.Expr | None, bool]:
    """An expression that is zero on ``fixed`` but not on the firing set; and whether undecided."""
    state = ctx.model.state_symbols
    candidates = []
    for e, y in zip(cycle, pre):
        candidates += [sp.expand(after_reset(f, y)) for f in atom_functions(e.guard, state)]
    candidates += [sp.expand(total[s] - s) for s in state]
    firing = [ctx.domain(cycle[0].source), ctx.taken(cycle[0].id)]
    undecided = False
    for q in dict.fromkeys(candidates):
        if q.is_number:
            continue
        on_fixed = ctx.search([fixed, sp.Ne(q, 0)], witness=False)[0]
        if on_fixed is Verdict.HOLDS:
            off_f = ctx.search([*firing, sp.Ne(q, 0)], witness=False)[0]
            if off_f is Verdict.FAILS:
                return q, False
            undecided |= off_f is Verdict.UNKNOWN
        undecided |= on_fixed is Verdict.UNKNOWN
    return None, undecided


def _finding(kind: str, ids, mode, message: str, witness) -> Finding:
    severity = {"livelock": "error", "zeno": "warning", "unknown": "warning"}.get(kind, "info")
    return Finding(NAME, severity, kind, mode, ids, message, witness)


def _examine(ctx: CheckContext, cycle: tuple[Edge, ...]) -> list[Finding]:  # noqa: C901
    ids = tuple(e.id for e in cycle)
    names = " -> ".join(ids + (ids[0],))
    mode = cycle[0].source
    S, pre, total = _unroll(ctx, cycle)
    verdict, _, _, reason = ctx.search(S, witness=False)
    if verdict is Verdict.HOLDS:
        return []
    if verdict is Verdict.UNKNOWN:
        return [_finding("unknown", ids, mode, f"could not decide whether {names} can fire "
                         f"without time passing: {reason}", None)]

    def witness(condition, found, is_exact):
        return ctx.witness(condition, found, exact=is_exact, mode=mode, edge=ids[0],
                           reset=total)

    undecided = f"the cycle {names} can fire without time passing; could not decide "
    moved = [sp.Ne(total[s], s, evaluate=False) for s in ctx.model.state_symbols
             if total[s] != s]
    moving = AllOf((S, sp.Or(*moved)))
    again = at(S, total)
    v_moving, st_moving, ex_moving, _ = ctx.search(moving) if moved else \
        (Verdict.HOLDS, None, True, "")
    if v_moving is Verdict.FAILS:
        closed = ctx.search([moving, Negation(again)], witness=False)[0]
        if closed is Verdict.HOLDS:
            return [_finding("livelock", ids, mode, (
                f"the cycle {names} fires again at once after its own resets from every "
                "state where it fires instantly: from the witness the run jumps forever "
                "without time passing (livelock)"), witness(moving, st_moving, ex_moving))]
        if closed is Verdict.UNKNOWN:
            return [_finding("unknown", ids, mode, undecided + "whether it fires forever",
                             witness(moving, st_moving, ex_moving))]
    fixed = AllOf((S, *[sp.Eq(total[s], s, evaluate=False) for s in ctx.model.state_symbols
                        if total[s] != s]))
    v_fixed, st_fixed, ex_fixed, _ = ctx.search(fixed)
    if v_fixed is Verdict.FAILS:
        w = witness(fixed, st_fixed, ex_fixed)
        q, unsure = _thin(ctx, cycle, fixed, pre, total)
        if q is not None:
            return [_finding("zeno", ids, mode, (
                f"the cycle {names} can fire forever without time passing only where {show(q)} = 0, "
                f"a thin part of the states where '{ids[0]}' fires: such states are reached "
                "only as the limit of ever shorter dwell times (Zeno behaviour)"), w)]
        if unsure:
            return [_finding("unknown", ids, mode, undecided +
                             "whether only in the limit (Zeno) or at once (livelock)", w)]
        return [_finding("livelock", ids, mode, (
            f"the cycle {names} leaves the witness state unchanged and fires again at once: "
            "the run jumps forever without time passing (livelock)"), w)]
    if v_fixed is Verdict.UNKNOWN or v_moving is Verdict.UNKNOWN:
        _, state, exact, _ = ctx.search(S)   # the witness, now that one is reported
        return [_finding("unknown", ids, mode, undecided + "whether it fires forever",
                         witness(S, state, exact))]
    if any(e.choose for e in cycle):   # the next round may choose other values: the
        # tests above held the choices fixed, so "not forever" is not shown
        return [_finding("unknown", ids, mode, undecided + "whether it fires forever: its "
                         "nondeterministic resets may choose other values in the next "
                         "round", witness(moving, st_moving, ex_moving))]
    return [_finding("instant-chain", ids, mode, (
        f"the cycle {names} can fire several times in a row without time passing (an angle "
        "shifted by one pitch until it is in range, say), but not forever: from some of "
        "these states the next round does not fire"), witness(moving, st_moving, ex_moving))]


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
