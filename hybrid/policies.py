"""When a run takes a may-transition: the simulator's policies.

An urgent edge fires at the first instant its guard holds. A *may*-transition (an edge
with ``urgent=False``, SpaceEx's default) may be taken at any instant its guard holds;
the run must leave its mode by some edge before the mode's invariant ends. One run has to
pick an instant; the *policy* says which:

``urgent`` (the default)
    at the first instant the guard holds, as if the edge were urgent;
``latest``
    as late as the mode allows: the run stays while the invariant holds and takes a
    may-transition enabled where the flow leaves the invariant (urgent edges still fire
    as soon as they hold). A guard whose window closes before the invariant ends is
    passed by: if no edge is enabled where the invariant ends, the run is ``blocked``.
``random:SEED``
    where a may-transition becomes enabled, an instant drawn uniformly between then and
    the latest instant of the mode (as ``latest`` finds it); the edge is taken there if
    its guard still holds, else the run goes on. The draws come from ``SEED`` alone, so
    a run is reproducible.

Of several may-transitions enabled together and tied in priority, the run takes the
first declared (``random``: one drawn); tied urgent edges stop the run as
``nondeterministic``, as they do without may-transitions.

The trace counts the *choices*: events at which only may-transitions were enabled (the
run could have waited), and values picked for nondeterministic resets (``Edge.choose``):
``random`` draws them uniformly from their interval, the other policies take its middle
(one bound finite: that bound; none: the value before the jump).

Example
-------
>>> parse_policy("random:7")
Policy(name='random', seed=7)
>>> parse_policy("latest").name
'latest'
"""
from __future__ import annotations

import dataclasses
import math
import random
from collections.abc import Sequence
from typing import NamedTuple

from .compiled import CompiledAutomaton, CompiledMode
from .engines.base import Engine, Outcome, decide
from .errors import OptionError

__all__ = ["Policy", "parse_policy", "POLICY_NAMES", "MayChooser", "chosen_value"]

POLICY_NAMES = ("urgent", "latest", "random:SEED")
"""The policies, as written on the command line."""


class Policy(NamedTuple):
    """A policy's name (``urgent``, ``latest`` or ``random``) and its seed."""

    name: str
    seed: int | None = None

    def __str__(self) -> str:
        return self.name if self.seed is None else f"{self.name}:{self.seed}"


def parse_policy(text: str | Policy) -> Policy:
    """The policy ``text`` names (``urgent``, ``latest``, ``random:SEED``).

    Raises
    ------
    OptionError
        For any other text (one line naming the choices).
    """
    if isinstance(text, Policy):
        return text
    name, _, seed = str(text).partition(":")
    if name in ("urgent", "latest") and not seed:
        return Policy(name)
    if name == "random" and seed.strip().lstrip("-").isdigit():
        return Policy("random", int(seed))
    raise OptionError(f"--policy {text}: expected one of {', '.join(POLICY_NAMES)} "
                      "(SEED an integer)")


def chosen_value(low: float, high: float, before: float, rng: random.Random | None) -> float:
    """The value a run gives a nondeterministic reset over ``[low, high]``.

    >>> chosen_value(0.0, 1.0, 5.0, None), chosen_value(-math.inf, 2.0, 5.0, None)
    (0.5, 2.0)
    """
    if math.isfinite(low) and math.isfinite(high):
        return rng.uniform(low, high) if rng is not None else low + (high - low) / 2
    if math.isfinite(low) or math.isfinite(high):
        return low if math.isfinite(low) else high
    return before


class MayChooser:
    """Takes the may-transitions of one run under a :class:`Policy`.

    ``segment`` replaces the engine's segment in a mode with may-transitions: it returns
    the outcome the driver applies, whose ``enabled`` lists the edges to choose from, or
    kind ``"pause"`` when the run goes on in the same mode from the outcome's state.
    """

    def __init__(self, C: CompiledAutomaton, engine: Engine, policy: Policy):
        self.C, self.engine, self.policy = C, engine, policy
        self.rng = random.Random(policy.seed) if policy.name == "random" else None
        self._masked: dict[int, CompiledMode] = {}

    def applies(self, mode: CompiledMode) -> bool:
        """Whether the policy changes anything in ``mode`` (it has may-transitions)."""
        return self.policy.name != "urgent" and \
            any(not self.C.edges[e].urgent for e in mode.edges)

    def masked(self, mode: CompiledMode) -> CompiledMode:
        """``mode`` with its urgent edges only (the engine then passes may guards by)."""
        out = self._masked.get(mode.index)
        if out is None:
            keep = [k for k, e in enumerate(mode.edges) if self.C.edges[e].urgent]
            out = self._masked[mode.index] = dataclasses.replace(
                mode, edges=tuple(mode.edges[k] for k in keep),
                guards=tuple(mode.guards[k] for k in keep))
        return out

    def segment(self, mode: CompiledMode, t: float, x: tuple, p: Sequence[float],
                t_end: float) -> Outcome:
        """The outcome of the segment from ``(t, x)`` in ``mode`` under the policy."""
        if self.policy.name == "latest":
            return self._latest(mode, self.engine.segment(self.masked(mode), t, x, p, t_end),
                                p)
        return self._random(mode, t, x, p, t_end)

    def _may_enabled(self, mode: CompiledMode, x: tuple, p) -> tuple[int, ...]:
        enabled, _ = decide(mode, x, p, self.engine.tol)
        return tuple(e for e in enabled if not self.C.edges[e].urgent)

    def _latest(self, mode: CompiledMode, out: Outcome, p) -> Outcome:
        """A blocked outcome of the masked mode becomes an event of the may-transitions
        enabled there, if any."""
        if out.kind != "blocked":
            return out
        may = self._may_enabled(mode, out.x, p)
        return out._replace(kind="event", enabled=may, message="") if may else out

    def _random(self, mode: CompiledMode, t: float, x: tuple, p, t_end: float) -> Outcome:
        first = self.engine.segment(mode, t, x, p, t_end)
        if first.kind != "event":
            return first
        urgent = tuple(e for e in first.enabled if self.C.edges[e].urgent)
        if urgent:
            return first._replace(enabled=urgent)
        masked = self.masked(mode)
        late = self.engine.segment(masked, first.t, first.x, p, t_end)
        u = self.rng.uniform(first.t, late.t)
        if u - first.t <= self.engine.tol.time_tol:
            return first
        mid = self.engine.segment(masked, first.t, first.x, p, u)
        segments = first.segments + mid.segments
        if mid.kind == "blocked":
            mid = self._latest(mode, mid, p)
        if mid.kind != "horizon" or mid.t >= t_end:
            return mid._replace(segments=segments)
        may = self._may_enabled(mode, mid.x, p)
        return mid._replace(kind="event" if may else "pause", enabled=may, segments=segments)

    def pick(self, tied: Sequence):
        """The may-transition taken of several enabled together and tied in priority:
        drawn under ``random``, else the first declared."""
        return self.rng.choice(list(tied)) if self.rng is not None else \
            min(tied, key=lambda e: e.index)
