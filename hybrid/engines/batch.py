"""The exact engine for many runs at once: one mode, thousands of states, numpy arrays.

:class:`BatchExactEngine` computes, for a group of runs that are all in the same mode,
what :meth:`hybrid.engines.exact.ExactEngine.segment` computes for each of them: the
decision at entry, the polynomial coefficients of the state and of the atom functions,
their roots in ``(time_tol, t_stop - t0]`` (linear and quadratic in closed form, higher
degrees by :func:`hybrid.roots.real_roots` row by row), and the decisions at the
candidate instants in time order, until each run has an event, leaves its invariant or
reaches the horizon. Every floating-point operation is the scalar engine's, in the same
order (:mod:`hybrid.vectorized`), so the outcomes are identical; the driver
(:func:`hybrid.batch.simulate_batch`) checks nothing and trusts that.

Where it cannot be identical it does not try: a mode without a closed form or whose
generated code is not array-safe, a quadratic with two close roots (the scalar engine
polishes them), or any floating-point exception of the array code gives ``None`` for the
run, and the driver asks the scalar engine.

Example
-------
>>> import numpy as np
>>> from hybrid.registry import load_model
>>> from hybrid.compiled import compile_automaton
>>> C = compile_automaton(load_model("bouncing_ball"))
>>> eng = BatchExactEngine(C, Tolerances())
>>> X = np.array([[10.0, 0.0], [5.0, 0.0]])
>>> outs = eng.segments(C.modes[0], np.zeros(2), X, list(C.defaults), 100.0)
>>> [(o.kind, round(o.t, 12)) for o in outs]
[('event', 1.427843122927), ('event', 1.009637554692)]
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..compiled import CompiledAutomaton, CompiledMode
from ..guards import Tree
from ..roots import real_roots
from ..semantics import TRUTH_TABLE
from ..trace import Segment
from ..vectorized import array_function, columns
from .base import Outcome, Tolerances
from .exact import PolynomialPiece, _wrong_way

__all__ = ["BatchExactEngine"]

_EPS = 2.220446049250313e-16


@dataclass(frozen=True)
class _ArrayMode:
    """A mode's generated functions for arrays, and its decision tables."""

    jets: object
    state_coeffs: object
    atom_coeffs: object
    atom_function: np.ndarray        # (atoms,) function index of each atom
    truth: np.ndarray                # (atoms, 2, 3) TRUTH_TABLE[op]
    guards: tuple                    # compiled trees over the truth matrix
    invariant: object


def _tree_fn(tree: Tree):
    """A condition tree as a function of the ``(n, atoms)`` truth matrix."""
    kind = tree[0]
    if kind == "atom":
        k = tree[1]
        return lambda T: T[:, k]
    if kind == "const":
        value = bool(tree[1])
        return lambda T: np.full(len(T), value)
    if kind == "not":
        inner = _tree_fn(tree[1])
        return lambda T: ~inner(T)
    parts = [_tree_fn(t) for t in tree[1]]
    if kind == "and":
        def conj(T):
            out = np.ones(len(T), dtype=bool)
            for f in parts:
                out &= f(T)
            return out
        return conj

    def disj(T):
        out = np.zeros(len(T), dtype=bool)
        for f in parts:
            out |= f(T)
        return out
    return disj


class BatchExactEngine:
    """The exact engine over arrays of runs (see the module docstring)."""

    name = "exact"

    def __init__(self, compiled: CompiledAutomaton, tolerances: Tolerances):
        self.compiled = compiled
        self.tol = tolerances
        self._modes: dict[int, _ArrayMode | None] = {}

    def supports(self, mode: CompiledMode) -> bool:
        """Whether runs in ``mode`` can be advanced as arrays."""
        return self._array_mode(mode) is not None

    def _array_mode(self, mode: CompiledMode) -> _ArrayMode | None:
        if mode.index in self._modes:
            return self._modes[mode.index]
        am = None
        if mode.exact is not None and len(mode.functions) > 0:
            fns = [array_function(f) for f in (mode.jets, mode.exact.state_coeffs,
                                               mode.exact.atom_coeffs)]
            if all(f is not None for f in fns):
                am = _ArrayMode(
                    *fns,
                    atom_function=np.array([a.function for a in mode.atoms], dtype=int),
                    truth=np.array([TRUTH_TABLE[a.op] for a in mode.atoms], dtype=bool
                                   ).reshape(len(mode.atoms), 2, 3),
                    guards=tuple(_tree_fn(g) for g in mode.guards),
                    invariant=_tree_fn(mode.invariant))
        self._modes[mode.index] = am
        return am

    # -- the decision -------------------------------------------------------------------
    def _decide(self, mode: CompiledMode, am: _ArrayMode, J: np.ndarray,
                forced: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Enabled-edge matrix ``(n, edges)`` and invariant truth ``(n,)`` from the jets:
        :func:`hybrid.engines.base.decide` row by row."""
        n = len(J)
        F, width, K1 = len(mode.functions), mode.jet_width, mode.jet_order + 1
        jets = J.reshape(n, F, width)
        values = jets[:, :, :K1 + 1]                  # f, Lf, ..., L^(K+1) f
        scales = jets[:, :, K1 + 1:]                  # S_0 .. S_K
        tol = self.tol
        band = tol.zero_rtol * scales + tol.time_tol * np.abs(values[:, :, 1:])
        zero = np.abs(values[:, :, :K1]) <= band      # is_zero of f .. L^K f
        if forced is not None:
            zero[:, :, 0] |= forced
        nonzero = ~zero
        first = nonzero.argmax(axis=2)
        found = nonzero.any(axis=2)
        lead = np.take_along_axis(values[:, :, :K1], first[:, :, None], axis=2)[:, :, 0]
        at_zero = ~found | (first > 0)
        sign = np.where(found, np.where(lead > 0, 1, -1), 0)
        af = am.atom_function
        truth = am.truth[np.arange(len(af)), at_zero[:, af].astype(int), sign[:, af] + 1]
        enabled = np.column_stack([g(truth) for g in am.guards]) if am.guards else \
            np.zeros((n, 0), dtype=bool)
        return enabled, am.invariant(truth)

    # -- candidates ---------------------------------------------------------------------
    def _candidates(self, mode: CompiledMode, AC: np.ndarray, horizon: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sorted candidate instants ``(n, M)`` (``inf`` padded), their functions, and the
        rows the scalar engine must do (two close roots of a quadratic)."""
        n = len(AC)
        lo, rtol = self.tol.time_tol, self.tol.zero_rtol
        taus: list[np.ndarray] = []
        funs: list[int] = []
        scalar = np.zeros(n, dtype=bool)
        inf = np.inf
        for j, (o, cnt) in enumerate(mode.exact.atom_layout):
            if cnt < 2:
                continue
            direction = mode.directions[j]
            c0, c1 = AC[:, o], AC[:, o + 1]
            linear = np.ones(n, dtype=bool) if cnt == 2 else \
                (AC[:, o + 2] == 0.0) if cnt == 3 else np.zeros(n, dtype=bool)
            ok = linear & (c1 != 0.0)
            r = np.where(ok, -c0 / np.where(ok, c1, 1.0), inf)
            ok &= (lo < r) & (r <= horizon) & (c1 * direction >= 0)
            lin = np.where(ok, r, inf)
            if cnt == 2:
                taus.append(lin)
                funs.append(j)
                continue
            if cnt == 3:
                quad = ~linear
                r1, r2, close = self._quadratic(c0, c1, AC[:, o + 2], quad, lo, horizon,
                                                direction, rtol)
                scalar |= close
                taus += [np.where(linear, lin, r1), r2]
                funs += [j, j]
                continue
            rows = [[r for r in real_roots(list(AC[i, o:o + cnt]), lo, float(horizon[i]))
                     if not (direction and _wrong_way(list(AC[i, o:o + cnt]), r, direction,
                                                      rtol))] if not linear[i] else []
                    for i in range(n)]
            width = max([len(rs) for rs in rows] + [1])
            block = np.full((n, width), inf)
            for i, rs in enumerate(rows):
                block[i, :len(rs)] = rs
            block[:, 0] = np.where(linear, lin, block[:, 0])
            taus += list(block.T)
            funs += [j] * width
        if not taus:
            return np.full((n, 1), inf), np.zeros((n, 1), dtype=int), scalar
        T = np.column_stack(taus)
        Fn = np.broadcast_to(np.array(funs, dtype=int), T.shape)
        order = np.lexsort((Fn, T), axis=-1)
        return np.take_along_axis(T, order, 1), np.take_along_axis(Fn, order, 1), scalar

    @staticmethod
    def _quadratic(c, b, a, rows, lo, hi, direction, rtol):
        """:func:`hybrid.roots.real_roots` and the wrong-way test of degree 2, on arrays
        (``inf`` where there is no root); ``close`` marks the rows the scalar polish
        would change."""
        inf = np.inf
        a_safe = np.where(rows, a, 1.0)
        disc = b * b - 4.0 * a * c
        tol = 16.0 * _EPS * (b * b + 4.0 * np.abs(a * c))
        none = ~rows | (disc < -tol)
        double = ~none & (disc <= tol)
        two = ~none & ~double
        d_root = -b / (2.0 * a_safe)
        q = -0.5 * (b + np.copysign(np.sqrt(np.where(two, disc, 0.0)), b))
        q_safe = np.where(two & (q != 0.0), q, 1.0)
        ra, rb = q / a_safe, c / q_safe
        r1 = np.where(two, np.minimum(ra, rb), np.where(double, d_root, inf))
        r2 = np.where(two, np.maximum(ra, rb), inf)
        s1, s2 = np.where(two, r1, 0.0), np.where(two, r2, 0.0)
        close = two & (s2 - s1 < 1e-4 * np.maximum(np.abs(s1), np.abs(s2)))
        out = []
        for r in (r1, r2):
            keep = np.isfinite(r) & (lo < r) & (r <= hi)
            if direction:
                rr = np.where(keep, r, 0.0)
                slope = b + 2.0 * a * rr
                scale = np.abs(b) + 2.0 * np.abs(a * rr)
                keep &= ~((slope * direction < 0) & (np.abs(slope) > rtol * scale))
            out.append(np.where(keep, r, inf))
        return out[0], out[1], close

    # -- segments -----------------------------------------------------------------------
    def segments(self, mode: CompiledMode, t0: np.ndarray, X: np.ndarray,
                 P: Sequence, t_stop: float) -> list[Outcome | None]:
        """The outcome of each run (row of ``X``, entry time ``t0``) in ``mode``, or
        ``None`` for a run the scalar engine must do. ``P`` holds each parameter as a
        float or an array over the runs."""
        n = len(t0)
        am = self._array_mode(mode)
        if am is None:
            return [None] * n
        try:
            with np.errstate(divide="raise", over="raise", invalid="raise", under="ignore"):
                return self._segments(mode, am, t0, X, P, t_stop)
        except (FloatingPointError, ArithmeticError, ValueError):
            return [None] * n

    def _segments(self, mode, am, t0, X, P, t_stop):
        n, d = X.shape
        xs = [X[:, i] for i in range(d)]
        J = columns(am.jets, xs, P, n)
        enabled, inv = self._decide(mode, am, J, None)
        out: list[Outcome | None] = [None] * n
        edges = np.array(mode.edges, dtype=int)
        singles = [(e,) for e in mode.edges]
        entry_fire = enabled.any(axis=1)
        entry_block = ~entry_fire & ~inv
        rows_x = X.tolist()
        for i in np.flatnonzero(entry_fire | entry_block):
            if entry_fire[i]:
                out[i] = Outcome("event", float(t0[i]), tuple(rows_x[i]), "exact",
                                 tuple(edges[enabled[i]].tolist()))
            else:
                out[i] = Outcome("blocked", float(t0[i]), tuple(rows_x[i]), "exact",
                                 message=f"the invariant of mode '{mode.id}' fails at "
                                         "once on entry (the state is outside it, or on "
                                         "its boundary with the flow leaving) and no guard "
                                         "is enabled")
        live = np.flatnonzero(~(entry_fire | entry_block))
        if not len(live):
            return out
        form = mode.exact
        sub = [v[live] if isinstance(v, np.ndarray) else v for v in P]
        xl = [c[live] for c in xs]
        SC = columns(am.state_coeffs, xl, sub, len(live))
        AC = columns(am.atom_coeffs, xl, sub, len(live))
        horizon = t_stop - t0[live]
        T, Fn, scalar = self._candidates(mode, AC, horizon)
        F = len(mode.functions)
        M = T.shape[1]
        pos = np.zeros(len(live), dtype=int)
        active = ~scalar
        ks = np.arange(M)
        sc_rows = SC.tolist()
        tol = self.tol.time_tol
        while active.any():
            a = np.flatnonzero(active)
            tau = T[a, np.minimum(pos[a], M - 1)]
            tau = np.where(pos[a] < M, tau, np.inf)
            done = ~np.isfinite(tau)
            for i in a[done]:
                x = _state_at_row(SC[i], form.state_layout, float(horizon[i]))
                out[live[i]] = Outcome("horizon", t_stop, x, "exact", (), (Segment(
                    mode.id, float(t0[live[i]]), t_stop, "exact",
                    PolynomialPiece(sc_rows[i], form.state_layout, float(t0[live[i]]))),))
            active[a[done]] = False
            a, tau = a[~done], tau[~done]
            if not len(a):
                break
            group = (ks[None, :] >= pos[a, None]) & (T[a] - tau[:, None] <= tol)
            forced = np.zeros((len(a), F), dtype=bool)
            gr, gc = np.nonzero(group)
            forced[gr, Fn[a][gr, gc]] = True
            xa = _states_at(SC[a], form.state_layout, tau)
            Ja = columns(am.jets, list(xa.T), [v[live][a] if isinstance(v, np.ndarray)
                                                else v for v in P], len(a))
            en, ok = self._decide(mode, am, Ja, forced)
            fire, block = en.any(axis=1), ~ok
            one = en.sum(axis=1) == 1
            first = en.argmax(axis=1)
            xa_rows = xa.tolist()
            for k in np.flatnonzero(fire | block):
                i = a[k]
                t_i = float(t0[live[i]])
                t_ev = t_i + float(tau[k])
                piece = Segment(mode.id, t_i, t_ev, "exact",
                                PolynomialPiece(sc_rows[i], form.state_layout, t_i))
                x = tuple(xa_rows[k])
                if fire[k]:
                    fired = singles[first[k]] if one[k] else tuple(edges[en[k]].tolist())
                    out[live[i]] = Outcome("event", t_ev, x, "exact", fired, (piece,))
                else:
                    out[live[i]] = Outcome(
                        "blocked", t_ev, x, "exact", (), (piece,),
                        f"the flow leaves the invariant of mode '{mode.id}' and no guard "
                        "is enabled")
            decided = fire | block
            active[a[decided]] = False
            pos[a] += group.sum(axis=1)
        return out


def _states_at(SC: np.ndarray, layout, tau: np.ndarray) -> np.ndarray:
    """The states at ``tau`` (one per row) from their coefficients: Horner's rule as in
    :func:`hybrid.roots.polyval`."""
    out = np.empty((len(SC), len(layout)))
    for k, (o, cnt) in enumerate(layout):
        acc = np.zeros(len(SC))
        for m in range(cnt - 1, -1, -1):
            acc = acc * tau + SC[:, o + m]
        out[:, k] = acc
    return out


def _state_at_row(coeffs: np.ndarray, layout, tau: float) -> tuple[float, ...]:
    return tuple(float(v) for v in _states_at(coeffs[None, :], layout, np.array([tau]))[0])
