"""The structural rules of a hybrid automaton, checked all at once when it is built.

:func:`validate` walks every part of an automaton and collects every problem as a
:class:`hybrid.errors.Problem` naming its place (``mode 'fall'``, ``edge 'g3'``,
``initial condition``) and the symbol concerned: undefined symbols, missing flows, resets
of unknown variables, edges to unknown modes, non-Boolean guards, duplicate ids, names the
expression grammar cannot write, auxiliaries that refer to each other in a cycle or grow
too large once expanded, analyses over unknown parameters or with names that are no file
names. :class:`hybrid.automaton.HybridAutomaton` raises them together as one
:class:`hybrid.errors.StructureError`.

Example
-------
>>> import sympy as sp
>>> from hybrid.automaton import HybridAutomaton, Mode, Variable
>>> x = sp.Symbol("x", real=True)
>>> try:
...     HybridAutomaton(name="m", variables=(Variable("x", x),),
...                     modes=(Mode("a", {x: sp.Symbol("y", real=True)}),),
...                     initial_mode="a", initial={x: sp.Integer(0)})
... except Exception as exc:
...     print([str(p) for p in exc.problems])
["mode 'a': undefined symbol 'y' in flow of 'x'"]
"""
from __future__ import annotations

import math
import re
from numbers import Real
from typing import Any

import sympy as sp

from .errors import Problem
from .expressions import (CONSTANTS, FUNCTIONS, KEYWORDS, NAME_PATTERN, check_size,
                          is_condition)

__all__ = ["validate", "is_finite_number", "ANALYSIS_NAME"]

ANALYSIS_NAME = r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}"
"""What an analysis name looks like (it becomes part of a report's file names)."""


def validate(H: Any) -> list[Problem]:
    """Every structural problem of ``H``, a :class:`hybrid.automaton.HybridAutomaton`
    being built (empty when it is well formed; the automaton module calls this, so this
    one does not import it)."""
    v = _Validation(H)
    v.names()
    v.auxiliaries()
    mode_ids = v.modes()
    v.edges(mode_ids)
    v.initial(mode_ids)
    if not v.problems:
        v.problems.extend(_size_problems(H))
    v.analyses()
    return v.problems


def is_finite_number(value: Any) -> bool:
    """A finite real number (numpy scalars included), not a bool."""
    return isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)


class _Validation:
    """The rules, one method per part of the automaton; ``problems`` collects them."""

    def __init__(self, H: Any):
        self.H = H
        self.problems: list[Problem] = []
        self.state = {v.symbol for v in H.variables}
        self.known = self.state | {p.symbol for p in H.parameters} | \
            {a.symbol for a in H.auxiliaries}
        self.known_by_name = {s.name: s for s in self.known}
        self.aux_symbols = {a.symbol for a in H.auxiliaries}

    def add(self, where: str, message: str, symbol: str | None = None) -> None:
        self.problems.append(Problem(where, message, symbol))

    def identifier(self, kind: str, name: Any) -> bool:
        if not isinstance(name, str) or not name.isidentifier():
            self.add(f"{kind} {name!r}", "name must be an identifier (letters, digits, _)")
            return False
        return True

    def duplicates(self, kind: str, ids: list[str]) -> None:
        seen = set()
        for i in ids:
            if i in seen:
                self.add(f"{kind} '{i}'", f"duplicate {kind} id", i)
            seen.add(i)

    def symbol_name(self, kind: str, name: Any) -> bool:
        """Names that expressions use must be writable in the model grammar (JSON)."""
        if not self.identifier(kind, name):
            return False
        if not re.fullmatch(NAME_PATTERN, name):
            self.add(f"{kind} '{name}'", "name must start with an ASCII letter and use only "
                     "ASCII letters, digits and _", name)
            return False
        if name in KEYWORDS or name in FUNCTIONS or name in CONSTANTS:
            self.add(f"{kind} '{name}'", "name is reserved by the expression grammar", name)
            return False
        return True

    def expression(self, where: str, what: str, expr: Any, *, boolean: bool,
                   allowed: set | None = None) -> None:
        if not isinstance(expr, sp.Basic):
            self.add(where, f"{what} must be a sympy expression, got {type(expr).__name__}")
            return
        if boolean and not is_condition(expr):
            self.add(where, f"{what} is not a Boolean condition: {expr}")
        if not boolean and is_condition(expr):
            self.add(where, f"{what} must be a number, not the condition {expr}")
        for sym in sorted(expr.free_symbols, key=lambda s: s.name):
            if sym not in (self.known if allowed is None else allowed):
                hint = (" (a symbol of that name is declared with other assumptions)"
                        if sym.name in self.known_by_name else "")
                self.add(where, f"undefined symbol '{sym.name}' in {what}{hint}", sym.name)

    # -- the parts -----------------------------------------------------------------------
    def names(self) -> None:
        """Variables, parameters and auxiliaries: names, symbols, bounds, values."""
        H, names = self.H, {}
        for kind, items in (("variable", H.variables), ("parameter", H.parameters),
                            ("auxiliary", H.auxiliaries)):
            for item in items:
                if not self.symbol_name(kind, item.name):
                    continue
                if item.name in names:
                    self.add(f"{kind} '{item.name}'",
                             f"name already used by a {names[item.name]}", item.name)
                names[item.name] = kind
                if not isinstance(item.symbol, sp.Symbol) or item.symbol.name != item.name:
                    self.add(f"{kind} '{item.name}'", "symbol does not match the name",
                             item.name)
        for v in H.variables:
            lo, hi = v.bounds
            if lo is not None and hi is not None and lo > hi:
                self.add(f"variable '{v.name}'", f"lower bound {lo} above upper bound {hi}")
        for p in H.parameters:
            if not is_finite_number(p.value):
                self.add(f"parameter '{p.name}'",
                         f"value must be a finite number, got {p.value!r}", p.name)
            span = getattr(p, "input_range", None)
            if span is None:
                continue
            if len(span) != 2 or not all(isinstance(b, Real) and not isinstance(b, bool)
                                         and not math.isnan(b) for b in span) \
                    or span[0] > span[1]:
                self.add(f"parameter '{p.name}'", f"input range must be [low, high] with "
                         f"low <= high, got {list(span)!r}", p.name)
            elif is_finite_number(p.value) and not span[0] <= p.value <= span[1]:
                self.add(f"parameter '{p.name}'", f"value {p.value!r} of the input is outside "
                         f"its range [{span[0]}, {span[1]}]", p.name)

    def _reaches_state(self, expr: sp.Basic) -> bool:
        """Whether ``expr`` depends on the state, directly or through auxiliaries."""
        defs = {a.symbol: a.expr for a in self.H.auxiliaries if isinstance(a.expr, sp.Basic)}
        seen, todo = set(), set(getattr(expr, "free_symbols", ()))
        while todo:
            sym = todo.pop()
            if sym in self.state:
                return True
            if sym in defs and sym not in seen:
                seen.add(sym)
                todo |= defs[sym].free_symbols
        return False

    def auxiliaries(self) -> None:
        """Auxiliaries: defined symbols, no cycles."""
        for a in self.H.auxiliaries:
            self.expression(f"auxiliary '{a.name}'", "its expression", a.expr, boolean=False)
        if not self.H.auxiliaries:
            return
        import networkx as nx   # only for models with auxiliaries (startup time)
        graph = nx.DiGraph()
        for a in self.H.auxiliaries:
            graph.add_node(a.symbol)
            if isinstance(a.expr, sp.Basic):
                for s in a.expr.free_symbols & self.aux_symbols:
                    graph.add_edge(a.symbol, s)
        for cycle in nx.simple_cycles(graph):
            self.add(f"auxiliary '{cycle[0].name}'", "auxiliary expressions refer to each "
                     f"other in a cycle: {' -> '.join(s.name for s in cycle)}", cycle[0].name)

    def modes(self) -> set[str]:
        """Modes: ids, a flow for every variable and for nothing else, the invariant."""
        H = self.H
        self.duplicates("mode", [m.id for m in H.modes])
        mode_ids = set()
        for m in H.modes:
            if not self.identifier("mode", m.id):
                continue
            mode_ids.add(m.id)
            where = f"mode '{m.id}'"
            for x in m.flow:
                if x not in self.state:
                    self.add(where, f"flow given for '{x}', which is not a state variable",
                             str(x))
            for v in H.variables:
                if v.symbol not in m.flow:
                    self.add(where, f"no flow for variable '{v.name}'", v.name)
                else:
                    self.expression(where, f"flow of '{v.name}'", m.flow[v.symbol],
                                    boolean=False)
            self.expression(where, "invariant", m.invariant, boolean=True)
        return mode_ids

    def edges(self, mode_ids: set[str]) -> None:
        """Edges: ids, their ends, guards, resets, impulses and priorities."""
        self.duplicates("edge", [e.id for e in self.H.edges])
        for e in self.H.edges:
            if not self.identifier("edge", e.id):
                continue
            where = f"edge '{e.id}'"
            for end, mode_id in (("source", e.source), ("target", e.target)):
                if mode_id not in mode_ids:
                    self.add(where, f"{end} mode '{mode_id}' is not declared", str(mode_id))
            self.expression(where, "guard", e.guard, boolean=True)
            for x, r in e.reset.items():
                if x not in self.state:
                    self.add(where, f"reset of '{x}', which is not a state variable", str(x))
                self.expression(where, f"reset of '{x}'", r, boolean=False)
            for x, bounds in e.choose.items():
                if x not in self.state or x in e.reset:
                    self.add(where, f"choice of '{x}', which is not a state variable or is "
                                    "also reset", str(x))
                if len(bounds) != 2 or bounds == (None, None):
                    self.add(where, f"the choice of '{x}' needs (low, high), at least one of "
                                    "them a bound", str(x))
                    continue
                for b in bounds:
                    if b is None:
                        continue
                    self.expression(where, f"bound of the choice of '{x}'", b, boolean=False)
            if e.impulse is not None:
                self.expression(where, "impulse", e.impulse, boolean=False)
            if e.priority is not None and (not isinstance(e.priority, int)
                                           or isinstance(e.priority, bool)):
                self.add(where, f"priority must be an integer, got {e.priority!r}")

    def initial(self, mode_ids: set[str]) -> None:
        """The initial mode, and a value for every variable (of the parameters)."""
        H, where = self.H, "initial condition"
        if H.initial_mode is None:
            self.add(where, "no initial mode")
        elif H.initial_mode not in mode_ids:
            self.add(where, f"initial mode '{H.initial_mode}' is not declared",
                     str(H.initial_mode))
        params = {p.symbol for p in H.parameters}
        for x, value in H.initial.items():
            if x not in self.state:
                self.add(where, f"value given for '{x}', which is not a state variable",
                         str(x))
            self.expression(where, f"value of '{x}'", value, boolean=False,
                            allowed=params | self.aux_symbols)
        for v in H.variables:
            if v.symbol not in H.initial:
                self.add(where, f"no initial value for variable '{v.name}'", v.name)
        self.regions("initial set", getattr(H, "initial_set", ()), mode_ids, need_mode=True)
        spec = getattr(H, "specification", None)
        self.regions("forbidden set", spec.forbidden if spec else (), mode_ids,
                     need_mode=False)

    def regions(self, what: str, regions, mode_ids: set[str], *, need_mode: bool) -> None:
        """Regions of a state set: a declared mode (or none, where allowed) and a
        condition on the state and the parameters."""
        allowed = self.known
        for k, r in enumerate(regions, start=1):
            where = f"{what} region {k}"
            if r.mode is None:
                if need_mode:
                    self.add(where, "no mode")
            elif r.mode not in mode_ids:
                self.add(where, f"mode '{r.mode}' is not declared", str(r.mode))
            self.expression(where, "condition", r.condition, boolean=True, allowed=allowed)

    def analyses(self) -> None:
        """Analyses: names that can name files, grids over known parameters."""
        param_names = {p.name for p in self.H.parameters}
        self.duplicates("analysis", [a.name for a in self.H.analyses
                                     if isinstance(a.name, str)])
        for a in self.H.analyses:
            if not isinstance(a.name, str) or not re.fullmatch(ANALYSIS_NAME, a.name):
                self.add(f"analysis {a.name!r}", "name must be 1-64 ASCII letters, digits, "
                         "'_', '-' or '.', starting with a letter or digit (it names files)")
            for name in a.grid:
                if name not in param_names:
                    self.add(f"analysis '{a.name}'", f"grid over unknown parameter '{name}'",
                             name)


def _size_problems(H: Any) -> list[Problem]:
    """Expressions that are too large once auxiliaries are expanded (see
    :func:`hybrid.expressions.check_size`): a chain of auxiliaries that use each other
    twice doubles at each link, and would exhaust time and memory downstream."""
    memo: dict = {}
    out = []
    too_large: set[sp.Symbol] = set()  # reported once, where the growth starts

    def check(where: str, what: str, expr) -> bool:
        if expr is None or expr.free_symbols & too_large:
            return expr is not None
        problem = check_size(H.expand(expr), memo)
        if problem is not None:
            out.append(Problem(where, f"{what} is too large: {problem}"))
        return problem is not None

    for a in H.auxiliaries:
        if check(f"auxiliary '{a.name}'", "its expansion", a.expr):
            too_large.add(a.symbol)
    for m in H.modes:
        for x, f in m.flow.items():
            check(f"mode '{m.id}'", f"the flow of '{x}'", f)
        check(f"mode '{m.id}'", "the invariant", m.invariant)
    for e in H.edges:
        check(f"edge '{e.id}'", "the guard", e.guard)
        for x, r in e.reset.items():
            check(f"edge '{e.id}'", f"the reset of '{x}'", r)
        check(f"edge '{e.id}'", "the impulse", e.impulse)
    for x, value in H.initial.items():
        check("initial condition", f"the value of '{x}'", value)
    return out
