"""The hybrid automaton H = (Q, X, P, Init, F, Inv, E, G, R) as immutable data.

Variables, parameters, auxiliary expressions, modes and edges are small frozen records;
:class:`HybridAutomaton` holds them, validates them on construction (collecting every
structural problem at once) and exposes the mode graph as a networkx ``MultiDiGraph``.
Most users declare models with :class:`hybrid.builder.ModelBuilder` instead of calling
these constructors directly.

Example
-------
>>> import sympy as sp
>>> from hybrid.automaton import Variable, Parameter, Mode, Edge, HybridAutomaton
>>> h, v, g = sp.symbols("h v g", real=True)
>>> H = HybridAutomaton(
...     name="ball",
...     variables=(Variable("h", h, "m"), Variable("v", v, "m/s")),
...     parameters=(Parameter("g", g, 9.81, "m/s^2", "gravity"),),
...     modes=(Mode("fall", {h: v, v: -g}, h >= 0),),
...     edges=(Edge("bounce", "fall", "fall", (h <= 0) & (v < 0), {v: -v / 2}),),
...     initial_mode="fall", initial={h: sp.Integer(1), v: sp.Integer(0)})
>>> sorted(H.graph.nodes), [k for _, _, k in H.graph.edges(keys=True)]
(['fall'], ['bounce'])
"""
from __future__ import annotations

import copyreg
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from numbers import Integral
from numbers import Rational as NumbersRational
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import sympy as sp

from .errors import ModelError, StructureError
from .sets import Region, Specification
from .validation import is_finite_number, validate

if TYPE_CHECKING:  # pragma: no cover
    import networkx as nx

__all__ = [
    "Variable",
    "Parameter",
    "Auxiliary",
    "Mode",
    "Edge",
    "Analysis",
    "HybridAutomaton",
]

Number = int | float



def _frozen_map(mapping: Mapping | None) -> Mapping:
    return MappingProxyType(dict(mapping or {}))


def _reduce_frozen_map(mapping: MappingProxyType):
    return _frozen_map, (dict(mapping),)


# A model travels to worker processes by pickling when no reference reloads it (a SpaceEx
# model with another --cfg): the read-only maps of its records pickle as their contents.
copyreg.pickle(MappingProxyType, _reduce_frozen_map)


@dataclass(frozen=True)
class Variable:
    """A continuous state variable: name, sympy symbol, unit, optional bounds."""

    name: str
    symbol: sp.Symbol
    unit: str = ""
    bounds: tuple[Number | None, Number | None] = (None, None)
    description: str = ""


@dataclass(frozen=True)
class Parameter:
    """A named constant of the model with a default value, a unit and a description.

    Inputs held constant over a run (a shifting force) and disturbances are parameters too.
    """

    name: str
    symbol: sp.Symbol
    value: Number
    unit: str = ""
    description: str = ""
    source: str = ""
    """Where the value comes from (a paper, a measurement, a calibration)."""
    input_range: tuple[Number, Number] | None = None
    """For an input (an uncontrolled variable of a SpaceEx model): the range it may take.
    A run holds it constant at ``value``, one choice among the signals in the range."""

    @property
    def is_input(self) -> bool:
        return self.input_range is not None


@dataclass(frozen=True)
class Auxiliary:
    """A named expression of state and parameters (an impulse, a contact force).

    Guards, resets and flows may use ``symbol``; :meth:`HybridAutomaton.expand` replaces it
    by ``expr`` before any analysis.
    """

    name: str
    symbol: sp.Symbol
    expr: sp.Expr
    unit: str = ""
    description: str = ""


@dataclass(frozen=True, eq=True)
class Mode:
    """A discrete mode: a flow ``dx/dt = flow[x]`` for each variable and an invariant."""

    id: str
    flow: Mapping[sp.Symbol, sp.Expr]
    invariant: sp.Basic = sp.true
    label: str = ""
    terminal: bool = False
    description: str = ""

    def __post_init__(self):
        object.__setattr__(self, "flow", _frozen_map(self.flow))
        if not self.label:
            object.__setattr__(self, "label", self.id)

    def __hash__(self):
        return hash(self.id)


@dataclass(frozen=True, eq=True)
class Edge:
    """A discrete transition ``source -> target`` taken when ``guard`` holds.

    ``reset`` maps variables to their new values (expressions of the pre-state); variables
    not named keep their value. A lower ``priority`` number wins when two edges are enabled
    at once. ``impulse``, when given, is recorded in the trace for each firing.

    ``urgent`` (the default) means the edge fires at the first instant its guard holds. An
    edge with ``urgent=False`` is a *may*-transition (SpaceEx's default): a run may take it
    at any instant its guard holds, and must leave the mode by some edge before the
    invariant ends; the simulator's ``policy`` chooses the instant
    (:mod:`hybrid.policies`).

    ``choose`` makes a reset nondeterministic: it maps a variable to ``(low, high)``, and
    the jump sets it to any value in that interval (``None``: unbounded on that side). The
    bounds are expressions of the parameters and of the state before the jump (``x - 1 <=
    x' <= x + 1``); a variable is in ``reset`` or in ``choose``, not both. The simulator
    picks the value by its policy; a jump whose interval is empty has no successor.

    >>> import sympy as sp
    >>> t = sp.Symbol("t", real=True)
    >>> Edge("go", "a", "b", t >= 1, urgent=False).urgent
    False
    """

    id: str
    source: str
    target: str
    guard: sp.Basic = sp.true
    reset: Mapping[sp.Symbol, sp.Expr] = field(default_factory=dict)
    priority: int | None = None
    description: str = ""
    impulse: sp.Expr | None = None
    urgent: bool = True
    choose: Mapping[sp.Symbol, tuple[sp.Expr | None, sp.Expr | None]] = field(
        default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "reset", _frozen_map(self.reset))
        object.__setattr__(self, "choose", _frozen_map(
            {x: tuple(bounds) for x, bounds in (self.choose or {}).items()}))
        if not isinstance(self.urgent, bool):
            raise ModelError(f"edge {self.id!r}: urgent must be True or False, "
                             f"got {self.urgent!r}")

    def __hash__(self):
        return hash(self.id)

    @property
    def is_self_loop(self) -> bool:
        return self.source == self.target


@dataclass(frozen=True)
class Analysis:
    """A named parameter study a model declares (the paper's Sect. 4.2 sweep, say).

    ``grid`` maps parameter names to ``"START:STOP:COUNT"`` text whose bounds may be
    expressions of the parameters (``"-pi/N:pi/N:100"``); ``metrics`` names the trace
    metrics the study plots; ``x`` is the axis to plot against, ``group`` an optional
    parameter whose values are summarised (max/min/mean) at each ``x``.
    """

    name: str
    title: str
    grid: Mapping[str, str]
    metrics: tuple[str, ...]
    x: str
    group: str | None = None
    description: str = ""

    def __post_init__(self):
        object.__setattr__(self, "grid", _frozen_map(self.grid))
        object.__setattr__(self, "metrics", tuple(self.metrics))


def _plain_number(value: Any) -> Any:
    """numpy scalars as Python int/float (JSON and sympy take those); others unchanged."""
    if isinstance(value, Integral) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, float):
        return float(value)
    return value


def _sympy_number(value: Number, *, exact: bool) -> sp.Number:
    """A parameter value as a sympy number; ``exact`` floats become the Rational of their
    shortest decimal text (``0.8`` -> 4/5)."""
    if isinstance(value, Integral):
        return sp.Integer(int(value))
    if isinstance(value, NumbersRational):  # fractions.Fraction: exact in both modes
        return sp.Rational(value.numerator, value.denominator)
    return sp.Rational(repr(float(value))) if exact else sp.Float(float(value))


class HybridAutomaton:
    """A validated hybrid automaton, read-only once built.

    Parameters
    ----------
    name : str
        Model name (``"amt_synchronizer"``).
    variables, parameters, auxiliaries, modes, edges : iterables of records
        The parts of the automaton; see :class:`Variable`, :class:`Parameter`,
        :class:`Auxiliary`, :class:`Mode`, :class:`Edge`.
    initial_mode : str
        The mode a run starts in.
    initial : mapping of Symbol to expression
        The initial value of every state variable, as expressions of the parameters.
    metrics : mapping of str to callable, optional
        Functions of a simulation trace that the model reports (``t_sum``, ``I_max``).
    analyses : iterable of Analysis, optional
        Named parameter studies the model declares.
    initial_set : iterable of Region, optional
        The set runs may start from (a union of regions, :mod:`hybrid.sets`); ``initial``
        is then one state of it, the one runs start from by default.
    specification : Specification, optional
        The forbidden set (:class:`hybrid.sets.Specification`).
    description, variant, source : str, optional
        Free text, the variant name, and where the model came from (a file path).

    Raises
    ------
    StructureError
        Listing every structural problem: undefined symbols, missing flows, resets of
        unknown variables, edges to unknown modes, non-Boolean guards, duplicate ids.
    """

    def __init__(self, *, name: str, variables: Iterable[Variable],
                 parameters: Iterable[Parameter] = (), auxiliaries: Iterable[Auxiliary] = (),
                 modes: Iterable[Mode], edges: Iterable[Edge] = (), initial_mode: str | None,
                 initial: Mapping[sp.Symbol, sp.Expr] | None = None,
                 metrics: Mapping[str, Callable[[Any], Any]] | None = None,
                 analyses: Iterable[Analysis] = (), description: str = "",
                 variant: str | None = None, source: str | None = None,
                 initial_set: Iterable[Region] = (),
                 specification: Specification | None = None):
        self.name = name
        self.description = description
        self.variant = variant
        self.source = source
        self.variables: tuple[Variable, ...] = tuple(variables)
        self.parameters: tuple[Parameter, ...] = tuple(parameters)
        self.auxiliaries: tuple[Auxiliary, ...] = tuple(auxiliaries)
        self.modes: tuple[Mode, ...] = tuple(modes)
        self.edges: tuple[Edge, ...] = tuple(edges)
        self.initial_mode = initial_mode
        self.initial: Mapping[sp.Symbol, sp.Expr] = _frozen_map(initial)
        self.metrics: Mapping[str, Callable[[Any], Any]] = _frozen_map(metrics)
        self.analyses: tuple[Analysis, ...] = tuple(analyses)
        self.initial_set: tuple[Region, ...] = tuple(initial_set)
        self.specification: Specification = specification or Specification()
        problems = validate(self)
        if problems:
            raise StructureError(name, problems)
        self._modes = {m.id: m for m in self.modes}
        self._edges = {e.id: e for e in self.edges}
        self._out: dict[str, list[Edge]] = {m.id: [] for m in self.modes}
        for e in self.edges:
            self._out[e.source].append(e)
        self._sealed = True

    def __setattr__(self, name: str, value: Any) -> None:
        if getattr(self, "_sealed", False):
            raise AttributeError(f"HybridAutomaton is read-only: cannot set {name!r} (make a "
                                 "changed copy with with_parameters() or concrete())")
        object.__setattr__(self, name, value)

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"HybridAutomaton is read-only: cannot delete {name!r}")

    # -- lookup ------------------------------------------------------------------------
    def __repr__(self) -> str:
        variant = f":{self.variant}" if self.variant else ""
        return (f"<HybridAutomaton {self.name}{variant}: {len(self.modes)} modes, "
                f"{len(self.edges)} edges, {len(self.variables)} variables>")

    def mode(self, mode_id: str) -> Mode:
        """The mode with id ``mode_id``; raises ``ModelError`` naming the known ids."""
        try:
            return self._modes[mode_id]
        except KeyError:
            raise ModelError(f"no mode {mode_id!r} in model '{self.name}' "
                             f"(modes: {', '.join(self._modes)})") from None

    def edge(self, edge_id: str) -> Edge:
        """The edge with id ``edge_id``; raises ``ModelError`` naming the known ids."""
        try:
            return self._edges[edge_id]
        except KeyError:
            raise ModelError(f"no edge {edge_id!r} in model '{self.name}'") from None

    @property
    def chosen_resets(self) -> tuple[Edge, ...]:
        """The edges with a nondeterministic reset (``Edge.choose``), in declaration order."""
        return tuple(e for e in self.edges if e.choose)

    def refuse_chosen_resets(self, what: str) -> None:
        """Raise ``ModelError`` naming the first edge with a nondeterministic reset, for an
        analysis (``what``) that does not cover them."""
        for e in self.chosen_resets:
            x, (lo, hi) = next(iter(e.choose.items()))
            raise ModelError(f"edge '{e.id}' sets {x} to any value in [{lo}, {hi}] (a "
                             f"nondeterministic reset): {what} does not cover such resets "
                             "yet (hybrid simulate does)")

    @property
    def may_edges(self) -> tuple[Edge, ...]:
        """The may-transitions (edges with ``urgent=False``), in declaration order."""
        return tuple(e for e in self.edges if not e.urgent)

    def out_edges(self, mode_id: str) -> tuple[Edge, ...]:
        """Edges leaving ``mode_id``, self-loops included, in declaration order."""
        self.mode(mode_id)
        return tuple(self._out[mode_id])

    @property
    def state_symbols(self) -> tuple[sp.Symbol, ...]:
        return tuple(v.symbol for v in self.variables)

    @property
    def parameter_values(self) -> dict[str, Number]:
        return {p.name: p.value for p in self.parameters}

    def parameter(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise ModelError(f"unknown parameter {name!r} of model '{self.name}' "
                         f"(known: {', '.join(p.name for p in self.parameters)})")

    def variable(self, name: str) -> Variable:
        for v in self.variables:
            if v.name == name:
                return v
        raise ModelError(f"unknown variable {name!r} of model '{self.name}' "
                         f"(known: {', '.join(v.name for v in self.variables)})")

    @cached_property
    def names(self) -> dict[str, sp.Symbol]:
        """Every name an expression of this model may use, mapped to its symbol."""
        out = {v.name: v.symbol for v in self.variables}
        out.update({p.name: p.symbol for p in self.parameters})
        out.update({a.name: a.symbol for a in self.auxiliaries})
        return out

    @cached_property
    def graph(self) -> nx.MultiDiGraph:
        """Modes as nodes (attribute ``mode``), edges keyed by id (attribute ``edge``)."""
        import networkx as nx   # imported on first use: most commands never need it
        g = nx.MultiDiGraph(name=self.name)
        for m in self.modes:
            g.add_node(m.id, mode=m, label=m.label, terminal=m.terminal)
        for e in self.edges:
            g.add_edge(e.source, e.target, key=e.id, edge=e)
        return g

    # -- expressions -------------------------------------------------------------------
    @cached_property
    def _aux_expansion(self) -> dict[sp.Symbol, sp.Expr]:
        done: dict[sp.Symbol, sp.Expr] = {}
        pending = {a.symbol: a.expr for a in self.auxiliaries}
        while pending:
            progressed = False
            for sym, expr in list(pending.items()):
                if not (expr.free_symbols & set(pending)):
                    done[sym] = expr.xreplace(done)
                    del pending[sym]
                    progressed = True
            if not progressed:  # cycles are rejected by validation
                raise ModelError("auxiliary expressions form a cycle")
        return done

    def expand(self, expr: sp.Basic) -> sp.Basic:
        """Replace auxiliary symbols by their definitions (recursively).

        Example
        -------
        >>> from hybrid.builder import ModelBuilder
        >>> b = ModelBuilder("demo")
        >>> x = b.variable("x")
        >>> k = b.parameter("k", 2.0)
        >>> double = b.auxiliary("double", k * x)
        >>> b.mode("m", flow={x: 1}, invariant=double <= 10)
        >>> b.initial("m", {x: 0})
        >>> H = b.build()
        >>> H.expand(H.mode("m").invariant)
        k*x <= 10
        """
        if not self.auxiliaries or not hasattr(expr, "xreplace"):
            return expr
        return expr.xreplace(self._aux_expansion)

    def parameter_substitution(self, overrides: Mapping[str, Number] | None = None,
                               *, exact: bool = False) -> dict[sp.Symbol, sp.Expr]:
        """Parameter symbol -> value, with ``overrides`` applied (names checked).

        With ``exact=True`` the values are sympy Rationals of their decimal text, so that
        z3 sees exactly the number the user typed.
        """
        values = self.parameter_values
        for name, value in (overrides or {}).items():
            if name not in values:
                self.parameter(name)  # raises with the known names
            if not is_finite_number(value):
                raise ModelError(f"parameter {name!r}: value must be a finite number, "
                                 f"got {value!r}")
            values[name] = value
        return {p.symbol: _sympy_number(values[p.name], exact=exact) for p in self.parameters}

    def with_parameters(self, overrides: Mapping[str, Number] | None = None,
                        **more: Number) -> "HybridAutomaton":
        """A copy with some parameter defaults changed: ``H.with_parameters(Fs=150)``.

        Raises ``ModelError`` for an unknown name or a non-numeric value.
        """
        changes = dict(overrides or {}, **more)
        self.parameter_substitution(changes)  # validates names and values
        params = tuple(replace(p, value=_plain_number(changes[p.name])) if p.name in changes
                       else p for p in self.parameters)
        # only values change: the structure, its validation and everything derived from
        # it (the graph, the expanded auxiliaries) stay valid and are shared
        clone = object.__new__(type(self))
        clone.__dict__.update(self.__dict__, parameters=params)
        return clone

    def concrete(self, overrides: Mapping[str, Number] | None = None, *,
                 exact: bool = False) -> "HybridAutomaton":
        """A copy in which every parameter and auxiliary is replaced by its value.

        The result has no parameters and no auxiliaries: flows, invariants, guards, resets
        and the initial condition are expressions of the state alone.

        Example
        -------
        >>> from hybrid.registry import load_model
        >>> C = load_model("bouncing_ball").concrete({"e": 0.5})
        >>> C.edge("bounce").reset
        mappingproxy({v: -0.5*v})
        """
        subs = self.parameter_substitution(overrides, exact=exact)

        def sub(expr):
            if expr is None:
                return None
            return self.expand(expr).xreplace(subs)

        modes = tuple(replace(m, flow={x: sub(f) for x, f in m.flow.items()},
                              invariant=sub(m.invariant)) for m in self.modes)
        edges = tuple(replace(e, guard=sub(e.guard),
                              reset={x: sub(r) for x, r in e.reset.items()},
                              choose={x: (sub(lo), sub(hi)) for x, (lo, hi) in
                                      e.choose.items()},
                              impulse=sub(e.impulse)) for e in self.edges)
        return self._copy(parameters=(), auxiliaries=(), modes=modes, edges=edges,
                          initial={x: sub(v) for x, v in self.initial.items()}, analyses=(),
                          initial_set=tuple(Region(r.mode, sub(r.condition))
                                            for r in self.initial_set),
                          specification=Specification(tuple(
                              Region(r.mode, sub(r.condition))
                              for r in self.specification.forbidden),
                              self.specification.horizon))

    def _copy(self, **changes) -> "HybridAutomaton":
        fields = dict(name=self.name, variables=self.variables, parameters=self.parameters,
                      auxiliaries=self.auxiliaries, modes=self.modes, edges=self.edges,
                      initial_mode=self.initial_mode, initial=self.initial,
                      metrics=self.metrics, analyses=self.analyses,
                      description=self.description, variant=self.variant, source=self.source,
                      initial_set=self.initial_set, specification=self.specification)
        fields.update(changes)
        return HybridAutomaton(**fields)

    # -- comparison --------------------------------------------------------------------
    def structure_key(self) -> tuple:
        """Everything that defines the automaton mathematically, for equality tests.

        Two automata with equal keys have the same variables (name, unit, bounds),
        parameters (name, value, unit), auxiliaries, modes, edges (with their urgency),
        initial condition,
        initial set and forbidden set.
        Metrics (Python callables) are not part of it.
        """
        def emap(m):
            return tuple(sorted(((str(k), v) for k, v in m.items()), key=lambda kv: kv[0]))
        return (
            self.name,
            tuple((v.name, v.unit, tuple(v.bounds), v.description) for v in self.variables),
            tuple((p.name, float(p.value), p.unit, p.description, p.source)
                  + ((tuple(p.input_range),) if p.input_range is not None else ())
                  for p in self.parameters),
            tuple((a.name, a.expr, a.unit, a.description) for a in self.auxiliaries),
            tuple((m.id, emap(m.flow), m.invariant, m.label, m.terminal, m.description)
                  for m in self.modes),
            tuple((e.id, e.source, e.target, e.guard, emap(e.reset), e.priority,
                   e.description, e.impulse) + (() if e.urgent else ("may",))
                  + ((("choose", emap(e.choose)),) if e.choose else ())
                  for e in self.edges),
            self.initial_mode, emap(self.initial),
            tuple((a.name, a.title, tuple(sorted(a.grid.items())), a.metrics, a.x, a.group,
                   a.description) for a in self.analyses),
        ) + ((("initial_set", tuple((r.mode, r.condition) for r in self.initial_set)),)
             if self.initial_set else ()) + (
            (("forbidden", tuple((r.mode, r.condition)
                                 for r in self.specification.forbidden)),)
            if self.specification else ()) + (
            (("horizon", self.specification.horizon),)
            if self.specification.horizon is not None else ())

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, HybridAutomaton):
            return NotImplemented
        return self.structure_key() == other.structure_key()

    __hash__ = None  # type: ignore[assignment]
