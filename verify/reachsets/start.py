"""Where the runs of a safety question start: boxes of initial states and parameters.

A :class:`Start` is a mode and a box: an interval for each state variable (a point where
the value is fixed) and for each parameter that is free. :func:`starts` reads them from
``--init`` ranges (``{"px": (-0.0168, -0.0166), "Fs": (100, 300)}``, the rest of the
state from the model's initial values) or from the model's initial set (a region that is
not a box is replaced by the box of its one-variable bounds, which contains it).
:func:`start_model` turns a start into an automaton whose free state values are new
parameters, so that :func:`verify.validated.validated_runs` follows every run from the
box at once.

Example
-------
>>> from hybrid.registry import load_model
>>> H = load_model("gearbox")
>>> (s,) = starts(H)
>>> s.mode, s.state["px"], s.state["vx"]
('free', (-0.0168, -0.0166), (0.0, 0.0))
>>> F, free = start_model(H, s)
>>> sorted(free), F.initial[F.names["px"]]
(['px_init', 'py_init'], px_init)
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import sympy as sp

from hybrid.automaton import HybridAutomaton, Parameter, Variable
from hybrid.errors import ModelError, OptionError
from hybrid.sets import Region, bounding_box, conjuncts, contains

__all__ = ["Start", "starts", "start_model", "POINT_PARAMETER"]

Interval = tuple[float, float]

POINT_PARAMETER = "start_point"
"""The name of the zero-width free parameter of a start with no free value (validated
runs need one)."""


@dataclass(frozen=True)
class Start:
    """Runs starting in ``mode`` with each state variable in ``state[name]`` and each
    free parameter in ``parameters[name]`` (intervals; a point has equal ends).
    ``region`` is the initial-set region the box was made from, when the box is only an
    enclosure of it (a polyhedron): a point of the box is an initial state only if it lies
    in the region (:meth:`holds`)."""

    mode: str
    state: Mapping[str, Interval]
    parameters: Mapping[str, Interval] = field(default_factory=dict)
    region: Region | None = field(default=None, compare=False)
    values: Mapping = field(default_factory=dict, compare=False, repr=False)
    derived: Mapping[str, sp.Expr] = field(default_factory=dict, compare=False, repr=False)
    """State variables whose initial value is the model's expression of free parameters
    (``state`` holds its enclosure over their box): name -> the expression."""
    varying: tuple[str, ...] = ()
    """Inputs (free parameters) that may change value at any instant along a run, within
    their interval (SpaceEx's uncontrolled variables); the other free parameters are
    constant along a run."""

    def values_at(self, parameters: Mapping[str, float]) -> dict[str, float]:
        """The derived initial values at the free parameters' values (name -> number)."""
        subs = {sp.Symbol(n, real=True): v for n, v in parameters.items()}
        return {n: float(e.xreplace(subs)) for n, e in self.derived.items()}
    def holds(self, state: Mapping[str, float]) -> bool:
        """Whether the state (name -> number) is an initial state of this start."""
        if self.region is None:
            return True
        symbols = {sp.Symbol(n, real=True): v for n, v in state.items()}
        return contains(self.region, self.mode, symbols, self.values, tol=0.0)
    @property
    def free(self) -> dict[str, Interval]:
        """The intervals of positive width, by name (not the derived initial values: they
        follow the parameters)."""
        return {n: iv for n, iv in {**self.state, **self.parameters}.items()
                if iv[1] > iv[0] and n not in self.derived}

    def to_json(self) -> dict:
        out = {"mode": self.mode, "state": {k: list(v) for k, v in self.state.items()},
               "parameters": {k: list(v) for k, v in self.parameters.items()},
               **({"varying": list(self.varying)} if self.varying else {})}
        if self.region is not None:
            from hybrid.expressions import to_text
            out["region"] = to_text(self.region.condition)
        return out


def starts(H: HybridAutomaton, init: Mapping[str, Interval] | None = None,
           *, constant_inputs: bool = False) -> list[Start]:
    """The starts of ``H``'s runs (see the module docstring).

    ``init`` names state variables or parameters; without it the model's initial set is
    used (its initial point when it has none): each region becomes the smallest box around
    the polyhedron of its linear conjuncts (:func:`hybrid.sets.bounding_box`). Inputs
    (parameters with a range) are free over their range and may change value at any
    instant (``Start.varying``, SpaceEx's reading), except SpaceEx constants given a range
    in the initial condition (constant by declaration); with ``constant_inputs`` each is
    held constant along a run instead.

    Raises
    ------
    ModelError, OptionError
        Unknown names, empty or unbounded intervals.
    """
    from hybrid.spaceex.context import RANGED_CONSTANT   # a constant known to a range
    inputs = {p.name: tuple(map(float, p.input_range)) for p in H.parameters if p.is_input}
    varying = () if constant_inputs else tuple(
        n for n in inputs if H.parameter(n).source != RANGED_CONSTANT)
    out = [replace(s, varying=tuple(n for n in varying if n in s.parameters))
           for s in _starts(H, init, inputs)]
    for s in out:
        for name, (lo, hi) in s.parameters.items():
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise OptionError(f"input {name} ranges over [{lo:g}, {hi:g}]: flowpipes "
                                  f"need bounded inputs; bound it with --init "
                                  f"{name}=LO:HI")
    return out


def _starts(H: HybridAutomaton, init: Mapping[str, Interval] | None,
            inputs: Mapping[str, Interval]) -> list[Start]:
    values = H.parameter_substitution()
    params = dict(inputs)
    given: set[str] = set()
    for name, (lo, hi) in (init or {}).items():
        _interval(name, lo, hi)
        if name in H.names and name not in {v.name for v in H.variables}:
            H.parameter(name)   # raises for an auxiliary
            params[name] = (float(lo), float(hi))
        elif name in {v.name for v in H.variables}:
            given.add(name)
        else:
            H.parameter(name)   # raises, naming the known parameters
    point, derived = _initial_values(H, params, values)
    if init:
        state = {n: ((float(init[n][0]), float(init[n][1])) if n in given else point[n])
                 for n in point}
        return [Start(H.initial_mode, state, params, None, values,
                      {n: e for n, e in derived.items() if n not in given})]
    if not H.initial_set:
        return [Start(H.initial_mode, point, params, None, values, derived)]
    free_symbols = {H.parameter(n).symbol for n in params}
    out = []
    for region in H.initial_set:
        if region.condition.free_symbols & free_symbols:
            raise ModelError(f"the initial set of mode '{region.mode}' depends on a free "
                             "input; flowpipes need it over the state only")
        box = bounding_box(region, H.state_symbols, values)
        state = {}
        for v in H.variables:
            lo, hi = box[v.symbol]
            if lo == -math.inf or hi == math.inf:
                # a variable the region leaves free may take any value (SpaceEx's reading);
                # a condition that is not linear (x**2 + y**2 <= 1, a disjunction) gives
                # the box no bound: either way no finite box contains the region
                raise ModelError(
                    f"the initial set of mode '{region.mode}' gives '{v.name}' no finite "
                    "bounds (a variable it leaves free, or a condition that is not a "
                    f"conjunction of linear ones: {region.condition}); give the box with "
                    f"--init {v.name}=LO:HI ...")
            _interval(v.name, lo, hi, where=f"the initial set of mode '{region.mode}'")
            state[v.name] = (float(lo), float(hi))
        exact = all(_one_variable(atom) for atom in conjuncts(region.condition))
        out.append(Start(region.mode or H.initial_mode, state, params,
                         None if exact else region, values))
    return out


def _initial_values(H: HybridAutomaton, params: Mapping[str, Interval], values
                    ) -> tuple[dict[str, Interval], dict[str, sp.Expr]]:
    """Each variable's initial value as an interval (an enclosure over the free
    parameters' box, in affine arithmetic, where it depends on them) and the expressions
    of those that depend on a free parameter."""
    from ..affine import Affine
    from ..validated.forms import compile_affine
    free = [H.parameter(n).symbol for n in params]
    fixed = {s: v for s, v in values.items() if s not in free}
    out, derived = {}, {}
    for v in H.variables:
        expr = H.expand(H.initial[v.symbol]).xreplace(fixed)
        if not expr.free_symbols & set(free):
            x = float(expr)
            out[v.name] = (x, x)
            continue
        derived[v.name] = expr
        m = len(free)
        args = [Affine.symbol(0.5 * (lo + hi), 0.5 * (hi - lo), k, m)
                for k, (lo, hi) in enumerate(params.values())]
        (value,) = compile_affine(free, [expr])(*args)
        out[v.name] = value.interval() if isinstance(value, Affine) else (value, value)
    return out, derived


def _one_variable(atom) -> bool:
    """A conjunct the box states exactly: a bound or a value of one variable."""
    return isinstance(atom, sp.Rel) and not isinstance(atom, sp.Ne) \
        and len(atom.free_symbols) <= 1


def _interval(name: str, lo: float, hi: float, where: str = "--init") -> None:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise OptionError(f"{where}: '{name}' needs finite bounds, got [{lo}, {hi}]")
    if lo > hi:
        raise OptionError(f"{where}: '{name}' has an empty interval [{lo}, {hi}]")


def start_model(H: HybridAutomaton, start: Start, *, clock: bool = False
                ) -> tuple[HybridAutomaton, dict[str, Interval]]:
    """An automaton starting at ``start`` whose free state values are parameters, and the
    box of free parameters (name -> interval) for :func:`verify.validated.validated_runs`.

    A state variable ``x`` with an interval starts at a new parameter ``x_init``; a point
    starts at its number; the start's free parameters keep their names. With ``clock``,
    a last state variable counts the global time from 0 (rate 1 everywhere, never reset):
    its enclosures are the affine forms of the event times, tighter than sums of
    intervals.
    """
    taken = {v.name for v in H.variables} | {p.name for p in H.parameters}
    variables, modes = H.variables, H.modes
    if clock:
        name = _fresh("global_time", taken)
        tick = Variable(name, sp.Symbol(name, real=True), "", (None, None),
                        "the global time (added for flowpipes)")
        variables = variables + (tick,)
        modes = tuple(replace(m, flow={**m.flow, tick.symbol: sp.Integer(1)}) for m in modes)
    initial, added, free = {}, [], {}
    for v in H.variables:
        lo, hi = start.state[v.name]
        if v.name in start.derived:   # the model's expression of free parameters
            initial[v.symbol] = H.initial[v.symbol]
        elif hi > lo:
            name = _fresh(f"{v.name}_init", taken)
            symbol = sp.Symbol(name, real=True)
            added.append(Parameter(name, symbol, 0.5 * (lo + hi), v.unit,
                                   f"initial value of {v.name}"))
            initial[v.symbol] = symbol
            free[name] = (lo, hi)
        else:
            initial[v.symbol] = sp.Float(lo)
    if clock:
        initial[tick.symbol] = sp.Integer(0)
    parameters = []
    for p in H.parameters:
        if p.name in start.parameters:
            lo, hi = start.parameters[p.name]
            p = replace(p, value=0.5 * (lo + hi), input_range=None)
            free[p.name] = (lo, hi)
        parameters.append(p)
    if not free:
        name = _fresh(POINT_PARAMETER, taken)
        added.append(Parameter(name, sp.Symbol(name, real=True), 0.0, "",
                               "a zero-width free parameter (the start is a point)"))
        free[name] = (0.0, 0.0)
    try:
        F = H._copy(variables=variables, modes=modes,
                    parameters=tuple(parameters) + tuple(added), initial=initial,
                    initial_mode=start.mode, analyses=(), initial_set=())
    except ModelError as exc:
        raise ModelError(f"model '{H.name}': cannot start in mode '{start.mode}': {exc}") \
            from None
    return F, free


def _fresh(name: str, taken: set[str]) -> str:
    out, k = name, 1
    while out in taken:
        k += 1
        out = f"{name}{k}"
    taken.add(out)
    return out
