"""``reach()``: the mode sequences of an automaton, from graph paths to z3 verdicts.

The paths of transitions from the initial mode to the terminal modes
(:func:`verify.paths.mode_paths`, bounded by ``depth`` and ``loops``) form a prefix tree
that :class:`verify.bmc.BoundedModelChecker` decides: a sequence is

* ``feasible`` when a witness run reaches it: from a point of the initial set, each dwell
  and jump certified by z3 in exact rationals (the witness lists the free parameters, the
  initial state, every jump with its dwell time and its pre- and post-state, self-loops
  included);
* ``infeasible`` when z3 proves that no run of the encoding takes one of its prefixes
  from the initial set (``step`` is that prefix's length, ``edge`` its last edge);
* ``unknown`` otherwise (``reason`` says why: a time-out, or neither a witness nor a
  proof within the proof depth).

The encoding over-approximates the automaton (see :mod:`verify.bmc`): an infeasibility
proof holds for the automaton and for the simulator; a witness is a run of the encoding,
which the cross-check (:mod:`verify.crosscheck`) replays in the simulator.

Example
-------
>>> from hybrid.registry import load_model
>>> r = reach(load_model("water_tank"), depth=3, targets=("fill1",))
>>> r.counts
{'graph': 1, 'feasible': 1, 'infeasible': 0, 'unknown': 0}
>>> s = r.sequences[0]
>>> s.modes, s.edges, s.status, [round(float(j.t), 6) for j in s.witness.jumps]
(('fill1', 'fill2', 'fill1'), ('to_tank2', 'to_tank1'), 'feasible', [2.0, 5.0])
"""
from __future__ import annotations

import itertools
import logging
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from hybrid.options import check_integer, check_seconds
from hybrid.automaton import HybridAutomaton
from hybrid.errors import ModelError, OptionError
from hybrid.grid import evaluate_value

from .bmc import (DEFAULT_PROOF_DEPTH, DEFAULT_SAMPLES, DEFAULT_SELF_LOOPS, DEFAULT_TIMEOUT,
                  BoundedModelChecker, NodeVerdict, Witness)
from .initial_set import FreeParameter
from .paths import mode_paths, modes_of, prefix_tree, terminal_modes

__all__ = ["reach", "ReachResult", "ModeSequence", "parse_free", "witness_points",
           "DEFAULT_DEPTH", "DEFAULT_LOOPS", "DEFAULT_WITNESS_GRID", "STATUSES"]

log = logging.getLogger(__name__)

DEFAULT_DEPTH = 12
"""Most transitions in a path (the synchronizer's sweeps need 12)."""
DEFAULT_LOOPS = 1
"""Most re-entries of one mode in a path (each cycle once more)."""
DEFAULT_WITNESS_GRID = 5
"""Witness runs start at this many values per free parameter (ends included)."""
STATUSES = ("feasible", "infeasible", "unknown")


@dataclass(frozen=True)
class ModeSequence:
    """One path of transitions and its verdict.

    Attributes
    ----------
    modes : tuple of str
        Modes entered (a trace's ``modes``: self-loops not repeated).
    edges : tuple of str
        The transitions (self-loops are not part of a path; a witness lists them).
    status : {"feasible", "infeasible", "unknown"}
    witness : Witness or None
        For a feasible sequence.
    step : int or None
        For an infeasible one: the length of the shortest prefix proved impossible.
    reason : str
        Why the verdict is unknown.
    """

    modes: tuple[str, ...]
    edges: tuple[str, ...]
    status: str
    witness: Witness | None = None
    step: int | None = None
    reason: str = ""

    @property
    def edge(self) -> str | None:
        """The edge of the first step that cannot be taken (infeasible sequences)."""
        return self.edges[self.step - 1] if self.step else None

    def to_dict(self) -> dict[str, Any]:
        return {"modes": list(self.modes), "edges": list(self.edges), "status": self.status,
                "witness": None if self.witness is None else self.witness.to_dict(),
                "step": self.step, "edge": self.edge, "reason": self.reason}


@dataclass(frozen=True)
class ReachResult:
    """The verdicts of :func:`reach` (see the module docstring).

    ``verdicts`` maps every examined prefix to its :class:`verify.bmc.NodeVerdict`;
    :meth:`verdict` classifies any path of transitions, :meth:`to_dict` is the JSON form
    (``sequences`` with ``modes``, ``edges``, ``status``, ``witness``; ``counts``).
    """

    model: str
    variant: str | None
    settings: Mapping[str, Any]
    sequences: tuple[ModeSequence, ...] = field(repr=False)
    verdicts: Mapping[tuple[str, ...], NodeVerdict] = field(repr=False)
    approximations: tuple[str, ...]
    witness_runs: tuple[Mapping[str, Any], ...] = field(repr=False)
    queries: int = 0

    @property
    def counts(self) -> dict[str, int]:
        """``graph`` (paths), ``feasible``, ``infeasible``, ``unknown``."""
        out = {"graph": len(self.sequences)}
        out.update({s: sum(1 for q in self.sequences if q.status == s) for s in STATUSES})
        return out

    def sequence(self, edges: Sequence[str]) -> ModeSequence | None:
        """The sequence with these transitions, if it is a path of the enumeration."""
        return self._by_edges.get(tuple(edges))

    @property
    def _by_edges(self) -> dict[tuple[str, ...], ModeSequence]:
        cache = self.__dict__.get("_index")
        if cache is None:
            cache = {s.edges: s for s in self.sequences}
            object.__setattr__(self, "_index", cache)
        return cache

    def verdict(self, edges: Sequence[str]) -> tuple[str, int | None, str]:
        """``(status, step, reason)`` of any path of transitions (a run's prefix too).

        ``infeasible`` with the step of the shortest refuted prefix; ``feasible`` for a
        feasible sequence or a prefix a witness run passed; else ``unknown``.
        """
        edges = tuple(edges)
        last = None
        for k in range(1, len(edges) + 1):
            v = self.verdicts.get(edges[:k])
            if v is None:
                break
            if v.status == "infeasible":
                return "infeasible", k, ""
            last = v
        if last is not None and last.status == "feasible" and edges in self.verdicts:
            return "feasible", None, ""
        return "unknown", None, last.reason if last is not None and last.reason else \
            "no witness run passes it and no proof refutes it"

    def refuted(self) -> list[tuple[str, ...]]:
        """The prefixes proved impossible (shortest ones: nothing below them is examined)."""
        return sorted(p for p, v in self.verdicts.items() if v.status == "infeasible")

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "variant": self.variant, "settings": dict(self.settings),
                "counts": self.counts, "approximations": list(self.approximations),
                "refuted_prefixes": [list(p) for p in self.refuted()],
                "witness_runs": [dict(r) for r in self.witness_runs],
                "queries": self.queries,
                "sequences": [s.to_dict() for s in self.sequences]}


# -- options ------------------------------------------------------------------------------
def parse_free(H: HybridAutomaton, texts: Iterable[str],
               values: Mapping[str, Any] | None = None) -> tuple[FreeParameter, ...]:
    """``NAME=LO:HI`` texts (bounds are expressions of the parameters, e.g. ``-pi/N``).

    Raises
    ------
    ModelError
        Unknown parameter or unreadable bound (from the restricted parser).
    OptionError
        A malformed text, a parameter freed twice, or ``LO > HI``.

    Example
    -------
    >>> from hybrid.registry import load_model
    >>> f = parse_free(load_model("amt_synchronizer"), ["dtheta0=-pi/N:pi/N"])[0]
    >>> f.name, round(float(f.high), 6)
    ('dtheta0', 0.060415)
    """
    values = dict(H.parameter_values) if values is None else dict(values)
    out, seen = [], set()
    for text in texts:
        name, sep, rest = text.partition("=")
        name = name.strip()
        parts = rest.split(":")
        if not sep or not name or len(parts) != 2:
            raise OptionError(f"--free {text!r}: expected NAME=LO:HI")
        H.parameter(name)
        if name in seen:
            raise OptionError(f"--free {text!r}: parameter {name!r} is freed twice")
        seen.add(name)
        lo, hi = (evaluate_value(H, p.strip(), values, what=f"bound of {name}") for p in parts)
        if lo > hi:
            raise OptionError(f"--free {text!r}: lower bound {lo:g} above upper bound {hi:g}")
        out.append(FreeParameter(name, sp.Rational(repr(float(lo))),
                                 sp.Rational(repr(float(hi)))))
    return tuple(out)


def witness_points(H: HybridAutomaton, free: Sequence[FreeParameter], *,
                   grid: int = DEFAULT_WITNESS_GRID) -> list[dict[str, float]]:
    """Where witness runs start: the defaults (when inside the box), then a grid.

    Example
    -------
    >>> from hybrid.registry import load_model
    >>> H = load_model("bouncing_ball")
    >>> witness_points(H, [FreeParameter("e", 0, 1)], grid=3)
    [{'e': 0.8}, {'e': 0.0}, {'e': 0.5}, {'e': 1.0}]
    """
    if not free:
        return [{}]
    values = H.parameter_values
    points = []
    default = {f.name: float(values[f.name]) for f in free}
    if all(float(f.low) <= default[f.name] <= float(f.high) for f in free):
        points.append(default)
    axes = [[float(f.low) + (float(f.high) - float(f.low)) * k / (grid - 1) for k in range(grid)]
            if grid > 1 else [(float(f.low) + float(f.high)) / 2] for f in free]
    for combo in itertools.product(*axes):
        p = dict(zip((f.name for f in free), combo))
        if p not in points:
            points.append(p)
    return points


def _check(depth, loops, timeout, witness_grid) -> None:
    for name, value in (("depth", depth), ("loops", loops), ("witness_grid", witness_grid)):
        check_integer(name, value)
    check_seconds("timeout", timeout)


# -- the driver ---------------------------------------------------------------------------
def reach(H: HybridAutomaton, *, depth: int = DEFAULT_DEPTH, loops: int = DEFAULT_LOOPS,
          free: Sequence[FreeParameter] | Sequence[str] | None = None,
          timeout: float = DEFAULT_TIMEOUT, self_loops: int = DEFAULT_SELF_LOOPS,
          samples: int = DEFAULT_SAMPLES, proof_depth: int = DEFAULT_PROOF_DEPTH,
          witness_grid: int = DEFAULT_WITNESS_GRID,
          points: Sequence[Mapping[str, float]] = (),
          targets: Sequence[str] | None = None) -> ReachResult:
    """Enumerate the mode sequences of ``H`` and decide each one.

    Parameters
    ----------
    H : HybridAutomaton
        The model with its parameter values.
    depth, loops : int
        Bounds of the path enumeration (:func:`verify.paths.mode_paths`).
    free : sequence of FreeParameter or of ``NAME=LO:HI`` texts, optional
        Parameters widened to intervals (:func:`parse_free`).
    timeout : float
        Seconds per solver query.
    self_loops : int
        Self-loop firings a witness run may have per mode visit.
    samples : int
        Interior urgency/invariant samples per dwell of the encoding.
    proof_depth : int
        Longest prefix whose infeasibility is searched from the initial set.
    witness_grid : int
        Witness runs start from the defaults and a grid of this many values per free
        parameter (:func:`witness_points`).
    points : sequence of mappings, optional
        More starting points for witness runs (free parameter values).
    targets : sequence of str, optional
        Modes where paths end (the terminal modes by default).

    Returns
    -------
    ReachResult

    Raises
    ------
    ModelError
        Unknown mode or parameter names.
    OptionError
        Bad bounds or time-out.
    """
    _check(depth, loops, timeout, witness_grid)
    if H.initial_mode is None:
        raise ModelError(f"model '{H.name}' has no initial mode")
    free = tuple(parse_free(H, free) if free and isinstance(free[0], str) else (free or ()))
    ends = tuple(targets) if targets is not None else tuple(sorted(terminal_modes(H.graph)))
    paths = list(mode_paths(H.graph, H.initial_mode, depth=depth, loops=loops, targets=ends))
    tree = prefix_tree(paths)
    checker = BoundedModelChecker(H, free=free, self_loops=self_loops, samples=samples,
                                  proof_depth=proof_depth, timeout=timeout)
    starts = witness_points(H, free, grid=witness_grid)
    names = {f.name for f in free}
    for p in points:
        q = {k: float(v) for k, v in p.items() if k in names}
        if q not in starts:
            starts.append(q)
    verdicts = checker.explore(tree, starts) if tree.get(()) else {}
    sequences = tuple(_sequence(H, p, verdicts) for p in paths)
    settings = {"depth": depth, "loops": loops, "self_loops": self_loops, "samples": samples,
                "proof_depth": proof_depth, "timeout": float(timeout),
                "witness_grid": witness_grid, "targets": list(ends),
                "free": {f.name: [float(f.low), float(f.high)] for f in free},
                "rtol": checker.encoding.rtol, "time_tol": checker.encoding.time_tol}
    runs = tuple({"point": point, "reached": list(reached), "reason": why}
                 for point, reached, why in getattr(checker, "runs", []))
    return ReachResult(H.name, H.variant, settings, sequences, verdicts,
                       _approximations(checker, samples), runs, checker.queries)


def _sequence(H: HybridAutomaton, path: tuple[str, ...],
              verdicts: Mapping[tuple[str, ...], NodeVerdict]) -> ModeSequence:
    modes = modes_of(H.graph, H.initial_mode, path)
    last = None
    for k in range(1, len(path) + 1):
        v = verdicts.get(path[:k])
        if v is None:
            break
        if v.status == "infeasible":
            return ModeSequence(modes, path, "infeasible", step=k)
        last = v
    full = verdicts.get(path)
    if full is not None and full.status == "feasible" and full.witness is not None:
        return ModeSequence(modes, path, "feasible", witness=full.witness)
    reason = last.reason if last is not None and last.status == "unknown" else \
        "no witness run reaches it and no proof refutes a prefix within the proof depth"
    return ModeSequence(modes, path, "unknown", reason=reason)


def _approximations(checker: BoundedModelChecker, samples: int) -> tuple[str, ...]:
    may = [e.id for e in checker.model.edges if not e.urgent]
    notes = [f"may-transitions ({', '.join(may[:6])}{', ...' if len(may) > 6 else ''}) are "
             "read as urgent, as the simulator's default policy takes them: 'infeasible' "
             "and refuted prefixes are about runs that take them as soon as their guard "
             "holds, not about runs that wait (an under-approximation of the may runs)"
             ] if may else []
    chosen = [e.id for e in checker.model.chosen_resets]
    notes += [f"nondeterministic resets ({', '.join(chosen[:6])}"
              f"{', ...' if len(chosen) > 6 else ''}): proofs range over every value a jump "
              "may choose; witness runs take the middle of each interval (the simulator's "
              "urgent policy), so a sequence that needs another value stays unknown"
              ] if chosen else []
    notes += [f"urgency: no edge must fire at the entry or at {samples} interior sample(s) "
             "of a dwell, a one-atom guard does not cross between them, and a dwell ends "
             "where an atom of the taken guard is at zero; an earlier event elsewhere in a "
             "dwell is not excluded (over-approximation)",
             "inequality invariants are checked at the entry, the samples and the exit of a "
             "dwell only",
             "every atom is decided only outside a zero band of rtol*(term scale) + "
             "time_tol*|rate|; inside it both truth values are admitted",
             "in proofs, a mode with self-loops may leave any state of its domain to its "
             "transition (any number of self-loops)"]
    for mode in checker.approximated:
        notes.append(f"mode '{mode}': no polynomial closed form; only the invariant "
                     "constrains its flow")
    return tuple(notes)
