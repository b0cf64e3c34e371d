"""Check ``flows``: every equality invariant is preserved by the mode's flow.

An equality conjunct ``a == b`` of a mode's invariant (a coupling such as
``omega_syn == omega_slv``) describes a surface the state must stay on. The flow keeps it
there when the Lie derivative ``L (a - b)`` vanishes on the mode's state space. The check
first asks sympy (``simplify(L) == 0`` proves it everywhere); when sympy cannot decide,
z3 searches for a state of the mode (bounds and invariant, so on the surface) where
``L != 0``: that is a ``flow-leaves-equality`` error with the witness. Equalities inside a
disjunction are not checked.

Example
-------
>>> import sympy as sp
>>> from hybrid import ModelBuilder
>>> from verify.checks._base import CheckContext
>>> b = ModelBuilder("coupled")
>>> w1, w2 = b.variable("w1"), b.variable("w2")
>>> b.mode("locked", flow={w1: 1, w2: 2 - w2}, invariant=sp.Eq(w1, w2))
>>> b.initial("locked", {w1: 0, w2: 0})
>>> [(f.kind, f.witness.state["w1"] != 1) for f in run(CheckContext(b.build(), timeout=2.0))]
[('flow-leaves-equality', True)]
"""
from __future__ import annotations

import sympy as sp

from hybrid.closed_form import lie_derivative

from ..findings import Finding
from ._base import CheckContext, show
from ._semantics import conjuncts

__all__ = ["NAME", "run"]

NAME = "flows"


def run(ctx: CheckContext) -> list[Finding]:
    """Equality invariants whose Lie derivative does not vanish, per mode in model order."""
    out: list[Finding] = []
    for m in ctx.model.modes:
        for atom in conjuncts(m.invariant):
            if not (isinstance(atom, sp.Eq)):
                continue
            rate = sp.simplify(lie_derivative(atom.lhs, m.flow))
            if rate == 0:
                continue
            out += ctx.judge(
                sp.And(ctx.domain(m.id), sp.Ne(rate, 0)), check=NAME,
                kind="flow-leaves-equality", severity="error", mode=m.id, edges=(),
                message=(f"the flow of mode '{m.id}' does not preserve the equality "
                         f"invariant '{show(atom)}': its rate of change "
                         f"{show(rate)} is not zero on it"),
                question=f"whether the flow of '{m.id}' preserves '{show(atom)}'")
    return out
