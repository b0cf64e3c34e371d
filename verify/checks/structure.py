"""Check ``structure``: the core's validation, encodability, and the initial state.

The core (:class:`hybrid.automaton.HybridAutomaton`) refuses to build an automaton with
undefined symbols, missing flows, unknown modes, dangling edges or no initial mode; its
:class:`hybrid.errors.StructureError` lists every problem, and :func:`from_problems` turns
them into findings. On an automaton that was built, this check reports each expression
the SMT encoding does not support (``unsupported``, a warning: the checks that need it say
``unknown``) and an initial state outside the initial mode's invariant or the variables'
bounds (``initial-state``, an error).

Example
-------
>>> import sympy as sp
>>> from hybrid import ModelBuilder
>>> from verify.checks._base import CheckContext
>>> b = ModelBuilder("pendulum")
>>> th, w = b.variable("theta"), b.variable("omega")
>>> b.mode("swing", flow={th: w, w: -sp.sin(th)}, invariant=th <= 3)
>>> b.initial("swing", {th: 4, w: 0})
>>> [(f.kind, f.severity) for f in run(CheckContext(b.build(), timeout=2.0))]
[('unsupported', 'warning'), ('initial-state', 'error')]
"""
from __future__ import annotations

import re
from collections.abc import Iterable, Iterator

import sympy as sp

from hybrid.errors import Problem

from ..findings import Finding, Witness
from ..smt import UnsupportedExpression
from ._base import CheckContext

__all__ = ["NAME", "run", "from_problems"]

NAME = "structure"

_WHERE = re.compile(r"^(mode|edge) '([^']*)'")


def from_problems(problems: Iterable[Problem]) -> list[Finding]:
    """Findings (errors) of the core's structural problems, naming mode or edge."""
    out = []
    for p in problems:
        m = _WHERE.match(p.where)
        mode = m.group(2) if m and m.group(1) == "mode" else None
        edges = (m.group(2),) if m and m.group(1) == "edge" else ()
        out.append(Finding(NAME, "error", "structure", mode, edges, str(p)))
    return out


def _expressions(ctx: CheckContext) -> Iterator[tuple[str | None, tuple, str, sp.Basic]]:
    """``(mode, edges, what, expression)`` for every expression the checks encode."""
    for m in ctx.model.modes:
        for v in ctx.model.variables:
            yield m.id, (), f"flow of '{v.name}' in mode '{m.id}'", m.flow[v.symbol]
        yield m.id, (), f"invariant of mode '{m.id}'", m.invariant
    for e in ctx.model.edges:
        yield e.source, (e.id,), f"guard of edge '{e.id}'", e.guard
        for x, r in e.reset.items():
            yield e.source, (e.id,), f"reset of '{x}' on edge '{e.id}'", r


def _unsupported(ctx: CheckContext) -> list[Finding]:
    out = []
    for mode, edges, what, expr in _expressions(ctx):
        try:
            ctx.encoder.encode(expr)
        except UnsupportedExpression as exc:
            out.append(Finding(NAME, "warning", "unsupported", mode, edges,
                               f"{what} uses {exc.expr}, which the SMT encoding does not "
                               f"support ({exc.reason}); checks that need it report "
                               "unknown"))
    return out


def _initial(ctx: CheckContext) -> list[Finding]:
    H = ctx.model
    state = dict(H.initial)
    if not all(isinstance(v, sp.Rational) for v in state.values()):
        return []
    inside = ctx.confirm(ctx.domain(H.initial_mode), state)
    if inside:
        return []
    witness = Witness.of(mode=H.initial_mode, state={s.name: state[s] for s in H.state_symbols})
    return [Finding(NAME, "error", "initial-state", H.initial_mode, (),
                    f"the initial state lies outside the invariant of the initial mode "
                    f"'{H.initial_mode}' or the variables' bounds", witness)]


def run(ctx: CheckContext) -> list[Finding]:
    """Unsupported expressions and the initial state (see the module docstring)."""
    return _unsupported(ctx) + _initial(ctx)
