"""The options of validated runs, as one frozen record, and the limits of the method.

:class:`ProofOptions` is what a proof depends on; :func:`verify.validated.validated_runs`
takes it (or its fields as keywords), the cells' journal pins it, the cross-check and the
command line build it. The limits below are the method's own (not options): how far a
piece may shrink, how long a trigger may be waited for, how many branches one box may
follow.

Example
-------
>>> options = ProofOptions(t_end=4.0, stop_at=("fill2",))
>>> options.stop_at, options.key()["t_end"]
(frozenset({'fill2'}), 4.0)
"""
from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from hybrid.errors import OptionError
from hybrid.options import check_integer, check_number

__all__ = ["ProofOptions", "CellOptions", "DEFAULT_MAX_BOXES", "DEFAULT_MAX_EVENTS", "DEFAULT_BRANCH_WIDTH",
           "DEFAULT_PATIENCE", "DEFAULT_MIN_WIDTH", "MAX_BRANCHES", "SHRINKS", "GROWTHS",
           "TOUCH_BISECTIONS", "ROOT_BISECTIONS", "ROOT_WIDENINGS", "ROOT_TIGHTENINGS",
           "MAX_ASSIGNMENTS", "GUARD_CACHE"]

DEFAULT_MAX_BOXES = 4000
"""Most boxes run before giving up on the rest."""
DEFAULT_MAX_EVENTS = 400
"""Most transitions of one box run."""
DEFAULT_BRANCH_WIDTH = 0.02
"""Boxes this narrow (relative to the initial set) branch instead of splitting."""
DEFAULT_PATIENCE = 10
"""Splits in a row without progress before a box is left undecided."""
DEFAULT_MIN_WIDTH = 1e-9
"""Boxes are not split below this fraction of the initial widths."""

MAX_BRANCHES = 256
"""Most runs (branches, leaves and waiting ones) one box may follow."""
SHRINKS = 40
"""Halvings of a piece while looking for the instant a guard may start to hold."""
GROWTHS = 64
"""Doublings of a piece while waiting for every trigger to cross."""
TOUCH_BISECTIONS = 30
"""Halvings that narrow the window of a crossing known only by its bounds."""
ROOT_BISECTIONS = 200
"""Bisections of a crossing time at the centre of the box (to a few ulps)."""
ROOT_WIDENINGS = 80
"""Doublings of a crossing time's error bound until both of its ends are verified."""
ROOT_TIGHTENINGS = 12
"""Bisections of a verified error bound towards the last one that failed (flowpipes)."""
MAX_ASSIGNMENTS = 6
"""Most undecided choices (functions' signs, equalities) an instant may branch over."""
GUARD_CACHE = 100_000
"""Most atom-truth patterns whose guards a mode remembers."""


@dataclass(frozen=True)
class ProofOptions:
    """What the validated runs of a box depend on.

    Attributes
    ----------
    t_end : float
        Horizon of every run.
    max_boxes : int
        Most box runs; boxes left over are undecided (per cell with cells).
    max_events : int
        Most transitions of one run.
    min_width : float
        Boxes are not split below this fraction of the initial widths.
    branch_width : float
        A box no wider than this fraction of the initial widths (in every parameter)
        follows both of two events it cannot separate instead of being split.
    patience : int
        Splits in a row that do not get a box's runs further before it is left undecided.
    stop_at : frozenset of str
        Modes where runs stop (status ``stopped``), as if terminal.
    """

    t_end: float = 100.0
    max_boxes: int = DEFAULT_MAX_BOXES
    max_events: int = DEFAULT_MAX_EVENTS
    min_width: float = DEFAULT_MIN_WIDTH
    branch_width: float = DEFAULT_BRANCH_WIDTH
    patience: int = DEFAULT_PATIENCE
    stop_at: frozenset = field(default_factory=frozenset)

    def __post_init__(self):
        object.__setattr__(self, "stop_at", frozenset(_names(self.stop_at)))
        for name in ("max_boxes", "max_events"):
            check_integer(name, getattr(self, name), minimum=1)
        check_integer("patience", self.patience)
        for name in ("t_end", "min_width", "branch_width"):
            check_number(name, getattr(self, name))

    def key(self) -> dict[str, Any]:
        """What a box's runs depend on (``max_boxes`` only bounds how many there are):
        the part of the options a journal's key records."""
        return {"t_end": float(self.t_end), "max_events": self.max_events,
                "min_width": self.min_width, "branch_width": self.branch_width,
                "patience": self.patience, "stop_at": self.stop_at}

    def settings(self) -> dict[str, Any]:
        """The options as the JSON of a result shows them."""
        return {"t_end": self.t_end, "max_boxes": self.max_boxes,
                "max_events": self.max_events, "min_width": self.min_width,
                "branch_width": self.branch_width, "patience": self.patience,
                "stop_at": sorted(self.stop_at)}


@dataclass(frozen=True)
class CellOptions:
    """A proof cell by cell (:mod:`verify.validated.cells`): ``cells`` pieces along each
    free parameter (None: the default count), one line per finished cell in ``journal``,
    ``resume`` to read back what it holds, ``force`` to overwrite it."""

    cells: int | None = None
    journal: str | os.PathLike | None = None
    resume: bool = False
    force: bool = False


def _names(stop_at) -> Iterable[str]:
    if isinstance(stop_at, str):
        raise OptionError(f"stop_at must be a collection of mode ids, got the string "
                          f"{stop_at!r}")
    return stop_at
