"""``simulate()``: run a hybrid automaton from its initial state with either engine.

The driver loop owns the discrete part, the engines (:mod:`hybrid.engines`) only the
continuous part: in the current mode the engine returns the first instant at which edges
are enabled; the driver picks the edge by priority (:func:`hybrid.semantics.resolve_priority`),
applies its reset (every right-hand side at the pre-state, simultaneously), records the
event and its impulse, and enters the target mode. A run ends

* ``terminal`` on entering a terminal mode;
* ``t_end`` at the horizon; ``max_events`` after that many events;
* ``zeno`` when events accumulate (:mod:`hybrid.engines.zeno`); ``t_end`` is then the
  estimated accumulation time;
* ``blocked`` when the flow leaves an inequality invariant with no edge enabled (but
  ``t_end`` when what ends is a time horizon ``t <= Tmax`` on a global clock,
  :mod:`hybrid.horizons`);
* ``nondeterministic`` when several edges are enabled at once and no priority separates
  them (the message names the edges and the state);
* ``error`` on a numerical failure (the message says which).

May-transitions (edges with ``urgent=False``) are taken at the instant the ``policy``
chooses (:mod:`hybrid.policies`: ``urgent``, ``latest``, ``random:SEED``); the trace
names the policy and counts the choices.

Example
-------
>>> from hybrid.registry import load_model
>>> tr = simulate(load_model("bouncing_ball"), parameters={"h0": 4.905})
>>> tr.status, round(tr.events[0].t, 12), round(tr.events[0].post["v"], 12)
('zeno', 1.0, 7.848)
"""
from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .automaton import HybridAutomaton
from .compiled import CompiledAutomaton, compile_automaton
from .engines import Tolerances, accumulation_time, get_engine
from .engines.base import DomainError, domain_reason
from .errors import HybridError, ModelError, OptionError
from .options import check_integer, check_number
from .policies import MayChooser, chosen_value, parse_policy
from .semantics import resolve_priority
from .signals import InputSignal
from .trace import Event, Trace, json_value

__all__ = ["simulate", "Tolerances", "parameter_vector", "check_run_options"]

log = logging.getLogger(__name__)

_DEFAULT_TOLERANCES = Tolerances()
_NUMERICAL_FAILURES = (ArithmeticError, ValueError, np.linalg.LinAlgError)


def parameter_vector(C: CompiledAutomaton, H: HybridAutomaton,
                     overrides: Mapping[str, Any] | None) -> tuple:
    """The parameter values in declaration order, ``overrides`` applied.

    Raises
    ------
    ModelError
        For an unknown parameter name (naming the known ones) or a non-numeric value.
    """
    if not overrides:
        return C.defaults
    p = list(C.defaults)
    for name, value in overrides.items():
        i = C.param_index.get(name)
        if i is None:
            H.parameter(name)  # raises, naming the known parameters
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise ModelError(f"parameter {name!r}: value must be a number, got {value!r}")
        p[i] = value
    return tuple(p)


def _initial(C: CompiledAutomaton, H: HybridAutomaton, p, initial, mode):
    x = list(C.initial_state(p))
    for name, value in (initial or {}).items():
        if name not in C.variables:
            H.variable(name)  # raises, naming the known variables
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) \
                or not math.isfinite(value):
            raise ModelError(f"initial value of {name!r} must be a finite number, "
                             f"got {value!r}")
        x[C.variables.index(name)] = float(value)
    mode_id = H.initial_mode if mode is None else mode
    if mode_id not in C.mode_index:
        H.mode(mode_id)  # raises, naming the known modes
    return tuple(x), C.mode_index[mode_id]


def check_run_options(*, t_end: Any, engine: Any, max_events: Any = 1) -> None:
    """Raise ``OptionError`` for a bad horizon, event budget (at least 1) or engine name."""
    get_engine(engine)
    check_number("t_end", t_end)
    check_integer("max_events", max_events, minimum=1)


def _state_text(C: CompiledAutomaton, x) -> str:
    return ", ".join(f"{n}={v:.12g}" for n, v in zip(C.variables, x))


def simulate(H: HybridAutomaton, *, parameters: Mapping[str, Any] | None = None,
             t_end: float = 100.0, engine: str = "exact", max_events: int = 10_000,
             initial: Mapping[str, float] | None = None, mode: str | None = None,
             tolerances: Tolerances | None = None, policy: str = "urgent",
             signals: Sequence[InputSignal] = ()) -> Trace:
    """Simulate ``H`` and return its :class:`hybrid.trace.Trace`.

    Parameters
    ----------
    H : HybridAutomaton
    parameters : mapping, optional
        Parameter values overriding the defaults (``{"Fs": 150}``).
    t_end : float
        Horizon (model time units).
    engine : {"exact", "numeric"}
        See :mod:`hybrid.engines`.
    max_events : int
        Stop with status ``max_events`` after this many events.
    initial : mapping, optional
        Initial values overriding the model's, by variable name.
    mode : str, optional
        Initial mode overriding the model's.
    tolerances : Tolerances, optional
        Numerical options (:class:`hybrid.engines.base.Tolerances`).
    policy : {"urgent", "latest", "random:SEED"}
        When may-transitions are taken (:mod:`hybrid.policies`).
    signals : sequence of InputSignal
        Inputs whose level changes along the run (:mod:`hybrid.signals`); the trace's
        ``inputs`` lists the switches, its ``parameters`` the levels at t = 0.

    Returns
    -------
    Trace

    Raises
    ------
    ModelError
        Unknown parameter, variable or mode name (the message names the known ones).
    OptionError
        Unknown engine or policy, negative horizon or event budget.

    Example
    -------
    >>> from hybrid.registry import load_model
    >>> tr = simulate(load_model("water_tank"), engine="numeric")
    >>> tr.status, round(tr.t_end, 9), tr.modes[:3]
    ('zeno', 8.0, ('fill1', 'fill2', 'fill1'))
    """
    check_run_options(t_end=t_end, max_events=max_events, engine=engine)
    chosen = parse_policy(policy)
    tol = tolerances if tolerances is not None else _DEFAULT_TOLERANCES
    engine_cls = get_engine(engine)
    C = compile_automaton(H, jet_order=tol.jet_order)
    p = parameter_vector(C, H, _first_levels(H, signals, parameters))
    x0, m0 = _initial(C, H, p, initial, mode)
    run = _Run(C, engine_cls(C, tol), tol, p, float(t_end), max_events)
    run.signals = [[C.param_index[s.name], s, 0] for s in signals]
    if H.may_edges or H.chosen_resets:
        run.policy, run.may = str(chosen), MayChooser(C, run.eng, chosen)
    run.loop(m0, x0)
    return _trace(H, C, run, engine, p, x0, m0)


def _first_levels(H: HybridAutomaton, signals: Sequence[InputSignal],
                  parameters: Mapping[str, Any] | None) -> Mapping[str, Any] | None:
    """``parameters`` with each signal's input at its first level (refusing a signal on
    a parameter that is not an input, or on an input also given a value)."""
    if not signals:
        return parameters
    out = dict(parameters or {})
    for s in signals:
        if not H.parameter(s.name).is_input:
            raise OptionError(f"{s.name!r} is a parameter, not an input: a signal drives an "
                              "input")
        if s.name in out:
            raise OptionError(f"input {s.name}: given both a value and a signal")
        out[s.name] = s.level(0)
    return out


class _Run:
    """The state of one run of the driver loop."""

    def __init__(self, C, eng, tol, p, t_end, max_events):
        self.C, self.eng, self.tol, self.p = C, eng, tol, p
        self.t_end, self.max_events = t_end, max_events
        self.events: list[tuple] = []
        self.times: list[float] = []
        self.edge_ids: list[str] = []
        self.modes: list[str] = []
        self.segments: list = []
        self.numeric: dict[str, None] = {}
        self.status, self.message = "", ""
        self.t, self.x, self.mode = 0.0, (), None
        self.policy, self.may, self.choices = "", None, 0
        self.signals: list[list] = []   # [parameter index, InputSignal, level index]
        self.switches: list[tuple[float, str, float]] = []

    def stop(self, status: str, message: str) -> None:
        self.status, self.message = status, message

    def begin(self, m: int, x: tuple) -> None:
        """Start in mode ``m`` at state ``x``, time 0."""
        self.t, self.x, self.mode = 0.0, x, m
        self.modes.append(self.C.mode_ids[m])

    def loop(self, m: int, x: tuple) -> None:
        self.begin(m, x)
        while not self.status:
            mode = self.next_mode()
            if mode is not None:
                self.step(mode)

    def next_mode(self):
        """The compiled mode to advance in, or ``None`` when the run stops here."""
        mode = self.C.modes[self.mode]
        if mode.terminal:
            self.stop("terminal", f"entered terminal mode '{mode.id}'")
        elif len(self.events) >= self.max_events:
            self.stop("max_events", f"stopped after {self.max_events} events")
        else:
            return mode
        return None

    def next_switch(self) -> float:
        """When an input signal changes level next (infinity without signals)."""
        return min((s.switch_time(k + 1) for _, s, k in self.signals), default=math.inf)

    def switch(self) -> None:
        """Give each signal due at ``self.t`` its next level."""
        p = list(self.p)
        for entry in self.signals:
            i, s, k = entry
            if s.switch_time(k + 1) <= self.t:
                entry[2] = k + 1
                p[i] = s.level(k + 1)
                self.switches.append((self.t, s.name, p[i]))
        self.p = tuple(p)

    def step(self, mode) -> None:
        stop = min(self.t_end, self.next_switch())
        try:
            if self.may is not None and self.may.applies(mode):
                out = self.may.segment(mode, self.t, self.x, self.p, stop)
            else:
                out = self.eng.segment(mode, self.t, self.x, self.p, stop)
        except HybridError:
            raise
        except DomainError as exc:
            self.stop("error", f"mode '{mode.id}' at t={exc.t:.12g}: {exc.what} has "
                               f"{domain_reason(exc.cause)} at {_state_text(self.C, exc.x)}")
            self.t, self.x = exc.t, exc.x
            return
        except _NUMERICAL_FAILURES as exc:
            self.stop("error", f"mode '{mode.id}' at t={self.t:.12g}: the model's functions "
                               f"give {domain_reason(exc)} at {_state_text(self.C, self.x)}")
            return
        self.apply(mode, out)

    def apply(self, mode, out, fired: tuple | None = None) -> None:
        """Take the engine's outcome of a segment in ``mode``: record it and fire, stop
        or go on. ``fired`` is ``(post, impulse)`` of the one enabled edge when the
        caller has computed them already (the batch driver)."""
        self.segments.extend(out.segments)
        if out.method == "numeric":
            self.numeric[mode.id] = None
        self.t, self.x = out.t, out.x
        if out.kind == "horizon" and self.t < self.t_end:   # an input signal switches
            self.switch()
        elif out.kind == "horizon":
            self.stop("t_end", f"reached t_end = {self.t_end:g}")
        elif out.kind == "blocked":
            self.stop("blocked", f"{out.message} at t={out.t:.12g} "
                                 f"({_state_text(self.C, out.x)})")
        elif out.kind == "error":
            self.stop("error", out.message)
        elif out.kind != "pause":  # pause: a policy's chosen instant passed, go on
            self.fire(mode, out, fired)

    def fire(self, mode, out, fired: tuple | None = None) -> None:
        C = self.C
        if self.policy and not any(C.edges[i].urgent for i in out.enabled):
            self.choices += 1
        best = (C.edges[out.enabled[0]],) if len(out.enabled) == 1 else \
            resolve_priority([C.edges[i] for i in out.enabled])
        if len(best) > 1 and self.may is not None and not any(e.urgent for e in best):
            best = (self.may.pick(best),)  # may-transitions: a choice, not a defect
        if len(best) > 1:
            names = ", ".join(f"'{e.id}'" for e in best)
            self.stop("nondeterministic",
                      f"edges {names} of mode '{mode.id}' are enabled together at "
                      f"t={out.t:.12g} and no priority separates them "
                      f"({_state_text(C, out.x)})")
            return
        edge = best[0]
        pre = out.x
        if fired is not None and len(out.enabled) == 1:
            post, impulse = fired
        else:
            try:
                post = tuple(map(float, edge.reset(pre, self.p))) if edge.reset else pre
                impulse = float(edge.impulse(pre, self.p)[0]) if edge.impulse else None
            except _NUMERICAL_FAILURES as exc:
                self.stop("error", f"edge '{edge.id}' at t={out.t:.12g}: the reset or "
                                   f"impulse gives {domain_reason(exc)} at "
                                   f"{_state_text(C, pre)}")
                return
        if edge.choose:
            picked = self.chosen(edge, pre, post)
            if picked is None:
                bounds = "; ".join(f"{self.C.variables[k]} in [{lo}, {hi}]"
                                   for k, lo, hi in edge.choose)
                self.stop("error", f"edge '{edge.id}' at t={out.t:.12g}: its reset chooses "
                                   f"{bounds}, an empty interval at "
                                   f"{_state_text(C, pre)}: the jump has no successor")
                return
            post = picked
        if not all(map(math.isfinite, post)):
            self.stop("error", f"edge '{edge.id}' at t={out.t:.12g}: the reset gives a "
                               f"non-finite state ({_state_text(C, post)})")
            return
        self.events.append((out.t, edge, pre, post, impulse))
        self.times.append(out.t)
        self.edge_ids.append(edge.id)
        self.x, self.mode = post, edge.target
        target = C.mode_ids[edge.target]
        if target != self.modes[-1]:
            self.modes.append(target)
        self.check_zeno()

    def chosen(self, edge, pre: tuple, post: tuple) -> tuple:
        """``post`` with the values of ``edge``'s nondeterministic reset picked."""
        values = dict(zip(self.C.params, self.p))
        values.update(zip(self.C.state, pre))   # bounds may use the state before the jump
        rng = self.may.rng if self.may is not None else None
        out = list(post)
        for k, low, high in edge.choose:
            lo, hi = (float(b.xreplace(values)) if b is not None else default
                      for b, default in ((low, -math.inf), (high, math.inf)))
            if not lo <= hi:
                return None
            out[k] = chosen_value(lo, hi, pre[k], rng)
            self.choices += 1
        return tuple(out)

    def check_zeno(self) -> None:
        tol = self.tol
        t_z = accumulation_time(self.times, self.edge_ids, cycles=tol.zeno_cycles,
                                ratio_tol=tol.zeno_ratio_tol, time_tol=tol.time_tol)
        if t_z is not None:
            self.stop("zeno", f"events accumulate (Zeno) at t~{t_z:.12g}; last event "
                              f"'{self.edge_ids[-1]}' at t={self.t:.12g}")
            self.t_zeno = t_z


def _horizon(H: HybridAutomaton, C: CompiledAutomaton, run: _Run, p) -> None:
    """A blocked run that stopped at a time horizon of its invariant, after time passed,
    ends at ``t_end``."""
    from .horizons import horizon_reached
    if run.t <= 0.0:
        return
    mode = C.mode_ids[run.mode]
    hit = horizon_reached(H, mode, dict(zip(C.variables, run.x)), dict(zip(C.param_names, p)))
    if hit is not None:
        run.stop("t_end", f"reached the time horizon {hit[0]} <= {hit[1]:g} of the invariant "
                          f"of mode '{mode}'")


def _trace(H, C: CompiledAutomaton, run: _Run, engine: str, p, x0, m0) -> Trace:
    if run.status == "blocked":
        _horizon(H, C, run, p)
    names = C.variables
    events = tuple(Event(t, e.id, C.mode_ids[e.source], C.mode_ids[e.target],
                         dict(zip(names, pre)), dict(zip(names, post)), imp)
                   for t, e, pre, post, imp in run.events)
    t_end = getattr(run, "t_zeno", run.t)
    trace = Trace(
        model=H.name, engine=engine, parameters=dict(zip(C.param_names, p)),
        status=run.status, message=run.message, t_end=t_end, modes=tuple(run.modes),
        events=events, segments=tuple(run.segments), variables=names, units=C.units,
        labels={m: C.labels[m] for m in run.modes}, initial=dict(zip(names, x0)),
        initial_mode=C.mode_ids[m0], final=dict(zip(names, run.x)),
        final_mode=C.mode_ids[run.mode], numeric_modes=tuple(run.numeric),
        policy=run.policy, choices=run.choices, inputs=tuple(run.switches))
    metrics, errors = _metrics(H, trace)
    object.__setattr__(trace, "metrics", metrics)
    object.__setattr__(trace, "metric_errors", errors)
    return trace


def _metrics(H: HybridAutomaton, trace: Trace) -> tuple[dict, dict]:
    values, errors = {}, {}
    for name, fn in H.metrics.items():
        try:
            value = json_value(fn(trace))
        except Exception as exc:  # noqa: BLE001 - a model's metric must not kill a sweep
            log.warning("metric %r of model %r raised %s: %s", name, H.name,
                        type(exc).__name__, exc)
            values[name], errors[name] = None, f"{type(exc).__name__}: {exc}"
            continue
        if value is not None and not isinstance(value, (bool, int, float, str)):
            raise ModelError(f"metric {name!r} of model '{H.name}' returned "
                             f"{type(value).__name__}; expected a number, a string or None")
        values[name] = value
    return values, errors
