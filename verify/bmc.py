"""Bounded model checking of mode sequences in z3: witness runs and proofs.

The paths of transitions (:mod:`verify.paths`) form a prefix tree. Each prefix is decided
against one z3 encoding of the automaton's steps (:class:`Encoding`), in two ways:

* **witness runs** (:meth:`BoundedModelChecker.run`): from a point of the initial set, a
  float scan of the closed form proposes the next event (the first instant at which some
  edge's guard holds robustly, the best-ranked edge there) and z3 certifies it, pinning
  the dwell time to a rational at which the encoding admits that edge; the post-state is
  then exact and the next step starts from it. A run follows one path, self-loops
  included; every prefix it passes is ``feasible`` and the leaf it reaches carries the
  witness (free parameters, initial state, each jump's time, dwell, pre- and post-state);
* **proofs** (:meth:`BoundedModelChecker.refute`): a prefix of at most ``proof_depth``
  transitions, unrolled from the initial set (free parameters as bounded reals), with the
  steps' constraints pushed on a stack shared by prefixes (:class:`_Solver`); unsat
  means *no* run of the encoding takes it: ``infeasible``, and so is every path below.

What one dwell encodes
----------------------
Entry state ``X``, dwell time ``tau >= 0``, exit state ``Y`` (the jump's pre-state):

* the flow ``Y = Phi_q(X, tau)``: the closed form (:func:`hybrid.closed_form.closed_form`)
  when the flow is polynomial in time (**exact**); otherwise only variables with zero flow
  keep their value and the invariant alone constrains the rest (**over-approximation**,
  listed in ``approximations``);
* the declared bounds and the invariant at ``X``, ``Y`` and ``samples`` interior instants
  (inequality invariants are **checked at these points only**);
* urgency, as necessary conditions only (**over-approximation**): when ``tau > 0`` no edge
  must fire at ``X`` or at the samples; an edge whose guard is one atom does not cross from
  robustly false to robustly true between consecutive points; and the dwell ends where an
  atom of the taken guard is at zero (a guard that becomes true does so where one of its
  atoms changes truth);
* the jump: the edge's guard may hold at ``Y`` and no edge of better priority must hold
  there; the next entry is the reset of ``Y`` (all right-hand sides at ``Y``).

"May" and "must" are decided with a zero band around every atom
(:mod:`verify.relaxed`), wide enough to contain both the exact semantics and the
simulator's tolerant one: an infeasibility proof therefore holds for the automaton and
for the simulator, and a run that contradicts one is a bug in one of the two. Witness
runs end dwells where the guard holds *robustly* (beyond the simulator's own band) so
that the simulator's just-after rule cannot decide differently at the same state. In
proofs a mode with self-loops may leave any state of its domain to the transition (any
number of self-loops, **over-approximation**).

Parameters are exact Rationals except the *free* ones (:class:`FreeParameter`): bounded
z3 reals, carried as state variables with zero flow. Each check poses the whole stack to
a fresh solver (z3's incremental mode is much weaker on nonlinear arithmetic) with a
time-out; a time-out is ``unknown``, never a pass. The seed is fixed: runs without
time-outs are the same run to run.

Example
-------
>>> from hybrid.registry import load_model
>>> from verify.paths import mode_paths, prefix_tree
>>> H = load_model("water_tank")
>>> tree = prefix_tree(mode_paths(H.graph, "fill1", targets={"fill1"}, depth=2, loops=1))
>>> out = BoundedModelChecker(H, timeout=5.0).explore(tree)
>>> v = out[("to_tank2", "to_tank1")]
>>> v.status, [round(float(j.t), 9) for j in v.witness.jumps]
('feasible', [2.0, 5.0])
"""
from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from types import MappingProxyType
from typing import Any

import numpy as np
import sympy as sp
import z3

from hybrid.options import check_integer, check_seconds
from hybrid.compiled import lambdify_real
from hybrid.automaton import HybridAutomaton, Variable
from hybrid.closed_form import TAU, closed_form
from hybrid.errors import ModelError
from hybrid.guards import AtomTable, decompose
from hybrid.roots import derivative, polyval, real_roots

from .checks import prepare
from .initial_set import FreeParameter, free_model
from .paths import self_loops as loops_of
from .relaxed import RTOL, TIGHT, TIME_TOL, band_expr, float_truth, holds, relax
from .smt import (DIGITS, SEED, Encoder, UnsupportedExpression, budget, budget_message,
                  out_of_budget, rationalize)

__all__ = ["Jump", "Witness", "NodeVerdict", "BoundedModelChecker",
           "Encoding", "DEFAULT_PROOF_DEPTH",
           "DEFAULT_SELF_LOOPS", "DEFAULT_SAMPLES", "DEFAULT_TIMEOUT"]

log = logging.getLogger(__name__)

DEFAULT_SELF_LOOPS = 8
"""Self-loop firings allowed per mode visit."""
DEFAULT_SAMPLES = 1
"""Interior instants per dwell at which urgency and the invariant are checked."""
DEFAULT_TIMEOUT = 2.0
"""Seconds per solver query."""
DEFAULT_PROOF_DEPTH = 3
"""Longest prefix (in transitions) whose feasibility is decided from the initial set."""
PIN_WIDTHS = (1e-12, 1e-10, 1e-8, 1e-6)
"""Relative widths around a proposed event time in which z3 looks for a dwell time."""


# -- results ------------------------------------------------------------------------------
def _text(value: sp.Rational) -> str:
    return str(value.p) if value.q == 1 else f"{value.p}/{value.q}"


def _state_dict(state: Mapping[str, sp.Rational]) -> dict[str, Any]:
    return {k: float(v) for k, v in state.items()}


@dataclass(frozen=True)
class Jump:
    """One jump of a witness: ``edge`` fired at time ``t`` after a dwell of ``dwell``."""

    edge: str
    source: str
    target: str
    t: sp.Rational
    dwell: sp.Rational
    pre: Mapping[str, sp.Rational]
    post: Mapping[str, sp.Rational]

    def to_dict(self) -> dict[str, Any]:
        return {"edge": self.edge, "source": self.source, "target": self.target,
                "t": float(self.t), "dwell": float(self.dwell), "t_exact": _text(self.t),
                "pre": _state_dict(self.pre), "post": _state_dict(self.post)}


@dataclass(frozen=True)
class Witness:
    """A run the encoding admits: free parameter values, initial state, jumps.

    ``exact`` is False when some value is a rational approximation of an irrational
    algebraic number found by z3.
    """

    parameters: Mapping[str, sp.Rational]
    initial_mode: str
    initial: Mapping[str, sp.Rational]
    jumps: tuple[Jump, ...]
    exact: bool = True

    @property
    def edges(self) -> tuple[str, ...]:
        """Every edge fired, self-loops included."""
        return tuple(j.edge for j in self.jumps)

    def to_dict(self) -> dict[str, Any]:
        return {"parameters": {k: float(v) for k, v in self.parameters.items()},
                "parameters_exact": {k: _text(v) for k, v in self.parameters.items()},
                "initial_mode": self.initial_mode, "initial": _state_dict(self.initial),
                "edges": list(self.edges), "dwell_times": [float(j.dwell) for j in self.jumps],
                "jumps": [j.to_dict() for j in self.jumps], "exact": self.exact}


@dataclass(frozen=True)
class NodeVerdict:
    """The verdict on one prefix: ``feasible``, ``infeasible`` or ``unknown``.

    ``witness`` is set for a feasible prefix that ends in a leaf of the tree; ``reason``
    explains an unknown.
    """

    status: str
    reason: str = ""
    witness: Witness | None = None


# -- the encoding -------------------------------------------------------------------------
class _Dwell:
    """z3 variables of one dwell: entry state, dwell time, exit state, edge choice."""

    def __init__(self, X, tau, Y):
        self.X, self.tau, self.Y = X, tau, Y
        self.post: list | None = None
        self.options: tuple[str, ...] = ()
        self.choice = None


class Encoding:
    """The z3 encoding of one automaton's steps (one z3 context).

    Parameters are as for :class:`BoundedModelChecker`.
    """

    def __init__(self, H: HybridAutomaton, *, free: Sequence[FreeParameter], samples: int,
                 digits: int, rtol: float, time_tol: float):
        self.original = H
        self.free = tuple(free)
        self.model = prepare(free_model(H, self.free), digits=digits)
        self.rtol, self.time_tol = rtol, time_tol
        self.samples = samples
        self.state = self.model.state_symbols
        self.names = tuple(s.name for s in self.state)
        self.enc = Encoder(self.state + (TAU,), digits=digits)
        self.ctx = self.enc.ctx
        self.bounds = sp.And(*[c for v in self.model.variables for c in _bounds(v)])
        self._flow: dict[str, tuple | None] = {}
        self._cond: dict[tuple, tuple] = {}
        self._relax: dict[tuple, tuple] = {}
        self._single: dict = {}
        self._steps = 0
        self.approximated = tuple(m.id for m in self.model.modes if self.flow(m.id) is None)

    def flow(self, mode_id: str) -> tuple | None:
        """z3 terms of ``Phi_q(x, tau)`` per variable, or None without a closed form."""
        if mode_id not in self._flow:
            mode = self.model.mode(mode_id)
            try:
                cf = closed_form(mode.flow, tau=TAU, where=f"mode '{mode_id}'")
                self._flow[mode_id] = tuple(self.enc.encode(cf.solution[x])[0]
                                            for x in self.state)
            except (ModelError, UnsupportedExpression) as exc:
                log.info("mode %s: no polynomial closed form (%s); over-approximated",
                         mode_id, exc)
                self._flow[mode_id] = None
        return self._flow[mode_id]

    def _relaxed(self, condition: sp.Basic, mode_id: str, side: list, robust: bool = False
                 ) -> tuple[z3.BoolRef, z3.BoolRef]:
        key = (condition, mode_id, robust)
        if key not in self._relax:
            own: list = []
            flow = self.model.mode(mode_id).flow
            scale = TIGHT if robust else 1
            pair = relax(self.enc, condition, self.state, flow, rtol=self.rtol * scale,
                         time_tol=self.time_tol * scale, side=own, robust=robust)
            self._relax[key] = (*pair, tuple(own))
        may, must, own = self._relax[key]
        side += own
        return may, must

    def condition(self, kind: str, name: str) -> tuple:
        """``(term, side)`` of a named relaxed condition over the base symbols (cached).

        ``boundary`` (edge): some atom of the guard is in its zero band (where a guard
        that was false becomes true, some atom changes truth: its function is at zero);
        ``domain`` (mode): bounds and invariant may hold; ``must_fire`` (mode): some
        edge of the mode must fire; ``taken`` (edge): the edge may fire
        and no edge of better priority must fire; ``taken_robust``: the same with the
        edge's guard holding robustly (:func:`relax` with ``robust=True``, a band
        :data:`TIGHT` times narrower), which only narrows the encoding.
        """
        key = (kind, name)
        if key not in self._cond:
            side: list = []
            if kind == "domain":
                inv = sp.And(self.bounds, self.model.mode(name).invariant)
                term = self._relaxed(inv, name, side)[0]
            elif kind == "boundary":
                edge = self.model.edge(name)
                flow = self.model.mode(edge.source).flow
                tree, table = decompose(edge.guard, self.state)
                near = []
                for f in table.functions:
                    F, s1 = self.enc.encode(f)
                    band, s2 = self.enc.encode(rationalize(band_expr(
                        f, flow, rtol=self.rtol, time_tol=self.time_tol)))
                    side += [*s1, *s2]
                    near.append(z3.And(F <= band, F >= -band))
                term = z3.Or(near) if near else z3.BoolVal(False, self.ctx)
            elif kind == "must_fire":
                terms = [self._relaxed(e.guard, name, side)[1]
                         for e in self.model.out_edges(name)]
                term = z3.Or(terms) if terms else z3.BoolVal(False, self.ctx)
            else:
                edge = self.model.edge(name)
                may = self._relaxed(edge.guard, edge.source, side,
                                    robust=kind == "taken_robust")[0]
                better = [z3.Not(self._relaxed(h.guard, h.source, side)[1])
                          for h in self.model.out_edges(edge.source) if _rank(h) < _rank(edge)]
                term = z3.And([may] + better)
            self._cond[key] = (term, tuple(dict.fromkeys(side)))
        return self._cond[key]

    def at(self, kind: str, name: str, state: Sequence[z3.ArithRef]) -> z3.BoolRef:
        """A named condition (with its side conditions) at a vector of z3 terms."""
        term, side = self.condition(kind, name)
        pairs = [(self.enc.vars[s], v) for s, v in zip(self.state, state)]
        return z3.And([z3.substitute(t, *pairs) for t in (term, *side)])

    def vector(self, tag: str) -> list[z3.ArithRef]:
        return [z3.Real(f"{n}{tag}", self.ctx) for n in self.names]

    def along(self, mode_id: str, X, tau) -> list[z3.ArithRef] | None:
        terms = self.flow(mode_id)
        if terms is None:
            return None
        pairs = [(self.enc.vars[s], v) for s, v in zip(self.state, X)]
        pairs.append((self.enc.vars[TAU], tau))
        return [z3.substitute(t, *pairs) for t in terms]

    def reset(self, edge_id: str, Y) -> list[z3.ArithRef | None]:
        """The post-state of ``edge_id`` from ``Y``; None for a variable the edge chooses."""
        edge = self.model.edge(edge_id)
        pairs = [(self.enc.vars[s], v) for s, v in zip(self.state, Y)]
        return [None if s in edge.choose else
                z3.substitute(self.enc.encode(edge.reset[s])[0], *pairs)
                if s in edge.reset else y for s, y in zip(self.state, Y)]

    def landing(self, edge_id: str, Y, post, *, middle: bool = False) -> list[z3.BoolRef]:
        """``post`` is where ``edge_id`` jumps from ``Y``: its reset, and any value in the
        bounds of a variable it chooses (``Edge.choose``), or with ``middle`` the value the
        simulator's urgent policy takes (:func:`hybrid.policies.chosen_value`: the middle,
        the one bound, or the value before) so that a witness run is canonical."""
        choose = self.model.edge(edge_id).choose
        pairs = [(self.enc.vars[s], v) for s, v in zip(self.state, Y)]

        def bound(expr):   # of the parameters and of the state before the jump
            return z3.substitute(self.enc.encode(expr)[0], *pairs)

        def y_of(s):
            return Y[self.state.index(s)]
        out = []
        for s, a, b in zip(self.state, post, self.reset(edge_id, Y)):
            if b is not None:
                out.append(a == b)
                continue
            lo, hi = choose[s]
            if middle:
                out.append(a == ((bound(lo) + bound(hi)) / 2 if lo is not None and
                                 hi is not None else bound(lo) if lo is not None else
                                 bound(hi) if hi is not None else y_of(s)))
                out += [bound(lo) <= bound(hi)] if lo is not None and hi is not None else []
                continue
            out += [a >= bound(lo)] if lo is not None else []
            out += [a <= bound(hi)] if hi is not None else []
        return out

    def dwell(self, mode_id: str, X, *, samples: int, edge: str | None = None
              ) -> tuple[_Dwell, list[z3.BoolRef]]:
        """One dwell in ``mode_id`` from ``X``: flow, domain, urgency at entry and samples.

        Urgency excludes states where some edge *must* fire. An edge whose guard is one atom
        must not cross from robustly false to robustly true between the entry, the samples
        and the exit (it would have fired at the crossing), except ``edge`` on the last
        stretch.
        """
        k = self._steps
        self._steps += 1
        tau = z3.Real(f"tau@{k}", self.ctx)
        Y = self.vector(f"^{k}")
        fire = "must_fire"
        cons = [tau >= 0, self.at("domain", mode_id, X), self.at("domain", mode_id, Y)]
        along = self.along(mode_id, X, tau)
        if along is None:
            flow = self.model.mode(mode_id).flow
            cons += [y == x for s, x, y in zip(self.state, X, Y) if flow[s] == 0]
        else:
            cons += [y == a for y, a in zip(Y, along)]
            inside = []
            for j in range(1, samples + 1):
                Z = self.along(mode_id, X, tau * _real(sp.Rational(j, samples + 1), self.ctx))
                inside += [self.at("domain", mode_id, Z), z3.Not(self.at(fire, mode_id, Z))]
            points = [X] + [self.along(mode_id, X, tau * _real(sp.Rational(j, samples + 1),
                                                                self.ctx))
                            for j in range(1, samples + 1)] + [Y]
            inside += self._no_crossing(mode_id, points, edge)
            if inside:
                cons.append(z3.Implies(tau > 0, z3.And(inside)))
        cons.append(z3.Or(tau == 0, z3.Not(self.at(fire, mode_id, X))))
        return _Dwell(X, tau, Y), cons

    def _no_crossing(self, mode_id: str, points: Sequence, edge: str | None) -> list:
        out = []
        for e in self.model.out_edges(mode_id):
            term = self._single_atom(e.guard, mode_id)
            if term is None:
                continue
            holds, fails = term
            last = len(points) - 2 if e.id == edge else len(points) - 1
            for a, b in zip(points[:last], points[1:last + 1]):
                pa = [(self.enc.vars[s], v) for s, v in zip(self.state, a)]
                pb = [(self.enc.vars[s], v) for s, v in zip(self.state, b)]
                out.append(z3.Not(z3.And(z3.substitute(fails[0], *pa),
                                         z3.substitute(holds[0], *pb))))
                if fails[1] is not None:  # an equality: crossing either way
                    out.append(z3.Not(z3.And(z3.substitute(fails[1], *pa),
                                             z3.substitute(holds[1], *pb))))
        return out

    def _single_atom(self, guard: sp.Basic, mode_id: str):
        """``((holds, holds2), (fails, fails2))`` of a one-atom guard, else None."""
        key = (guard, mode_id)
        if key not in self._single:
            tree, table = decompose(guard, self.state)
            out = None
            if tree[0] == "atom" and not self.enc.encode(table.functions[0])[1]:
                a = table.atoms[tree[1]]
                f = self.enc.encode(table.functions[a.function])[0]
                band = self.enc.encode(band_expr(table.functions[a.function],
                                                 self.model.mode(mode_id).flow,
                                                 rtol=self.rtol, time_tol=self.time_tol))[0]
                if a.op == "==":
                    out = ((f > band, f < -band), (f < -band, f > band))
                elif a.op in (">", ">="):
                    out = ((f > band, None), (f < -band, None))
                elif a.op in ("<", "<="):
                    out = ((f < -band, None), (f > band, None))
            self._single[key] = out
        return self._single[key]

    def jump(self, d: _Dwell, options: Sequence[str], *, robust: bool = False
             ) -> list[z3.BoolRef]:
        """The dwell ends by one of ``options`` (edge ids); a z3 integer chooses which."""
        d.options = tuple(options)
        d.post = self.vector(f"@{self._steps}")
        taken = "taken_robust" if robust else "taken"
        alts = [z3.And([self.at(taken, e, d.Y), z3.Or(d.tau == 0, self.at("boundary", e, d.Y))]
                       + self.landing(e, d.Y, d.post, middle=robust))
                for e in options]
        if len(alts) == 1:
            return alts
        d.choice = z3.Int(f"edge@{self._steps - 1}", self.ctx)
        return [d.choice >= 0, d.choice < len(alts)] + \
            [z3.Implies(d.choice == i, a) for i, a in enumerate(alts)]

    def havoc(self, mode_id: str, X) -> tuple[list[z3.ArithRef], list[z3.BoolRef]]:
        """Any state of the mode's domain reachable by its self-loops (over-approximation).

        Free parameters, and variables that neither flow nor any self-loop changes, keep
        their value.
        """
        mode = self.model.mode(mode_id)
        kept = {s for s in self.state if mode.flow[s] == 0}
        for e in self.model.out_edges(mode_id):
            if e.source == e.target:
                kept -= set(e.reset) | set(e.choose)
        k = self._steps
        self._steps += 1
        X2 = self.vector(f"~{k}")
        return X2, [self.at("domain", mode_id, X2)] + \
            [a == b for s, a, b in zip(self.state, X2, X) if s in kept]

    def initial(self) -> tuple[list[z3.ArithRef], list[z3.BoolRef]]:
        """Entry state of the initial mode and its constraints (free parameters bounded)."""
        H = self.original
        free = {f.name for f in self.free}
        subs = {p.symbol: v for p, v in zip(
            H.parameters, H.parameter_substitution(exact=True).values())
            if p.name not in free}
        X = self.vector("@init")
        by_symbol = dict(zip(self.state, X))
        pairs = [(self.enc.vars[p.symbol], by_symbol[p.symbol])
                 for p in H.parameters if p.name in free]
        cons = []
        for v in H.variables:
            value = rationalize(H.expand(H.initial[v.symbol]).xreplace(subs),
                                digits=self.enc.digits)
            term = self.enc.encode(value)[0]
            cons.append(by_symbol[v.symbol] == (z3.substitute(term, *pairs) if pairs
                                                else term))
        for f in self.free:
            x = by_symbol[H.parameter(f.name).symbol]
            cons += [x >= _real(f.low, self.ctx), x <= _real(f.high, self.ctx)]
        return X, cons


# -- solving --------------------------------------------------------------------------------
def _value(model: z3.ModelRef, term) -> tuple[sp.Rational, bool]:
    """A model value as a Rational, and whether it is exact (not an algebraic number)."""
    v = model.eval(term, model_completion=True)
    if z3.is_algebraic_value(v):
        v = v.approx(DIGITS)
        return sp.Rational(v.numerator_as_long(), v.denominator_as_long()), False
    if z3.is_int_value(v):
        return sp.Integer(v.as_long()), True
    return sp.Rational(v.numerator_as_long(), v.denominator_as_long()), True


class _Solver:
    """A stack of constraints with ``push``/``pop``; each check asks a fresh z3 solver.

    z3's incremental solver is much weaker on nonlinear real arithmetic than its
    ``simplify; propagate-values; solve-eqs; qfnra-nlsat`` pipeline, which only a fresh
    solver runs: the constraints of a prefix are built once and kept on the stack, and
    every check poses the whole stack (plus ``extra``) with a time-out and a fixed seed.
    """

    def __init__(self, ctx: z3.Context, timeout: float):
        self.ctx = ctx
        self.timeout = timeout
        self.queries = 0
        self._stack: list[list[z3.BoolRef]] = [[]]
        self._model: z3.ModelRef | None = None

    def push(self) -> None:
        self._stack.append([])

    def pop(self) -> None:
        self._stack.pop()

    def add(self, constraints) -> None:
        self._stack[-1].extend(constraints)

    def model(self) -> z3.ModelRef:
        return self._model

    def check(self, *extra) -> tuple[str, str]:
        self.queries += 1
        ctx = self.ctx
        solver = z3.Then(*[z3.Tactic(t, ctx=ctx) for t in _TACTICS]).solver()
        budget(solver, self.timeout)
        solver.set("seed", SEED)
        for level in self._stack:
            solver.add(level)
        solver.add(*extra)
        status = solver.check()
        self._model = solver.model() if status == z3.sat else None
        if status == z3.sat:
            return "sat", ""
        if status == z3.unsat:
            return "unsat", ""
        reason = solver.reason_unknown() or "unknown"
        if out_of_budget(reason):
            reason = budget_message(self.timeout)
        return "unknown", f"z3: {reason}"


_TACTICS = ("simplify", "propagate-values", "solve-eqs", "simplify", "qfnra-nlsat")


class BoundedModelChecker:
    """Decides the prefixes of a prefix tree of paths: witness runs and proofs from the root.

    Parameters
    ----------
    H : HybridAutomaton
        The model, with its parameter values.
    free : sequence of FreeParameter, optional
        Parameters widened to intervals.
    self_loops : int
        Self-loop firings a witness may have per mode visit.
    samples : int
        Interior urgency/invariant samples per dwell of the proof encoding.
    proof_depth : int
        Longest prefix whose feasibility is decided from the initial set.
    timeout : float
        Seconds per solver query.
    digits : int
        Digits of rationalised constants (:data:`verify.smt.DIGITS`).
    rtol, time_tol : float
        The zero band of every atom (:func:`band_expr`).

    Raises
    ------
    ModelError
        For a negative count, a non-positive time-out or an unknown free parameter.
    """

    def __init__(self, H: HybridAutomaton, *, free: Sequence[FreeParameter] = (),
                 self_loops: int = DEFAULT_SELF_LOOPS, samples: int = DEFAULT_SAMPLES,
                 proof_depth: int = DEFAULT_PROOF_DEPTH, timeout: float = DEFAULT_TIMEOUT,
                 digits: int = DIGITS, rtol: float = RTOL, time_tol: float = TIME_TOL):
        for name, value, low in (("self_loops", self_loops, 0), ("samples", samples, 0),
                                 ("proof_depth", proof_depth, 0)):
            check_integer(name, value, minimum=low, error=ModelError)
        check_seconds("timeout", timeout, error=ModelError)
        self.encoding = Encoding(H, free=free, samples=samples, digits=digits, rtol=rtol,
                                 time_tol=time_tol)
        self.model = self.encoding.model
        self.self_loops, self.samples, self.proof_depth = self_loops, samples, proof_depth
        self.timeout = float(timeout)
        self._proofs: dict[tuple[str, ...], tuple[str, str]] = {}
        self._proof = _Solver(self.encoding.ctx, self.timeout)
        self._search = _Solver(self.encoding.ctx, self.timeout)
        self._scans: dict[str, _Scan | None] = {}

    @property
    def approximated(self) -> tuple[str, ...]:
        """Modes without a polynomial closed form (only their invariant constrains the flow)."""
        return self.encoding.approximated

    @property
    def queries(self) -> int:
        """Solver queries so far."""
        return self._proof.queries + self._search.queries

    # -- proofs -------------------------------------------------------------------------------
    def refute(self, prefix: tuple[str, ...]) -> tuple[str, str]:
        """Whether any run of the encoding takes ``prefix`` from the initial set.

        Returns ``("unsat", "")`` when none does (a proof), ``("sat", "")`` or
        ``("unknown", reason)`` otherwise; prefixes longer than ``proof_depth`` are not
        examined (``("unknown", reason)``). Queries are memoised.
        """
        if len(prefix) > self.proof_depth:
            return "unknown", f"deeper than the proof depth {self.proof_depth}"
        if prefix not in self._proofs:
            self._proofs[prefix] = self._refute(prefix)
        return self._proofs[prefix]

    def _refute(self, prefix: tuple[str, ...]) -> tuple[str, str]:
        E = self.encoding
        X, cons = E.initial()
        mode = self.model.initial_mode
        try:
            for edge_id in prefix:
                if loops_of(self.model.graph, mode):
                    X, c = E.havoc(mode, X)
                    cons += c
                d, c = E.dwell(mode, X, samples=self.samples, edge=edge_id)
                cons += c + E.jump(d, (edge_id,))
                X, mode = d.post, self.model.edge(edge_id).target
        except UnsupportedExpression as exc:
            return "unknown", f"unsupported expression {exc.expr}"
        solver = self._proof
        solver.push()
        try:
            solver.add(cons)
            return solver.check()
        finally:
            solver.pop()

    # -- witness search -----------------------------------------------------------------------
    def scan(self, mode_id: str) -> "_Scan | None":
        """The float event scan of a mode (None without a polynomial closed form)."""
        if mode_id not in self._scans:
            try:
                self._scans[mode_id] = _Scan(self.encoding, mode_id)
            except (ModelError, TypeError, ValueError, sp.PolynomialError) as exc:
                # a guard atom that is not polynomial along the flow (the printed tan(theta_gr)):
                # no witness search in this mode, its sequences stay unknown
                log.info("mode %s: no event scan (%s)", mode_id, exc)
                self._scans[mode_id] = None
        return self._scans[mode_id]

    def _pin(self, d: _Dwell, t: float) -> bool:
        """Pin ``d.tau`` to a rational at or near ``t`` that the encoding admits.

        Tries ``t`` itself (its decimal), then the closest admitted value in intervals of
        growing relative width :data:`PIN_WIDTHS`. The solver's model is kept.
        """
        solver, ctx = self._search, self.encoding.ctx
        exact = sp.Rational(repr(float(max(t, 0.0))))
        if solver.check(d.tau == _real(exact, ctx))[0] == "sat":
            solver.add([d.tau == _real(exact, ctx)])
            return True
        for width in PIN_WIDTHS:
            lo = sp.Rational(repr(float(t * (1 - width))))
            hi = sp.Rational(repr(float(t * (1 + width)))) + sp.Rational(1, 10**15)
            status, _ = solver.check(d.tau >= _real(lo, ctx), d.tau <= _real(hi, ctx))
            if status != "sat":
                continue
            value, _ = _value(solver.model(), d.tau)
            if solver.check(d.tau == _real(value, ctx))[0] == "sat":
                solver.add([d.tau == _real(value, ctx)])
                return True
        return False

    def step(self, mode_id: str, entry: Sequence[sp.Rational], *, horizon: float
             ) -> tuple[Jump | None, str]:
        """The next event of a run in ``mode_id`` from the exact state ``entry``.

        The float scan proposes the first instant at which some edge's guard robustly
        holds and the edge that ranks best there; z3 then pins the dwell time to a nearby
        rational at which the encoding admits that edge. Returns the jump (exact pre- and
        post-state), or None and the reason.
        """
        scan = self.scan(mode_id)
        if scan is None:
            return None, f"mode '{mode_id}' has no polynomial closed form"
        found = scan.first(np.array([float(v) for v in entry]), horizon)
        if found is None:
            return None, f"no edge of '{mode_id}' fires within {horizon:g}"
        t, edge_id = found
        E, ctx = self.encoding, self.encoding.ctx
        X = [_real(v, ctx) for v in entry]
        d, cons = E.dwell(mode_id, X, samples=self.samples, edge=edge_id)
        self._search.push()
        try:
            self._search.add(cons + E.jump(d, (edge_id,), robust=True))
            if not self._pin(d, t):
                return None, f"z3 does not admit '{edge_id}' after {t:.12g} in '{mode_id}'"
            model = self._search.model()
            dwell = _value(model, d.tau)[0]
            pre = tuple(_value(model, y)[0] for y in d.Y)
            post = tuple(_value(model, x)[0] for x in d.post)
        finally:
            self._search.pop()
        e = self.model.edge(edge_id)
        return Jump(edge_id, e.source, e.target, dwell, dwell, pre, post), ""

    def run(self, tree: Mapping[tuple[str, ...], Sequence[str]], point: Mapping[str, Any],
            *, horizon: float = 100.0) -> tuple[tuple[str, ...], Witness | None, str]:
        """Follow the run from ``point`` (free parameter values) along ``tree``.

        Each step is certified by z3 from the exact (rational) post-state of the step
        before. Returns the prefix reached, the witness when it is a leaf of ``tree``, and
        why the run stopped otherwise.
        """
        E = self.encoding
        X, cons = E.initial()
        by_name = dict(zip(E.names, X))
        for name, value in point.items():
            cons.append(by_name[name] == _real(sp.Rational(repr(float(value))), E.ctx))
        self._search.push()
        try:
            self._search.add(cons)
            if self._search.check()[0] != "sat":
                return (), None, "the point is outside the initial set"
            entry = tuple(_value(self._search.model(), x)[0] for x in X)
        finally:
            self._search.pop()
        start, jumps = entry, []
        prefix, mode_id, loops = (), self.model.initial_mode, 0
        while tree.get(prefix):
            jump, why = self.step(mode_id, entry, horizon=horizon)
            if jump is None:
                return prefix, None, why
            jumps.append(jump)
            entry = jump.post
            if jump.target == mode_id:
                loops += 1
                if loops > self.self_loops:
                    return prefix, None, f"more than {self.self_loops} self-loops in '{mode_id}'"
                continue
            if jump.edge not in tree[prefix]:
                return prefix, None, f"'{jump.edge}' fires next, beyond the paths"
            prefix, mode_id, loops = prefix + (jump.edge,), jump.target, 0
        return prefix, self._witness(start, jumps), ""

    # -- exploration ----------------------------------------------------------------------------
    def explore(self, tree: Mapping[tuple[str, ...], Sequence[str]],
                points: Sequence[Mapping[str, Any]] = ({},)
                ) -> dict[tuple[str, ...], NodeVerdict]:
        """Verdicts on the prefixes of ``tree`` (``()`` the root -> next edges).

        The run from each of ``points`` (free parameter values; ``{}`` when there are none)
        is followed first: the prefixes it passes are ``feasible`` and the leaf it reaches
        carries its witness. Every other prefix up to ``proof_depth`` transitions is
        ``infeasible`` when no run of the encoding takes it from the initial set (nothing
        below it is examined), else ``unknown``; deeper prefixes get no verdict.
        """
        out: dict[tuple[str, ...], NodeVerdict] = {}
        self.runs: list[tuple[dict, tuple[str, ...], str]] = []
        for point in points:
            reached, witness, why = self.run(tree, point)
            self.runs.append((dict(point), reached, why))
            for k in range(1, len(reached) + 1):
                old = out.get(reached[:k])
                if old is None or (old.witness is None and k == len(reached)):
                    out[reached[:k]] = NodeVerdict(
                        "feasible", witness=witness if k == len(reached) else None)
        self._refute_tree(tree, (), out)
        return out

    def _refute_tree(self, tree, prefix, out) -> None:
        for edge_id in tree.get(prefix, ()):
            node = prefix + (edge_id,)
            if node in out and out[node].status == "feasible":
                self._refute_tree(tree, node, out)
                continue
            if len(node) > self.proof_depth:
                continue
            status, reason = self.refute(node)
            if status == "unsat":
                out[node] = NodeVerdict("infeasible")
                continue
            out[node] = NodeVerdict("unknown", reason or "not refuted from the initial "
                                    "set, and no witness run passes it")
            self._refute_tree(tree, node, out)

    def _witness(self, start: Sequence[sp.Rational], jumps: Sequence[Jump]) -> Witness:
        """The witness of a run: times accumulated, states keyed by variable name."""
        E = self.encoding
        names = [v.name for v in E.original.variables]
        index = {n: i for i, n in enumerate(E.names)}

        def state(values) -> Mapping[str, sp.Rational]:
            return MappingProxyType({n: values[index[n]] for n in names})

        out, t = [], sp.Integer(0)
        for j in jumps:
            t += j.dwell
            out.append(Jump(j.edge, j.source, j.target, t, j.dwell, state(j.pre), state(j.post)))
        free = {f.name: start[index[f.name]] for f in E.free}
        return Witness(MappingProxyType(free), self.model.initial_mode, state(start), tuple(out))


class _Scan:
    """Float evaluation of a mode's closed form and relaxed guards, for the witness search.

    Candidate instants are the entry and the roots of every guard atom's polynomial in
    ``tau`` (:func:`hybrid.roots.real_roots`); the first at which some edge's guard may
    hold (every atom in its band or on its side, :func:`relax` in floats) is the proposed
    event, and the edge that ranks best there (priority) the proposed edge.
    """

    def __init__(self, E: Encoding, mode_id: str):
        model = E.model
        mode = model.mode(mode_id)
        cf = closed_form(mode.flow, tau=TAU, where=f"mode '{mode_id}'")
        state = E.state
        self.edges = sorted(model.out_edges(mode_id), key=_rank)
        self.table = AtomTable(state)
        self.trees = [self.table.add(e.guard, where=f"edge '{e.id}'") for e in self.edges]
        functions = self.table.functions
        polys = []
        for f in functions:
            p = sp.Poly(cf.along(f), TAU)  # raises for a non-polynomial atom
            polys.append(list(reversed(p.all_coeffs())))
        self.degree = max((len(c) for c in polys), default=1)
        flat = [c for cs in polys for c in cs]
        self.layout = []
        k = 0
        for cs in polys:
            self.layout.append((k, len(cs)))
            k += len(cs)
        self._coeffs = lambdify_real([state], flat)
        self._state_coeffs = lambdify_real([state], [cf.coefficients[x] for x in state])
        self._values = lambdify_real([state], list(functions))
        self._bands = lambdify_real([state], [band_expr(
            f, mode.flow, rtol=E.rtol * TIGHT, time_tol=E.time_tol * TIGHT) for f in functions])

    def state_at(self, x: np.ndarray, t: float) -> np.ndarray:
        return np.array([sum(c * t**k for k, c in enumerate(cs))
                         for cs in self._state_coeffs(list(x))], dtype=float)

    def first(self, x: np.ndarray, horizon: float) -> tuple[float, str] | None:
        """The first candidate instant at which some edge's guard robustly holds."""
        flat = self._coeffs(list(x))
        times = {0.0}
        for j, (o, n) in enumerate(self.layout):
            coeffs = [float(c) for c in flat[o:o + n]]
            slope = derivative(coeffs)
            for r in real_roots(coeffs, 0.0, horizon):
                times.add(r)
                band = self._bands(list(self.state_at(x, r)))[j]
                rate = abs(polyval(slope, r))
                times.add(r + (3 * band / rate if rate > 0 else 0.0) + 1e-15)
        for t in sorted(times):
            if t > horizon:
                break
            y = self.state_at(x, t)
            values = self._values(list(y))
            bands = self._bands(list(y))
            truth = [float_truth(a.op, values[a.function], bands[a.function])
                     for a in self.table.atoms]
            for e, tree in zip(self.edges, self.trees):
                if holds(tree, truth):
                    return float(t), e.id
        return None





def _rank(edge) -> tuple:
    return (edge.priority is None, edge.priority if edge.priority is not None else 0)


def _bounds(v: Variable) -> list[sp.Basic]:
    lo, hi = v.bounds
    out = []
    if lo is not None:
        out.append(v.symbol >= sp.Rational(repr(lo)) if isinstance(lo, float) else
                   v.symbol >= sp.Rational(lo))
    if hi is not None:
        out.append(v.symbol <= sp.Rational(repr(hi)) if isinstance(hi, float) else
                   v.symbol <= sp.Rational(hi))
    return out


def _real(value: sp.Rational, ctx: z3.Context) -> z3.ArithRef:
    value = sp.Rational(value)
    return z3.RealVal(Fraction(int(value.p), int(value.q)), ctx)
