"""Check ``resets``: a jump taken from a guard state lands inside the target mode.

For each edge, the check searches for a pre-state inside the source mode (bounds and
invariant) where the edge is taken (its guard holds in the simulator's just-after sense
and no edge of better priority fires) whose
post-state (the reset applied, other variables unchanged; a nondeterministic reset with
any value it may choose) violates the target mode's
invariant (``reset-outside-invariant``, an error) or, while inside the invariant, a
variable's declared bounds (``reset-outside-bounds``, a warning). The witness gives both
the pre-state and the post-state.

Example
-------
>>> from hybrid import ModelBuilder
>>> from verify.checks._base import CheckContext
>>> b = ModelBuilder("jump")
>>> x = b.variable("x")
>>> b.mode("a", flow={x: 1}, invariant=x <= 2)
>>> b.mode("b", flow={x: 0}, invariant=x >= 0, terminal=True)
>>> b.edge("go", "a", "b", guard=x >= 1, reset={x: x - 3})
>>> b.initial("a", {x: 0})
>>> [f.kind for f in run(CheckContext(b.build(), timeout=2.0))]
['reset-outside-invariant']
"""
from __future__ import annotations

import sympy as sp


from ..findings import Finding
from ._base import CheckContext, show
from ._conditions import Negation, at

__all__ = ["NAME", "run"]

NAME = "resets"


def run(ctx: CheckContext) -> list[Finding]:
    """Resets landing outside the target invariant or bounds, per edge in model order."""
    out: list[Finding] = []
    for e in ctx.model.edges:
        target = ctx.mode(e.target)
        taken = [ctx.domain(e.source), ctx.taken(e.id), *ctx.choice_bounds(e)]
        reset = ctx.reset(e)
        lands_inside = at(target.invariant, reset)
        if target.invariant is not sp.true:
            out += ctx.judge(
                [*taken, Negation(lands_inside)], check=NAME,
                kind="reset-outside-invariant", severity="error", mode=e.source,
                edges=(e.id,), edge=e.id, reset=reset,
                message=(f"edge '{e.id}' ({e.source} -> {e.target}) can jump to a state "
                         f"outside the invariant '{show(target.invariant)}' of "
                         f"'{e.target}'"),
                question=f"whether the reset of '{e.id}' lands inside '{e.target}'")
        if ctx.bounds is not sp.true and reset:
            out += ctx.judge(
                [*taken, lands_inside, Negation(at(ctx.bounds, reset))],
                check=NAME, kind="reset-outside-bounds", severity="warning", mode=e.source,
                edges=(e.id,), edge=e.id, reset=reset,
                message=(f"edge '{e.id}' can jump to a state outside the variables' "
                         f"declared bounds '{show(ctx.bounds)}'"),
                question=f"whether the reset of '{e.id}' respects the variables' bounds")
    return out
