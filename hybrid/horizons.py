"""Time horizons written into invariants: ``t <= Tmax`` on a global clock.

Models written for reachability tools (ARCH-COMP's, SpaceEx's) often bound time inside
the invariants: a clock ``t`` that runs at rate 1 in every mode and is never reset, and
an invariant conjunct ``t <= Tmax`` in some modes. A run that reaches ``t = Tmax`` has
reached the end of the question, not a defect of the model: the simulator ends it with
status ``t_end`` (not ``blocked``), and ``hybrid check`` reports the horizon (not an
unguarded exit).

Example
-------
>>> from hybrid import ModelBuilder
>>> b = ModelBuilder("clocked")
>>> x, t = b.variable("x"), b.variable("t")
>>> b.mode("run", flow={x: -x, t: 1}, invariant=(x >= 0) & (t <= 20))
>>> b.initial("run", {x: 1, t: 0})
>>> H = b.build()
>>> [v.name for v in global_clocks(H)], time_bounds(H, "run")
(['t'], ((t, 20),))
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import sympy as sp
from sympy.core.relational import Relational

from .automaton import HybridAutomaton
from .sets import conjuncts

__all__ = ["global_clocks", "time_bounds", "horizon_reached", "describe"]


def global_clocks(H: HybridAutomaton) -> tuple[sp.Symbol, ...]:
    """The variables with rate 1 in every mode where time passes (urgent modes, whose
    invariant is false, are skipped) that no edge resets."""
    timed = [m for m in H.modes if m.invariant is not sp.false]
    reset = {x for e in H.edges for x, value in e.reset.items() if value != x} | \
        {x for e in H.edges for x in e.choose}
    return tuple(x for x in H.state_symbols
                 if timed and x not in reset and all(m.flow.get(x) == 1 for m in timed))


def time_bounds(H: HybridAutomaton, mode_id: str,
                clocks: Sequence[sp.Symbol] | None = None
                ) -> tuple[tuple[sp.Symbol, sp.Expr], ...]:
    """``(clock, bound)`` for each conjunct ``clock <= bound`` (or ``<``, or the same
    written the other way round) of the mode's invariant, where ``clock`` is a global
    clock (``clocks``: :func:`global_clocks`, computed when not given) and ``bound`` has no
    state variable in it."""
    clocks = set(global_clocks(H) if clocks is None else clocks)
    if not clocks:
        return ()
    state = set(H.state_symbols)
    invariant = H.expand(H.mode(mode_id).invariant)
    out = []
    for c in conjuncts(invariant):
        if not isinstance(c, Relational) or c.rel_op not in ("<", "<=", ">", ">="):
            continue
        small, big = (c.lhs, c.rhs) if c.rel_op in ("<", "<=") else (c.rhs, c.lhs)
        if small in clocks and not (big.free_symbols & state):
            out.append((small, big))
    return tuple(out)


def horizon_reached(H: HybridAutomaton, mode_id: str, state: Mapping[str, float],
                    parameters: Mapping[str, float], *, rtol: float = 1e-9
                    ) -> tuple[sp.Symbol, float] | None:
    """The ``(clock, bound)`` of the mode's invariant that ``state`` has reached (within
    ``rtol``), or ``None``."""
    values = {p.symbol: parameters[p.name] for p in H.parameters if p.name in parameters}
    for clock, bound in time_bounds(H, mode_id):
        try:
            b = float(bound.xreplace(values))
        except TypeError:  # pragma: no cover - a bound with an unknown symbol
            continue
        if state[clock.name] >= b - rtol * max(1.0, abs(b)):
            return clock, b
    return None


def describe(bounds: Sequence[tuple[sp.Symbol, sp.Expr]]) -> str:
    """``"t <= 20"`` for the bounds of :func:`time_bounds`."""
    return ", ".join(f"{clock} <= {bound}" for clock, bound in bounds)
