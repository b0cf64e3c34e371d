"""What validated runs establish: the runs of each box, and what they prove together.

Example
-------
>>> b = BoxRun({"w": (0.6, 0.7)}, ((("to_tank2",), "horizon"),))
>>> r = ValidatedRuns("water_tank", {"w": (0.6, 0.7)}, (b,), ("to_tank1", "to_tank2"))
>>> r.complete, r.never_fired
(True, ('to_tank1',))
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["BoxRun", "ValidatedRuns", "CellProgress"]


@dataclass(frozen=True)
class BoxRun:
    """The runs of one box: ``box`` maps each free parameter to ``(low, high)``.

    ``runs`` lists ``(edges, status)`` pairs: the transitions taken (self-loops included)
    and how the run ended: ``terminal``, ``horizon`` (t_end with no event) or
    ``nondeterministic`` (two edges of one rank certainly enabled together). One run
    unless ``branched`` (events that could not be separated on the box were both
    followed). ``decided`` is False when the box could not be followed to the end and
    could not be split further; ``reason`` says where.
    """

    box: Mapping[str, tuple[float, float]]
    runs: tuple[tuple[tuple[str, ...], str], ...]
    decided: bool = True
    branched: bool = False
    reason: str = ""
    visits: tuple = field(default=(), compare=False, repr=False)
    """With recording (flowpipes), the :class:`verify.validated.records.Visit` of every
    stretch of flow of the box's runs."""

    def to_dict(self) -> dict[str, Any]:
        return {"box": {k: list(v) for k, v in self.box.items()},
                "runs": [{"edges": list(e), "status": st} for e, st in self.runs],
                "decided": self.decided, "branched": self.branched, "reason": self.reason}


@dataclass(frozen=True)
class CellProgress:
    """How a proof cell by cell went: ``total`` cells, ``resumed`` read back from the
    ``journal`` (its path, or None), ``seconds`` of work in all the cells."""

    cells: int
    total: int
    resumed: int
    journal: str | None
    seconds: float

    def settings(self) -> dict[str, Any]:
        """The keys a result's settings show."""
        return {"cells": self.cells, "cells_total": self.total,
                "cells_resumed": self.resumed, "journal": self.journal,
                "cell_seconds": round(self.seconds, 1)}


@dataclass(frozen=True)
class ValidatedRuns:
    """What :func:`verify.validated.validated_runs` established.

    ``complete`` is True when every box was decided; then ``never_fired`` lists the edges
    proved unreachable from the initial set (for runs up to ``t_end``). ``cells`` tells
    how a proof cell by cell went (None without cells); ``options`` are the
    :class:`verify.validated.ProofOptions` it ran with.
    """

    model: str
    free: Mapping[str, tuple[float, float]]
    boxes: tuple[BoxRun, ...]
    edge_ids: tuple[str, ...]
    settings: Mapping[str, Any] = field(default_factory=dict)
    cells: CellProgress | None = None
    options: Any = None

    @property
    def undecided(self) -> tuple[BoxRun, ...]:
        return tuple(b for b in self.boxes if not b.decided)

    @property
    def complete(self) -> bool:
        return not self.undecided

    @property
    def fired(self) -> frozenset[str]:
        """Edges taken in some run of a decided box."""
        return frozenset(e for b in self.boxes for edges, _ in b.runs for e in edges)

    @property
    def stop_at(self) -> tuple[str, ...]:
        """The modes the runs stopped at (sorted; empty for a proof to the end)."""
        return tuple(sorted(self.options.stop_at)) if self.options is not None else ()

    @property
    def never_fired(self) -> tuple[str, ...]:
        """Edges proved unreachable (empty unless ``complete``); with ``stop_at`` in the
        settings, unreachable before a run first enters one of those modes."""
        if not self.complete:
            return ()
        fired = self.fired
        return tuple(e for e in self.edge_ids if e not in fired)

    @property
    def sequences(self) -> dict[tuple[str, ...], int]:
        """Distinct edge sequences (self-loops included) and how many boxes took each."""
        out: dict[tuple[str, ...], int] = {}
        for b in self.boxes:
            for edges, _ in b.runs:
                out[edges] = out.get(edges, 0) + 1
        return out

    def volume(self, decided: bool = True) -> float:
        """Share of the initial box covered by decided (or undecided) boxes."""
        total = 1.0
        for lo, hi in self.free.values():
            total *= (hi - lo) or 1.0
        part = 0.0
        for b in self.boxes:
            if b.decided == decided:
                v = 1.0
                for n, (lo, hi) in b.box.items():
                    v *= (hi - lo) if self.free[n][1] > self.free[n][0] else 1.0
                part += v
        return part / total

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "free": {k: list(v) for k, v in self.free.items()},
                "complete": self.complete, "boxes": len(self.boxes),
                "branched": sum(1 for b in self.boxes if b.branched),
                "undecided_share": self.volume(decided=False),
                "undecided": [b.to_dict() for b in self.undecided[:50]],
                "fired": sorted(self.fired), "never_fired": list(self.never_fired),
                "sequences": len(self.sequences), "settings": dict(self.settings)}
