"""Validated runs over boxes of free parameters: which edges *can* fire from the initial set.

The automaton is deterministic once its parameters are fixed, so the runs from an initial
set widened by free parameters (``Fs`` in [100, 300] N, any tooth position) form a family
indexed by a box. :func:`validated_runs` follows that family with affine arithmetic
(:mod:`verify.affine`), one box at a time:

* the entry state is an affine enclosure over the box; along a mode's polynomial closed
  form every atom of every guard is a polynomial in the dwell time with affine
  coefficients (:mod:`.forms`, :mod:`.entry`);
* the dwell is scanned in pieces on which every guard is decided for *all* parameters of
  the box at once (three-valued logic and the rules of :mod:`hybrid.semantics`:
  inequality atoms just after the instant, equality atoms pointwise);
* the first piece on which a guard may hold must contain one *trigger* atom that crosses
  zero monotonically while every other atom is decided; the crossing time is enclosed by
  an affine function of the parameters (the implicit function, verified by the sign of
  the atom on both sides), the exit state is the closed form at that time, and the guard
  of each edge that may fire there is decided at the instant; priorities choose
  (:mod:`.crossings`, :mod:`.polynomials`);
* functions known to be exactly zero (*facts*, :mod:`.facts`) are evaluated as exact
  zeros, so that the state a restitution impact leaves behind is on its contact boundary
  with the flow leaving, as in the simulator.

A box whose run cannot be decided (two guards crossing in the same piece, a tangential
touch, a remainder that grows too wide) is split in two along the parameter that matters
most and both halves are run again, up to ``max_boxes``; they resume from the last mode
entry at which the state did not depend on the split parameter yet (the synchronizer's
tooth position enters at Σ13), so nothing before it is recomputed. A box narrow enough
*branches* instead: over both orders of two crossings, over every assignment of the atoms
undecided at an instant (one sign per function; an assignment that enables nothing
continues the visit with those signs assumed), over a parabola that may touch zero at its
vertex (never crosses / crosses before it); each branch over-approximates the parameters
where it happens (:mod:`.cases`, :mod:`.explore`). ``stop_at`` ends the runs at their
first entry into given modes, for a proof about the runs up to there. ``cells`` and
``journal`` explore the box as a grid of cells, one JSON line per finished cell,
resumable (:mod:`.cells`). When every box reaches a terminal mode (or the horizon), the
edges that fired in some box are all the edges that can fire from the initial set:
**every other edge is proved unreachable**, with no bound on the number of transitions.
The proof is for the exact semantics of the automaton (no tolerance band); floating-point
rounding is covered by the remainders.

The modules, each one topic: :mod:`.options` (the options record and the method's
limits), :mod:`.results` (what a proof establishes), :mod:`.records` (frames, events,
failures), :mod:`.facts`, :mod:`.forms`, :mod:`.entry`, :mod:`.cases`,
:mod:`.polynomials`, :mod:`.crossings`, :mod:`.runner` (one box), :mod:`.explore`
(splitting), :mod:`.cells` (cells and their journal), :mod:`.driver` (the public function).

Example
-------
>>> from hybrid.registry import load_model
>>> r = validated_runs(load_model("water_tank"), free={"w": (0.6, 0.7)}, t_end=4.0)
>>> r.complete, sorted(r.fired), r.never_fired   # tank 1 lasts beyond t = 4 for every w
(True, ['to_tank2'], ('to_tank1',))
"""
from .driver import validated_runs
from .options import (DEFAULT_BRANCH_WIDTH, DEFAULT_MAX_BOXES, DEFAULT_MAX_EVENTS,
                      DEFAULT_MIN_WIDTH, DEFAULT_PATIENCE, CellOptions, ProofOptions)
from .results import BoxRun, CellProgress, ValidatedRuns

__all__ = ["validated_runs", "ValidatedRuns", "BoxRun", "CellProgress", "ProofOptions",
           "CellOptions",
           "DEFAULT_MAX_BOXES", "DEFAULT_MAX_EVENTS", "DEFAULT_BRANCH_WIDTH",
           "DEFAULT_PATIENCE", "DEFAULT_MIN_WIDTH"]
