"""Simulation coverage: modes entered, edges fired, guard conditions exercised.

Like state, transition and condition coverage in model-based design tools, computed from
simulated runs (sweep lines or trace JSON: ``modes``, ``events`` with ``edge``, ``source``
and ``pre``, ``parameters``):

* **modes**: how many runs entered each mode;
* **edges**: how often each edge fired;
* **conditions**: for each edge, each atom of its guard (after ``Abs``/``Min``/``Max``
  case splits, :func:`hybrid.guards.decompose`) evaluated at every jump *of its source
  mode* (the pre-state of every event leaving that mode): how often it was true and how
  often false; a condition is covered when both occurred. The guard as a whole
  (the decision) is counted the same way.

An atom is evaluated with the tolerance of :func:`verify.relaxed.band_expr`: within its zero
band an atom counts as at zero (``==``, ``<=``, ``>=`` true; ``<``, ``>``, ``!=`` false).

Example
-------
>>> from hybrid import load_model, simulate
>>> H = load_model("bouncing_ball")
>>> run = simulate(H, t_end=3.0).to_json()
>>> cov = coverage(H, [run])
>>> cov.modes["fall"], cov.edges["bounce"], cov.percent()["conditions"]
(1, 1, 0.0)
>>> cov.conditions[0]   # the only jump of 'fall' is a bounce: h <= 0 was never false
ConditionCoverage(edge='bounce', atom='h <= 0', true=1, false=0)
"""
from __future__ import annotations

import hashlib
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import sympy as sp

from hybrid import code_cache
from hybrid.compiled import compile_key, lambdify_real
from hybrid.automaton import HybridAutomaton
from hybrid.expressions import to_text
from hybrid.guards import AtomTable, evaluate
from hybrid.vectorized import array_function, columns

from .relaxed import RTOL, TIME_TOL, band_expr

__all__ = ["Coverage", "ConditionCoverage", "FloatConditions", "coverage"]


class FloatConditions:
    """Conditions of a model evaluated on float states with a tolerance (cached per use).

    ``holds(condition, mode, state, parameters)``: the condition's truth where an atom in
    its zero band (:func:`verify.relaxed.band_expr` with the mode's flow) counts as at zero.
    States and parameters are name -> float mappings.
    """

    def __init__(self, H: HybridAutomaton, *, rtol: float = RTOL, time_tol: float = TIME_TOL):
        self.H = H
        self.rtol, self.time_tol = rtol, time_tol
        self.state = H.state_symbols
        self.params = tuple(p.symbol for p in H.parameters)
        self._cache: dict[tuple, tuple] = {}
        self._disk: code_cache.CodeCache | None = None

    def compiled(self, condition: sp.Basic, mode_id: str) -> tuple:
        """``(table, tree, functions)``: the decomposition and one float function.

        The function (the atoms' values, then their zero bands) is generated with
        common subexpressions factored out (``cse``: the synchronizer's largest guard
        has 1,340 powers written out otherwise; the values agree with the plain
        expressions' to rounding) and kept in the disk cache of :mod:`hybrid.code_cache`
        with the compiled modes: generating the synchronizer's 68 guards costs about 9 s
        of CPU, reading them back 0.4 s (docs/performance.md).
        """
        key = (condition, mode_id)
        if key not in self._cache:
            H = self.H
            table = AtomTable(self.state)
            tree = table.add(H.expand(condition))
            fn = self._generated(condition, mode_id, table)
            self._cache[key] = (table, tree, fn)
        return self._cache[key]

    def _generated(self, condition: sp.Basic, mode_id: str, table: AtomTable):
        def make():
            H = self.H
            flow = {x: H.expand(f) for x, f in H.mode(mode_id).flow.items()}
            exprs = list(table.functions) + [band_expr(f, flow, rtol=self.rtol,
                                                       time_tol=self.time_tol)
                                             for f in table.functions]
            return lambdify_real((self.state, self.params), exprs, cse=True)
        part = f"conditions-{code_cache.fingerprint((condition, mode_id))[:32]}"
        return code_cache.generated(self._disk_cache(), part, make)

    def _disk_cache(self) -> code_cache.CodeCache | None:
        """The disk cache of this model's conditions (None when the cache is off); its
        key holds the tolerances and the source of the modules that make the bands."""
        if not code_cache.enabled():
            return None
        if self._disk is None:
            self._disk = code_cache.CodeCache(("float conditions", compile_key(self.H),
                                               repr(self.rtol), repr(self.time_tol),
                                               _band_source_digest()))
        return self._disk

    def atoms(self, condition: sp.Basic, mode_id: str, state: Mapping[str, float],
              parameters: Mapping[str, float]) -> list[bool]:
        """The truth of each atom of the condition (table order)."""
        table, _, fn = self.compiled(condition, mode_id)
        x = [float(state[v.name]) for v in self.H.variables]
        p = [float(parameters[q.name]) for q in self.H.parameters]
        return _atom_truths(table, fn(x, p))

    def holds(self, condition: sp.Basic, mode_id: str, state: Mapping[str, float],
              parameters: Mapping[str, float]) -> bool:
        """The truth of the condition at ``state``."""
        _, tree, _ = self.compiled(condition, mode_id)
        return evaluate(tree, self.atoms(condition, mode_id, state, parameters))


@lru_cache(maxsize=1)
def _band_source_digest() -> str:
    """A SHA-256 of the modules whose code decides the generated condition functions."""
    here = Path(__file__).parent
    return hashlib.sha256(b"".join((here / name).read_bytes()
                                   for name in ("coverage.py", "relaxed.py"))).hexdigest()


def _atom_truths(table: AtomTable, values: Sequence[float]) -> list[bool]:
    """The truth of each atom of ``table`` from the values of its functions followed by
    their bands (what :meth:`FloatConditions.compiled`'s function returns)."""
    n = len(table.functions)
    return [_truth(a.op, values[a.function], values[n + a.function]) for a in table.atoms]


def _values(fn, xs: list[list[float]], ps: list[list[float]]) -> np.ndarray:
    """``fn`` at every row of ``xs`` and ``ps``, an ``(rows, outputs)`` array: in one
    call of its array version (bit for bit the scalar results, :mod:`hybrid.vectorized`)
    where its code allows, row by row otherwise."""
    g = array_function(fn)
    if g is not None:
        X, P = np.array(xs, dtype=float), np.array(ps, dtype=float).reshape(len(ps), -1)
        try:
            with np.errstate(divide="raise", over="raise", invalid="raise"):
                return columns(g, tuple(X.T), tuple(P.T), len(xs))
        except (FloatingPointError, ValueError, ZeroDivisionError, OverflowError):
            pass    # the scalar code decides what such a state gives
    return np.array([[float(v) for v in fn(x, p)] for x, p in zip(xs, ps)], dtype=float)


def _truth_columns(table: AtomTable, values: np.ndarray) -> np.ndarray:
    """:func:`_truth` of every atom at every row: a ``(rows, atoms)`` boolean array."""
    n = len(table.functions)
    out = np.zeros((values.shape[0], len(table.atoms)), dtype=bool)
    with np.errstate(invalid="ignore"):
        for k, a in enumerate(table.atoms):
            f, band = values[:, a.function], values[:, n + a.function]
            inside = np.abs(f) <= band
            beyond = {"<": f < 0, "<=": f < 0, ">": f > 0, ">=": f > 0,
                      "==": np.zeros_like(inside), "!=": np.ones_like(inside)}[a.op]
            at_zero = a.op in ("==", "<=", ">=")
            out[:, k] = np.isfinite(f) & np.isfinite(band) & np.where(inside, at_zero, beyond)
    return out


def _evaluate_columns(tree, truth: np.ndarray) -> np.ndarray:
    """:func:`hybrid.guards.evaluate` of ``tree`` at every row of an atom-truth array."""
    kind = tree[0]
    if kind == "atom":
        return truth[:, tree[1]]
    if kind in ("and", "or"):
        parts = [_evaluate_columns(t, truth) for t in tree[1]]
        start = np.full(truth.shape[0], kind == "and")
        combine = np.logical_and if kind == "and" else np.logical_or
        for part in parts:
            start = combine(start, part)
        return start
    if kind == "not":
        return ~_evaluate_columns(tree[1], truth)
    return np.full(truth.shape[0], bool(tree[1]))


def _truth(op: str, f: float, band: float) -> bool:
    if not (math.isfinite(f) and math.isfinite(band)):
        return False
    if abs(f) <= band:
        return op in ("==", "<=", ">=")
    return {"<": f < 0, "<=": f < 0, ">": f > 0, ">=": f > 0, "==": False,
            "!=": True}[op]


@dataclass(frozen=True)
class ConditionCoverage:
    """One atom of an edge's guard: how often it was true and false at its mode's jumps."""

    edge: str
    atom: str
    true: int
    false: int

    @property
    def covered(self) -> bool:
        return self.true > 0 and self.false > 0

    def to_dict(self) -> dict[str, Any]:
        return {"edge": self.edge, "atom": self.atom, "true": self.true, "false": self.false,
                "covered": self.covered}


@dataclass(frozen=True)
class Coverage:
    """Mode, edge, condition and decision coverage of a set of runs.

    ``explanations`` maps each edge that no run fired to why (filled by the cross-check:
    a replayed witness, a proof that it is unreachable, a dead guard, or undecided).
    """

    runs: int
    modes: Mapping[str, int]
    edges: Mapping[str, int]
    conditions: tuple[ConditionCoverage, ...]
    decisions: Mapping[str, tuple[int, int]]
    explanations: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    @property
    def unexercised(self) -> tuple[str, ...]:
        """Edges no run fired, in model order."""
        return tuple(e for e, n in self.edges.items() if n == 0)

    def percent(self) -> dict[str, float]:
        """Covered share of modes, edges, conditions and decisions, in percent."""
        def share(hit: int, total: int) -> float:
            return round(100.0 * hit / total, 2) if total else 100.0
        return {"modes": share(sum(1 for n in self.modes.values() if n), len(self.modes)),
                "edges": share(sum(1 for n in self.edges.values() if n), len(self.edges)),
                "conditions": share(sum(1 for c in self.conditions if c.covered),
                                    len(self.conditions)),
                "decisions": share(sum(1 for t, f in self.decisions.values() if t and f),
                                   len(self.decisions))}

    def to_dict(self) -> dict[str, Any]:
        return {"runs": self.runs, "percent": self.percent(), "modes": dict(self.modes),
                "edges": dict(self.edges), "unexercised": list(self.unexercised),
                "conditions": [c.to_dict() for c in self.conditions],
                "decisions": {e: {"true": t, "false": f} for e, (t, f) in self.decisions.items()},
                "explanations": {e: dict(v) for e, v in self.explanations.items()}}


def coverage(H: HybridAutomaton, runs: Iterable[Mapping[str, Any]], *,
             conditions: FloatConditions | None = None) -> Coverage:
    """The coverage of ``runs`` (sweep lines or ``Trace.to_json()`` dicts) on ``H``.

    Parameters
    ----------
    H : HybridAutomaton
    runs : iterable of mappings
        Each with ``modes``, ``events`` (``edge``, ``source``, ``pre``) and ``parameters``.
    conditions : FloatConditions, optional
        A shared evaluator (one is made otherwise).

    Returns
    -------
    Coverage
    """
    conditions = conditions or FloatConditions(H)
    modes = {m.id: 0 for m in H.modes}
    edges = {e.id: 0 for e in H.edges}
    tables = {e.id: conditions.compiled(e.guard, e.source) for e in H.edges}
    atom_counts = {e.id: [[0, 0] for _ in tables[e.id][0].atoms] for e in H.edges}
    decisions = {e.id: [0, 0] for e in H.edges}
    by_source: dict[str, list] = {}
    for e in H.edges:
        by_source.setdefault(e.source, []).append(e)
    jumps: dict[str, tuple[list, list]] = {}   # source mode -> pre-states, parameters
    count = 0
    for run in runs:
        count += 1
        for m in set(run.get("modes", ())):
            if m in modes:
                modes[m] += 1
        params = run["parameters"]
        p = [float(params[q.name]) for q in H.parameters]
        for ev in run.get("events", ()):
            if ev["edge"] in edges:
                edges[ev["edge"]] += 1
            pre = ev["pre"]
            if ev["source"] not in by_source or any(v is None for v in pre.values()):
                continue
            xs, ps = jumps.setdefault(ev["source"], ([], []))
            xs.append([float(pre[v.name]) for v in H.variables])
            ps.append(p)
    for source, (xs, ps) in jumps.items():
        for e in by_source[source]:
            table, tree, fn = tables[e.id]
            truth = _truth_columns(table, _values(fn, xs, ps))
            for k in range(truth.shape[1]):
                hits = int(np.count_nonzero(truth[:, k]))
                atom_counts[e.id][k][0] += hits
                atom_counts[e.id][k][1] += len(xs) - hits
            hits = int(np.count_nonzero(_evaluate_columns(tree, truth)))
            decisions[e.id][0] += hits
            decisions[e.id][1] += len(xs) - hits
    out = []
    for e in H.edges:
        table = tables[e.id][0]
        for a, (t, f) in zip(table.atoms, atom_counts[e.id]):
            text = f"{to_text(table.functions[a.function])} {a.op} 0"
            out.append(ConditionCoverage(e.id, text, t, f))
    return Coverage(count, MappingProxyType(modes), MappingProxyType(edges), tuple(out),
                    MappingProxyType({k: (v[0], v[1]) for k, v in decisions.items()}))



