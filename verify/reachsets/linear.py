"""Flowpipes of affine flows ``x' = A x + b``: Taylor steps with a proved remainder.

For a mode whose flow is affine in the state (the thermostat's ``x' = -K x``, any
linear ARCH benchmark), the state after a time ``s`` is ``x(s) = sum_k s**k/k! d_k + R(s)``
with ``d_0 = x0``, ``d_1 = A x0 + b``, ``d_(k+1) = A d_k`` and, by Taylor's theorem and
Gronwall's inequality (infinity norms),

    |R(s)| <= s**(K+1)/(K+1)! * (|A|**(K+1) X + |A|**K |b|),
    X = exp(|A| s) * (|x0| + s |b|) >= sup |x| over the step.

The set is a zonotope (:mod:`.zonotope`): the step map ``x0 -> sum_k d_k s**k/k!`` is
linear, exact on the generators, so the initial set's correlations are kept; the
remainder, the floating-point error of the matrices and of every product go into the
zonotope's interval remainder. Each step of length ``step`` gives one box: the set at the
step's midpoint, plus the largest slope over the step (``sum_k s**(k-1)/(k-1)! |d_k|``
and the remainder's) times the half step, plus the remainder. Boxes are cut to the bounds
of the mode's invariant.

Jumps (urgent semantics): a step whose box may meet an edge's guard adds the box, cut to
the guard's one-variable bounds, to that edge's jump set (the box hull over the visit's
steps: one set per edge and visit); the visit ends at the first step whose *initial* set
lies wholly inside some guard (every run has left by then) or wholly outside the invariant,
or past the horizon. A jump set is reset in affine arithmetic and put on the waiting list,
unless a box already visited in that mode contains it (its runs are among those already
followed); the visit records its entry box as an instant (runs that enter inside a guard
leave at once, even outside the invariant: the simulator tests guards first), then cuts it
to the invariant's bounds before it flows. An enclosure that is no longer finite ends the
visit and leaves the flowpipe incomplete. A visit beyond ``max_jumps``
transitions, or more than ``max_visits`` visits, leaves the flowpipe incomplete (never a
proof).

Example
-------
>>> from hybrid.registry import load_model
>>> from verify.reachsets.start import starts
>>> H = load_model("thermostat")
>>> pipe, done = linear_flowpipe(H, starts(H, {"x": (19.5, 20.5)})[0], horizon=20.0)
>>> done.complete, pipe.modes()
(True, ['off', 'on'])
>>> lo, hi = pipe.bounds()["x"]
>>> 18.0 <= lo < 19.0 and 21.0 < hi <= 22.0
True
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from hybrid.automaton import HybridAutomaton
from hybrid.errors import ModelError
from hybrid.sets import Region, region_box

from ..affine import ULP, Affine, interval_of
from ..validated.forms import compile_affine
from .flowpipe import Flowpipe, Segment
from .linearised import Linearisation, a_priori, polynomial_flow
from .regions import RegionTest, strict
from .start import Start
from .zonotope import DEFAULT_ORDER, Zonotope

__all__ = ["linear_flowpipe", "affine_flow", "LinearRuns", "DEFAULT_STEPS", "TAYLOR_ORDER",
           "MAX_VISITS", "MAX_STEPS"]

DEFAULT_STEPS = 1000
"""Steps over the horizon when no step is given."""
TAYLOR_ORDER = 6
"""Terms of the Taylor expansion of a step."""
MAX_VISITS = 2000
"""Mode visits (entries of the waiting list) before the flowpipe is left incomplete."""
MAX_STEPS = 20_000
"""Time steps over all visits before the flowpipe is left incomplete (some seconds)."""


@dataclass
class LinearRuns:
    """How a linear flowpipe ended: ``complete`` when every visit was followed to its end
    (``reasons`` says why not), ``limits`` the limits reached (``horizon``)."""

    complete: bool = True
    reasons: list[str] = field(default_factory=list)
    limits: set[str] = field(default_factory=set)
    visits: int = 0
    steps: int = 0
    linearised: bool = False
    """Some mode's polynomial flow was linearised (:mod:`.linearised`)."""

    def account(self, segments: list, seg, end: str, mode_id: str) -> None:
        """Keep a visit's segment and what its end says about the flowpipe."""
        if seg is not None:
            segments.append(seg)
            self.steps += len(seg.times)
        if end == "horizon":
            self.limits.add("horizon")
        if end == "overflow":
            self.complete = False
            self.reasons.append(f"mode '{mode_id}': the enclosure is no longer finite (a "
                                "stiff or fast-growing flow for the step; a smaller horizon "
                                "or step may help)")


def affine_flow(H: HybridAutomaton, mode_id: str, columns, values: Mapping
                ) -> tuple[np.ndarray, np.ndarray]:
    """``A, b`` of the mode's flow over ``columns`` (symbols; those without a flow in the
    mode have rate 0, a clock rate 1 is given by the caller's ``values``).

    Raises
    ------
    ModelError
        When the flow is not affine in the state with numeric coefficients.
    """
    mode = H.mode(mode_id)
    n = len(columns)
    A, b = np.zeros((n, n)), np.zeros(n)
    zero = {x: sp.Integer(0) for x in columns}
    for i, x in enumerate(columns):
        f = mode.flow.get(x)
        if f is None:
            continue
        f = sp.expand(H.expand(f).xreplace(values))
        for j, y in enumerate(columns):
            a = sp.diff(f, y)
            if not a.is_number:
                raise ModelError(f"mode '{mode_id}': the flow of '{x}' is not affine in the "
                                 f"state ({f})")
            A[i, j] = float(a)
        c = f.xreplace(zero) if isinstance(f, sp.Basic) else sp.Integer(f)
        if not c.is_number:
            raise ModelError(f"mode '{mode_id}': the flow of '{x}' has a term that is "
                             f"neither constant nor linear ({f})")
        b[i] = float(c)
    return A, b


class _Mode:
    """One mode's step matrices, invariant, guards and resets over the columns."""

    def __init__(self, H, mode_id, columns, values, step, clock, may=False, inputs=None):
        self.may, self.id, self.step, self.clock = may, mode_id, step, clock
        self.terminal = H.mode(mode_id).terminal
        self.lin = None
        self.inputs = inputs   # column -> interval of the inputs that vary in time
        self.push = np.zeros(len(columns))   # per variable, the largest rate time-varying
        # inputs add to it
        try:
            A, b = affine_flow(H, mode_id, columns, values)
        except ModelError:   # a polynomial flow: linearised step by step
            self.lin = Linearisation(polynomial_flow(H, mode_id, columns, values), columns)
            A, b = self.lin.at(np.zeros(len(columns)))
            flows = [H.expand(f).free_symbols for f in H.mode(mode_id).flow.values()]
            if inputs and any(columns[j] in f for f in flows for j in inputs):
                raise ModelError(f"mode '{mode_id}': a flow that is not affine, with an "
                                 "input that varies in time, is not covered "
                                 "(--constant-inputs holds inputs constant)") from None
        if inputs and self.lin is None:
            A, b, self.push = _inputs_apart(A, b, inputs)
        self._set(A, b)
        # what the inputs add over one step, per variable: |e_i| <= step (push_i + (exp(|A|
        # step) - 1) max push) for e = the integral of exp(A (step - s)) B w(s) ds
        self.input_step = self.step * (self.push + (self.growth - 1.0) * self.push.max())
        values = dict(values)
        self.invariant = _bounds(H, H.mode(mode_id).invariant, columns, values)
        self.invariant[clock] = (0.0, math.inf)   # the global time is never negative
        self.edges, self.strict = [], []   # strict: the guards with strict inequalities
        self.choices: dict[str, list] = {}   # edge -> what its reset chooses (chosen())
        self.stay = self.invariant.copy()   # where a run still in the mode may be
        for e in H.out_edges(mode_id):
            guard = H.expand(e.guard)
            if not may and _one_bound(guard.xreplace(values), columns):
                # a run in the mode has this guard false: it lies in the closure of the
                # complement (x <= c fires: the runs that stay have x >= c)
                self.stay = _cut(self.stay, _bounds(H, sp.Not(guard), columns, values)) \
                    if self.stay is not None else None
            test = RegionTest(Region(None, guard), columns, values)
            self.strict.append(RegionTest(Region(None, strict(guard)), columns, values))
            reset = compile_affine(columns, [H.expand(e.reset[x]).xreplace(values)
                                             if x in e.reset else x for x in columns])
            self.edges.append((e, test, _bounds(H, guard, columns, values), reset))
            self.choices[e.id] = _choice_bounds(H, e, columns, values)
        # where edges are tested: an input that varies in time may take any value of its
        # range at the instant of a jump, whatever the invariant and the other guards say
        # of it at other instants (the simulator tests guards before the invariant)
        self.invariant_jump = _without(self.invariant, inputs)
        self.stay_jump = _without(self.stay, inputs)

    def _set(self, A: np.ndarray, b: np.ndarray) -> None:
        """The step matrices of the flow ``A x + b`` (the clock's rate put in)."""
        self.raw = (A.copy(), b.copy())
        A[self.clock, :] = 0.0
        b[self.clock] = 0.0 if self.terminal else 1.0
        self.A, self.b = A, b
        n, K, step = len(b), TAYLOR_ORDER, self.step
        self.norm_A, self.norm_b = float(np.abs(A).sum(axis=1).max()), float(np.abs(b).max())
        self.phi, self.v = _taylor(A, b, step, K)
        self.phi_mid, self.v_mid = _taylor(A, b, 0.5 * step, K)
        self.growth = _exp(self.norm_A * step)
        self.fact = step ** (K + 1) / math.factorial(K + 1)
        # entry-wise error of phi and v, times n for a row sum (the infinity norm)
        self.matrix_error = 8 * (K + n) * n * ULP * self.growth

    def linearised_remainder(self, Z: Zonotope, step_box) -> float | None:
        """For a polynomial flow: linearise at ``Z``'s centre and return the step's whole
        remainder (Taylor's and the input's, :mod:`.linearised`), None when no a-priori
        box is found; for an affine flow, Taylor's remainder."""
        rho = self.remainder(float(Z.magnitude().max()))
        if self.lin is None:
            return rho
        c = Z.c.copy()
        self._set(*self.lin.at(c))
        rho = self.remainder(float(Z.magnitude().max()))
        A, b = self.raw
        reach = self.step * _exp(self.norm_A * self.step)
        found = a_priori(lambda extra: step_box(self, Z, rho + extra), Z,
                         lambda B: reach * self.lin.input_bound(A, b, B))
        return None if found is None else rho + found[0]

    def error(self, Z: Zonotope) -> float:
        """The floating-point error of the step matrices applied to ``Z``: that of ``phi``
        times the set's size, that of ``v`` times the step and ``|b|``."""
        return self.matrix_error * (float(Z.magnitude().max()) + self.step * self.norm_b)

    def free_inputs(self, Z: Zonotope) -> Zonotope:
        """``Z`` with each input that varies in time back at its whole range: a cut by a
        guard, an invariant or the stay region holds at one instant only."""
        if not self.inputs:
            return Z
        c, G, rad = Z.c.copy(), Z.G.copy(), Z.rad.copy()
        for j, (lo, hi) in self.inputs.items():
            c[j], G[j, :], rad[j] = 0.5 * (lo + hi), 0.0, 0.5 * (hi - lo) + ULP * (
                abs(lo) + abs(hi))
        return Zonotope(c, G, rad)

    def remainder(self, size: float) -> float:
        """The Taylor remainder's bound over a step from a set of infinity norm ``size``."""
        X = self.growth * (size + self.step * self.norm_b)
        K = TAYLOR_ORDER
        return self.fact * (self.norm_A ** (K + 1) * X + self.norm_A ** K * self.norm_b)


def _inputs_apart(A: np.ndarray, b: np.ndarray, inputs: Mapping[int, tuple[float, float]]
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The flow ``A x + b`` with the columns of time-varying inputs taken out: their
    middle values go into ``b``, and the largest rate their deviations can add to each
    variable, ``sum_j |A_ij| r_j`` (``r`` the half-widths, rounding included), is returned
    per variable.

    >>> A, b, push = _inputs_apart(np.array([[-1.0, 2.0], [0.0, 0.0]]), np.zeros(2),
    ...                            {1: (0.5, 1.5)})
    >>> A.tolist(), b.tolist(), push.round(12).tolist()
    ([[-1.0, 0.0], [0.0, 0.0]], [2.0, 0.0], [1.0, 0.0])
    """
    cols = list(inputs)
    mid = np.array([0.5 * (lo + hi) for lo, hi in inputs.values()])
    rad = np.array([0.5 * (hi - lo) for lo, hi in inputs.values()])
    B = A[:, cols].copy()
    A, b = A.copy(), b + B @ mid
    A[:, cols] = 0.0
    slack = 8 * ULP * (np.abs(B) @ (np.abs(mid) + rad) + np.abs(b))
    return A, b, np.abs(B) @ rad + np.where(np.abs(B).sum(axis=1) > 0, slack, 0.0)


def _exp(x: float) -> float:
    """``exp(x)``, infinite where it overflows (an enclosure that is no longer finite)."""
    return math.exp(x) if x < 709.0 else math.inf


def _taylor(A: np.ndarray, b: np.ndarray, s: float, K: int) -> tuple[np.ndarray, np.ndarray]:
    """``sum_k (A s)**k / k!`` and ``sum_(k>=1) s**k A**(k-1) b / k!``."""
    n = len(b)
    phi, term = np.eye(n), np.eye(n)
    v, vterm = np.zeros(n), b * s
    for k in range(1, K + 1):
        term = term @ A * (s / k)
        phi = phi + term
        v = v + vterm
        vterm = A @ vterm * (s / (k + 1))
    return phi, v


def _one_bound(guard, columns) -> bool:
    """A guard that is one inequality on one state variable (its complement is a bound)."""
    return isinstance(guard, (sp.LessThan, sp.StrictLessThan, sp.GreaterThan,
                              sp.StrictGreaterThan)) \
        and len(guard.free_symbols & set(columns)) == 1 \
        and len(guard.free_symbols - set(columns)) == 0


def _bounds(H, condition, columns, values) -> np.ndarray:
    box = region_box(Region(None, H.expand(condition)), columns, values)
    return np.array([box[x] for x in columns], dtype=float)


def _without(bounds: np.ndarray | None, inputs: Mapping | None) -> np.ndarray | None:
    """``bounds`` with the rows of ``inputs`` (column -> range) unbounded."""
    if bounds is None or not inputs:
        return bounds
    out = bounds.copy()
    out[list(inputs)] = (-math.inf, math.inf)
    return out


def _cut(box: np.ndarray, bounds: np.ndarray) -> np.ndarray | None:
    out = np.stack([np.maximum(box[:, 0], bounds[:, 0]), np.minimum(box[:, 1], bounds[:, 1])],
                   axis=1)
    return out if (out[:, 0] <= out[:, 1]).all() else None


def _step_box(m: _Mode, Z: Zonotope, rho: float) -> np.ndarray:
    """The box of every state over one step from ``Z`` (see the module docstring)."""
    mid = Z.map(m.phi_mid, m.v_mid, m.error(Z) + rho).box()
    slope = _slope(m, Z, rho, m.step)
    spread = 0.5 * m.step * slope * (1 + 8 * ULP)
    return np.stack([np.nextafter(mid[:, 0] - spread, -np.inf),
                     np.nextafter(mid[:, 1] + spread, np.inf)], axis=1)


def _slope(m: _Mode, Z: Zonotope, rho: float, length: float) -> np.ndarray:
    """Per coordinate, the largest rate of a run from ``Z`` over ``length``: the Taylor
    terms' ``sum_k s**(k-1)/(k-1)! |d_k|`` and the remainder's own slope."""
    d = Z.map(m.A, m.b)
    slope = d.magnitude()
    scale = 1.0
    for k in range(2, TAYLOR_ORDER + 1):
        d = d.map(m.A)
        scale *= length / (k - 1)
        slope = slope + scale * d.magnitude()
    return slope + rho * (TAYLOR_ORDER + 1) / length


def linear_flowpipe(H: HybridAutomaton, start: Start, *, horizon: float,
                    max_jumps: int = 400, steps: int = DEFAULT_STEPS,
                    order: int = DEFAULT_ORDER, max_visits: int = MAX_VISITS,
                    semantics: str = "urgent") -> tuple[Flowpipe, LinearRuns]:
    """The flowpipe of the runs of ``H`` (every mode reached with an affine flow) from
    ``start`` up to ``horizon``, in steps of ``horizon / steps``. With ``semantics="may"``
    (SpaceEx's reading) an edge may fire whenever its guard holds and a run may stay while
    the invariant holds: no guard cuts the boxes and no guard ends a visit; those runs
    include the urgent ones, so a proof for them holds for the urgent reading too.

    Raises
    ------
    ModelError
        A mode reached whose flow is not affine.
    """
    names = [v.name for v in H.variables]
    free = [n for n in start.parameters]
    clock_symbol = sp.Dummy("global_time")
    columns = list(H.state_symbols) + [clock_symbol] + [H.parameter(n).symbol for n in free]
    clock = len(names)
    may = semantics == "may"
    values = {p.symbol: sp.Float(p.value) for p in H.parameters if p.name not in free}
    step = horizon / steps
    inputs = {columns.index(H.parameter(n).symbol): tuple(start.parameters[n])
              for n in start.varying}
    modes: dict[str, _Mode] = {}
    box = np.array([start.state[n] for n in names] + [(0.0, 0.0)]
                   + [start.parameters[n] for n in free], dtype=float)
    waiting = [(start.mode, box, ())]
    seen: dict[str, list[np.ndarray]] = {}
    segments: list[Segment] = []
    runs = LinearRuns()
    while waiting:
        mode_id, box, edges = waiting.pop(0)
        if any((old[:, 0] <= box[:, 0]).all() and (box[:, 1] <= old[:, 1]).all()
               for old in seen.get(mode_id, [])):
            continue
        seen.setdefault(mode_id, []).append(box)
        runs.visits += 1
        if runs.visits > max_visits or runs.steps > MAX_STEPS:
            runs.complete = False
            runs.reasons.append(f"more than {max_visits} mode visits" if runs.visits >
                                max_visits else f"more than {MAX_STEPS} time steps")
            break
        if mode_id not in modes:
            modes[mode_id] = _Mode(H, mode_id, columns, values, step, clock, may, inputs)
        m = modes[mode_id]
        runs.linearised = runs.linearised or m.lin is not None
        with np.errstate(invalid="ignore", over="ignore"):   # overflow is tested for
            seg, jumps, end = _visit(m, box, edges, horizon, order, clock, len(names))
        runs.account(segments, seg, end, mode_id)
        for e, jump in jumps:
            if len(edges) + 1 > max_jumps:
                runs.complete = False
                runs.reasons.append(f"more than {max_jumps} transitions (--max-jumps)")
                continue
            target = _reset(modes, H, e, jump, m, columns, values, step, clock)
            if target is None:
                runs.complete = False
                runs.reasons.append(f"edge '{e.id}': the reset's enclosure is not finite")
            else:
                waiting.append((e.target, target, edges + (e.id,)))
    return Flowpipe(tuple(names), tuple(segments)), runs


def _visit(m: _Mode, box, edges, horizon, order, clock, n):
    """Follow one visit: its segment, the jump set of each edge, how it ended (``overflow``:
    an enclosure that is no longer finite, which leaves the flowpipe incomplete)."""
    times, boxes, end = [], [], "terminal"
    jumps: dict[str, tuple] = {}

    def add(e, bounds, piece) -> None:
        if piece is None:
            return
        cut = _cut(piece, bounds)
        if cut is not None:   # a jump after the horizon is not followed
            cut[clock, 1] = min(cut[clock, 1], horizon)
            cut = cut if cut[clock, 0] <= cut[clock, 1] else None
        if cut is not None:
            old = jumps.get(e.id)
            jumps[e.id] = (e, cut if old is None else np.stack(
                [np.minimum(old[1][:, 0], cut[:, 0]), np.maximum(old[1][:, 1], cut[:, 1])],
                axis=1))
    if m.terminal:
        if box[clock, 0] <= horizon:
            times.append((box[clock, 0], min(box[clock, 1], horizon)))
            boxes.append(box)
    else:
        end = "horizon"
        # the entry instant: runs that enter inside a guard leave at once, even outside the
        # invariant (the simulator fires the guard before it tests the invariant)
        if box[clock, 0] <= horizon:
            times.append((box[clock, 0], min(box[clock, 1], horizon)))
            boxes.append(box)
        for e, test, bounds, _ in m.edges:
            if test.on_box("", box) is not False:
                add(e, bounds, box)
        inside = _cut(box, m.invariant)
        if inside is None:
            end = "invariant"
        Z = m.free_inputs(Zonotope.from_box(inside if inside is not None else box))
        for _ in range(int(math.ceil(horizon / m.step)) + 2 if inside is not None else 0):
            start_box = Z.box()
            if not np.isfinite(start_box).all():
                end = "overflow"
                break
            if start_box[clock, 0] >= horizon:
                break
            if not m.may and any(test.on_box("", start_box) is True for test in m.strict):
                end = "guard"   # every run has left (a guard holds just after each state)
                break
            if m.stay is None:
                end = "guard"
                break
            cut = _cut(start_box, m.stay)
            if cut is None:
                end = "guard"
                break
            if (cut != start_box).any():   # runs that left are not followed further
                Z = m.free_inputs(Zonotope.from_box(cut))
            rho = m.linearised_remainder(Z, _step_box)
            if rho is None:
                end = "overflow"
                break
            # the states over the step: Taylor's remainder and what inputs add to it
            piece = _step_box(m, Z, rho + float(m.input_step.max()))
            if not (np.isfinite(piece).all() and math.isfinite(rho)):
                end = "overflow"
                break
            jumping = _cut(piece, m.invariant_jump)   # = the next cut without inputs
            piece = _cut(piece, m.invariant)
            if piece is None:
                end = "invariant"
                break
            for e, test, bounds, _ in m.edges:
                if jumping is not None and test.on_box("", jumping) is not False:
                    add(e, bounds, _cut(jumping, m.stay_jump))
            piece = _cut(piece, m.stay)
            if piece is None:
                end = "guard"
                break
            times.append((piece[clock, 0], min(piece[clock, 1], horizon)))
            boxes.append(piece)
            Z = Z.map(m.phi, m.v, m.error(Z) + rho)
            Z = m.free_inputs(Z.plus_box(m.input_step).reduce(order, boxed=True)) \
                if m.inputs else Z.reduce(order)
    if not boxes:
        return None, list(jumps.values()), end
    b = np.array(boxes)
    t = np.array(times)
    seg = Segment(m.id, edges, end, (0.0, float(t[-1, 1] - t[0, 0])), t, b[:, :n, :])
    return seg, list(jumps.values()), end


def _choice_bounds(H: HybridAutomaton, edge, columns, values) -> list:
    """``[(column, low, high)]`` of the variables ``edge``'s reset chooses
    (``Edge.choose``), each bound compiled over the columns (None: unbounded)."""
    def bound(b):
        return None if b is None else \
            compile_affine(columns, [H.expand(b).xreplace(dict(values))])
    return [(columns.index(x), bound(lo), bound(hi)) for x, (lo, hi) in edge.choose.items()]


def chosen(choices: list, args) -> list[tuple[int, float, float]]:
    """``[(column, low, high)]``: an enclosure of the values a nondeterministic reset may
    choose from a set whose affine forms are ``args`` (an infinite side where unbounded).

    >>> x = sp.Symbol("x")
    >>> c = [(0, compile_affine([x], [sp.Integer(1)]), None)]
    >>> k, lo, hi = chosen(c, [Affine.symbol(0.0, 1.0, 0, 1)])[0]
    >>> k, lo < 1 < lo + 1e-9, hi
    (0, True, inf)
    """
    out = []
    for k, low, high in choices:
        lo = -math.inf if low is None else interval_of(low(*args)[0])[0]
        hi = math.inf if high is None else interval_of(high(*args)[0])[1]
        out.append((k, lo, hi))
    return out


def _reset(modes, H, edge, box, m: _Mode, columns, values, step, clock):
    """The box after ``edge``'s reset from ``box`` (the target's visit tests its guards
    at the entry instant before it cuts the box to its invariant); None when it is not
    finite."""
    k = len(columns)
    args = [Affine.symbol(0.5 * (lo + hi), 0.5 * (hi - lo), i, k) for i, (lo, hi) in
            enumerate(box)]
    reset = next(r for e, _, _, r in m.edges if e.id == edge.id)
    out = np.array([v.interval() if isinstance(v, Affine) else (float(v), float(v))
                    for v in reset(*args)])
    for i, lo, hi in chosen(m.choices[edge.id], args):
        out[i] = (lo, hi)
    for j, (lo, hi) in (m.inputs or {}).items():   # a guard's cut held only at the jump
        out[j] = (lo, hi)
    out[clock] = box[clock]
    if edge.target not in modes:
        modes[edge.target] = _Mode(H, edge.target, columns, values, step, clock, m.may,
                                   m.inputs)
    return out if np.isfinite(out).all() else None
