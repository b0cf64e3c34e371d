"""Facts: functions known to be exactly zero along a run, carried through flows and jumps.

The state a restitution impact leaves behind lies on its contact boundary, and an
enclosure cannot tell "zero" from "near zero": so the runs carry *facts*, the atom
functions known to be exactly zero (the trigger at its jump, what a reset sets to zero,
what the initial state makes zero, combinations of these, and along a flow those whose
rates are combinations of facts). Every atom function of every mode is an entry of one
*universe* (up to sign); a fact is its index there.

Example
-------
>>> import sympy as sp
>>> from hybrid.registry import load_model
>>> H = load_model("bouncing_ball").concrete()
>>> facts = Facts(H, {})
>>> h = facts.universe[facts.uid(H.variable("h").symbol)]
>>> facts.span(2 * h, frozenset({facts.uid(h)}))
True
"""
from __future__ import annotations

from collections.abc import Mapping

import mpmath
import sympy as sp

from hybrid.automaton import HybridAutomaton
from hybrid.guards import AtomTable

__all__ = ["Facts"]


class Facts:
    """The universe of candidate facts of an automaton and the rules that carry them.

    Parameters
    ----------
    H : HybridAutomaton
        The automaton (free parameters already state variables).
    subs : mapping
        The fixed parameters' values (symbol -> exact number).
    """

    def __init__(self, H: HybridAutomaton, subs: Mapping[sp.Symbol, sp.Expr]):
        self.H, self.state, self.subs = H, H.state_symbols, dict(subs)
        self.universe: list[sp.Expr] = []
        self._index: dict[sp.Expr, int] = {}
        self._zero: dict[tuple, tuple[bool, ...]] = {}
        self._persist: dict[tuple, frozenset] = {}
        self._coefficients: dict[sp.Expr, dict | None] = {}
        self._after: dict[tuple, frozenset] = {}
        self._unchanged: dict[tuple, bool] = {}
        for mode in H.modes:
            table = AtomTable(self.state)
            for e in H.out_edges(mode.id):
                table.add(H.expand(e.guard), where=f"edge '{e.id}'")
            for f in table.functions:
                self.uid(f)

    def numeric(self, expr):
        """A model expression with the fixed parameters' values (model objects only)."""
        return expr.xreplace(self.subs) if isinstance(expr, sp.Basic) else expr

    def uid(self, f: sp.Expr) -> int:
        """Index of a function (up to sign) in the universe of candidate facts."""
        g = sp.expand(self.numeric(f))
        for key in (g, -g):
            if key in self._index:
                return self._index[key]
        self._index[g] = len(self.universe)
        self.universe.append(g)
        return self._index[g]

    def initial(self, values: Mapping[sp.Symbol, sp.Expr]) -> frozenset:
        """The facts of the initial state (functions it makes exactly zero)."""
        return frozenset(i for i, f in enumerate(self.universe)
                         if sp.expand(f.xreplace(dict(values))) == 0)

    # -- combinations of facts -----------------------------------------------------------
    def span(self, h: sp.Expr, facts) -> bool:
        """Whether ``h`` is a constant combination of the fact functions (or zero).

        Decided on the polynomial coefficients in 40-digit arithmetic (the constants hold
        values such as ``tan(alpha)`` that sympy does not always simplify against
        ``sin(alpha)/cos(alpha)``): a residual below 1e-25 of the coefficients is zero.
        """
        hc = self.coefficients(h)
        if hc is None:
            return False
        scale = max((abs(v) for v in hc.values()), default=mpmath.mpf(0))
        if scale == 0:
            return True
        gs = [self.coefficients(self.universe[i]) for i in sorted(facts)]
        gs = [g for g in gs if g]
        if not gs:
            return False
        monomials = sorted(set(hc).union(*gs))
        with mpmath.workdps(40):
            basis = _orthonormal([[g.get(mono, mpmath.mpf(0)) for mono in monomials]
                                  for g in gs])
            r = [hc.get(mono, mpmath.mpf(0)) for mono in monomials]
            for q in basis:
                d = mpmath.fsum(a * b for a, b in zip(r, q))
                r = [a - d * b for a, b in zip(r, q)]
            residual = mpmath.sqrt(mpmath.fsum(a * a for a in r))
            return residual <= mpmath.mpf("1e-25") * scale

    def coefficients(self, f: sp.Expr):
        """The polynomial coefficients of ``f`` in the state, in 40 digits (None if it is
        not a polynomial)."""
        key = f
        if key not in self._coefficients:
            terms = _monomials(sp.expand(f), self.state)
            if terms is None:
                try:
                    terms = sp.Poly(sp.expand(f), *self.state).as_dict()
                except sp.PolynomialError:
                    self._coefficients[key] = None
                    return None
            with mpmath.workdps(40):
                out = {}
                for mono, c in terms.items():
                    v = _mp(c)
                    if v != 0:
                        out[mono] = v
            self._coefficients[key] = out
        return self._coefficients[key]

    # -- the rules -----------------------------------------------------------------------
    def zero_vector(self, mode_id: str, uids, facts: frozenset) -> tuple[bool, ...]:
        """Which of a mode's functions (their universe indices ``uids``) are exactly zero
        given the facts."""
        key = (mode_id, facts)
        if key not in self._zero:
            self._zero[key] = tuple(
                u in facts or (bool(facts) and self.span(self.universe[u], facts))
                for u in uids)
        return self._zero[key]

    def persistent(self, mode_id: str, facts: frozenset) -> frozenset:
        """The facts that stay zero along the mode's flow (their rates are combinations
        of facts that stay zero): the greatest such subset."""
        key = (mode_id, facts)
        if key not in self._persist:
            flow = {x: self.numeric(self.H.expand(f))
                    for x, f in self.H.mode(mode_id).flow.items()}
            keep = set(facts)
            changed = True
            while changed:
                changed = False
                for i in sorted(keep):
                    rate = sum(sp.diff(self.universe[i], x) * f for x, f in flow.items())
                    if not self.span(rate, keep):
                        keep.discard(i)
                        changed = True
            self._persist[key] = frozenset(keep)
        return self._persist[key]

    def carry(self, edge, sides: frozenset) -> frozenset:
        """The known sides that hold after ``edge``: functions its reset leaves alone."""
        out = set()
        for u, side in sides:
            key = (edge.id, u)
            if key not in self._unchanged:
                h = self.universe[u]
                reset = self._reset(edge)
                self._unchanged[key] = not reset or sp.expand(h.xreplace(reset) - h) == 0
            if self._unchanged[key]:
                out.add((u, side))
        return frozenset(out)

    def after(self, edge, facts: frozenset) -> frozenset:
        """Facts at the entry of ``edge``'s target: functions whose value after the reset
        is a combination of the facts at the jump."""
        key = (edge.id, facts)
        if key not in self._after:
            reset = self._reset(edge)
            self._after[key] = frozenset(
                i for i, h in enumerate(self.universe)
                if self.span(h.xreplace(reset) if reset else h, facts))
        return self._after[key]

    def _reset(self, edge) -> dict:
        return {x: self.numeric(self.H.expand(edge.reset[x])) for x in edge.reset}


def _mp(c: sp.Expr):
    """A coefficient in the current mpmath precision: a Float's binary value exactly, a
    Rational's quotient rounded once, anything else through 45 digits."""
    if c.is_Float:
        return mpmath.mpf(c._mpf_)
    if c.is_Rational:
        return mpmath.mpf(int(c.p)) / int(c.q)
    return mpmath.mpf(str(sp.N(c, 45)))


def _monomials(expr: sp.Expr, state) -> dict | None:
    """``{exponents: coefficient}`` of an expanded polynomial in ``state`` whose
    coefficients are numbers, read off its terms (much faster than ``sp.Poly``); None
    when a term is anything else (then ``sp.Poly`` decides)."""
    index = {x: i for i, x in enumerate(state)}
    out: dict[tuple, sp.Expr] = {}
    for term, c in expr.as_coefficients_dict().items():
        if not c.is_Number:
            return None
        exps = [0] * len(state)
        if term != 1:
            for base, e in term.as_powers_dict().items():
                if base in index and e.is_Integer and e >= 0:
                    exps[index[base]] += int(e)
                elif not (base.free_symbols or e.free_symbols):
                    c = c * base ** e    # a constant factor such as sin(pi/5)
                else:
                    return None
        mono = tuple(exps)
        out[mono] = out.get(mono, sp.Integer(0)) + c
    return out


def _orthonormal(vectors: list[list]) -> list[list]:
    """Modified Gram-Schmidt in the current mpmath precision; dependent vectors drop out."""
    basis = []
    for v in vectors:
        for q in basis:
            d = mpmath.fsum(a * b for a, b in zip(v, q))
            v = [a - d * b for a, b in zip(v, q)]
        norm = mpmath.sqrt(mpmath.fsum(a * a for a in v))
        if norm > mpmath.mpf("1e-30"):
            basis.append([a / norm for a in v])
    return basis
