"""Validated runs over boxes of free parameters: which edges *can* fire from the initial set.

The automaton is deterministic once its parameters are fixed, so the runs from an initial
set widened by free parameters (``Fs`` in [100, 300] N, any tooth position) form a family
indexed by a box. :func:`validated_runs` follows that family with affine arithmetic
(:mod:`verify.affine`), one box at a time (:mod:`verify.validated.runner`), splitting what
cannot be decided and branching what is narrow (:mod:`verify.validated.explore`), in one
process, on worker processes, or cell by cell with a journal
(:mod:`verify.validated.cells`). When every box reaches a terminal mode (or the horizon),
the edges that fired in some box are all the edges that can fire from the initial set:
**every other edge is proved unreachable**, with no bound on the number of transitions.

Example
-------
>>> from hybrid.registry import load_model
>>> r = validated_runs(load_model("water_tank"), free={"w": (0.6, 0.7)}, t_end=4.0,
...                    max_boxes=50)
>>> r.options.max_boxes, len(r.boxes), r.complete
(50, 1, True)
>>> sorted(r.fired), r.never_fired   # tank 1 lasts beyond t = 4 for every w
(['to_tank2'], ('to_tank1',))
"""
from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from concurrent.futures import Executor

from hybrid.automaton import HybridAutomaton
from hybrid.errors import OptionError

from .explore import explore_all
from .options import ProofOptions
from .results import ValidatedRuns

__all__ = ["validated_runs"]


def validated_runs(H: HybridAutomaton, *, free: Mapping[str, tuple[float, float]],
                   options: ProofOptions | None = None, workers: int | None = None,
                   progress=None, cells: int | None = None,
                   journal: str | os.PathLike | None = None, resume: bool = False,
                   force: bool = False, executor: Executor | None = None,
                   record: int = 0, **option_values) -> ValidatedRuns:
    """Run ``H`` over the box ``free`` (name -> (low, high)) with validated enclosures.

    Parameters
    ----------
    H : HybridAutomaton
        Every mode reached must have a polynomial closed form.
    free : mapping
        The free parameters and their intervals (the initial set's widening).
    options : ProofOptions, optional
        What the runs depend on: ``t_end``, ``max_boxes``, ``max_events``, ``min_width``,
        ``branch_width``, ``patience``, ``stop_at`` (see :class:`ProofOptions`); its
        fields may also be given as keywords (``t_end=4.0``).
    workers : int, optional
        Processes: the initial box is cut into ``4 * workers`` pieces run in a process
        pool (each with ``max_boxes`` shared out). One process by default.
    progress : callable or bool, optional
        Called with ``(boxes run, boxes waiting)`` after each box (after each piece with
        workers; ``(cells done, cells left)`` with cells, where True or None on a terminal
        shows a progress bar).
    cells, journal, resume, force, executor :
        Cut the box into ``cells`` pieces along each free parameter, each explored with
        ``max_boxes`` boxes of its own, one line per finished cell in the JSONL
        ``journal`` (an existing one refused unless ``resume``, which reads its decided
        cells back, or ``force``), on ``executor`` (:class:`CellOptions`,
        :mod:`verify.validated.cells`).
    record : int
        When positive, each decided box keeps its runs' stretches of flow in ``record``
        time pieces (``BoxRun.visits``: :mod:`verify.reachsets`' flowpipes); no cells.

    Returns
    -------
    ValidatedRuns

    Raises
    ------
    OptionError, ModelError
        An empty or inverted interval, bad counts; unknown parameter or mode names.
    """
    options = _options(options, option_values)
    bounds = _bounds(H, free)
    for mode_id in options.stop_at:
        H.mode(mode_id)
    settings = options.settings()
    if cells is not None or journal is not None or resume or force:
        if record:
            raise OptionError("validated runs cell by cell do not record visits")
        return _by_cells(H, bounds, cells, options, settings, journal=journal,
                         resume=resume, force=force, workers=workers, executor=executor,
                         progress=progress)
    done, count = explore_all(H, bounds, options, workers, progress, record)
    done.sort(key=lambda b: tuple(b.box[n] for n in bounds))
    settings["boxes_run"] = count
    return ValidatedRuns(H.name, bounds, tuple(done), tuple(e.id for e in H.edges), settings,
                         None, options)


def _by_cells(H: HybridAutomaton, bounds: dict, cells: int | None, options: ProofOptions,
              settings: dict, **how) -> ValidatedRuns:
    """The runs cell by cell (:func:`verify.validated.cells.run_cells`)."""
    from .cells import DEFAULT_CELLS, run_cells   # journals and pools: only when asked
    done, count, progress_of_cells = run_cells(
        H, bounds, DEFAULT_CELLS if cells is None else cells, options, **how)
    settings.update(progress_of_cells.settings(), boxes_run=count)
    return ValidatedRuns(H.name, bounds, tuple(done), tuple(e.id for e in H.edges),
                         settings, progress_of_cells, options)


def _options(options: ProofOptions | None, values: Mapping) -> ProofOptions:
    if options is None:
        return ProofOptions(**values)
    if values:
        return dataclasses.replace(options, **values)
    return options


def _bounds(H: HybridAutomaton, free: Mapping[str, tuple[float, float]]) -> dict:
    H.refuse_chosen_resets("validated runs")
    names = list(free)
    if not names:
        raise OptionError("validated runs need at least one free parameter")
    for n in names:
        H.parameter(n)
        lo, hi = free[n]
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise OptionError(f"free parameter '{n}': bad interval [{lo}, {hi}]")
    return {n: (float(free[n][0]), float(free[n][1])) for n in names}
