"""Check ``coverage``: split triggers must be covered, and invariant exits must be guarded.

**Families.** Edges of one mode whose guards are ``T & c1``, ``T & c2``, ... with a common
set of conjuncts ``T`` (compared in canonical form) and remainders ``c_i`` that all compare
one expression (up to constants, scale, sign and ``Abs``) split one trigger ``T`` by a
condition (the paper's g2/g3/g4 split cone contact by omega_slv - omega_gr against
eps_omega). The check searches for a state of the mode where ``T`` holds and keeps
holding just after (an equality of ``T`` must persist: a state the flow only passes
through needs no edge) and no edge of the mode fires: every guard false, and none
holding in the simulator's just-after sense either. Such a state is a ``coverage-hole``
(error).

**Exits.** Where the flow leaves an inequality of the invariant (the state satisfies the
closed invariant, and the invariant is false just after: an atom ``p >= 0`` at ``p = 0``
with the first non-zero Lie derivative negative), some edge must fire; otherwise a run is
``blocked`` there (error). Terminal modes are exempt, and so is the time horizon of an
invariant (``t <= Tmax`` on a global clock, :mod:`hybrid.horizons`): the exits are
searched before it, and the horizon itself is reported as ``horizon`` (info), with a state
at it.

Example
-------
>>> from hybrid import ModelBuilder
>>> from verify.checks._base import CheckContext
>>> b = ModelBuilder("split")
>>> x, w = b.variable("x"), b.variable("w")
>>> b.mode("free", flow={x: 1, w: 0})
>>> b.mode("done", flow={x: 0, w: 0}, terminal=True)
>>> b.edge("ahead", "free", "done", guard=(x >= 1) & (w > 0))
>>> b.edge("behind", "free", "done", guard=(x >= 1) & (w < 0))
>>> b.initial("free", {x: 0, w: 1})
>>> [(f.kind, f.witness.state["w"]) for f in run(CheckContext(b.build(), timeout=2.0))]
[('coverage-hole', 0)]
"""
from __future__ import annotations

import sympy as sp

from hybrid.automaton import Edge
from hybrid.horizons import describe, global_clocks, time_bounds

from ..findings import Finding
from ._base import CheckContext, show
from sympy.core.relational import Relational

from ._conditions import Negation
from ._semantics import closure, conjuncts, core, just_after

__all__ = ["NAME", "run", "families"]

NAME = "coverage"


def _split_core(rest: list) -> sp.Expr | None:
    """The one expression all remainder atoms compare (``w > eps``, ``Abs(w) <= eps``)."""
    cores = {core(c) if isinstance(c, Relational) else None for c in rest}
    return cores.pop() if len(cores) == 1 and None not in cores else None


def families(edges: tuple[Edge, ...]) -> list[tuple[tuple, tuple[Edge, ...]]]:
    """``[(T, members)]``: groups of edges whose guards share the conjuncts ``T``.

    Every member's remainder beyond ``T`` compares one expression (the same for the
    whole family, up to constants, scale, sign and ``Abs``): the split condition.
    Families are listed once, in model order.
    """
    parts = {e.id: conjuncts(e.guard) for e in edges}
    seen, out = set(), []
    for i, a in enumerate(edges):
        for b in edges[i + 1:]:
            common = set(parts[a.id]) & set(parts[b.id])
            if not common:
                continue
            T = tuple(c for c in parts[a.id] if c in common)
            groups: dict[sp.Expr, list[Edge]] = {}
            for e in edges:
                rest = [c for c in parts[e.id] if c not in common]
                split = _split_core(rest) if common <= set(parts[e.id]) and rest else None
                if split is not None:
                    groups.setdefault(split, []).append(e)
            for members in groups.values():
                key = (T, tuple(e.id for e in members))
                if len(members) >= 2 and key not in seen:
                    seen.add(key)
                    out.append((T, tuple(members)))
    return out


def _family_findings(ctx: CheckContext, mode_id: str) -> list[Finding]:
    out = []
    edges = ctx.model.out_edges(mode_id)
    nothing_fires = [Negation(e.guard) for e in edges] + \
        [Negation(ctx.fires(e.id)) for e in edges]
    for T, members in families(edges):
        ids = tuple(e.id for e in members)
        trigger = show(sp.And(*T))
        m = ctx.mode(mode_id)
        stays = just_after(sp.And(*T), m.flow, ctx.model.state_symbols, persist=True)
        condition = [ctx.domain(mode_id), *T, stays, *nothing_fires]
        out += ctx.judge(
            condition, check=NAME, kind="coverage-hole", severity="error", mode=mode_id,
            edges=ids,
            message=(f"edges {', '.join(repr(i) for i in ids)} of mode '{mode_id}' split the "
                     f"trigger '{trigger}' by a condition, but the split does not cover it: "
                     "where the trigger holds and none of their conditions does, no edge "
                     "fires"),
            question=f"whether {', '.join(ids)} cover the trigger '{trigger}'")
    return out


def _horizon_findings(ctx: CheckContext, mode_id: str, bounds) -> list[Finding]:
    m = ctx.mode(mode_id)
    at = [sp.Eq(clock, bound) for clock, bound in bounds]
    return ctx.judge(
        [ctx.bounds, closure(m.invariant), sp.Or(*at)], check=NAME, kind="horizon",
        severity="info", mode=mode_id, edges=(),
        message=(f"the invariant of mode '{mode_id}' ends at the time horizon "
                 f"{describe(bounds)}: runs that reach it end there (status t_end), "
                 "which is the end of the question, not a blocked run"),
        question=f"whether the time horizon of '{mode_id}' can be reached")


def _exit_findings(ctx: CheckContext, mode_id: str, clocks) -> list[Finding]:
    m = ctx.mode(mode_id)
    if m.terminal or m.invariant is sp.true:
        return []
    edges = ctx.model.out_edges(mode_id)
    bounds = time_bounds(ctx.model, mode_id, clocks)
    condition = [ctx.bounds, closure(m.invariant), Negation(ctx.stays(mode_id)),
                 *[Negation(ctx.fires(e.id)) for e in edges],
                 *[sp.StrictLessThan(clock, bound) for clock, bound in bounds]]
    return (_horizon_findings(ctx, mode_id, bounds) if bounds else []) + ctx.judge(
        condition, check=NAME, kind="blocked", severity="error", mode=mode_id,
        edges=tuple(e.id for e in edges),
        message=(f"in mode '{mode_id}' the flow can leave the invariant "
                 f"'{show(m.invariant)}' at a state where no guard holds: a run "
                 "would be blocked there"),
        question=f"whether every exit from the invariant of '{mode_id}' is guarded")


def run(ctx: CheckContext) -> list[Finding]:
    """Coverage holes of split triggers, then unguarded invariant exits, per mode."""
    out: list[Finding] = []
    clocks = global_clocks(ctx.model)
    for m in ctx.model.modes:
        out += _family_findings(ctx, m.id)
        out += _exit_findings(ctx, m.id, clocks)
    return out
