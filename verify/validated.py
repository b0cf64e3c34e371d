"""Validated runs over boxes of free parameters: which edges *can* fire from the initial set.

The automaton is deterministic once its parameters are fixed, so the runs from an initial
set widened by free parameters (``Fs`` in [100, 300] N, any tooth position) form a family
indexed by a box. :func:`validated_runs` follows that family with affine arithmetic
(:mod:`verify.affine`), one box at a time:

* the entry state is an affine enclosure over the box; along a mode's polynomial closed
  form every atom of every guard is a polynomial in the dwell time with affine
  coefficients;
* the dwell is scanned in pieces on which every guard is decided for *all* parameters of
  the box at once (Kleene logic: true, false, or undecided; inequality atoms just after
  the instant, equality atoms pointwise, the rules of :mod:`hybrid.guards`);
* the first piece on which a guard may hold must contain one *trigger* atom that crosses
  zero monotonically while every other atom is decided; the crossing time is enclosed by
  an affine function of the parameters (the implicit function, verified by the sign of
  the atom on both sides), the exit state is the closed form at that time, and the guard
  of each edge that may fire there is decided at the instant; priorities choose;
* functions known to be exactly zero (*facts*: the trigger at its jump, what a reset sets
  to zero, what the initial state makes zero, combinations of these, and along a flow
  those whose rates are combinations of facts) are evaluated as exact zeros, so that the
  state a restitution impact leaves behind is on its contact boundary with the flow
  leaving, as in the simulator.

A box whose run cannot be decided (two guards crossing in the same piece, a tangential
touch, a remainder that grows too wide) is split in two along the parameter that matters
most and both halves are run again, up to ``max_boxes``; they resume from the last mode
entry at which the state did not depend on the split parameter yet (the synchronizer's
tooth position enters at Σ13), so nothing before it is recomputed. A box narrow enough
*branches* instead: over both orders of two crossings, over every assignment of the atoms
undecided at an instant (one sign per function; an assignment that enables nothing
continues the visit with those signs assumed), over a parabola that may touch zero at its
vertex (never crosses / crosses before it); each branch over-approximates the parameters
where it happens. ``stop_at`` ends the runs at their first entry into given modes, for a
proof about the runs up to there. ``cells`` and ``journal`` explore the box as a grid of
cells, one JSON line per finished cell, resumable (:mod:`verify.cells`). When every box reaches a
terminal mode (or the horizon), the edges that fired in some box are all the edges that
can fire from the initial set: **every other edge is proved unreachable**, with no bound
on the number of transitions. The proof is for the exact semantics of the automaton
(no tolerance band); floating-point rounding is covered by the remainders.

Example
-------
>>> from hybrid.registry import load_model
>>> r = validated_runs(load_model("water_tank"), free={"w": (0.6, 0.7)}, t_end=4.0)
>>> r.complete, sorted(r.fired), r.never_fired   # tank 1 lasts beyond t = 4 for every w
(True, ['to_tank2'], ('to_tank1',))
"""
from __future__ import annotations

import itertools
import logging
import math
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

import mpmath
import numpy as np
import sympy as sp

from hybrid.options import check_integer
from hybrid.compiled import lambdify_real
from hybrid.automaton import HybridAutomaton
from hybrid.closed_form import TAU, mode_closed_form
from hybrid.errors import ModelError, OptionError
from hybrid.guards import AtomTable, polarities
from hybrid.semantics import resolve_priority

from .affine import FUNCTIONS, ULP, Affine

__all__ = ["validated_runs", "ValidatedRuns", "BoxRun", "DEFAULT_MAX_BOXES",
           "DEFAULT_MAX_EVENTS", "DEFAULT_BRANCH_WIDTH", "DEFAULT_PATIENCE"]

log = logging.getLogger(__name__)

DEFAULT_MAX_BOXES = 4000
"""Most boxes run before giving up on the rest."""
DEFAULT_MAX_EVENTS = 400
"""Most transitions of one box run."""
DEFAULT_BRANCH_WIDTH = 0.02
"""Boxes this narrow (relative to the initial set) branch instead of splitting."""
DEFAULT_PATIENCE = 10
"""Splits in a row without progress before a box is left undecided."""
_T, _F, _U = 1, 0, 2   # Kleene truth values
_SHRINKS = 40          # halvings of a piece before a box is declared undecided


@dataclass(frozen=True)
class BoxRun:
    """The runs of one box: ``box`` maps each free parameter to ``(low, high)``.

    ``runs`` lists ``(edges, status)`` pairs: the transitions taken (self-loops included)
    and how the run ended: ``terminal``, ``horizon`` (t_end with no event) or
    ``nondeterministic`` (two edges of one rank certainly enabled together). One run
    unless ``branched`` (events that could not be separated on the box were both
    followed). ``decided`` is False when the box could not be followed to the end and
    could not be split further; ``reason`` says where.
    """

    box: Mapping[str, tuple[float, float]]
    runs: tuple[tuple[tuple[str, ...], str], ...]
    decided: bool = True
    branched: bool = False
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"box": {k: list(v) for k, v in self.box.items()},
                "runs": [{"edges": list(e), "status": st} for e, st in self.runs],
                "decided": self.decided, "branched": self.branched, "reason": self.reason}


@dataclass(frozen=True)
class ValidatedRuns:
    """What :func:`validated_runs` established.

    ``complete`` is True when every box was decided; then ``never_fired`` lists the edges
    proved unreachable from the initial set (for runs up to ``t_end``).
    """

    model: str
    free: Mapping[str, tuple[float, float]]
    boxes: tuple[BoxRun, ...]
    edge_ids: tuple[str, ...]
    settings: Mapping[str, Any] = field(default_factory=dict)

    @property
    def undecided(self) -> tuple[BoxRun, ...]:
        return tuple(b for b in self.boxes if not b.decided)

    @property
    def complete(self) -> bool:
        return not self.undecided

    @property
    def fired(self) -> frozenset[str]:
        """Edges taken in some run of a decided box."""
        return frozenset(e for b in self.boxes for edges, _ in b.runs for e in edges)

    @property
    def never_fired(self) -> tuple[str, ...]:
        """Edges proved unreachable (empty unless ``complete``); with ``stop_at`` in the
        settings, unreachable before a run first enters one of those modes."""
        if not self.complete:
            return ()
        fired = self.fired
        return tuple(e for e in self.edge_ids if e not in fired)

    @property
    def sequences(self) -> dict[tuple[str, ...], int]:
        """Distinct edge sequences (self-loops included) and how many boxes took each."""
        out: dict[tuple[str, ...], int] = {}
        for b in self.boxes:
            for edges, _ in b.runs:
                out[edges] = out.get(edges, 0) + 1
        return out

    def volume(self, decided: bool = True) -> float:
        """Share of the initial box covered by decided (or undecided) boxes."""
        total = 1.0
        for lo, hi in self.free.values():
            total *= (hi - lo) or 1.0
        part = 0.0
        for b in self.boxes:
            if b.decided == decided:
                v = 1.0
                for n, (lo, hi) in b.box.items():
                    v *= (hi - lo) if self.free[n][1] > self.free[n][0] else 1.0
                part += v
        return part / total

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "free": {k: list(v) for k, v in self.free.items()},
                "complete": self.complete, "boxes": len(self.boxes),
                "branched": sum(1 for b in self.boxes if b.branched),
                "undecided_share": self.volume(decided=False),
                "undecided": [b.to_dict() for b in self.undecided[:50]],
                "fired": sorted(self.fired), "never_fired": list(self.never_fired),
                "sequences": len(self.sequences), "settings": dict(self.settings)}


# -- compiled modes -----------------------------------------------------------------------
class _Mode:
    """A mode's closed form, guard atoms as polynomials in tau, and resets (compiled)."""

    def __init__(self, runs: "_Runner", mode_id: str):
        H, state = runs.H, runs.state
        mode = H.mode(mode_id)
        try:
            cf = mode_closed_form(H, mode_id, tau=TAU)
        except ModelError as exc:
            raise _Unsupported(str(exc)) from exc
        self.id, self.terminal = mode_id, mode.terminal
        sol = [cf.solution[x] for x in state]
        self.phi = runs.compile((*state, TAU), [runs.numeric(e) for e in sol])
        table = AtomTable(state)
        self.edges = []
        for e in H.out_edges(mode_id):
            self.edges.append((e, table.add(runs.expand(e.guard), where=f"edge '{e.id}'")))
        self.atoms = [(a.function, a.op) for a in table.atoms]
        # the atoms as arrays, for deciding all of them over a piece at once
        self.atom_function = np.array([f for f, _ in self.atoms], dtype=int)
        ops = [op for _, op in self.atoms]
        self.atom_less = np.array([op in ("<", "<=") for op in ops], dtype=bool)
        self.atom_greater = np.array([op in (">", ">=") for op in ops], dtype=bool)
        self.atom_eq = np.array([op == "==" for op in ops], dtype=bool)
        self.atom_ne = np.array([op == "!=" for op in ops], dtype=bool)
        self.atom_closed = np.array([op in ("<=", ">=", "==") for op in ops], dtype=bool)
        self.guard_cache: dict[tuple, list[int]] = {}
        self.functions = list(table.functions)
        self.uids = [runs.uid(f) for f in self.functions]
        # +1 where the function is its universe entry, -1 where it is the negative
        self.orient = [1 if runs.universe[u] == sp.expand(runs.numeric(f)) else -1
                       for u, f in zip(self.uids, self.functions)]
        coeffs: list[list[sp.Expr]] = []
        for f in self.functions:
            poly = sp.Poly(sp.expand(f.xreplace(dict(cf.solution))), TAU)
            cs = [sp.expand(c) for c in reversed(poly.all_coeffs())]
            coeffs.append(cs)
        self.degree = max((len(c) for c in coeffs), default=1)
        padded = [c + [sp.Integer(0)] * (self.degree - len(c)) for c in coeffs]
        # coefficients that vanish identically stay exact zeros
        self.exact_zero = np.array([[c == 0 or runs.numeric(c) == 0 for c in row]
                                    for row in padded],
                                   dtype=bool).reshape(len(padded), self.degree)
        flat = [runs.numeric(c) for row in padded for c in row]
        self.coefficients = runs.compile(state, flat) if flat else None
        self.resets = {}
        for e, _ in self.edges:
            self.resets[e.id] = runs.compile(
                state, [runs.numeric(runs.expand(e.reset[x])) if x in e.reset else x
                        for x in state])


class _Unsupported(Exception):
    pass


class _Undecided(Exception):
    """A box run that cannot be followed; ``split`` says whether halving the box may help."""

    def __init__(self, reason: str, weights: np.ndarray | None = None, split: bool = True):
        super().__init__(reason)
        self.reason, self.weights, self.split = reason, weights, split


@dataclass
class _Entry:
    """The atom polynomials of one mode visit: intervals and affine forms."""

    lo: np.ndarray          # (functions, degree)
    hi: np.ndarray
    forms: list             # forms[j][k]: Affine coefficient
    zero: np.ndarray        # function j exactly zero at entry
    shifted: tuple | None = None   # coefficients with the zero functions divided by tau
    facts: frozenset = frozenset()
    assumed: dict = field(default_factory=dict)   # function -> its sign just after entry


# -- the runner ---------------------------------------------------------------------------
class _Runner:
    def __init__(self, H: HybridAutomaton, free: Mapping[str, tuple[float, float]],
                 t_end: float, max_events: int, stop_at: frozenset = frozenset()):
        from .initial_set import FreeParameter, free_model

        self.original = H
        self.free_names = tuple(free)
        fp = [FreeParameter(n, sp.Rational(repr(float(lo))), sp.Rational(repr(float(hi))))
              for n, (lo, hi) in free.items()]
        self.H = free_model(H, fp)
        self.state = self.H.state_symbols
        self.m = len(fp)
        self.subs = {p.symbol: v for p, v in zip(
            self.H.parameters, self.H.parameter_substitution(exact=True).values())}
        self.t_end, self.max_events = float(t_end), int(max_events)
        self.stop_at = frozenset(stop_at)
        self.max_branches, self.branch, self.symbols, self.progress = 256, False, self.m, 0
        self.why = ""
        self._modes: dict[str, _Mode] = {}
        self._zero_cache: dict[tuple, tuple[bool, ...]] = {}
        self._persist: dict[tuple, frozenset] = {}
        self._coeff_cache: dict[sp.Expr, dict | None] = {}
        self._after: dict[tuple, frozenset] = {}
        self._unchanged: dict[tuple, bool] = {}
        # every atom function of every mode (numeric parameters): the candidate facts
        self.universe: list[sp.Expr] = []
        self._uindex: dict[sp.Expr, int] = {}
        for mode in self.H.modes:
            table = AtomTable(self.state)
            for e in self.H.out_edges(mode.id):
                table.add(self.expand(e.guard), where=f"edge '{e.id}'")
            for f in table.functions:
                self.uid(f)
        init = [self.numeric(H.expand(H.initial[v.symbol])) for v in H.variables]
        self.initial_exprs = dict(zip(H.state_symbols, init))
        self.initial_fn = self.compile(self.state, init)
        self.free_index = [self.state.index(self.H.names[n]) for n in self.free_names]

    def expand(self, expr):
        return self.H.expand(expr)

    def uid(self, f: sp.Expr) -> int:
        """Index of a function (up to sign) in the universe of candidate facts."""
        g = sp.expand(self.numeric(f))
        for key in (g, -g):
            if key in self._uindex:
                return self._uindex[key]
        self._uindex[g] = len(self.universe)
        self.universe.append(g)
        return self._uindex[g]

    def numeric(self, expr):
        """A model expression with the fixed parameters' values (model objects only)."""
        return expr.xreplace(self.subs) if isinstance(expr, sp.Basic) else expr

    def compile(self, args, exprs):
        return lambdify_real(args, list(exprs), modules=[FUNCTIONS])

    def mode(self, mode_id: str) -> _Mode:
        if mode_id not in self._modes:
            self._modes[mode_id] = _Mode(self, mode_id)
        return self._modes[mode_id]

    # -- one box ----------------------------------------------------------------------
    def initial(self, box: Sequence[tuple[float, float]]):
        m = self.m
        free = [Affine.symbol(0.5 * (lo + hi), 0.5 * (hi - lo), k, m)
                for k, (lo, hi) in enumerate(box)]
        args = [Affine.constant(0.0, m) for _ in self.state]
        for k, i in enumerate(self.free_index):
            args[i] = free[k]
        values = [_lift(v, m) for v in self.initial_fn(*args)]
        X = values + free
        facts = frozenset(i for i, f in enumerate(self.universe)
                          if sp.expand(f.xreplace(self.initial_exprs)) == 0)
        return X, facts

    def run(self, box: Sequence[tuple[float, float]], branch: bool = False,
            start: tuple | None = None) -> list[tuple[tuple[str, ...], str, str]]:
        """The runs of one box: ``[(edges, status, reason), ...]`` (one unless ``branch``).

        With ``branch``, events of different triggers that cannot be separated on the box
        are both followed (an over-approximation: each branch's enclosure covers the
        parameters where its event comes first). ``start`` is a checkpoint of a run of
        an enclosing box (:attr:`checkpoints`): the run resumes there, its enclosures
        restricted to ``box``. Every mode entry of a run that has not branched is kept
        in ``checkpoints``.

        Raises
        ------
        _Undecided
            When some run of the box cannot be followed.
        """
        self.symbols, self.branch, self.progress = self.m, branch, 0
        self.checkpoints = []
        if start is None:
            X, facts = self.initial(box)
            stack = [(X, self.mode(self.H.initial_mode), facts, (), (0.0, 0.0), None, frozenset())]
        else:
            parent, X, mode, facts, edges, t, symbols, sides = start
            X = [_restrict(x, parent, box) for x in X]
            self.symbols = symbols
            stack = [(X, mode, facts, edges, t, None, sides)]
        leaves, steps = [], 0
        while stack:
            X, mode, facts, edges, t, assumed, sides = stack.pop()
            while True:
                self.progress = max(self.progress, len(edges))
                if not leaves and not stack and assumed is None:
                    self.checkpoints.append((list(box), X, mode, facts, edges, t,
                                             self.symbols, sides))
                if mode.terminal or mode.id in self.stop_at:
                    leaves.append((edges, "terminal" if mode.terminal else "stopped", ""))
                    break
                steps += 1
                if len(edges) >= self.max_events or steps > 4 * self.max_events:
                    raise _Undecided(f"more than {self.max_events} transitions (Zeno?)",
                                     split=False)
                found = self.next_event(mode, X, facts, self.t_end - t[0], assumed, sides)
                if found[0] == "horizon":
                    leaves.append((edges, "horizon", ""))
                    break
                events = found[1]
                if len(leaves) + len(stack) + len(events) > self.max_branches:
                    raise _Undecided(f"more than {self.max_branches} branches")
                nexts = []
                for ev in events:
                    if ev[0] == "nondeterministic":
                        leaves.append((edges, "nondeterministic", ev[1]))
                        continue
                    if ev[0] == "continue":   # no edge at the entry instant, on one side
                        nexts.append((X, mode, facts, edges, t, ev[1], sides))
                        continue
                    if ev[0] == "continue_at":   # a crossing that enables no edge there
                        _, signs, tau, Y, trigger, order = ev
                        kept = self.persistent(mode.id, facts) | {mode.uids[trigger]}
                        nexts.append(([_lift(v, self.m) for v in Y], mode, kept, edges,
                                      self.later(t, tau, edges, leaves), signs, order))
                        continue
                    _, edge, tau, Y, trigger, order = ev
                    instant = tau.radius == 0 and tau.c == 0
                    carried = self.carry(edge, (sides if instant else frozenset()) | order)
                    post = [_lift(v, self.m) for v in mode.resets[edge.id](*Y)]
                    target = self.mode(edge.target)
                    kept = facts if tau.radius == 0 and tau.c == 0 else \
                        self.persistent(mode.id, facts)
                    if trigger is not None:
                        kept = kept | {mode.uids[trigger]}
                    nexts.append((post, target, self.after(edge, kept), edges + (edge.id,),
                                  self.later(t, tau, edges, leaves), None, carried))
                if not nexts:
                    break
                stack += nexts[1:]
                X, mode, facts, edges, t, assumed, sides = nexts[0]
        return leaves

    def later(self, t: tuple, tau: Affine, edges: tuple, leaves: list) -> tuple:
        """The time window after an event ``tau`` past ``t`` (lowest, highest over the
        box); where it may lie beyond the horizon the run may also end before the event,
        with ``edges`` (a leaf)."""
        lo, hi = tau.interval()
        out = (t[0] + max(0.0, lo), t[1] + max(0.0, hi))
        if out[1] > self.t_end and (edges, "horizon", "") not in leaves:
            leaves.append((edges, "horizon", ""))
        return out

    def resume_point(self, axis: int) -> tuple | None:
        """The latest checkpoint of the last run whose state does not depend on free
        parameter ``axis`` yet (but for the parameter itself): halves of the box split
        along ``axis`` can resume there with nothing recomputed."""
        own = set(self.free_index)
        for point in reversed(self.checkpoints):
            X = point[1]
            if all(i in own or axis >= x.g.shape[0] or x.g[axis] == 0
                   for i, x in enumerate(X)):
                return point
        return None

    # -- events -----------------------------------------------------------------------
    def entry(self, mode: _Mode, X, zero) -> _Entry:
        if mode.coefficients is None:
            return _Entry(np.zeros((0, 1)), np.zeros((0, 1)), [], np.zeros(0, dtype=bool))
        flat = mode.coefficients(*X)
        n, d = len(mode.functions), mode.degree
        forms = [[None] * d for _ in range(n)]
        lo, hi = np.zeros((n, d)), np.zeros((n, d))
        for j in range(n):
            for k in range(d):
                if mode.exact_zero[j, k] or (k == 0 and zero[j]):
                    forms[j][k] = Affine.constant(0.0, self.m)
                    continue
                a = _lift(flat[j * d + k], self.m)
                forms[j][k] = a
                lo[j, k], hi[j, k] = a.interval()
        return _Entry(lo, hi, forms, zero)

    def next_event(self, mode: _Mode, X, facts: frozenset, t_left: float,
                   assumed: Mapping[int, int] | None = None, sides: frozenset = frozenset()):
        E = self.entry(mode, X, self.zero_vector(mode, facts))
        for u, side in sides:    # known sides of functions at entry (zero included)
            for j, (uj, o) in enumerate(zip(mode.uids, mode.orient)):
                if uj == u and not E.zero[j]:
                    if side * o > 0:
                        E.lo[j, 0] = max(E.lo[j, 0], 0.0)
                    else:
                        E.hi[j, 0] = min(E.hi[j, 0], 0.0)
        E.facts = facts
        E.assumed = dict(assumed or {})
        # the instant of entry: inequality atoms just after, equality atoms at the point
        # (a branch that continues a visit has had its instant: ``assumed`` is not None)
        truth = self.atom_truth(mode, E, 0.0, None)
        enabled = self.guards(mode, truth) if assumed is None else [_F] * len(mode.edges)
        if any(v == _U for v in enabled):
            events = self.entry_cases(mode, E, X, truth, enabled) if self.branch else None
            if events is None:
                weights = self.weights(E, sorted({f for (f, _), v in zip(mode.atoms, truth)
                                                  if v == _U}))
                raise _Undecided(f"mode {mode.id}: a guard is undecided at entry "
                                 f"({self.undecided_edges(mode, enabled)})", weights)
            return "events", events
        if any(v == _T for v in enabled):
            fire = [e for (e, _), v in zip(mode.edges, enabled) if v == _T]
            return "events", [self.choose(fire, Affine.constant(0.0, self.m), X, None)]
        a, h = 0.0, self.first_step(E, t_left)
        while a < t_left:
            # gallop to the first piece on which some guard may hold
            b = min(a + h, t_left)
            truth = self.atom_truth(mode, E, a, b)
            enabled = self.guards(mode, truth)
            if all(v == _F for v in enabled):
                a, h = b, h * 2
                continue
            # bisect to the instant where that starts, then let certify() grow the piece
            for _ in range(_SHRINKS):
                if b - a <= 1e-7 * max(b, 1e-9):
                    break
                mid = 0.5 * (a + b)
                if all(v == _F for v in self.guards(mode, self.atom_truth(mode, E, a, mid))):
                    a = mid
                else:
                    b = mid
            truth = self.atom_truth(mode, E, a, b)
            enabled = self.guards(mode, truth)
            if all(v == _F for v in enabled):   # the wider piece overestimated
                a, h = b, max(b - a, 1e-9)
                continue
            event = self.certify(mode, E, X, a, b, t_left)
            if event is None:
                weights = self.weights(E, [j for j in range(len(mode.functions))
                                           if any(truth[i] == _U for i, (f, _) in
                                                  enumerate(mode.atoms) if f == j)])
                raise _Undecided(f"mode {mode.id}: cannot separate the events of "
                                 f"{self.undecided_edges(mode, enabled)} near t+{a:.9g} "
                                 f"({self.why})", weights)
            if event[0] == "advance":
                a, h = event[1], max(event[1] - a, 1e-9)
                continue
            return "events", event
        return "horizon", ""

    def entry_cases(self, mode: _Mode, E: _Entry, X, truth, enabled) -> list | None:
        """Branches at an entry instant where some guard is undecided, or None.

        Each assignment of the undecided atoms (true or false just after the instant)
        either enables edges, which fire at once (priorities choose), or none: the run
        then continues in the mode with each undecided function's sign just after entry
        assumed (:meth:`ranges` uses it). Together the branches cover every parameter of
        the box, so following all of them over-approximates the box's runs.
        """
        trees = [tree for (_, tree), v in zip(mode.edges, enabled) if v == _U]
        found = self.outcomes(mode, E, truth, trees, mode.edges, "entry")
        if not found:
            return None
        zero = Affine.constant(0.0, self.m)
        return [("continue", o) if isinstance(o, dict) else self.choose(o, zero, X, None)
                for o in found]

    def outcomes(self, mode: _Mode, E: _Entry, truth, trees, edges, where: str,
                 fire_only: bool = False) -> list | None:
        """The distinct outcomes of every assignment of the atoms of ``trees`` undecided in
        ``truth`` (:func:`_cases`): the list of ``edges`` it enables, or, where it enables
        none, the signs just after the instant to assume (dicts; left out with
        ``fire_only``). None, with the reason, when that cannot be decided."""
        out, seen = [], set()
        vanish = self.may_vanish(E)
        for case in _cases(truth, trees, mode.atoms, vanish):
            if case is None:
                return self._fail(f"too many atoms undecided at {where}")
            fire = [e for e, tree in edges if _kleene(tree, case) == _T]
            if fire:
                options = [fire]
            elif fire_only:
                continue
            else:
                options = self.case_signs(mode, E, truth, case, vanish)
                if options is None:
                    return self._fail(f"a guard is undecided at {where}")
            for o in options:   # no sign options: the assignment contradicts the state
                key = tuple(sorted(o.items())) if isinstance(o, dict) else \
                    tuple(sorted(e.id for e in o))
                if key not in seen:
                    seen.add(key)
                    out.append(o)
        return out

    def case_signs(self, mode: _Mode, E: _Entry, truth, case,
                   vanish: frozenset = frozenset()) -> list | None:
        """The possible just-after signs of the undecided functions under ``case``: a list
        of dicts (function -> sign; empty when the assignment is impossible), or None when
        some function may vanish identically along the flow (no sign just after).

        Inequality atoms fix their function's sign; a function with only undecided
        equality atoms may leave the instant on either side (one dict each)."""
        signs = dict(E.assumed)
        open_: set[int] = set()
        for i, (f, op) in enumerate(mode.atoms):
            if truth[i] != _U or case[i] == _U:    # decided, or not in the case
                continue
            if op in ("==", "!="):
                open_.add(f)
                continue
            positive = (case[i] == _T) == (op in (">", ">="))
            sgn = 1 if positive else -1
            if signs.get(f, sgn) != sgn:
                # both signs: the function vanishing along the flow, which no sign
                # just after describes
                return None if f in vanish else []
            signs[f] = sgn
        options = [signs]
        for f in sorted(open_ - set(signs)):
            lo, hi = (0.0, 0.0) if E.zero[f] else (E.lo[f, 0], E.hi[f, 0])
            nonzero = any(mode.atoms[i][0] == f and truth[i] == _U
                          and mode.atoms[i][1] == "==" and case[i] == _F
                          for i in range(len(mode.atoms)))
            # f(0) != 0: f leaves on the side it is on
            sides = [sgn for sgn in (1, -1)
                     if not nonzero or (hi > 0 if sgn > 0 else lo < 0)]
            options = [{**o, f: sgn} for o in options for sgn in sides]
        out = []
        for o in options:
            ok = True
            for f, sgn in o.items():
                if f in E.assumed:
                    continue
                lo, hi = (0.0, 0.0) if E.zero[f] else (E.lo[f, 0], E.hi[f, 0])
                if (sgn > 0 and hi < 0) or (sgn < 0 and lo > 0):
                    ok = False
                    break
                if all(E.lo[f, k] <= 0 <= E.hi[f, k]
                       for k in range(1 if E.zero[f] else 0, E.lo.shape[1])):
                    return None    # may be identically zero: neither sign just after
            if ok:
                out.append(o)
        return out

    @staticmethod
    def first_step(E: _Entry, t_left: float) -> float:
        """Length of the first piece the scan tries: about half the time before which no
        atom function that is nonzero just after entry can reach zero, bounding its
        higher-order terms. Only a starting length: every piece is still checked."""
        if E.shifted is None or not E.lo.size:
            return 1e-9
        slo, shi = E.shifted
        margin = np.where(slo[:, 0] > 0, slo[:, 0], np.where(shi[:, 0] < 0, -shi[:, 0], 0.0))
        d = slo.shape[1]
        best = t_left
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            for k in range(1, d):
                size = np.maximum(np.abs(slo[:, k]), np.abs(shi[:, k]))
                ok = (margin > 0) & (size > 0)
                if ok.any():
                    best = min(best, float(np.min((margin[ok] / ((d - 1) * size[ok]))
                                                  ** (1.0 / k))))
        if not math.isfinite(best):
            best = t_left
        return float(min(max(0.5 * best, 1e-9), max(t_left, 1e-9)))

    @staticmethod
    def may_vanish(E: _Entry) -> frozenset:
        """Functions that may be identically zero along the flow for some parameter of the
        box (every coefficient's enclosure holds 0)."""
        n, d = E.lo.shape
        return frozenset(f for f in range(n) if f not in E.assumed and all(
            E.lo[f, k] <= 0 <= E.hi[f, k] for k in range(1 if E.zero[f] else 0, d)))

    def ranges(self, E: _Entry, a: float, b: float):
        """Enclosure of every atom polynomial over tau in [a, b] (zero ones divided by tau)."""
        n, d = E.lo.shape
        lo, hi = np.zeros(n), np.zeros(n)
        if E.shifted is None:
            slo = np.where(E.zero[:, None], np.roll(E.lo, -1, axis=1), E.lo)
            shi = np.where(E.zero[:, None], np.roll(E.hi, -1, axis=1), E.hi)
            if d:
                slo[E.zero, d - 1] = 0.0
                shi[E.zero, d - 1] = 0.0
            E.shifted = (slo, shi)
        shifted_lo, shifted_hi = E.shifted
        for k in range(d):
            # 0 <= a <= b, so tau**k runs over [a**k, b**k]: each term's extremes are at
            # an end, chosen by the sign of the coefficient bound
            ta, tb = a ** k, b ** k
            clo, chi = shifted_lo[:, k], shifted_hi[:, k]
            lo += np.where(clo >= 0, clo * ta, clo * tb)
            hi += np.where(chi >= 0, chi * tb, chi * ta)
        slack = 8 * ULP * (np.abs(lo) + np.abs(hi)) + 1e-300
        lo, hi = lo - slack, hi + slack
        for f, sgn in E.assumed.items():
            lo[f], hi[f] = self.assumed_range(E, f, sgn, a, b)
        return lo, hi

    @staticmethod
    def assumed_range(E: _Entry, f: int, sgn: int, a: float, b: float):
        """Range of function ``f`` over ``[a, b]`` (``(0, b]`` when a = 0) given that its
        sign just after entry is ``sgn``: ``f = f(0) + tau * g(tau)`` with ``f(0)`` on
        that side (or zero)."""
        if abs(sgn) == 2:   # on that side for the whole visit
            return (1e-300, math.inf) if sgn > 0 else (-math.inf, -1e-300)
        lo0, hi0 = (0.0, 0.0) if E.zero[f] else (E.lo[f, 0], E.hi[f, 0])
        lo0, hi0 = (max(lo0, 0.0), hi0) if sgn > 0 else (lo0, min(hi0, 0.0))
        glo = ghi = 0.0
        for k in range(1, E.lo.shape[1]):
            ta, tb = a ** (k - 1), b ** (k - 1)
            p = (E.lo[f, k] * ta, E.lo[f, k] * tb, E.hi[f, k] * ta, E.hi[f, k] * tb)
            glo, ghi = glo + min(p), ghi + max(p)
        slack = 8 * ULP * (abs(glo) + abs(ghi) + abs(lo0) + abs(hi0)) + 1e-300
        glo, ghi = glo - slack, ghi + slack
        if a == 0.0 and ((sgn > 0 and glo > 0) or (sgn < 0 and ghi < 0)):
            # on its side at 0 and moving away: strictly on that side over (0, b]
            return (1e-300, max(1e-300, hi0 + b * ghi)) if sgn > 0 else \
                (min(-1e-300, lo0 + b * glo), -1e-300)
        lo = lo0 + min(a * glo, b * glo) - slack
        hi = hi0 + max(a * ghi, b * ghi) + slack
        return lo, hi

    def atom_truth(self, mode: _Mode, E: _Entry, a: float, b: float | None) -> list[int]:
        """Kleene truth of each atom: at the instant ``a`` (b None) or over ``[a, b]``."""
        if not mode.atoms:
            return []
        if b is None:
            # inequality atoms just after a: a short piece decides them when it can
            lo, hi = self.ranges(E, a, a + 1e-12 * max(1.0, a))
            if a == 0.0:
                for f, sgn in E.assumed.items():
                    lo[f], hi[f] = (1e-300, 1e-300) if sgn > 0 else (-1e-300, -1e-300)
            plo, phi_ = E.lo[:, 0].copy(), E.hi[:, 0].copy()
            plo[E.zero] = 0.0
            phi_[E.zero] = 0.0
        else:
            return self._piece_truth(mode, E, *self.ranges(E, a, b))
        identically_zero = E.zero & mode.exact_zero[:, 1:].all(axis=1)
        out = []
        for f, op in mode.atoms:
            if identically_zero[f]:
                out.append(_T if op in ("<=", ">=", "==") else _F)
                continue
            if op == "!=" and b is None:
                # just after the instant, as in hybrid.guards: nonzero there
                out.append(_T if (lo[f] > 0 or hi[f] < 0) else _U)
                continue
            if op in ("==", "!="):
                if b is None:
                    if E.zero[f]:
                        v = _T
                    else:
                        v = _F if (plo[f] > 0 or phi_[f] < 0) else _U
                else:
                    v = _F if (lo[f] > 0 or hi[f] < 0) else _U   # after the entry
                out.append(v if op == "==" else _negate(v))
                continue
            if op in ("<", "<="):
                v = _T if hi[f] < 0 else _F if lo[f] > 0 else _U
            else:
                v = _T if lo[f] > 0 else _F if hi[f] < 0 else _U
            out.append(v)
        return out

    @staticmethod
    def _piece_truth(mode: _Mode, E: _Entry, lo: np.ndarray, hi: np.ndarray) -> tuple:
        """Kleene truth of each atom over a piece whose function ranges are ``lo, hi``
        (the rules of :meth:`atom_truth`, for all atoms at once)."""
        f = mode.atom_function
        pos, neg = lo[f] > 0, hi[f] < 0
        out = np.full(len(f), _U)
        out[mode.atom_less & neg] = _T
        out[mode.atom_less & pos] = _F
        out[mode.atom_greater & pos] = _T
        out[mode.atom_greater & neg] = _F
        out[mode.atom_eq & (pos | neg)] = _F
        out[mode.atom_ne & (pos | neg)] = _T
        zero = (E.zero & mode.exact_zero[:, 1:].all(axis=1))[f]
        out[zero] = np.where(mode.atom_closed[zero], _T, _F)
        return tuple(out.tolist())

    def guards(self, mode: _Mode, truth) -> list[int]:
        key = tuple(truth)
        found = mode.guard_cache.get(key)
        if found is None:
            found = [_kleene(tree, key) for _, tree in mode.edges]
            if len(mode.guard_cache) < 100_000:
                mode.guard_cache[key] = found
        return list(found)

    @staticmethod
    def undecided_edges(mode: _Mode, enabled) -> str:
        return ", ".join(e.id for (e, _), v in zip(mode.edges, enabled) if v != _F)

    def weights(self, E: _Entry, functions: Sequence[int]) -> np.ndarray:
        w = np.zeros(self.m)
        for j in functions:
            for a in E.forms[j]:
                w += np.abs(a.g[:self.m])
        return w

    def certify(self, mode: _Mode, E: _Entry, X, a, b, t_left):
        """The first events after ``a``, if trigger atoms decide them, else None.

        ``[a, b]`` is the first piece on which some guard may hold. Each edge that may
        fire there needs a *trigger*: an undecided atom's function whose value at ``a``
        keeps the guard false whatever the other undecided atoms do. ``[a, b]`` grows
        until every trigger has crossed zero for every parameter of the box; at each
        crossing the guards are decided at the exit state (the trigger just after its
        zero). One trigger gives one event (priorities choose among its edges); with
        branching on, several triggers, or edges still undecided at the crossing, give
        one branch each. ``("advance", t)`` when the crossings enable nothing.
        """
        signs: dict[int, int] = {}
        for _ in range(64):
            truth = self.atom_truth(mode, E, a, b)
            enabled = self.guards(mode, truth)
            candidates = [(e, tree) for (e, tree), v in zip(mode.edges, enabled) if v != _F]
            groups = self.triggers(mode, E, candidates, truth, a, signs)
            if groups is None:
                return self._fail("an edge that may fire has no trigger")
            if len(groups) > 1 and not self.branch:
                return self._fail("two triggers cross in the same piece")
            vertices = {f: self.vertex(E, f, signs[f]) for f in groups} if self.branch \
                else {}
            if all(_sign(*_poly_interval(E.forms[f], b)) == -signs[f]
                   or (vertices.get(f) is not None and vertices[f].interval()[1] <= b)
                   for f in groups):
                break
            if b >= t_left:
                return self._fail("a trigger may cross after the horizon")
            b = min(a + 2 * (b - a), t_left)
        else:
            return self._fail("a trigger does not cross")
        events = []
        for f, edges in groups.items():
            forms, sa = E.forms[f], signs[f]
            dlo, dhi = self.derivative_range(forms, a, b)
            crossed = _sign(*_poly_interval(forms, b)) == -sa
            tau = None
            unique = dlo > 0 or dhi < 0 or self.bends_across(forms, sa)
            if crossed and unique:
                tau = _root(forms, a, b, sa, -sa, self.symbols,
                            from_zero=a == 0.0 and f in E.assumed)
                if tau is None and self.branch:
                    # the unique crossing lies in (a, c] for the earliest c past it
                    c = b
                    for _ in range(30):
                        mid = 0.5 * (a + c)
                        if mid <= a or _sign(*_poly_interval(forms, mid)) != -sa:
                            break
                        c = mid
                    tau = _interval_time(a, c, self.symbols)
            touch = vertices.get(f) if tau is None else None
            base: dict = {}
            if touch is not None:
                # a trigger that turns back at its vertex: where it stays on its side
                # it never crosses in this visit (one branch); elsewhere it crosses
                # between a and the vertex, just after it on the other side (another)
                top = touch.interval()[1]
                events.append((({**E.assumed, f: 2 * sa},), None, None, f))
                kiss = self.touching(mode, E, X, f, sa, touch, edges)
                if kiss is None:
                    return None
                events += kiss
                tau = _interval_time(a, top, self.symbols)
                base = {f: -sa}
            elif tau is None:
                later = self.past_vertex(E, f, sa, a, b) if len(groups) == 1 else None
                if later is not None:     # it turns before it crosses: scan on from there
                    return ("advance", later)
                return self._fail("a trigger is not monotone where it crosses"
                                  if crossed and not unique else
                                  "the crossing time cannot be enclosed")
            self.symbols = max(self.symbols, tau.g.shape[0])
            Y = [_lift(v, self.m) for v in mode.phi(*X, tau)]
            facts = self.persistent(mode.id, E.facts) | {mode.uids[f]}
            EY = self.entry(mode, Y, self.zero_vector(mode, facts))
            EY.assumed = dict(base)
            at = self.atom_truth(mode, EY, 0.0, None)
            sure = [e for e, tree in edges if _kleene(tree, at) == _T]
            maybe = [(e, tree) for e, tree in edges if _kleene(tree, at) == _U]
            if not maybe:
                # the edges that hold fire; if none does, the visit goes on from the
                # crossing (the trigger now on its other side)
                outcomes = [sure] if sure else [dict(base)]
            elif not self.branch:
                return self._fail("a guard is undecided at its trigger's crossing")
            else:
                # one branch per set of edges some assignment of the undecided atoms
                # enables; an assignment enabling none goes on past the crossing
                outcomes = self.outcomes(mode, EY, at, [tree for _, tree in maybe], edges,
                                         "its trigger's crossing")
                if outcomes is None:
                    return None
            events.append((outcomes, tau, Y, f))
        if not events:
            return self._fail("no progress")
        # a branch whose event comes after another one for every parameter is not first
        out = []
        for outcomes, tau, Y, f in events:
            if tau is None:     # a trigger that never crosses: the visit again from entry
                out.append(("continue", outcomes[0]))
                continue
            if any(other is not None and other is not tau and (tau - other).interval()[0] > 0
                   for _, other, _, _ in events):
                continue
            # where this crossing comes first, the triggers of the other branches are
            # still on their side (not those whose crossing enables nothing: they may
            # have crossed already)
            order = frozenset((mode.uids[g], signs[g] * mode.orient[g])
                              for _, _, _, g in events if g != f)
            for fire in outcomes:
                if isinstance(fire, dict):
                    out.append(("continue_at", fire, tau, Y, f, order))
                else:
                    ev = self.choose(fire, tau, Y, f)
                    out.append(ev[:5] + (order,) if ev[0] == "event" else ev)
        return out

    @staticmethod
    def bends_across(forms, sign: int) -> bool:
        """A parabola that starts on side ``sign`` and curves towards the other side:
        (convex from below, concave from above): its sign changes once at most after the
        start, so a crossing it has is unique even where it is not monotone."""
        if len(forms) < 3 or any(c.interval() != (0.0, 0.0) for c in forms[3:]):
            return False
        lo, hi = forms[2].interval()
        return (sign < 0 and lo > 0) or (sign > 0 and hi < 0)

    def past_vertex(self, E: _Entry, f: int, sign: int, a: float, b: float) -> float | None:
        """The latest vertex time of a parabola trigger that turns inside ``(a, b)``,
        if it stays on its side ``sign`` until then (nothing it holds back fires
        before), else None."""
        forms = E.forms[f]
        if len(forms) < 3 or any(c.interval() != (0.0, 0.0) for c in forms[3:]):
            return None
        lo, hi = forms[2].interval()
        if lo <= 0 <= hi:
            return None
        vlo, vhi = (-forms[1] / (forms[2] * 2.0)).interval()
        if not (a < vlo and vhi < b):
            return None
        rlo, rhi = self.ranges(E, a, vhi)
        if (sign > 0 and rlo[f] > 0) or (sign < 0 and rhi[f] < 0):
            return vhi
        return None

    def touching(self, mode: _Mode, E: _Entry, X, f: int, sa: int, touch: Affine,
                 edges) -> list | None:
        """Events where trigger ``f`` just touches zero at its vertex and goes back to its
        side ``sa``: the edges of its group that some assignment enables at that instant
        (assignments that enable none are the branch where it never crosses). None
        when that cannot be decided."""
        self.symbols = max(self.symbols, touch.g.shape[0])
        Y = [_lift(v, self.m) for v in mode.phi(*X, touch)]
        facts = self.persistent(mode.id, E.facts) | {mode.uids[f]}
        EY = self.entry(mode, Y, self.zero_vector(mode, facts))
        EY.assumed = {f: sa}
        at = self.atom_truth(mode, EY, 0.0, None)
        if all(_kleene(tree, at) == _F for _, tree in edges):
            return []
        if not self.branch:
            return self._fail("a trigger may touch zero and enable an edge there")
        outcomes = self.outcomes(mode, EY, at, [tree for _, tree in edges], edges,
                                 "a touch", fire_only=True)
        if outcomes is None:
            return None
        return [(outcomes, touch, Y, f)] if outcomes else []

    def vertex(self, E: _Entry, f: int, sign: int) -> Affine | None:
        """The vertex time of trigger ``f`` when it is a parabola turning back to the side
        ``sign`` it starts on (so that past the vertex it never crosses), else None."""
        forms = E.forms[f]
        if len(forms) < 3 or sign == 0 or any(c.interval() != (0.0, 0.0) for c in forms[3:]):
            return None
        lo, hi = forms[2].interval()
        if not ((sign > 0 and lo > 0) or (sign < 0 and hi < 0)):
            return None
        return -forms[1] / (forms[2] * 2.0)

    def _fail(self, why: str) -> None:
        self.why = why
        return None

    @staticmethod
    def triggers(mode: _Mode, E: _Entry, candidates, truth, a: float, signs
                 ) -> dict[int, list] | None:
        """Trigger function -> the candidate edges it holds back, or None when some
        candidate has none. ``signs`` collects each trigger's sign at ``a``."""
        groups: dict[int, list] = {}
        for e, tree in candidates:
            functions = sorted({mode.atoms[i][0] for i in polarities(tree) if truth[i] == _U})
            chosen = None
            for f in functions:
                if a == 0.0 and f in E.assumed:
                    signs[f] = int(np.sign(E.assumed[f]))
                elif E.zero[f] and a == 0.0:
                    continue
                if f not in signs:
                    signs[f] = _sign(*_poly_interval(E.forms[f], a))
                if signs[f] == 0:
                    continue
                held = list(truth)
                for i, (g, op) in enumerate(mode.atoms):
                    if g == f:
                        held[i] = _after(op, signs[f]) if op not in ("==", "!=") else \
                            (_F if op == "==" else _T)
                if _kleene(tree, held) == _F:
                    chosen = f
                    break
            if chosen is None:
                return None
            groups.setdefault(chosen, []).append((e, tree))
        return groups

    @staticmethod
    def derivative_range(forms, a, b) -> tuple[float, float]:
        lo = hi = 0.0
        for k in range(1, len(forms)):
            clo, chi = forms[k].interval()
            ta, tb = k * a ** (k - 1), k * b ** (k - 1)
            p = (clo * ta, clo * tb, chi * ta, chi * tb)
            lo, hi = lo + min(p), hi + max(p)
        slack = 8 * ULP * (abs(lo) + abs(hi))
        return lo - slack, hi + slack

    def choose(self, fire, tau, Y, trigger):
        best = resolve_priority(fire)
        if len(best) > 1:
            return "nondeterministic", ", ".join(e.id for e in best)
        return "event", best[0], tau, Y, trigger, frozenset()

    # -- facts: functions exactly zero -------------------------------------------------
    def _span(self, h: sp.Expr, facts) -> bool:
        """Whether ``h`` is a constant combination of the fact functions (or zero).

        Decided on the polynomial coefficients in 40-digit arithmetic (the constants hold
        values such as ``tan(alpha)`` that sympy does not always simplify against
        ``sin(alpha)/cos(alpha)``): a residual below 1e-25 of the coefficients is zero.
        """
        hc = self._coefficients(h)
        if hc is None:
            return False
        scale = max((abs(v) for v in hc.values()), default=mpmath.mpf(0))
        if scale == 0:
            return True
        gs = [self._coefficients(self.universe[i]) for i in sorted(facts)]
        gs = [g for g in gs if g]
        if not gs:
            return False
        monomials = sorted(set(hc).union(*gs))
        with mpmath.workdps(40):
            basis = []   # modified Gram-Schmidt; dependent facts drop out
            for g in gs:
                v = [g.get(mono, mpmath.mpf(0)) for mono in monomials]
                for q in basis:
                    d = mpmath.fsum(a * b for a, b in zip(v, q))
                    v = [a - d * b for a, b in zip(v, q)]
                norm = mpmath.sqrt(mpmath.fsum(a * a for a in v))
                if norm > mpmath.mpf("1e-30"):
                    basis.append([a / norm for a in v])
            r = [hc.get(mono, mpmath.mpf(0)) for mono in monomials]
            for q in basis:
                d = mpmath.fsum(a * b for a, b in zip(r, q))
                r = [a - d * b for a, b in zip(r, q)]
            residual = mpmath.sqrt(mpmath.fsum(a * a for a in r))
            return residual <= mpmath.mpf("1e-25") * scale

    def _coefficients(self, f: sp.Expr):
        key = f
        if key not in self._coeff_cache:
            try:
                poly = sp.Poly(sp.expand(f), *self.state)
            except sp.PolynomialError:
                self._coeff_cache[key] = None
            else:
                with mpmath.workdps(40):
                    out = {}
                    for mono, c in poly.as_dict().items():
                        v = mpmath.mpf(str(sp.N(c, 45)))
                        if v != 0:
                            out[mono] = v
                self._coeff_cache[key] = out
        return self._coeff_cache[key]

    def zero_vector(self, mode: _Mode, facts: frozenset) -> np.ndarray:
        """Which of the mode's functions are exactly zero given the facts."""
        key = (mode.id, facts)
        if key not in self._zero_cache:
            self._zero_cache[key] = tuple(
                u in facts or (bool(facts) and self._span(self.universe[u], facts))
                for u in mode.uids)
        return np.array(self._zero_cache[key], dtype=bool)

    def persistent(self, mode_id: str, facts: frozenset) -> frozenset:
        """The facts that stay zero along the mode's flow (their rates are combinations
        of facts that stay zero): the greatest such subset."""
        key = (mode_id, facts)
        if key not in self._persist:
            flow = {x: self.numeric(self.expand(f))
                    for x, f in self.H.mode(mode_id).flow.items()}
            keep = set(facts)
            changed = True
            while changed:
                changed = False
                for i in sorted(keep):
                    rate = sum(sp.diff(self.universe[i], x) * f for x, f in flow.items())
                    if not self._span(rate, keep):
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
                reset = {x: self.numeric(self.expand(edge.reset[x])) for x in edge.reset}
                self._unchanged[key] = not reset or sp.expand(h.xreplace(reset) - h) == 0
            if self._unchanged[key]:
                out.add((u, side))
        return frozenset(out)

    def after(self, edge, facts: frozenset) -> frozenset:
        """Facts at the entry of ``edge``'s target: functions whose value after the reset
        is a combination of the facts at the jump."""
        key = (edge.id, facts)
        if key not in self._after:
            reset = {x: self.numeric(self.expand(edge.reset[x])) for x in edge.reset}
            self._after[key] = frozenset(
                i for i, h in enumerate(self.universe)
                if self._span(h.xreplace(reset) if reset else h, facts))
        return self._after[key]


# -- helpers ------------------------------------------------------------------------------
def _lift(v, m: int) -> Affine:
    return v if isinstance(v, Affine) else Affine.constant(float(v), m)


def _restrict(x: Affine, parent, box) -> Affine:
    """An enclosure over ``parent`` rewritten for the sub-box ``box`` (same remainder)."""
    g = x.g.copy()
    c = x.c
    for i, ((pl, ph), (bl, bh)) in enumerate(zip(parent, box)):
        if i >= g.shape[0] or ph == pl:
            continue
        half = 0.5 * (ph - pl)
        shift = (0.5 * (bl + bh) - 0.5 * (pl + ph)) / half
        scale = 0.5 * (bh - bl) / half
        c += g[i] * shift
        g[i] *= scale
    slack = 4 * ULP * (abs(x.c) + float(np.abs(x.g).sum()))
    return Affine(c, g, x.r + slack)


def _cases(truth: Sequence[int], trees, atoms, vanish: frozenset = frozenset(),
           limit: int = 6):
    """Every completion of ``truth`` on the undecided atoms of ``trees``.

    The inequality atoms of one function take the values of one sign of it just after
    the instant (+ or -), so that ``f > 0`` and ``f <= 0`` never hold together; a function
    in ``vanish`` (it may be zero all along the flow) also takes the values of that case
    (``<=`` and ``>=`` true, ``<`` and ``>`` false). Each undecided equality atom is true or
    false. Yields a single None when there are more than ``limit`` such choices.
    """
    undecided = sorted({i for tree in trees for i in polarities(tree) if truth[i] == _U})
    units: dict = {}
    for i in undecided:
        f, op = atoms[i]
        key = ("eq", i) if op in ("==", "!=") else ("sign", f)
        units.setdefault(key, []).append(i)
    keys = list(units)
    if len(keys) > limit:
        yield None
        return
    choices = [(True, False) if key[0] == "eq" else
               ((1, -1, 0) if key[1] in vanish else (1, -1)) for key in keys]
    for values in itertools.product(*choices):
        case = list(truth)
        for key, value in zip(keys, values):
            for i in units[key]:
                op = atoms[i][1]
                if key[0] == "eq":
                    case[i] = _T if value else _F
                elif value == 0:
                    case[i] = _T if op in ("<=", ">=") else _F
                else:
                    case[i] = _T if (value > 0) == (op in (">", ">=")) else _F
        yield case


def _negate(v: int) -> int:
    return _U if v == _U else 1 - v


def _after(op: str, sign: int) -> int:
    if op in ("<", "<="):
        return _T if sign < 0 else _F
    if op in (">", ">="):
        return _T if sign > 0 else _F
    if op == "==":
        return _T
    return _F   # "!=" at its zero


def _kleene(tree, truth) -> int:
    kind = tree[0]
    if kind == "atom":
        return truth[tree[1]]
    if kind == "const":
        return _T if tree[1] else _F
    if kind == "not":
        return _negate(_kleene(tree[1], truth))
    values = [_kleene(t, truth) for t in tree[1]]
    if kind == "and":
        return _F if _F in values else _U if _U in values else _T
    return _T if _T in values else _U if _U in values else _F


def _sign(lo: float, hi: float) -> int:
    return 1 if lo > 0 else -1 if hi < 0 else 0


def _poly_interval(forms, t: float) -> tuple[float, float]:
    return _horner(forms, Affine.constant(t, forms[0].g.shape[0])).interval()


def _horner(forms, tau):
    out = forms[-1]
    for c in reversed(forms[:-1]):
        out = out * tau + c
    return out


def _interval_time(lo: float, hi: float, new: int) -> Affine:
    """An event time known only to lie in ``[lo, hi]``: a new noise symbol (index
    ``new``) of its own."""
    g = np.zeros(new + 1)
    g[new] = 0.5 * (hi - lo)
    return Affine(0.5 * (lo + hi), g, 0.0)


def _root(forms, a: float, b: float, sa: int, sb: int, new: int,
          from_zero: bool = False) -> Affine | None:
    """The crossing time as an affine function of the noise symbols, verified, or None.

    The atom's polynomial is monotone on ``[a, b]`` with signs ``sa`` at ``a`` and ``sb``
    at ``b`` for every parameter (checked by the caller), so its root there is unique.
    ``from_zero``: ``a`` is 0 and the sign ``sa`` just after it is assumed (the value at
    0 may be zero); the root then lies in ``(0, high]``, and the lower bound needs
    checking only where it is positive.

    ``tc + d . eps`` is the implicit function's linearisation at the centre; its error
    bound ``rho`` becomes the coefficient of a new symbol (index ``new``), so that every
    quantity computed from the event time stays correlated with it.
    """
    m = max(f.g.shape[0] for f in forms)
    forms = [f if f.g.shape[0] == m else f + Affine.constant(0.0, m) for f in forms]
    c = [f.c for f in forms]

    def p(t):
        return sum(ck * t ** k for k, ck in enumerate(c))
    lo, hi = a, b
    if from_zero and np.sign(p(lo)) != sa:
        lo = 0.5 * (a + b)
        for _ in range(200):
            if np.sign(p(lo)) == sa or lo <= 1e-300:
                break
            lo *= 0.5
    if np.sign(p(lo)) == np.sign(p(hi)):
        return None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if np.sign(p(mid)) == np.sign(p(lo)):
            lo = mid
        else:
            hi = mid
    tc = 0.5 * (lo + hi)
    grad = sum(f.g * tc ** k for k, f in enumerate(forms))
    slope = sum(k * ck * tc ** (k - 1) for k, ck in enumerate(c) if k)
    if slope == 0:
        return None
    d = -grad / slope
    rho = 4 * ULP * max(tc, 1e-300) + sum(f.r * tc ** k for k, f in enumerate(forms)) / abs(slope)
    spread = float(np.abs(d).sum())
    for _ in range(80):
        low = Affine(tc - rho, d, 0.0)
        high = Affine(tc + rho, d, 0.0)
        high_ok = _sign(*_horner(forms, high).interval()) == sb
        if high_ok and _sign(*_horner(forms, low).interval()) == sa:
            g = np.zeros(max(new + 1, m))
            g[:m] = d
            g[new] += rho
            # the unique root in [a, b] lies between both bounds when they straddle it
            # (from zero: in (0, high], and low holds the sign where it is positive)
            positive = not from_zero or tc + rho - spread > 0   # high(p) > 0 for every p
            if tc + spread - rho <= b and positive and (from_zero or tc - spread + rho >= a):
                return Affine(tc, g, 0.0)
            return None
        if high_ok and from_zero and tc + rho + spread <= b and tc + rho - spread > 0:
            # the root lies in (0, high]: half of high plus a new symbol of half its top
            g = np.zeros(max(new + 1, m))
            g[:m] = 0.5 * d
            top = tc + rho + spread
            g[new] += 0.5 * top
            return Affine(0.5 * (tc + rho), g, 0.0)
        rho *= 2
        if rho > (b - a):
            return None
    return None


# -- the driver ---------------------------------------------------------------------------
_RUNNERS: dict = {}


def _explore(H: HybridAutomaton, bounds, root, max_boxes: int, options, progress
             ) -> tuple[list[BoxRun], int]:
    """Split-and-run over one root box (in this process; the runner is cached)."""
    key = (H.structure_key(), tuple(H.parameter_values.items()), tuple(bounds.items()),
           options["t_end"], options["max_events"], options["stop_at"])
    runner = _RUNNERS.get(key)
    if runner is None:
        runner = _RUNNERS[key] = _Runner(H, bounds, options["t_end"], options["max_events"],
                                         options["stop_at"])
    names = list(bounds)
    widths = np.array([hi - lo for lo, hi in bounds.values()], dtype=float)
    min_width, branch_width = options["min_width"], options["branch_width"]
    patience = options["patience"]
    # box, splits without progress, progress, start, parameters the last failure did not
    # depend on (they do not keep a box from branching)
    stack = [(list(root), 0, -1, None, frozenset())]
    done: list[BoxRun] = []
    count = 0
    while stack:
        box, stale, before, start, idle = stack.pop()
        count += 1
        named = dict(zip(names, box))
        rel = np.array([hi - lo for lo, hi in box]) / np.where(widths > 0, widths, 1.0)
        branch = all(r <= branch_width or k in idle for k, r in enumerate(rel))
        try:
            runs = runner.run(box, branch=branch, start=start)
        except _Unsupported as exc:
            done.append(BoxRun(named, (), False, reason=f"unsupported: {exc}"))
            break
        except _Undecided as exc:
            stale = 0 if runner.progress > before else stale + 1
            # wide boxes halve their widest side until they may branch; narrow ones the
            # parameter the undecided functions depend on most
            # halfway through its patience a narrow box stops trusting the weights and
            # halves its widest relevant side instead
            split = _split_axis(box, widths, exc.weights, min_width,
                                by_weight=branch and 2 * stale <= patience) \
                if exc.split and stale <= patience else None
            if split is None or count + len(stack) >= max_boxes:
                why = exc.reason if stale <= patience else \
                    f"{exc.reason} (no progress after {patience} splits)"
                done.append(BoxRun(named, (), False, branch, why))
            else:
                lo, hi = box[split]
                mid = 0.5 * (lo + hi)
                left, right = list(box), list(box)
                left[split], right[split] = (lo, mid), (mid, hi)
                progress_now = max(runner.progress, before)
                # a checkpoint that depends on the split parameter would keep its remainder:
                # the halves then start again from the initial state
                resume = runner.resume_point(split)
                w = exc.weights
                idle_now = frozenset(k for k in range(len(box))
                                     if w is not None and k < len(w) and w[k] == 0
                                     and np.any(w[:len(box)] > 0))
                stack += [(right, stale, progress_now, resume, idle_now),
                          (left, stale, progress_now, resume, idle_now)]
        else:
            unique = tuple(dict.fromkeys((edges, status) for edges, status, _ in runs))
            done.append(BoxRun(named, unique, True, branch and len(unique) > 1))
        if progress:
            progress(count, len(stack))
    for box, *_ in stack:   # left over when the budget ran out
        done.append(BoxRun(dict(zip(names, box)), (), False,
                           reason=f"not run: more than {max_boxes} boxes"))
    return done, count


def _explore_job(reference: str, values, bounds, root, max_boxes, options):
    """Worker task: :func:`_explore` on the model loaded from its reference."""
    from hybrid.jobs import worker_model
    H = worker_model(reference).with_parameters(values)
    return _explore(H, bounds, root, max_boxes, options, None)


def _chunks(box, n: int) -> list:
    """``box`` cut into about ``n`` equal pieces (halving the widest side each time)."""
    out = [list(box)]
    while len(out) < n:
        piece = out.pop(0)
        k = int(np.argmax([hi - lo for lo, hi in piece]))
        lo, hi = piece[k]
        left, right = list(piece), list(piece)
        left[k], right[k] = (lo, 0.5 * (lo + hi)), (0.5 * (lo + hi), hi)
        out += [left, right]
    return out


def validated_runs(H: HybridAutomaton, *, free: Mapping[str, tuple[float, float]],
                   t_end: float = 100.0, max_boxes: int = DEFAULT_MAX_BOXES,
                   max_events: int = DEFAULT_MAX_EVENTS, min_width: float = 1e-9,
                   branch_width: float = DEFAULT_BRANCH_WIDTH,
                   patience: int = DEFAULT_PATIENCE, workers: int | None = None,
                   stop_at: Sequence[str] = (), progress=None, cells: int | None = None,
                   journal: str | os.PathLike | None = None, resume: bool = False,
                   force: bool = False, executor: Executor | None = None) -> ValidatedRuns:
    """Run ``H`` over the box ``free`` (name -> (low, high)) with validated enclosures.

    Parameters
    ----------
    H : HybridAutomaton
        Every mode reached must have a polynomial closed form.
    free : mapping
        The free parameters and their intervals (the initial set's widening).
    t_end : float
        Horizon of every run.
    max_boxes : int
        Most box runs; boxes left over are undecided.
    max_events : int
        Most transitions of one run.
    min_width : float
        Boxes are not split below this fraction of the initial widths.
    branch_width : float
        A box no wider than this fraction of the initial widths (in every parameter)
        follows both of two events it cannot separate instead of being split.
    patience : int
        Splits in a row that do not get a box's runs further (more transitions) before
        the box is left undecided (a Zeno run, say, does not improve by splitting).
    workers : int, optional
        Processes: the initial box is cut into ``4 * workers`` pieces run in a process
        pool (each with ``max_boxes`` shared out). One process by default.
    stop_at : sequence of str
        Modes where runs stop (status ``stopped``), as if terminal: the edges that fire
        then are those that can fire *before* a run first enters one of them (a proof
        about the prefix of the runs, split from what happens after).
    progress : callable or bool, optional
        Called with ``(boxes run, boxes waiting)`` after each box (after each piece with
        workers; ``(cells done, cells left)`` with cells). With cells, True or None on a
        terminal shows a progress bar.
    cells : int, optional
        Cut the initial box into this many equal pieces along each free parameter and
        explore each on its own, with ``max_boxes`` boxes *per cell*
        (:mod:`verify.cells`); the default with a journal is
        :data:`verify.cells.DEFAULT_CELLS`.
    journal : path, optional
        JSONL journal (:mod:`hybrid.journal`) receiving one line per finished cell; an
        existing file is refused unless ``resume`` or ``force``.
    resume : bool
        Read the cells ``journal`` holds decided back instead of running them again.
    force : bool
        Overwrite an existing ``journal`` instead of refusing it.
    executor : concurrent.futures.Executor, optional
        With cells, where they run (a Dask cluster's, say); else a process pool of
        ``workers``.

    Returns
    -------
    ValidatedRuns

    Raises
    ------
    OptionError
        For an empty or inverted interval, or bad counts.
    ModelError
        For unknown parameter names.
    """
    names = list(free)
    if not names:
        raise OptionError("validated runs need at least one free parameter")
    for n in names:
        H.parameter(n)
        lo, hi = free[n]
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise OptionError(f"free parameter '{n}': bad interval [{lo}, {hi}]")
    for label, v in (("max_boxes", max_boxes), ("max_events", max_events)):
        check_integer(label, v, minimum=1)
    bounds = {n: (float(free[n][0]), float(free[n][1])) for n in names}
    for mode_id in stop_at:
        H.mode(mode_id)
    options = _options(t_end, max_events, min_width, branch_width, patience, stop_at)
    settings = {"t_end": t_end, "max_boxes": max_boxes, "max_events": max_events,
                "min_width": min_width, "branch_width": branch_width, "patience": patience,
                "stop_at": sorted(stop_at)}
    if cells is not None or journal is not None or resume or force:
        from .cells import DEFAULT_CELLS, run_cells
        done, count, extra = run_cells(
            H, bounds, DEFAULT_CELLS if cells is None else cells, max_boxes, options,
            journal=journal, resume=resume, force=force, workers=workers,
            executor=executor, progress=progress)
        settings.update(extra, boxes_run=count)
        return ValidatedRuns(H.name, bounds, tuple(done), tuple(e.id for e in H.edges),
                             settings)
    roots = _chunks(list(bounds.values()), 1 if not workers or workers < 2 else 4 * workers)
    share = max(1, max_boxes // len(roots))
    done: list[BoxRun] = []
    count = 0
    reference = None
    if len(roots) > 1:
        from hybrid.jobs import model_reference
        reference = model_reference(H)
        if reference is None:
            log.info("model '%s' has no reference for worker processes: one process",
                     H.name)
            roots = [list(bounds.values())]
    if len(roots) == 1:
        part, count = _explore(H, bounds, roots[0], max_boxes, options, progress)
        done += part
    else:
        from hybrid.jobs import run_unordered
        values = dict(H.parameter_values)

        def collect(_, result) -> None:
            nonlocal count
            done.extend(result[0])
            count += result[1]
            if progress:
                progress(count, 0)
        run_unordered(((None, _explore_job, (reference, values, bounds, root, share, options))
                       for root in roots), collect, workers=workers, window=len(roots))
    done.sort(key=lambda b: tuple(b.box[n] for n in names))
    settings["boxes_run"] = count
    return ValidatedRuns(H.name, bounds, tuple(done), tuple(e.id for e in H.edges), settings)


def _options(t_end, max_events, min_width, branch_width, patience, stop_at) -> dict:
    """The options a box run depends on (what a journal's key records)."""
    return {"t_end": float(t_end), "max_events": max_events, "min_width": min_width,
            "branch_width": branch_width, "patience": patience,
            "stop_at": frozenset(stop_at)}


def _split_axis(box, widths, weights, min_width, by_weight: bool = True) -> int | None:
    """The parameter to halve: the one the undecided functions depend on most
    (``by_weight``), else the widest (relative to the initial set) of those they depend
    on at all; the widest when nothing is known."""
    w = np.array([hi - lo for lo, hi in box]) / np.where(widths > 0, widths, 1.0)
    ok = w > min_width
    if not ok.any():
        return None
    if weights is not None and np.any(weights[:len(w)][ok] > 0):
        weights = weights[:len(w)]
        score = np.where(ok & (weights > 0), weights if by_weight else w, -1.0)
    else:
        score = np.where(ok, w, -1.0)
    return int(np.argmax(score))
