"""The numeric engine: ``scipy.integrate.solve_ivp`` with terminal, directional events.

Each atom function of the mode is a terminal event of ``solve_ivp`` whose direction is
the crossing that can enable a guard or leave the invariant. At a located root the
decision of :func:`hybrid.engines.base.decide` is taken; when nothing fires, integration
restarts from the root. Events at the entry instant are decided by the just-after rule,
not by the solver: an event function that is at zero on entry reports the sign it has
just after entry at the initial instant (so the solver sees no crossing there), and a
function that is identically zero along the flow is not an event. ``solve_ivp`` locates
roots with ``brentq`` on the dense output to a few ulps of time; with the default
``rtol = atol = 1e-12`` of DOP853 event times agree with the exact engine far below
1e-9 s on the built-in models (polynomial flows are integrated exactly).

Example
-------
>>> from hybrid.registry import load_model
>>> from hybrid.compiled import compile_automaton
>>> from hybrid.engines.base import Tolerances
>>> C = compile_automaton(load_model("bouncing_ball"))
>>> out = NumericEngine(C, Tolerances()).segment(C.modes[0], 0.0, (10.0, 0.0), C.defaults, 100.0)
>>> out.kind, round(out.t, 12)
('event', 1.427843122927)
"""
from __future__ import annotations

import math
from collections.abc import Sequence

from ..compiled import CompiledMode
from ..trace import Segment
from .base import DomainError, Engine, Outcome, classify, decide

__all__ = ["NumericEngine"]

_MAX_RESTARTS = 10_000
_MAX_STALLS = 20
_TINY = 1e-300
_EPS = 2.220446049250313e-16
_NOISE = 64 * _EPS


class _Values:
    """Memoised values: solve_ivp calls every event function with the same (t, y)."""

    def __init__(self, fn, p: Sequence[float]):
        self.fn, self.p = fn, p
        self.t = self.y = self.v = None

    def __call__(self, t, y):
        if t != self.t or y is not self.y:
            try:
                v = self.fn(y, self.p)
            except (ArithmeticError, ValueError) as exc:
                raise DomainError("a guard or invariant function", t, y, exc) from None
            self.t, self.y, self.v = t, y, v
        return self.v


def _event(values: _Values, j: int, direction: int, t_start: float, start_sign: int,
           window: float):
    """Event function of value ``j``; within ``window`` of the start it keeps the sign the
    value has just after the start (rounding noise around zero is not a crossing)."""
    if start_sign:
        t_mask = t_start + window

        def g(t, y):
            if t <= t_mask:
                return start_sign * max(abs(values(t, y)[j]), _TINY)
            return values(t, y)[j]
    else:
        def g(t, y):
            return values(t, y)[j]
    g.terminal = True
    g.direction = direction
    return g


def _start(d0: float, d1: float, d2: float, s0: float, s1: float, tol) -> tuple[int, float]:
    """Just-after sign of a value at zero on entry, and how long rounding noise may last.

    ``d0, d1, d2``: the value and its first two Lie derivatives; ``s0, s1``: term scales.
    Returns ``(0, 0)`` when the value is not at zero.
    """
    if abs(d0) > tol.zero_rtol * s0 + tol.time_tol * abs(d1):
        return 0, 0.0
    if abs(d1) > tol.zero_rtol * s1 + tol.time_tol * abs(d2):
        sign = 1 if d1 > 0 else -1
    else:
        sign = (d2 > 0) - (d2 < 0)
    noise = _NOISE * s0
    escape = [noise / abs(d1)] if d1 else []
    if d2:
        escape.append(math.sqrt(2.0 * noise / abs(d2)))
    return sign, max(tol.time_tol, min(escape, default=0.0))


class NumericEngine(Engine):
    """Numeric integration of every mode."""

    name = "numeric"

    def segment(self, mode: CompiledMode, t0: float, x0: tuple[float, ...],
                p: Sequence[float], t_stop: float) -> Outcome:
        at_entry = self.entry(mode, t0, x0, p, "numeric")
        if at_entry is not None:
            return at_entry
        tol = self.tol
        flow = mode.flow

        def fun(t, y):
            try:
                return flow(y, p)
            except (ArithmeticError, ValueError) as exc:
                raise DomainError(f"the flow of mode '{mode.id}'", t, y, exc) from None

        pieces: list[Segment] = []
        t, x = t0, x0
        stalls = 0
        for _ in range(_MAX_RESTARTS):
            if t >= t_stop:
                return Outcome("horizon", t, x, "numeric", (), tuple(pieces))
            events, index, signs = self._events(mode, t, x, p)
            from scipy.integrate import (
                solve_ivp,  # here: a run of closed forms never needs scipy
            )
            sol = solve_ivp(fun, (t, t_stop), x, method=tol.ode_method, rtol=tol.ode_rtol,
                            atol=tol.ode_atol, events=events or None, dense_output=True)
            if sol.status < 0:
                return Outcome("error", t, x, "numeric", (), tuple(pieces),
                               f"solve_ivp failed in mode '{mode.id}': {sol.message}")
            t_new = float(sol.t[-1])
            x_new = tuple(float(v) for v in sol.y[:, -1])
            if sol.status == 0:
                pieces.append(Segment(mode.id, t, t_new, "numeric", _Dense(sol.sol)))
                return Outcome("horizon", t_new, x_new, "numeric", (), tuple(pieces))
            fired = [index[k] for k, te in enumerate(sol.t_events)
                     if len(te) and abs(te[-1] - t_new) <= tol.time_tol]
            t_new, x_new, roots = self._located(mode, sol, events, index, signs, t, t_new,
                                                x_new, p, fired)
            pieces.append(Segment(mode.id, t, t_new, "numeric", _Dense(sol.sol)))
            enabled, inv_ok = decide(mode, x_new, p, tol, roots)
            if enabled:
                return Outcome("event", t_new, x_new, "numeric", enabled, tuple(pieces))
            if not inv_ok:
                return Outcome("blocked", t_new, x_new, "numeric", (), tuple(pieces),
                               f"the flow leaves the invariant of mode '{mode.id}' and "
                               "no guard is enabled")
            stalls = stalls + 1 if t_new - t <= tol.time_tol else 0
            if stalls > _MAX_STALLS:
                return Outcome("error", t_new, x_new, "numeric", (), tuple(pieces),
                               f"mode '{mode.id}': event location makes no progress at "
                               f"t={t_new:.12g}")
            t, x = t_new, x_new
        return Outcome("error", t, x, "numeric", (), tuple(pieces),
                       f"mode '{mode.id}': more than {_MAX_RESTARTS} event restarts")

    def _located(self, mode, sol, events, index, signs, t, t_new, x_new, p, fired):
        """The candidate instant of a stop, its state and the functions at a root there.

        The solver stopped at ``t_new`` at the roots (``fired``) of atom functions or of
        their slopes (extrema). No slope has a root in ``(t, t_new)``, so every atom
        function is monotone there: one whose sign at ``t_new`` differs from its sign
        after ``t`` without a located root was stepped over (two crossings inside one
        step); its root is located by ``brentq`` on the dense output and the earliest
        such root becomes the candidate. An extremum where the function is at zero is a
        touch.
        """
        roots = {j for j in fired if j >= 0}
        zero, sign = classify(mode, x_new, p, self.tol, roots)
        missed = []
        for j, start in enumerate(signs):
            if j not in roots and not zero[j] and start and sign[j] != start:
                g = events[index.index(j)]
                from scipy.optimize import brentq
                root = brentq(lambda s: g(s, sol.sol(s)), t, t_new, xtol=4 * _EPS,
                              rtol=4 * _EPS)
                missed.append((root, j))
        if missed:
            root, _ = min(missed)
            if root < t_new - self.tol.time_tol:
                group = {k for r, k in missed if r - root <= self.tol.time_tol}
                return root, tuple(float(v) for v in sol.sol(root)), group
            roots.update(k for _, k in missed)
        roots.update(-j - 1 for j in fired if j < 0 and zero[-j - 1])
        return t_new, x_new, roots

    def _events(self, mode: CompiledMode, t: float, x, p) -> tuple[list, list[int], list[int]]:
        """Event functions from ``(t, x)``, what each stands for, and the start signs.

        ``index[k]`` is ``j`` for the root of atom function ``f_j`` and ``-j - 1`` for the
        root of its slope ``L f_j`` (an extremum); ``signs[j]`` is the sign ``f_j`` has
        just after ``t`` (0 when it is identically zero along the flow).
        """
        if not mode.functions:
            return [], [], []
        tol = self.tol
        jets, width, nd = mode.jets(x, p), mode.jet_width, mode.jet_order + 2
        values, slopes = _Values(mode.values, p), _Values(mode.slopes, p)
        events, index, signs = [], [], []
        for j in range(len(mode.functions)):
            d, sc = jets[j * width:j * width + nd], jets[j * width + nd:(j + 1) * width]
            sign, window = _start(d[0], d[1], d[2], sc[0], sc[1], tol)
            signs.append(sign if window else (1 if d[0] > 0 else -1))
            if sign == 0 and window:
                continue  # identically zero along the flow: never crosses
            events.append(_event(values, j, mode.directions[j], t, sign, window))
            index.append(j)
            if len(d) < 4:
                continue
            sign, window = _start(d[1], d[2], d[3], sc[1], sc[2], tol)
            if sign == 0 and window:
                continue  # the slope stays at zero: f is linear along the flow
            events.append(_event(slopes, j, 0, t, sign, window))
            index.append(-j - 1)
        return events, index, signs


class _Dense:
    """Dense output of a numeric segment: states as rows."""

    def __init__(self, sol):
        self.sol = sol

    def __call__(self, t):
        return self.sol(t).T
