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

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import sympy as sp

from hybrid.compiled import lambdify_real
from hybrid.automaton import HybridAutomaton
from hybrid.expressions import to_text
from hybrid.guards import AtomTable, evaluate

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

    def compiled(self, condition: sp.Basic, mode_id: str) -> tuple:
        """``(table, tree, functions)``: the decomposition and one float function."""
        key = (condition, mode_id)
        if key not in self._cache:
            H = self.H
            flow = {x: H.expand(f) for x, f in H.mode(mode_id).flow.items()}
            table = AtomTable(self.state)
            tree = table.add(H.expand(condition))
            exprs = list(table.functions) + [band_expr(f, flow, rtol=self.rtol,
                                                       time_tol=self.time_tol)
                                             for f in table.functions]
            fn = lambdify_real((self.state, self.params), exprs)
            self._cache[key] = (table, tree, fn)
        return self._cache[key]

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


def _atom_truths(table: AtomTable, values: Sequence[float]) -> list[bool]:
    """The truth of each atom of ``table`` from the values of its functions followed by
    their bands (what :meth:`FloatConditions.compiled`'s function returns)."""
    n = len(table.functions)
    return [_truth(a.op, values[a.function], values[n + a.function]) for a in table.atoms]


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
            if any(v is None for v in pre.values()):
                continue
            x = [float(pre[v.name]) for v in H.variables]
            for e in by_source.get(ev["source"], ()):
                table, tree, fn = tables[e.id]
                truth = _atom_truths(table, fn(x, p))
                for k, value in enumerate(truth):
                    atom_counts[e.id][k][0 if value else 1] += 1
                decisions[e.id][0 if evaluate(tree, truth) else 1] += 1
    out = []
    for e in H.edges:
        table = tables[e.id][0]
        for a, (t, f) in zip(table.atoms, atom_counts[e.id]):
            text = f"{to_text(table.functions[a.function])} {a.op} 0"
            out.append(ConditionCoverage(e.id, text, t, f))
    return Coverage(count, MappingProxyType(modes), MappingProxyType(edges), tuple(out),
                    MappingProxyType({k: (v[0], v[1]) for k, v in decisions.items()}))



