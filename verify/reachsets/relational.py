"""Flowpipes of affine flows whose jump sets stay zonotopes: correlations survive the jumps.

The box-hull jump sets of :mod:`.linear` lose the relations between variables at every
jump. Where a guard depends on a difference of two large quantities (the synchronizer's
tooth position ``theta_slv - theta_gr``, with both angles tens of radians and the pitch a
tenth of one) a box loses everything. Here every set stays a :class:`.zonotope.Zonotope`
from the entry set to the last jump:

* a **time step** ``[s, s + h]`` from the set ``Z`` is enclosed by the zonotope
  ``Z(s + h/2)`` plus one generator ``h/2 (A c + b)`` along the flow at its centre ``c``
  (the time column moves with it) plus a box: ``x(s') = x_m + (s' - s - h/2) f(x_m) +
  integral of A (x - x_m)``, so the box is ``h/2 |A| (|G_m| + rad_m)`` (the flow's spread
  over the set) plus ``(h/2)**2 |A| slope`` with ``slope`` the largest rate over the step
  (:func:`.linear._step_box`'s bound);
* a guard, an invariant or a stay condition (the complement of a one-variable guard) is
  tested in affine arithmetic over the zonotope (:meth:`.regions.RegionTest.on_forms`),
  and its linear conjuncts ``a . x <= b`` **tighten** it (:func:`tighten`), by the
  smaller of two enclosures: each noise symbol ``e_j`` narrowed to where ``w_j e_j <=
  b - a . c + |a| . rad + sum of the other |w_i|`` (``w = a G``) can hold, or the symbol
  most aligned with ``a`` solved for and replaced by ``y = a . x`` over ``[lowest, b]``
  (a strip; its own bound dropped, a superset); every state that satisfies the rows is
  kept (a relative slack of 1e-9 covers rounding);
* the **jump set** of an edge in a visit is the span of its *window* (the steps from the
  first to the last that may meet its guard) from the window's first start set, cut by
  the invariant, the stay conditions, the guard and the facts still valid; two jump sets
  of one edge merge by Girard's convex-hull enclosure (:func:`hull`); the reset is
  applied in affine arithmetic (exact on the generators for an affine reset);
* the semantics reads inequalities just after the instant: a step is no window step of
  an edge when an inequality of its guard is false at the step's start (or a fact says
  the runs are on its boundary) and strictly growing over the step; at the entry instant
  (before the invariant cuts) an edge whose guard may hold gets the entry set as a jump
  set unless that rule shows the guard false just after; a visit ends at the
  first step whose start set lies wholly inside a guard with its inequalities made
  strict (every run has left), wholly outside the invariant or past the horizon; runs
  that stay satisfy the complement of each one-variable guard, which tightens the set;
* **facts** (:attr:`Entry.facts`): rows known to hold exactly at the entry (where a
  validated run's trigger crossed, which an enclosure holds only up to rounding); a fact
  stays valid along the visit while no run moves back across it (its rate is at most 0
  over each step) and goes with a jump whose reset leaves its variables alone.

Nothing is cut that a run could be in, so the flowpipe encloses every run; the visits are
followed breadth first up to ``max_jumps`` transitions and ``max_visits`` visits, beyond
which the result is incomplete (never a proof).

Example
-------
>>> from hybrid.registry import load_model
>>> from verify.reachsets.start import starts
>>> H = load_model("thermostat")
>>> pipe, runs, fired = relational_flowpipe(H, starts(H, {"x": (19.5, 20.5)})[0],
...                                         horizon=20.0)
>>> runs.complete, pipe.modes(), sorted(fired)
(True, ['off', 'on'], ['turn_off', 'turn_on'])
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np
import sympy as sp

from hybrid.automaton import HybridAutomaton
from hybrid.errors import ModelError
from hybrid.sets import Region, conjuncts, linear_conjuncts

from ..affine import ULP, Affine
from .flowpipe import Flowpipe, Segment
from .regions import RegionTest, strict
from .linear import (DEFAULT_STEPS, MAX_STEPS, MAX_VISITS, TAYLOR_ORDER, LinearRuns, _Mode,
                     _exp, _slope, _taylor, chosen)
from .start import Start
from .zonotope import DEFAULT_ORDER, Zonotope

__all__ = ["relational_flowpipe", "Entry", "tighten", "hull", "forms", "from_forms"]

SLACK = 1e-9
"""Relative slack of a tightening (covers the rounding of the rows and of the set)."""


class Entry(NamedTuple):
    """A set entering ``mode`` after the transitions ``edges``: ``Z`` over the columns
    (the state, the global time, the free parameters)."""

    mode: str
    Z: Zonotope
    edges: tuple[str, ...] = ()
    facts: tuple = ()
    """Rows ``(a, b)`` with ``a . x <= b`` exactly for every run that enters (an equality
    is two rows): a boundary an enclosure holds only up to rounding, such as where a
    validated run's trigger crossed."""


def forms(Z: Zonotope) -> list[Affine]:
    """The zonotope as one affine form per coordinate (its generators are the symbols)."""
    return [Affine(Z.c[i], Z.G[i].copy(), Z.rad[i]) for i in range(Z.n)]


def from_forms(values: Sequence, m: int) -> Zonotope:
    """The zonotope that affine forms (or numbers) over ``m`` symbols enclose."""
    n = len(values)
    c, G, rad = np.zeros(n), np.zeros((n, m)), np.zeros(n)
    for i, v in enumerate(values):
        if isinstance(v, Affine):
            c[i], rad[i] = v.c, v.r
            G[i, :len(v.g)] = v.g
        else:
            c[i] = float(v)
            rad[i] = ULP * abs(c[i])
    return Zonotope(c, G, rad)


def tighten(Z: Zonotope, rows: Sequence[tuple[np.ndarray, float]]) -> Zonotope | None:
    """``Z`` cut down to an enclosure of its states that satisfy every row ``a . x <= b``
    (None: no state does). Every state of ``Z`` that satisfies them stays.

    >>> Z = Zonotope.from_box(np.array([[0.0, 4.0], [0.0, 1.0]]))
    >>> [[round(float(v), 6) + 0.0 for v in row] for row in tighten(Z, [(np.array([1.0, 0.0]),
    ...                                                                  1.0)]).box()]
    [[0.0, 1.0], [0.0, 1.0]]
    """
    c, G, rad = Z.c, Z.G, Z.rad
    if rows:   # the remainder as generators of its own, so that the rows narrow it too
        wide = np.flatnonzero(rad > 0)
        box = np.zeros((len(c), len(wide)))
        box[wide, np.arange(len(wide))] = rad[wide]
        G, rad = np.hstack([G, box]), np.zeros(len(c))
    for a, b in rows:
        w = G.T @ a
        centre = float(a @ c)
        spread = float(np.abs(w).sum())
        fuzz = float(np.abs(a) @ rad)
        slack = SLACK * (abs(centre) + spread + fuzz + abs(b)) + 1e-300
        room = b - centre + fuzz + slack          # the rows hold where w . e <= room
        if room < -spread:
            return None
        if room >= spread:
            continue
        narrow = _narrow(c, G, rad, w, room, spread)
        strip = _strip(c, G, rad, a, w, centre - spread - fuzz - slack, b + slack)
        c, G, rad = min((narrow, strip), key=lambda z: _size(z, Z))
    return Zonotope(c, G, rad)


def _size(z, Z: Zonotope) -> float:
    """The widths of ``z = (c, G, rad)``'s box, each relative to ``Z``'s (a choice)."""
    scale = np.abs(Z.G).sum(axis=1) + Z.rad
    width = np.abs(z[1]).sum(axis=1) + z[2]
    keep = scale > 0
    return float((width[keep] / scale[keep]).sum())


def _narrow(c, G, rad, w, room, spread):
    """Each noise symbol narrowed to where ``w . e <= room`` can hold."""
    lo, hi = np.full(len(w), -1.0), np.full(len(w), 1.0)
    for j in np.flatnonzero(np.abs(w) > 1e-300):
        bound = (room + spread - abs(w[j])) / w[j]
        widen = SLACK * (abs(bound) + 1.0)
        if w[j] > 0:
            hi[j] = min(1.0, bound + widen)
        else:
            lo[j] = max(-1.0, bound - widen)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    c = c + G @ mid
    rad = rad + 4 * ULP * (np.abs(c) + np.abs(G).sum(axis=1))
    return c, G * half, rad


def _strip(c, G, rad, a, w, y_lo, y_hi):
    """The states with ``y = a . x`` in ``[y_lo, y_hi]``: the symbol that ``y`` depends on
    most, relative to its size, is replaced by ``y`` itself (solved for, its own bound
    dropped: a superset)."""
    size = np.abs(G).sum(axis=0)
    aligned = np.where(np.abs(w) >= 0.1 * np.abs(w).max(), np.abs(w) / np.maximum(size, 1e-300),
                       -1.0)
    j = int(np.argmax(aligned))
    g = G[:, j] / w[j]
    G = G - np.outer(g, w)
    y_mid, y_rad = 0.5 * (y_lo + y_hi), 0.5 * (y_hi - y_lo)
    c = c + g * (y_mid - float(a @ c))
    G[:, j] = g * y_rad
    ratio = np.abs(w).sum() / abs(w[j])
    rad = rad + 16 * (len(w) + 2) * ULP * (np.abs(c) + np.abs(G).sum(axis=1)
                                           + np.abs(g) * (abs(y_mid) + y_rad)) * ratio \
        + np.abs(g) * float(np.abs(a) @ rad)
    return c, G, rad


def hull(A: Zonotope, B: Zonotope) -> Zonotope:
    """A zonotope containing both (Girard's enclosure of the convex hull)."""
    m = max(A.G.shape[1], B.G.shape[1])
    Ga, Gb = (np.pad(G, ((0, 0), (0, m - G.shape[1]))) for G in (A.G, B.G))
    G = np.hstack([0.5 * (Ga + Gb), 0.5 * (A.c - B.c)[:, None], 0.5 * (Ga - Gb)])
    rad = np.maximum(A.rad, B.rad) + 4 * ULP * (np.abs(A.c) + np.abs(B.c)
                                                + np.abs(Ga).sum(axis=1)
                                                + np.abs(Gb).sum(axis=1))
    return Zonotope(0.5 * (A.c + B.c), G, rad)


class _Rows:
    """A mode's linear rows: its invariant, each guard, and where runs that stay are;
    each guard's strict test and its rows from inequalities (see :func:`_moving_away`)."""

    def __init__(self, H: HybridAutomaton, m: _Mode, columns, values, may: bool):
        self.invariant = linear_conjuncts(H.expand(H.mode(m.id).invariant), columns, values)
        self.guards, self.strict, self.inequalities = {}, {}, {}
        for e, _, _, _ in m.edges:
            guard = H.expand(e.guard)
            self.guards[e.id] = linear_conjuncts(guard, columns, values)
            self.strict[e.id] = RegionTest(Region(None, strict(guard)), columns, values)
            self.inequalities[e.id] = [row for atom in conjuncts(guard)
                                       if not isinstance(atom, sp.Equality)
                                       for row in linear_conjuncts(atom, columns, values)]
        self.stay = []
        if not may and m.stay is not None:
            for i, (lo, hi) in enumerate(m.stay):
                unit = np.zeros(len(columns))
                unit[i] = 1.0
                if math.isfinite(hi):
                    self.stay.append((unit, float(hi)))
                if math.isfinite(lo):
                    self.stay.append((-unit, -float(lo)))


def _step_set(m: _Mode, Z: Zonotope, rho: float, length: float | None = None) -> Zonotope:
    """Every state over a time ``length`` (one step by default) from ``Z``, ``rho`` the
    Taylor remainder's bound over it (see the module docstring)."""
    length = m.step if length is None else length
    half = 0.5 * length
    if length == m.step:
        phi_mid, v_mid, error = m.phi_mid, m.v_mid, m.error(Z)
    else:
        phi_mid, v_mid = _taylor(m.A, m.b, half, TAYLOR_ORDER)
        error = 8 * (TAYLOR_ORDER + Z.n) * Z.n * ULP * _exp(m.norm_A * length) * (
            float(Z.magnitude().max()) + length * m.norm_b)
    Zm = Z.map(phi_mid, v_mid, error + rho)
    slope = _slope(m, Z, rho, length)
    absA = np.abs(m.A)
    flow = m.A @ Zm.c + m.b
    spread = half * (absA @ (np.abs(Zm.G).sum(axis=1) + Zm.rad)) + half * half * (absA @ slope)
    rounding = 16 * (Z.n + 2) * ULP * (half * (absA @ Zm.magnitude() + np.abs(m.b))
                                       + np.abs(Zm.c))
    return Zonotope(Zm.c, np.hstack([Zm.G, half * flow[:, None]]),
                    Zm.rad + spread * (1 + 8 * ULP) + rounding)


def _rate(m: _Mode, a: np.ndarray, values: Sequence) -> Affine | float:
    """``a . (A x + b)`` over the affine forms ``values`` of the state."""
    rate = 0.0
    for i in np.flatnonzero(a):
        rate = rate + float(a[i]) * (sum((float(m.A[i, j]) * values[j]
                                          for j in np.flatnonzero(m.A[i])), 0.0)
                                     + float(m.b[i]))
    return rate if isinstance(rate, Affine) else Affine(rate, np.zeros(1), 0.0)


def _moving_away(m: _Mode, rows, Z: Zonotope, flow: Sequence, facts=()) -> bool:
    """Whether some inequality row ``a . x <= b`` of a guard is false on the start set
    ``Z`` of a step (``a . x >= b`` there, or one of the ``facts`` says so) and strictly
    growing over the step (``flow``: the affine forms of its set): then it is false just
    after every instant of the step, and the guard cannot fire in it."""
    start = forms(Z)
    for a, b in rows:
        known = any(_same_row(-a, -b, f) for f in facts)
        if not known:
            lo = sum((float(a[i]) * start[i] for i in np.flatnonzero(a)), 0.0)
            known = isinstance(lo, Affine) and lo.interval()[0] >= b
        if known and _rate(m, a, flow).interval()[0] > 0.0:
            return True
    return False


def _same_row(a: np.ndarray, b: float, fact: tuple[np.ndarray, float]) -> bool:
    """Whether the row ``a . x <= b`` is ``fact`` (up to a positive scale)."""
    k = np.flatnonzero(a)
    if len(k) == 0 or not fact[0][k[0]] * a[k[0]] > 0:
        return False
    scale = fact[0][k[0]] / a[k[0]]
    return bool(np.allclose(fact[0], scale * a, rtol=1e-12, atol=0.0)
                and math.isclose(fact[1], scale * b, rel_tol=1e-12, abs_tol=1e-15))


def _remainder(m: _Mode, size: float, length: float) -> float:
    """The Taylor remainder's bound over ``length`` from a set of infinity norm ``size``
    (:meth:`.linear._Mode.remainder` for any length)."""
    K = TAYLOR_ORDER
    X = _exp(m.norm_A * length) * (size + length * m.norm_b)
    return length ** (K + 1) / math.factorial(K + 1) * (m.norm_A ** (K + 1) * X
                                                       + m.norm_A ** K * m.norm_b)


def relational_flowpipe(H: HybridAutomaton, start: Start | Sequence[Entry] | None = None, *,
                        horizon: float, max_jumps: int = 400, steps: int = DEFAULT_STEPS,
                        order: int = DEFAULT_ORDER, max_visits: int = MAX_VISITS,
                        semantics: str = "urgent", columns: Sequence[sp.Symbol] | None = None,
                        values: Mapping | None = None, max_steps: int = MAX_STEPS
                        ) -> tuple[Flowpipe, LinearRuns, dict[str, int]]:
    """The flowpipe of the runs of ``H`` (affine flows) from ``start`` (a box of the
    initial set, or entry zonotopes over ``columns``: the state symbols, then the global
    time, then any free parameters, with ``values`` for the other parameters) up to
    ``horizon``; also how many jump sets each edge had (the edges that may fire).

    Raises
    ------
    ModelError
        A mode reached whose flow is not affine.
    """
    names = [v.name for v in H.variables]
    clock = len(names)
    if isinstance(start, Start):
        free = list(start.parameters)
        columns = list(H.state_symbols) + [sp.Dummy("global_time")] \
            + [H.parameter(n).symbol for n in free]
        values = {p.symbol: sp.Float(p.value) for p in H.parameters if p.name not in free}
        box = np.array([start.state[n] for n in names] + [(0.0, 0.0)]
                       + [start.parameters[n] for n in free], dtype=float)
        entries = [Entry(start.mode, Zonotope.from_box(box))]
    else:
        entries = list(start)
    step = horizon / steps
    may = semantics == "may"
    modes: dict[str, tuple[_Mode, _Rows]] = {}

    def mode(mode_id: str) -> tuple[_Mode, _Rows]:
        if mode_id not in modes:
            m = _Mode(H, mode_id, columns, values, step, clock, may)
            if m.lin is not None:
                raise ModelError(f"mode '{mode_id}': zonotope jump sets need affine flows "
                                 "(this one is polynomial)")
            modes[mode_id] = (m, _Rows(H, m, columns, values, may))
        return modes[mode_id]

    waiting = list(entries)
    segments: list[Segment] = []
    runs, fired = LinearRuns(), {}
    while waiting:
        entry = waiting.pop(0)
        runs.visits += 1
        if runs.visits > max_visits or runs.steps > max_steps:
            runs.complete = False
            runs.reasons.append(f"more than {max_visits} mode visits" if runs.visits >
                                max_visits else f"more than {max_steps} time steps")
            break
        m, rows = mode(entry.mode)
        with np.errstate(invalid="ignore", over="ignore"):   # overflow is tested for
            seg, jumps, end = _visit(m, rows, entry, horizon, order, clock, len(names))
        runs.account(segments, seg, end, m.id)
        for e, J, known in jumps:
            fired[e.id] = fired.get(e.id, 0) + 1
            if len(entry.edges) + 1 > max_jumps:
                runs.complete = False
                runs.reasons.append(f"more than {max_jumps} transitions (--max-jumps)")
                continue
            mode(e.target)
            reset = next(r for x, _, _, r in m.edges if x.id == e.id)
            args = forms(J)
            landing = list(reset(*args))
            for i, lo, hi in chosen(m.choices[e.id], args):   # a nondeterministic reset
                landing[i] = Affine.from_interval(lo, hi, J.G.shape[1])
            post = from_forms(landing, J.G.shape[1])
            post.c[clock], post.G[clock], post.rad[clock] = J.c[clock], J.G[clock], J.rad[clock]
            if not np.isfinite(post.box()).all():
                runs.complete = False
                runs.reasons.append(f"edge '{e.id}': the reset's enclosure is not finite")
                continue
            changed = [i for i, x in enumerate(columns) if x in e.reset or x in e.choose]
            kept = tuple(f for f in known if not f[0][changed].any())
            waiting.append(Entry(e.target, post.reduce(order), entry.edges + (e.id,), kept))
    return Flowpipe(tuple(names), tuple(segments)), runs, fired


def _visit(m: _Mode, rows: _Rows, entry: Entry, horizon: float, order: int, clock: int,
           n: int):
    """One visit: its segment, each edge's jump set with the facts that hold there (rows
    of the entry's facts along which no run has moved back), how it ended."""
    times, boxes = [], []
    jumps: dict[str, tuple] = {}
    windows: dict[str, list] = {}   # edge -> [edge, first step's start set, steps, facts]
    facts = list(entry.facts)

    def add(e, S: Zonotope, known) -> None:
        J = tighten(S, rows.guards[e.id] + list(known))
        if J is None or J.box()[clock, 0] > horizon:
            return
        old = jumps.get(e.id)
        if old is not None:   # facts both sets keep (the same objects)
            J = hull(old[1], J).reduce(order)
            known = [f for f in old[2] if any(f is k for k in known)]
        jumps[e.id] = (e, J, tuple(known))

    def record(S: Zonotope) -> None:
        b = S.box()
        times.append((b[clock, 0], min(b[clock, 1], horizon)))
        boxes.append(b)

    def segment(end: str):
        if not boxes:
            return None, list(jumps.values()), end
        b, t = np.array(boxes), np.array(times)
        return (Segment(m.id, entry.edges, end, (0.0, float(t[-1, 1] - t[0, 0])), t,
                        b[:, :n, :]), list(jumps.values()), end)

    Z = entry.Z if not facts else tighten(entry.Z, facts)
    if Z is None:
        return None, [], "invariant"
    if Z.box()[clock, 0] <= horizon:
        record(Z)
    here = forms(Z)
    # the entry instant, before the invariant: a run that enters inside a guard leaves at
    # once (unless the guard's inequality is false there and growing: then just after too)
    first = None if m.terminal else _step_set(m, Z, m.remainder(float(Z.magnitude().max())))
    for e, test, _, _ in m.edges:
        if test.on_forms("", here) is not False and not (
                first is not None and np.isfinite(first.box()).all()
                and _moving_away(m, rows.inequalities[e.id], Z, forms(first), facts)):
            add(e, Z, facts)
    if not m.may and any(rows.strict[e.id].on_forms("", here) is True
                         for e, _, _, _ in m.edges):
        return segment("guard")   # every run leaves at the entry instant
    end = "terminal" if m.terminal else "horizon"
    Z = None if m.terminal else tighten(Z, rows.invariant)
    if Z is None and not m.terminal:
        end = "invariant"
    for _ in range(int(math.ceil(horizon / m.step)) + 2 if Z is not None else 0):
        start_box = Z.box()
        if not np.isfinite(start_box).all():
            end = "overflow"
            break
        if start_box[clock, 0] >= horizon:
            break
        here = forms(Z)
        if not m.may and any(rows.strict[e.id].on_forms("", here) is True
                             for e, _, _, _ in m.edges):
            end = "guard"
            break
        Z = tighten(Z, rows.stay)
        if Z is None:
            end = "guard"
            break
        rho = m.remainder(float(Z.magnitude().max()))
        S = _step_set(m, Z, rho)
        if not (np.isfinite(S.box()).all() and math.isfinite(rho)):
            end = "overflow"
            break
        S = tighten(S, rows.invariant)
        if S is None:
            end = "invariant"
            break
        S = tighten(S, rows.stay)   # runs that left are not followed further
        if S is None:
            end = "guard"
            break
        step_forms = forms(S)
        facts = [f for f in facts if _rate(m, f[0], step_forms).interval()[1] <= 0.0]
        for e, test, _, _ in m.edges:
            if test.on_forms("", step_forms) is not False and not _moving_away(
                    m, rows.inequalities[e.id], Z, step_forms, facts):
                w = windows.setdefault(e.id, [e, Z, len(boxes), 0, facts])
                w[3], w[4] = len(boxes), facts
        record(S)
        Z = Z.map(m.phi, m.v, m.error(Z) + rho).reduce(order)
    for e, Z0, first, last, known in windows.values():
        # every state over the window's steps: one span from its first start set
        length = (last - first + 1) * m.step
        rho = _remainder(m, float(Z0.magnitude().max()), length)
        S = tighten(_step_set(m, Z0, rho, length), rows.invariant + rows.stay)
        if S is not None:
            add(e, S, known)
    return segment(end)
