"""What every check shares: the prepared automaton, the solver, and turning answers into findings.

:func:`prepare` makes the automaton the checks reason about: ``H.concrete(exact=True)``
(parameters as exact Rationals) with every remaining non-rational constant rationalised
(:func:`verify.smt.rationalize`). A :class:`CheckContext` holds it with one
:class:`verify.smt.Encoder`; :meth:`CheckContext.judge` searches for a state satisfying a
defect condition (a sympy condition on one state) and returns the finding: none when the
condition is unsatisfiable, an ``unknown`` warning on a time-out or an unsupported
expression, else the finding with its witness, confirmed by substituting it back into the
sympy condition.

Example
-------
>>> from hybrid.registry import load_model
>>> ctx = CheckContext(load_model("bouncing_ball"), timeout=2.0)
>>> h, v = ctx.symbol("h"), ctx.symbol("v")
>>> [f.witness.state["h"] for f in ctx.judge(ctx.domain("fall") & (v > 1), check="demo",
...     kind="demo", severity="info", mode="fall", edges=(), message="moving up",
...     question="whether the ball can move up")]
[0]
"""
from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from functools import cached_property

import sympy as sp

from hybrid.automaton import Edge, HybridAutomaton, Mode
from hybrid.errors import ModelError

from ..findings import Finding, Verdict, Witness
from ..smt import (DIGITS, Encoder, UnsupportedExpression, budget_message, out_of_budget,
                   rationalize, solve)
from ._conditions import AllOf, Condition, Negation, encode, truth
from ._semantics import just_after

__all__ = ["prepare", "CheckContext", "show"]

log = logging.getLogger("verify.checks")


def prepare(H: HybridAutomaton, *, digits: int = DIGITS) -> HybridAutomaton:
    """The concrete automaton the checks use: exact parameters, rationalised constants."""
    C = H.concrete(exact=True)
    constants: dict = {}  # one rounding per constant, shared by all expressions

    def rat(e):
        return None if e is None else rationalize(e, digits=digits, cache=constants)

    modes = tuple(replace(m, flow={x: rat(f) for x, f in m.flow.items()},
                          invariant=rat(m.invariant)) for m in C.modes)
    edges = tuple(replace(e, guard=rat(e.guard), reset={x: rat(r) for x, r in e.reset.items()},
                          impulse=rat(e.impulse),
                          choose={x: (rat(lo), rat(hi)) for x, (lo, hi) in e.choose.items()})
                  for e in C.edges)
    return HybridAutomaton(
        name=C.name, variables=C.variables, modes=modes, edges=edges,
        initial_mode=C.initial_mode, initial={x: rat(v) for x, v in C.initial.items()},
        metrics=C.metrics, analyses=(), description=C.description, variant=C.variant,
        source=C.source)


def show(expr: sp.Basic) -> str:
    """An expression for a message: long rationals as 6-digit decimals.

    Example
    -------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> show(x >= sp.Rational(9097230425211718, 1781894571834835697))
    'x >= 0.00510537'
    """
    long = {r: sp.Float(r, 6) for r in expr.atoms(sp.Rational)
            if abs(r.p) > 10**6 or r.q > 10**6}
    return sp.sstr(expr.xreplace(long) if long else expr)


def _choices(H: HybridAutomaton) -> dict[sp.Symbol, tuple[str, sp.Symbol, tuple]]:
    """A symbol per nondeterministic reset, ``symbol -> (edge id, variable, bounds)``, the
    bounds as conditions on the symbol (``low <= symbol``, ``symbol <= high``)."""
    out = {}
    for e in H.chosen_resets:
        for x, (lo, hi) in e.choose.items():
            c = sp.Symbol(f"{x.name}@{e.id}", real=True)
            out[c] = (e.id, x, tuple(b for b in (None if lo is None else lo <= c,
                                                 None if hi is None else c <= hi)
                                     if b is not None))
    return out


def _conjunction(condition) -> Condition:
    return AllOf(tuple(condition)) if isinstance(condition, (list, tuple)) else condition


def _bound(value) -> sp.Rational:
    return sp.Rational(repr(value)) if isinstance(value, float) else sp.Rational(value)


class CheckContext:
    """The prepared automaton, its encoder and the per-query time-out of one check run.

    Parameters
    ----------
    H : HybridAutomaton
        The model as declared (with parameters); it is prepared with :func:`prepare`.
    timeout : float
        Seconds per solver query.
    digits : int
        Digits of rationalised constants.
    """

    def __init__(self, H: HybridAutomaton, *, timeout: float, digits: int = DIGITS):
        if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
            raise ModelError(f"timeout must be a positive number of seconds, got {timeout!r}")
        self.original = H
        self.model = prepare(H, digits=digits)
        self.timeout = float(timeout)
        self.digits = digits
        self.choices = _choices(self.model)
        self.encoder = Encoder(self.model.state_symbols + tuple(self.choices), digits=digits)
        self.queries = 0
        self._fires: dict[str, sp.Basic] = {}
        self._stays: dict[str, sp.Basic] = {}
        self._answers: dict = {}  # the same question (shared guards) is asked once

    # -- expressions -------------------------------------------------------------------
    def symbol(self, name: str) -> sp.Symbol:
        """The state symbol called ``name``."""
        return self.model.variable(name).symbol

    @cached_property
    def bounds(self) -> sp.Basic:
        """The variables' declared bounds, as one condition."""
        parts = []
        for v in self.model.variables:
            lo, hi = v.bounds
            if lo is not None:
                parts.append(v.symbol >= _bound(lo))
            if hi is not None:
                parts.append(v.symbol <= _bound(hi))
        return sp.And(*parts)

    def reset(self, edge: Edge) -> dict[sp.Symbol, sp.Expr]:
        """The post-state map of ``edge``: its reset, and a choice symbol for each variable
        it sets nondeterministically (``Edge.choose``). A question that uses it states the
        symbols' bounds at the edge's pre-state (:meth:`choice_bounds`), so the search
        ranges over every value the jump may pick."""
        out = dict(edge.reset)
        out.update({x: symbol for symbol, (e, x, _) in self.choices.items() if e == edge.id})
        return out

    def choice_bounds(self, edge: Edge) -> list[sp.Basic]:
        """The bounds of the choice symbols of ``edge`` (``low <= symbol`` ...), over the
        state before the jump."""
        return [b for symbol, (e, _, bounds) in self.choices.items() if e == edge.id
                for b in bounds]

    def mode(self, mode_id: str) -> Mode:
        return self.model.mode(mode_id)

    def domain(self, mode_id: str) -> sp.Basic:
        """The state space of a mode: bounds and invariant (equalities included)."""
        return sp.And(self.bounds, self.model.mode(mode_id).invariant)

    def fires(self, edge_id: str) -> sp.Basic:
        """Where the edge fires: its guard in the simulator's just-after sense."""
        if edge_id not in self._fires:
            e = self.model.edge(edge_id)
            flow = self.model.mode(e.source).flow
            self._fires[edge_id] = just_after(e.guard, flow, self.model.state_symbols)
        return self._fires[edge_id]

    def taken(self, edge_id: str) -> Condition:
        """Where the edge is taken: it fires and no edge of better priority fires.

        Ranks as :func:`hybrid.semantics.resolve_priority`: lower numbers first, an edge
        without a priority after every numbered one.
        """
        e = self.model.edge(edge_id)

        def rank(x):
            return (x.priority is None, x.priority if x.priority is not None else 0)
        better = [Negation(self.fires(h.id)) for h in self.model.out_edges(e.source)
                  if rank(h) < rank(e)]
        return AllOf((self.fires(edge_id), *better)) if better else self.fires(edge_id)

    def stays(self, mode_id: str) -> sp.Basic:
        """Where the mode's invariant still holds just after (the flow does not leave it)."""
        if mode_id not in self._stays:
            m = self.model.mode(mode_id)
            self._stays[mode_id] = just_after(m.invariant, m.flow, self.model.state_symbols)
        return self._stays[mode_id]

    def post(self, reset: Mapping[sp.Symbol, sp.Expr],
             state: Mapping[sp.Symbol, sp.Rational]) -> dict[str, sp.Rational]:
        """The post-state of ``reset`` from ``state``, exact, keyed by variable name."""
        out = {}
        for v in self.model.variables:
            value = reset.get(v.symbol, v.symbol).xreplace(dict(state))
            out[v.name] = value if isinstance(value, sp.Rational) else \
                rationalize(value, digits=self.digits)
        return out

    # -- solving -----------------------------------------------------------------------
    def search(self, condition: Condition | Sequence, *, witness: bool = True
               ) -> tuple[Verdict, dict | None, bool, str]:
        """Find a state satisfying ``condition``: ``(verdict, state, exact, reason)``.

        ``condition`` is a sympy condition, a :mod:`._conditions` tree, or a list of them
        (their conjunction). ``FAILS`` means a state was found (the defect exists),
        ``HOLDS`` that none exists. The state is canonical (:func:`verify.smt.solve`)
        unless ``witness`` is False: a caller that needs only the verdict saves the
        shrinking.
        """
        question = _conjunction(condition)
        try:
            hit = self._answers.get(question)
        except TypeError:  # an unhashable piece: ask again
            hit, question = None, None
        if hit is None or (witness and not hit[1]):
            hit = (self._ask(question if question is not None else _conjunction(condition),
                             canonical=witness), witness)
            if question is not None:
                self._answers[question] = hit
        verdict, state, exact, reason = hit[0]
        return verdict, None if state is None else dict(state), exact, reason

    def _ask(self, condition: Condition, *, canonical: bool
             ) -> tuple[Verdict, dict | None, bool, str]:
        try:
            term, side = encode(self.encoder, condition)
            constraints = [term, *dict.fromkeys(side)]
        except UnsupportedExpression as exc:
            return Verdict.UNKNOWN, None, False, f"unsupported expression {exc.expr}"
        self.queries += 1
        result = solve(self.encoder, constraints, timeout=self.timeout, canonical=canonical)
        if result.status == "unsat":
            return Verdict.HOLDS, None, True, ""
        if result.status == "unknown":
            reason = result.reason
            if out_of_budget(reason):
                reason = budget_message(self.timeout)
            return Verdict.UNKNOWN, None, False, f"z3: {reason}"
        return Verdict.FAILS, dict(result.model), result.exact, ""

    def confirm(self, condition: Condition | Sequence,
                state: Mapping[sp.Symbol, sp.Rational]) -> bool:
        """True when substituting ``state`` makes ``condition`` exactly true."""
        return truth(_conjunction(condition), state)

    def judge(self, condition: Condition | Sequence, *, check: str, kind: str, severity: str,
              mode: str | None, edges: Sequence[str], message: str, question: str,
              edge: str | None = None, reset: Mapping | None = None) -> list[Finding]:
        """Search for a state satisfying the defect ``condition`` and report it.

        Returns no finding when the condition is unsatisfiable; an ``unknown`` warning
        (saying it could not decide ``question``) on a time-out or an unsupported
        expression; otherwise the finding, whose witness is the state found (and its
        post-state under ``reset``, when given).
        """
        verdict, state, exact, reason = self.search(condition)
        if verdict is Verdict.HOLDS:
            return []
        if verdict is Verdict.UNKNOWN:
            return [Finding(check, "warning", "unknown", mode, tuple(edges),
                            f"could not decide {question}: {reason}")]
        witness = self.witness(condition, state, exact=exact, mode=mode, edge=edge,
                               reset=reset)
        return [Finding(check, severity, kind, mode, tuple(edges), message, witness)]

    def witness(self, condition: Condition | Sequence, state: Mapping[sp.Symbol, sp.Rational], *,
                exact: bool, mode: str | None, edge: str | None,
                reset: Mapping | None = None) -> Witness:
        """The witness of a state found for ``condition``, confirmed in sympy."""
        if not self.confirm(condition, state):
            log.warning("witness %s does not satisfy the condition exactly", state)
            exact = False
        return Witness.of(mode=mode, edge=edge,
                          state={s.name: state[s] for s in self.model.state_symbols},
                          post=None if reset is None else self.post(reset, state),
                          exact=exact)
