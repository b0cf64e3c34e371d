"""The initial set of a family of runs: parameters widened to intervals.

A model's runs start from one state; :class:`FreeParameter` widens a parameter to an
interval, and :func:`free_model` turns the widened parameters into state variables of
zero flow with the intervals as their bounds, so that the reachability analyses (bounded
model checking, validated runs, the cross-check's proofs) reason about every run from the
set at once.

Example
-------
>>> from hybrid.registry import load_model
>>> F = free_model(load_model("bouncing_ball"), [FreeParameter("e", "1/2", "9/10")])
>>> [v.name for v in F.variables], F.variable("e").bounds
(['h', 'v', 'e'], (1/2, 9/10))
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp

from hybrid.automaton import HybridAutomaton, Variable
from hybrid.errors import ModelError

__all__ = ["FreeParameter", "free_model"]


@dataclass(frozen=True)
class FreeParameter:
    """A parameter widened to the interval ``[low, high]`` (exact Rationals)."""

    name: str
    low: sp.Rational
    high: sp.Rational

    def __post_init__(self):
        object.__setattr__(self, "low", sp.Rational(self.low))
        object.__setattr__(self, "high", sp.Rational(self.high))
        if self.low > self.high:
            raise ModelError(f"free parameter '{self.name}': lower bound {self.low} above "
                             f"upper bound {self.high}")


def free_model(H: HybridAutomaton, free: Sequence[FreeParameter]) -> HybridAutomaton:
    """``H`` with each free parameter turned into a state variable of zero flow.

    The new variable has the parameter's name and symbol and the free interval as its
    bounds; its initial value is the parameter's default (the checker replaces it by the
    interval). Analyses are dropped (they may sweep the freed names).

    Raises
    ------
    ModelError
        For an unknown parameter name.
    """
    names = [f.name for f in free]
    params = {p.name: p for p in H.parameters}
    for name in names:
        H.parameter(name)  # raises, naming the known parameters
    freed = tuple(Variable(f.name, params[f.name].symbol, params[f.name].unit,
                           (f.low, f.high), params[f.name].description) for f in free)
    defaults = {params[n].symbol: sp.Rational(repr(params[n].value)) for n in names}
    zero = {v.symbol: sp.Integer(0) for v in freed}
    modes = tuple(type(m)(m.id, {**m.flow, **zero}, m.invariant, m.label, m.terminal,
                          m.description) for m in H.modes)
    initial = {x: H.expand(v).xreplace(defaults) for x, v in H.initial.items()}
    initial.update(defaults)
    return HybridAutomaton(
        name=H.name, variables=H.variables + freed,
        parameters=tuple(p for p in H.parameters if p.name not in names),
        auxiliaries=H.auxiliaries, modes=modes, edges=H.edges, initial_mode=H.initial_mode,
        initial=initial, description=H.description, variant=H.variant, source=H.source)

