"""Declare a hybrid automaton the way a paper's tables read: one call per mode, per edge.

Example
-------
>>> from hybrid.builder import ModelBuilder
>>> b = ModelBuilder("bouncing_ball", description="A ball dropped on a floor")
>>> h, v = b.variable("h", "m"), b.variable("v", "m/s")
>>> g = b.parameter("g", 9.81, "m/s^2", "gravitational acceleration")
>>> e = b.parameter("e", 0.8, "1", "coefficient of restitution")
>>> b.mode("fall", flow={h: v, v: -g}, invariant=h >= 0)
>>> b.edge("bounce", "fall", "fall", guard=(h <= 0) & (v < 0), reset={v: -e * v})
>>> b.initial("fall", {h: 1, v: 0})
>>> H = b.build()
>>> H
<HybridAutomaton bouncing_ball: 1 modes, 1 edges, 2 variables>
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import sympy as sp

from .automaton import Analysis, Auxiliary, Edge, HybridAutomaton, Mode, Parameter, Variable
from .automaton import _plain_number
from .errors import ModelError
from .sets import Region, Specification

__all__ = ["ModelBuilder"]


def _as_expr(value: Any) -> sp.Basic:
    """Numbers and sympy objects only: strings are refused (use the JSON loader)."""
    if isinstance(value, sp.Basic):
        return value
    if isinstance(value, bool):
        return sp.true if value else sp.false
    if isinstance(value, int):
        return sp.Integer(value)
    if isinstance(value, float):
        return sp.Float(value)
    raise ModelError(f"expected a sympy expression or a number, got {type(value).__name__} "
                     f"{value!r}")


class ModelBuilder:
    """Collects the parts of an automaton; :meth:`build` validates and freezes them.

    All symbols are created ``real=True``. The builder does not validate as it goes:
    :meth:`build` reports every structural problem at once.
    """

    def __init__(self, name: str, *, description: str = "", variant: str | None = None):
        self.name = name
        self.description = description
        self.variant = variant
        self._variables: list[Variable] = []
        self._parameters: list[Parameter] = []
        self._auxiliaries: list[Auxiliary] = []
        self._modes: list[Mode] = []
        self._edges: list[Edge] = []
        self._initial_mode: str | None = None
        self._initial: dict[sp.Symbol, sp.Basic] = {}
        self._metrics: dict[str, Callable[[Any], Any]] = {}
        self._analyses: list[Analysis] = []
        self._initial_set: list[Region] = []
        self._forbidden: list[Region] = []
        self._horizon: float | None = None

    # -- declarations ------------------------------------------------------------------
    def variable(self, name: str, unit: str = "", *, bounds: tuple = (None, None),
                 description: str = "") -> sp.Symbol:
        """Declare a state variable; returns its symbol."""
        sym = sp.Symbol(name, real=True)
        self._variables.append(Variable(name, sym, unit, tuple(bounds), description))
        return sym

    def parameter(self, name: str, value: int | float, unit: str = "",
                  description: str = "", *, source: str = "",
                  input_range: tuple[float, float] | None = None) -> sp.Symbol:
        """Declare a parameter with its default value (and where it comes from);
        ``input_range=(low, high)`` makes it an input, an uncontrolled variable in that
        range (a run holds it at ``value`` unless told otherwise)."""
        sym = sp.Symbol(name, real=True)
        self._parameters.append(Parameter(
            name, sym, _plain_number(value), unit, description, source,
            None if input_range is None else tuple(map(_plain_number, input_range))))
        return sym

    def auxiliary(self, name: str, expr: sp.Expr, unit: str = "",
                  description: str = "") -> sp.Symbol:
        """Declare a named expression usable in guards, resets and flows; returns its symbol."""
        sym = sp.Symbol(name, real=True)
        self._auxiliaries.append(Auxiliary(name, sym, _as_expr(expr), unit, description))
        return sym

    def mode(self, id: str, *, flow: Mapping[sp.Symbol, Any], invariant: Any = True,
             label: str = "", terminal: bool = False, description: str = "") -> None:
        """Declare a mode. ``flow`` gives dx/dt for every state variable."""
        self._modes.append(Mode(id, {x: _as_expr(f) for x, f in flow.items()},
                                _as_expr(invariant), label, terminal, description))

    def edge(self, id: str, source: str, target: str, *, guard: Any = True,
             reset: Mapping[sp.Symbol, Any] | None = None, priority: int | None = None,
             description: str = "", impulse: Any = None, urgent: bool = True,
             choose: Mapping[sp.Symbol, tuple[Any, Any]] | None = None) -> None:
        """Declare an edge; ``reset`` maps variables to expressions of the pre-state;
        ``urgent=False`` makes it a may-transition, ``choose`` maps variables to the
        ``(low, high)`` of a nondeterministic reset (see :class:`hybrid.automaton.Edge`)."""
        chosen = {x: tuple(None if b is None else _as_expr(b) for b in bounds)
                  for x, bounds in (choose or {}).items()}
        self._edges.append(Edge(id, source, target, _as_expr(guard),
                                {x: _as_expr(r) for x, r in (reset or {}).items()},
                                priority, description,
                                None if impulse is None else _as_expr(impulse), urgent,
                                chosen))

    def initial(self, mode: str, state: Mapping[sp.Symbol, Any]) -> None:
        """Set the initial mode and the initial value of each variable."""
        self._initial_mode = mode
        self._initial = {x: _as_expr(v) for x, v in state.items()}

    def initial_set(self, mode: str | None, condition: Any) -> None:
        """Add a region to the initial set: states of ``mode`` (None: any) satisfying
        ``condition`` (see :mod:`hybrid.sets`); the runs start from :meth:`initial`."""
        self._initial_set.append(Region(mode, _as_expr(condition)))

    def forbidden(self, mode: str | None, condition: Any) -> None:
        """Add a region to the forbidden set of the model's safety specification."""
        self._forbidden.append(Region(mode, _as_expr(condition)))

    def horizon(self, t: float) -> None:
        """The time up to which the safety specification is asked (``hybrid verify``'s
        default horizon)."""
        self._horizon = float(t)

    def metric(self, name: str, function: Callable[[Any], Any]) -> None:
        """Declare a metric: a function of a simulation trace."""
        self._metrics[name] = function

    def analysis(self, name: str, *, title: str, grid: Mapping[str, str],
                 metrics: tuple[str, ...], x: str, group: str | None = None,
                 description: str = "") -> None:
        """Declare a named parameter study (see :class:`hybrid.automaton.Analysis`)."""
        self._analyses.append(Analysis(name, title, grid, tuple(metrics), x, group,
                                       description))

    # -- result ------------------------------------------------------------------------
    def build(self, *, source: str | None = None) -> HybridAutomaton:
        """Validate and return the automaton; raises ``StructureError`` listing all problems."""
        return HybridAutomaton(
            name=self.name, description=self.description, variant=self.variant,
            source=source, variables=self._variables, parameters=self._parameters,
            auxiliaries=self._auxiliaries, modes=self._modes, edges=self._edges,
            initial_mode=self._initial_mode, initial=self._initial, metrics=self._metrics,
            analyses=self._analyses, initial_set=self._initial_set,
            specification=Specification(tuple(self._forbidden), self._horizon))
