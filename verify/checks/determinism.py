"""Check ``determinism``: two edges of one mode that can fire at the same state.

For each mode and each pair of its edges (self-loops included), the check searches for a
state inside the mode (bounds and invariant, equality invariants included) where both
guards hold in the simulator's just-after sense (:func:`verify.checks._semantics.just_after`):
a guard on its boundary with the flow leaving it does not count, so an impact self-loop
and the edge that follows it do not clash on the state the impact leaves behind. Such a
state is an ``overlap``: an **error**, or **info** when the edges' priorities settle it
(:func:`hybrid.semantics.resolve_priority`: the lower number wins, a numbered edge beats an
unnumbered one) or when both are may-transitions (``urgent=False``: a choice the model
leaves open by design, which the simulator's policy takes, :mod:`hybrid.policies`).

Example
-------
>>> from hybrid import ModelBuilder
>>> from verify.checks._base import CheckContext
>>> b = ModelBuilder("heater")
>>> x = b.variable("x")
>>> b.mode("on", flow={x: 1}, invariant=x <= 10)
>>> b.mode("off", flow={x: -1})
>>> b.edge("stop", "on", "off", guard=x >= 8)
>>> b.edge("trip", "on", "off", guard=x >= 9)
>>> b.initial("on", {x: 0})
>>> [(f.kind, f.severity, f.edges) for f in run(CheckContext(b.build(), timeout=2.0))]
[('overlap', 'error', ('stop', 'trip'))]
"""
from __future__ import annotations

from itertools import combinations

from hybrid.automaton import Edge
from hybrid.semantics import resolve_priority

from ..findings import Finding
from ._base import CheckContext

__all__ = ["NAME", "run"]

NAME = "determinism"


def _priority_note(a: Edge, b: Edge) -> tuple[str, str]:
    best = resolve_priority([a, b])
    if len(best) > 1 and not (a.urgent or b.urgent):
        return "info", ("; both are may-transitions: which one a run takes is a choice the "
                        "model leaves open")
    if len(best) == 1:
        loser = b if best[0] is a else a
        return "info", (f"; priority settles it: '{best[0].id}' (priority "
                        f"{best[0].priority}) wins over '{loser.id}' (priority "
                        f"{loser.priority})")
    return "error", "; no priority decides between them"


def run(ctx: CheckContext) -> list[Finding]:
    """Overlapping guards of every mode, in model order."""
    out: list[Finding] = []
    for m in ctx.model.modes:
        for a, b in combinations(ctx.model.out_edges(m.id), 2):
            severity, note = _priority_note(a, b)
            condition = [ctx.domain(m.id), ctx.fires(a.id), ctx.fires(b.id)]
            out += ctx.judge(
                condition, check=NAME, kind="overlap", severity=severity, mode=m.id,
                edges=(a.id, b.id),
                message=(f"edges '{a.id}' and '{b.id}' can both fire in mode '{m.id}': "
                         f"their guards hold together inside its invariant{note}"),
                question=f"whether the guards of '{a.id}' and '{b.id}' overlap")
    return out
