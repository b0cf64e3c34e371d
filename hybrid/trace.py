"""The result of a simulation: modes, events, dense output, status and metrics.

A :class:`Trace` is what :func:`hybrid.simulation.simulate` returns for either engine. Its
:meth:`Trace.to_json` has the keys of the command-line contract (``parameters``,
``status``, ``t_end``, ``modes``, ``events`` with ``t``, ``edge``, ``source``,
``target``, ``impulse``, ``pre``, ``post``, and ``metrics``) plus ``model``, ``engine``,
``message``, ``numeric_modes``, ``initial``, ``initial_mode``, ``final`` and
``final_mode`` (and ``policy`` and ``choices`` for a model with may-transitions). The same trace always gives byte-identical :meth:`Trace.dumps` output.

Example
-------
>>> ev = Event(t=1.5, edge="bounce", source="fall", target="fall",
...            pre={"h": 0.0, "v": -3.0}, post={"h": 0.0, "v": 2.4}, impulse=5.4)
>>> ev.to_json()["post"]
{'h': 0.0, 'v': 2.4}
"""
from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np

__all__ = ["Event", "Segment", "Trace", "STATUSES", "json_value"]

STATUSES = ("terminal", "t_end", "zeno", "max_events", "blocked", "nondeterministic", "error")
"""Every status a run can end with."""


def json_value(value: Any) -> Any:
    """A JSON-safe copy: numpy scalars to Python, non-finite floats to ``None``.

    Example
    -------
    >>> json_value({"a": float("nan"), "b": (1, 2.5)})
    {'a': None, 'b': [1, 2.5]}
    """
    kind = type(value)
    if kind is float:
        return value if math.isfinite(value) else None
    if kind is str or kind is int or value is None:
        return value
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {str(k): json_value(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_value(v) for v in value]
    return value


def _state_json(state: Mapping[str, float]) -> dict[str, float | None]:
    return {k: (v if math.isfinite(v) else None) for k, v in state.items()}


@dataclass(frozen=True)
class Event:
    """One discrete transition: at time ``t`` edge ``edge`` took ``pre`` to ``post``."""

    t: float
    edge: str
    source: str
    target: str
    pre: dict[str, float]
    post: dict[str, float]
    impulse: float | None = None

    def to_json(self) -> dict[str, Any]:
        """The event with the contract's keys."""
        return {"t": json_value(self.t), "edge": self.edge, "source": self.source,
                "target": self.target, "impulse": json_value(self.impulse),
                "pre": _state_json(self.pre), "post": _state_json(self.post)}


class Segment(NamedTuple):
    """A piece of continuous evolution in one mode, from ``t0`` to ``t1`` (immutable).

    ``evaluate(t)`` maps an array of times in ``[t0, t1]`` to the states, shape
    ``(len(t), n_variables)``. ``method`` is ``"exact"`` or ``"numeric"``.
    """

    mode: str
    t0: float
    t1: float
    method: str
    evaluate: Callable[[np.ndarray], np.ndarray]

    def extent(self, k: int) -> tuple[float, float]:
        """The smallest and largest value of variable ``k`` (by index) on the segment:
        exact for a closed-form piece (its value at the ends and at the real roots of its
        derivative), from 200 samples otherwise.

        >>> from hybrid import load_model, simulate
        >>> seg = simulate(load_model("bouncing_ball"), t_end=3.0).segments[0]
        >>> low, high = seg.extent(0)      # the height falls from h0 to the floor
        >>> round(low, 12), high
        (0.0, 10.0)
        """
        variable = getattr(self.evaluate, "variable", None)
        if variable is None:
            _, states = self.sample(200)
            return float(states[:, k].min()), float(states[:, k].max())
        from .roots import derivative, polyval, real_roots
        c = variable(k)
        if not c:
            return 0.0, 0.0
        span = self.t1 - self.t0
        if len(c) == 3:  # a quadratic: its derivative's root as real_roots finds it
            slope = 2 * c[2]
            r = -c[1] / slope if slope != 0.0 else math.nan
            taus = [0.0, span, r] if 0.0 < r <= span else [0.0, span]
        elif len(c) > 3:
            taus = [0.0, span, *real_roots(derivative(c), 0.0, span)]
        else:
            taus = [0.0, span]
        values = [polyval(c, tau) for tau in taus]
        return min(values), max(values)

    def sample(self, points: int = 50, variables: Sequence[int] | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """``points`` equally spaced times (end points included) and the states there;
        with ``variables`` (indices) only those columns, in that order (a closed-form
        piece then evaluates only those).

        >>> from hybrid import load_model, simulate
        >>> seg = simulate(load_model("bouncing_ball"), t_end=3.0).segments[0]
        >>> t, v = seg.sample(3, variables=[1])
        >>> v.shape, float(v[0, 0])
        ((3, 1), 0.0)
        """
        t = np.linspace(self.t0, self.t1, max(2, points))
        variable = getattr(self.evaluate, "variable", None)
        if variables is not None and variable is not None:
            tau = t - self.evaluate.t0
            out = np.empty((len(t), len(variables)))
            for col, k in enumerate(variables):
                acc = np.zeros_like(tau)
                for c in reversed(variable(k)):  # Horner, as numpy.polyval
                    acc = acc * tau + c
                out[:, col] = acc
            return t, out
        states = np.asarray(self.evaluate(t), dtype=float).reshape(len(t), -1)
        return t, states if variables is None else states[:, list(variables)]


@dataclass(frozen=True)
class Trace:
    """A simulated run (see the module docstring for the JSON form).

    Attributes
    ----------
    model, engine : str
        Model name, engine name.
    parameters : dict
        Every parameter's value in the run.
    status : str
        One of :data:`STATUSES`; ``message`` says why in words.
    t_end : float
        When the run ended; for ``zeno`` the estimated accumulation time.
    modes : tuple of str
        Modes entered, in order; consecutive repeats (self-loops) are not repeated.
    events : tuple of Event
    segments : tuple of Segment
        Dense output, one segment per stretch of flow.
    variables, units : tuple of str
    labels : dict
        Mode id -> display label, for the modes entered.
    initial, final : dict
        State at the start and at ``t_end`` (for ``zeno``: at the last event).
    initial_mode, final_mode : str
    numeric_modes : tuple of str
        Modes whose flow was integrated numerically.
    metrics : dict
        ``name -> value`` of the model's metrics (a number, a string or ``None``).
    metric_errors : dict
        ``name -> message`` for metrics that raised (their value is ``None``).
    policy : str
        When the model has may-transitions: the policy that chose their instants
        (:mod:`hybrid.policies`); empty otherwise.
    choices : int
        Events at which only may-transitions were enabled (the run could have waited).
    inputs : tuple of (t, name, level)
        Where an input signal changed level (:mod:`hybrid.signals`); empty otherwise.
    """

    model: str
    engine: str
    parameters: dict[str, float]
    status: str
    message: str
    t_end: float
    modes: tuple[str, ...]
    events: tuple[Event, ...]
    segments: tuple[Segment, ...] = field(repr=False)
    variables: tuple[str, ...]
    units: tuple[str, ...]
    labels: dict[str, str]
    initial: dict[str, float]
    initial_mode: str
    final: dict[str, float]
    final_mode: str
    numeric_modes: tuple[str, ...] = ()
    metrics: dict[str, Any] = field(default_factory=dict)
    metric_errors: dict[str, str] = field(default_factory=dict)
    policy: str = ""
    choices: int = 0
    inputs: tuple[tuple[float, str, float], ...] = ()

    # -- dense output ---------------------------------------------------------------------
    def sample(self, points_per_segment: int = 50) -> tuple[np.ndarray, np.ndarray]:
        """Times and states sampled along every segment, in order.

        Returns ``t`` of shape ``(n,)`` and ``y`` of shape ``(n, n_variables)``; at an
        event the time appears twice (pre- and post-state) so that jumps plot as jumps.
        """
        ts, ys = [], []
        for seg in self.segments:
            t, y = seg.sample(points_per_segment)
            ts.append(t)
            ys.append(y)
        if not ts:
            return np.zeros(0), np.zeros((0, len(self.variables)))
        return np.concatenate(ts), np.concatenate(ys)

    @cached_property
    def t(self) -> np.ndarray:
        """Sampled times (:meth:`sample` with its default density)."""
        return self.sample()[0]

    @cached_property
    def y(self) -> np.ndarray:
        """Sampled states, shape ``(len(t), n_variables)``."""
        return self.sample()[1]

    def variable(self, name: str) -> np.ndarray:
        """The samples of one variable (same times as :attr:`t`)."""
        return self.y[:, self.variables.index(name)]

    # -- JSON --------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        """The trace as JSON-ready data (DESIGN.md keys first)."""
        return {
            "model": self.model, "engine": self.engine,
            "parameters": json_value(self.parameters), "status": self.status,
            "message": self.message, "t_end": json_value(self.t_end),
            "modes": list(self.modes), "events": [e.to_json() for e in self.events],
            "metrics": json_value(self.metrics),
            "numeric_modes": list(self.numeric_modes),
            "initial_mode": self.initial_mode, "initial": json_value(self.initial),
            "final_mode": self.final_mode, "final": json_value(self.final),
            **({"metric_errors": dict(self.metric_errors)} if self.metric_errors else {}),
            **({"policy": self.policy, "choices": self.choices} if self.policy else {}),
            **({"inputs": [{"t": json_value(t), "input": name, "level": json_value(v)}
                           for t, name, v in self.inputs]} if self.inputs else {}),
        }

    def dumps(self, **options: Any) -> str:
        """Deterministic JSON text of :meth:`to_json` (``options`` go to ``json.dumps``)."""
        options.setdefault("separators", (",", ":"))
        return json.dumps(self.to_json(), ensure_ascii=False, allow_nan=False, **options)
