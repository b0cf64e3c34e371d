"""The records of a box run: where a run is, what comes next, and why it cannot go on.

A run of a box is followed as a stack of :class:`Frame` (one per branch waiting); each
step finds the next :data:`Event` of the mode it is in. A run that cannot be followed
raises :class:`Undecided` (with the parameters the undecided functions depend on, to
choose the split); one that needs what the method does not support, :class:`Unsupported`.

Example
-------
>>> Undecided("two triggers cross in the same piece").split
True
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple, Union

import numpy as np

from ..affine import Affine

__all__ = ["Frame", "Checkpoint", "Visit", "Fire", "Nondeterministic", "Continue", "ContinueAt",
           "Advance", "Event", "Leaf", "Undecided", "Unsupported"]


class Frame(NamedTuple):
    """A run at the entry of a mode (or going on in it after a crossing).

    ``state`` is the affine enclosure of the state; ``facts`` the functions exactly zero;
    ``edges`` the transitions so far; ``window`` the lowest and highest time over the
    box; ``assumed`` the signs just after entry a branch assumes (None at a real entry);
    ``sides`` the known sides of functions (universe index, sign) carried from before.
    """

    state: list[Affine]
    mode: object
    facts: frozenset
    edges: tuple[str, ...]
    window: tuple[float, float]
    assumed: Mapping[int, int] | None
    sides: frozenset


class Checkpoint(NamedTuple):
    """A mode entry of a run that had not branched: the halves of a split box can resume
    there, their enclosures restricted (``box`` is the box the frame was computed on)."""

    box: list[tuple[float, float]]
    frame: Frame
    symbols: int
    visits: tuple = ()


class Visit(NamedTuple):
    """A recorded stretch of a mode visit, for flowpipes (``BoxRunner(record=pieces)``).

    ``mode`` is the mode's id, ``edges`` the transitions before it, ``end`` the edge that
    ends it (or ``"horizon"``, ``"terminal"``, ``"stopped"``, ``"continue"``), ``dwell``
    the enclosure of its duration. ``times[k]`` and ``boxes[k]`` (a ``(variables, 2)``
    array of lows and highs) enclose, for time piece ``k`` of the dwell, the global time
    and the state of every run of the box that is in the mode then; ``exit`` the box of the
    state where the stretch ends (None at the horizon and at an instant); ``forms`` the
    affine forms of the state (over the box's noise symbols) where a run stops at a
    ``stop_at`` mode, for a flowpipe that goes on from there, and ``facts`` the functions
    of the state (sympy expressions, the fixed parameters' values in) exactly zero there.
    """

    mode: str
    edges: tuple[str, ...]
    end: str
    dwell: tuple[float, float]
    times: np.ndarray
    boxes: np.ndarray
    exit: np.ndarray | None = None
    forms: tuple | None = None
    facts: tuple = ()


class Fire(NamedTuple):
    """``edge`` fires at the time ``tau`` (an affine form), from the state ``state``;
    ``trigger`` is the crossing function (None at an entry), ``order`` the sides the other
    branches' triggers are known to be on."""

    edge: object
    tau: Affine
    state: list
    trigger: int | None
    order: frozenset


class Nondeterministic(NamedTuple):
    """Edges of one rank certainly enabled together (named, comma-separated)."""

    edges: str


class Continue(NamedTuple):
    """No edge at the entry instant on one side: the visit goes on with ``signs`` (function
    -> sign just after entry) assumed."""

    signs: Mapping[int, int]


class ContinueAt(NamedTuple):
    """A crossing at ``tau`` that enables no edge: the visit goes on from there."""

    signs: Mapping[int, int]
    tau: Affine
    state: list
    trigger: int
    order: frozenset


class Advance(NamedTuple):
    """Nothing happens before ``t``: the scan goes on from there."""

    t: float


Event = Union[Fire, Nondeterministic, Continue, ContinueAt]


class Leaf(NamedTuple):
    """A finished run: the edges taken, its status, and a note (the edges of a tie)."""

    edges: tuple[str, ...]
    status: str
    note: str


class Undecided(Exception):
    """A box run that cannot be followed; ``split`` says whether halving the box may
    help, ``weights`` how much each free parameter the undecided functions depend on."""

    def __init__(self, reason: str, weights: np.ndarray | None = None, split: bool = True):
        super().__init__(reason)
        self.reason, self.weights, self.split = reason, weights, split

    def within(self, context: str, weights: np.ndarray | None) -> "Undecided":
        """The same failure, said where it happened (``context`` names the mode and the
        events; the reason follows in parentheses)."""
        return Undecided(f"{context} ({self.reason})", weights, self.split)


class Unsupported(Undecided):
    """A mode the method cannot follow at all (no polynomial closed form)."""

    def __init__(self, reason: str):
        super().__init__(reason, None, split=False)


def total(weights: Sequence[np.ndarray]) -> np.ndarray:
    """The sum of weight vectors (zeros of length 0 for none)."""
    return sum(weights) if weights else np.zeros(0)
