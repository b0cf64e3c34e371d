"""One mode as validated runs see it: its closed form, atoms and resets, compiled.

Along the mode's polynomial closed form (:func:`hybrid.closed_form.mode_closed_form`) every
atom function of every out-edge's guard is a polynomial in the dwell time ``tau`` whose
coefficients are polynomials of the entry state: compiled once per mode so that a visit
evaluates them on affine forms. The atoms' operators become arrays of their truth by the
rules of :mod:`hybrid.semantics`, so that a piece decides all atoms at once.

Example
-------
>>> from hybrid.registry import load_model
>>> from verify.validated.facts import Facts
>>> H = load_model("bouncing_ball").concrete()
>>> fall = ModeForms(H, "fall", Facts(H, {}))
>>> fall.degree, [e.id for e, _ in fall.edges]
(3, ['bounce'])
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from hybrid.automaton import HybridAutomaton
from hybrid.closed_form import TAU, mode_closed_form
from hybrid.compiled import lambdify_real
from hybrid.errors import ModelError
from hybrid.guards import AtomTable
from hybrid.semantics import POINTWISE, atom_truth

from ..affine import FUNCTIONS
from .facts import Facts
from .records import Unsupported

__all__ = ["ModeForms", "atom_rules", "compile_affine"]


def atom_rules(ops: list[str]) -> dict[str, np.ndarray]:
    """Arrays over atoms of the rules of :mod:`hybrid.semantics`: each atom's truth where
    its function is positive (``when_positive``), negative (``when_negative``) just after,
    or identically zero along the flow (``when_still``), and which atoms are judged at
    the instant (``pointwise``).

    >>> atom_rules(["<", "=="])["when_negative"].tolist()
    [1, 0]
    """
    return {"when_positive": np.array([atom_truth(op, False, 1) for op in ops], dtype=int),
            "when_negative": np.array([atom_truth(op, False, -1) for op in ops], dtype=int),
            "when_still": np.array([atom_truth(op, True, 0) for op in ops], dtype=int),
            "pointwise": np.array([op in POINTWISE for op in ops], dtype=bool)}


def compile_affine(args, exprs):
    """A function of affine forms (:mod:`verify.affine`) computing ``exprs``."""
    return lambdify_real(args, list(exprs), modules=[FUNCTIONS])


class ModeForms:
    """A mode's closed form, guard atoms as polynomials in tau, and resets (compiled).

    Attributes
    ----------
    phi : callable
        ``phi(*state, tau)``: the state after ``tau`` in the mode.
    edges : list of (Edge, Tree)
        The out-edges and their decomposed guards.
    atoms : list of (int, str)
        ``(function, op)`` of each atom; ``functions`` the atom functions.
    when_positive, when_negative, when_still : arrays of Truth
        Each atom's truth where its function is positive, negative (just after), and
        where it is identically zero along the flow (the rules of hybrid.semantics).
    pointwise : array of bool
        The atoms judged at the instant (equalities).
    uids, orient : lists
        Each function's index in the universe of facts, and +1 or -1 as it is that
        entry or its negative.
    coefficients : callable or None
        The flat coefficients (functions x degree) of the atom polynomials at an entry.
    exact_zero : array of bool
        Coefficients that vanish identically (stay exact zeros).
    resets : dict
        Edge id -> the reset as a function of the pre-state.
    """

    def __init__(self, H: HybridAutomaton, mode_id: str, facts: Facts):
        state = H.state_symbols
        mode = H.mode(mode_id)
        try:
            cf = mode_closed_form(H, mode_id, tau=TAU)
        except ModelError as exc:
            raise Unsupported(str(exc)) from exc
        self.id, self.terminal = mode_id, mode.terminal
        sol = [cf.solution[x] for x in state]
        self.phi = compile_affine((*state, TAU), [facts.numeric(e) for e in sol])
        self._solution, self._facts, self._state = sol, facts, state
        self._state_coefficients = None
        table = AtomTable(state)
        self.edges = [(e, table.add(H.expand(e.guard), where=f"edge '{e.id}'"))
                      for e in H.out_edges(mode_id)]
        self.atoms = [(a.function, a.op) for a in table.atoms]
        self._rules([op for _, op in self.atoms])
        self.guard_cache: dict[tuple, list[int]] = {}
        self.functions = list(table.functions)
        self.uids = [facts.uid(f) for f in self.functions]
        # +1 where the function is its universe entry, -1 where it is the negative
        self.orient = [1 if facts.universe[u] == sp.expand(facts.numeric(f)) else -1
                       for u, f in zip(self.uids, self.functions)]
        self._coefficients(cf, facts, state)
        self.resets = {e.id: compile_affine(state, [facts.numeric(H.expand(e.reset[x]))
                                                    if x in e.reset else x for x in state])
                       for e, _ in self.edges}

    def _rules(self, ops: list[str]) -> None:
        """Each atom's truth by the sign of its function, as arrays over the atoms."""
        self.atom_function = np.array([f for f, _ in self.atoms], dtype=int)
        for name, rule in atom_rules(ops).items():
            setattr(self, name, rule)

    def _coefficients(self, cf, facts: Facts, state) -> None:
        coeffs: list[list[sp.Expr]] = []
        for f in self.functions:
            poly = sp.Poly(sp.expand(f.xreplace(dict(cf.solution))), TAU)
            coeffs.append([sp.expand(c) for c in reversed(poly.all_coeffs())])
        self.degree = max((len(c) for c in coeffs), default=1)
        padded = [c + [sp.Integer(0)] * (self.degree - len(c)) for c in coeffs]
        # coefficients that vanish identically stay exact zeros
        self.exact_zero = np.array([[c == 0 or facts.numeric(c) == 0 for c in row]
                                    for row in padded],
                                   dtype=bool).reshape(len(padded), self.degree)
        flat = [facts.numeric(c) for row in padded for c in row]
        self.coefficients = compile_affine(state, flat) if flat else None

    def state_coefficients(self, state) -> tuple[int, list]:
        """The degree ``d`` of the closed form in tau and its coefficients at the entry
        ``state``: ``d * len(state)`` values, variable by variable, lowest power first
        (compiled on first use: only flowpipes need them)."""
        if self._state_coefficients is None:
            rows = [[sp.expand(c) for c in reversed(sp.Poly(sp.expand(e), TAU).all_coeffs())]
                    for e in self._solution]
            d = max(len(r) for r in rows)
            flat = [self._facts.numeric(c) for r in rows
                    for c in r + [sp.Integer(0)] * (d - len(r))]
            self._state_coefficients = (d, compile_affine(self._state, flat))
        d, fn = self._state_coefficients
        return d, fn(*state)

    def still(self, zero: np.ndarray) -> np.ndarray:
        """The functions identically zero along the flow: zero at entry, with every
        higher coefficient an exact zero."""
        return zero & self.exact_zero[:, 1:].all(axis=1)
