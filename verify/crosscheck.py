"""``crosscheck()``: the simulator and the symbolic analysis checked against each other.

Over a sweep (:func:`hybrid.sweeps.sweep`, its default executor, the grid syntax of
:mod:`hybrid.grid`) with the exact engine:

* every jump satisfies its edge's guard at the pre-state, and the post-state the target
  mode's invariant; every invariant holds at ``dense`` interior samples of every dwell
  (the closed form evaluated from the event states; modes without one are skipped). An
  atom counts as satisfied within its zero band (:func:`verify.relaxed.band_expr`: ``rtol``
  times the scale of its terms plus ``time_tol`` times its rate), so equalities are
  judged relative to the size of the terms they compare;
* every run's transitions form a walk of the mode graph and no prefix of it is one that
  reachability (:func:`verify.reach.reach`) proved impossible;
* every ``feasible`` witness of the reachability is replayed in the simulator: confirmed,
  or listed in ``feasible_not_simulated`` with the edge the simulator fired instead;
* the numeric engine reruns ``compare`` of the runs (all by default): same status, same
  edges, event times within ``time_tolerance`` seconds;
* validated runs (:func:`verify.validated.validated_runs`) over the grid's box: with
  ``prove`` (off by default) the whole initial set is followed with affine enclosures;
  when every box is decided, the edges no box fires are proved unreachable (no bound on
  the number of transitions), and a simulated run that fires one is a contradiction
  (``unreachable_edge``). With ``stop_at`` in the ``ProofOptions`` they are proved not to
  fire before those modes only (explanations stay ``undecided``, with ``before``).
  Skipped (``settings["prove_skipped"]`` says why) when a run of the sweep does not end
  in a terminal mode or at ``t_end`` (a Zeno run);
* coverage (:mod:`verify.coverage`) of modes, edges and guard conditions; every edge no
  run fired is explained (a replayed witness, a proof that no run from the initial set
  fires it, a proof that no path within the bounds reaches it, a guard that cannot hold
  in its mode, or undecided).

Any violation is a ``contradiction`` (``kind``: ``guard``, ``target_invariant``,
``flow_invariant``, ``not_a_path``, ``infeasible_sequence``) with the run's index and
parameters; ``ok`` is False when there is a contradiction or an engine disagreement.

Reachability runs with the swept parameters free over the grid's ranges, and its witness
search also starts from one run of every simulated sequence (unless ``reach`` is given).

Example
-------
>>> from hybrid.registry import load_model
>>> r = crosscheck(load_model("water_tank"), grid=["w=0.6:0.7:2"], workers=1,
...                reach_options={"depth": 3, "targets": ("fill1",)})
>>> r.ok, r.runs, len(r.contradictions), r.engines_compared
(True, 2, 0, 2)
"""
from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from hybrid.options import check_integer
from hybrid.compiled import lambdify_real
from hybrid.automaton import HybridAutomaton
from hybrid.closed_form import closed_form
from hybrid.errors import HybridError, ModelError, OptionError
from hybrid.grid import Grid, parse_grid
from hybrid.simulation import simulate
from hybrid.sweeps import SweepResult, sweep

from .initial_set import FreeParameter
from .relaxed import RTOL, TIME_TOL
from .coverage import Coverage, FloatConditions, coverage
from .paths import split_self_loops, walk_error
from .reach import ReachResult, reach as run_reach
from .validated import CellOptions, ProofOptions, ValidatedRuns, validated_runs
from .validated.cells import check_journal

__all__ = ["crosscheck", "CrosscheckResult", "TIME_TOLERANCE", "DENSE_SAMPLES"]

log = logging.getLogger(__name__)

TIME_TOLERANCE = 1e-9
"""Largest difference of event times between the engines, in seconds."""
DENSE_SAMPLES = 4
"""Interior samples per dwell at which the mode's invariant is checked."""


@dataclass(frozen=True)
class CrosscheckResult:
    """What :func:`crosscheck` found (see the module docstring).

    ``simulated_sequences`` has one entry per distinct path of transitions the runs took:
    ``modes``, ``edges``, ``runs`` (how many), ``status`` (the reachability verdict),
    ``example`` (the swept values of its first run).
    """

    model: str
    variant: str | None
    settings: Mapping[str, Any]
    runs: int
    statuses: Mapping[str, int]
    contradictions: tuple[Mapping[str, Any], ...]
    engine_disagreements: tuple[Mapping[str, Any], ...]
    engines_compared: int
    simulated_sequences: tuple[Mapping[str, Any], ...]
    confirmed_witnesses: tuple[Mapping[str, Any], ...]
    feasible_not_simulated: tuple[Mapping[str, Any], ...]
    beyond_bounds: int
    coverage: Coverage
    reach: ReachResult = field(repr=False)
    validated: ValidatedRuns | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        """No contradiction and no engine disagreement."""
        return not self.contradictions and not self.engine_disagreements

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "variant": self.variant, "ok": self.ok,
                "settings": dict(self.settings), "runs": self.runs,
                "statuses": dict(self.statuses),
                "contradictions": [dict(c) for c in self.contradictions],
                "engine_disagreements": [dict(d) for d in self.engine_disagreements],
                "engines_compared": self.engines_compared,
                "simulated_sequences": [dict(s) for s in self.simulated_sequences],
                "confirmed_witnesses": [dict(w) for w in self.confirmed_witnesses],
                "feasible_not_simulated": [dict(w) for w in self.feasible_not_simulated],
                "beyond_bounds": self.beyond_bounds, "coverage": self.coverage.to_dict(),
                "reach": {"counts": self.reach.counts, "settings": dict(self.reach.settings),
                          "approximations": list(self.reach.approximations)},
                "validated": self.validated.to_dict() if self.validated else None}


# -- jumps and dwells ---------------------------------------------------------------------
class _RunChecker:
    """Checks the jumps and dwells of runs against the model's conditions."""

    def __init__(self, H: HybridAutomaton, conditions: FloatConditions, dense: int):
        self.H, self.conditions, self.dense = H, conditions, dense
        self._flows: dict[str, Any] = {}

    def flow(self, mode_id: str):
        """Float closed form ``(state, params, tau) -> state`` of a mode, or None."""
        if mode_id not in self._flows:
            H = self.H
            flow = {x: H.expand(f) for x, f in H.mode(mode_id).flow.items()}
            try:
                cf = closed_form(flow, where=f"mode '{mode_id}'")
            except ModelError:
                self._flows[mode_id] = None
            else:
                params = tuple(p.symbol for p in H.parameters)
                self._flows[mode_id] = lambdify_real(
                    (H.state_symbols, params, cf.tau),
                    [cf.solution[x] for x in H.state_symbols])
        return self._flows[mode_id]

    def check(self, index: int, run: Mapping[str, Any], point: Mapping[str, Any]) -> list:
        H, C = self.H, self.conditions
        params = run["parameters"]
        out = []
        state, mode, t = run.get("initial"), run.get("initial_mode", H.initial_mode), 0.0
        for k, ev in enumerate(run.get("events", ())):
            where = {"run": index, "point": dict(point), "event": k + 1, "edge": ev["edge"],
                     "t": ev["t"]}
            if state is not None and None not in state.values():
                out += self._dwell(where, mode, state, params, ev["t"] - t)
            if not C.holds(H.edge(ev["edge"]).guard, ev["source"], ev["pre"], params):
                out.append({"kind": "guard", **where, "state": ev["pre"],
                            "message": f"the guard of '{ev['edge']}' does not hold at the "
                                       "pre-state"})
            if not C.holds(H.mode(ev["target"]).invariant, ev["target"], ev["post"], params):
                out.append({"kind": "target_invariant", **where, "state": ev["post"],
                            "message": f"the post-state of '{ev['edge']}' is outside the "
                                       f"invariant of '{ev['target']}'"})
            state, mode, t = ev["post"], ev["target"], ev["t"]
        return out

    def _dwell(self, where, mode_id, state, params, dwell) -> list:
        fn = self.flow(mode_id)
        if fn is None or not dwell > 0:
            return []
        H = self.H
        x = [float(state[v.name]) for v in H.variables]
        p = [float(params[q.name]) for q in H.parameters]
        inv = H.mode(mode_id).invariant
        for j in range(1, self.dense + 1):
            tau = dwell * j / (self.dense + 1)
            y = dict(zip((v.name for v in H.variables), fn(x, p, tau)))
            if not self.conditions.holds(inv, mode_id, y, params):
                return [{"kind": "flow_invariant", **where, "mode": mode_id,
                         "t": where["t"] - dwell + tau, "state": y,
                         "message": f"the invariant of '{mode_id}' fails along the flow"}]
        return []


# -- the driver ---------------------------------------------------------------------------
def _grid(H: HybridAutomaton, grid, base) -> Grid:
    if isinstance(grid, Grid):
        return grid
    if not grid:
        raise OptionError("crosscheck needs a grid (NAME=START:STOP:COUNT)")
    values = dict(H.parameter_values, **(base or {}))
    return parse_grid(H, list(grid), values)


def _reused(G: Grid, base: Mapping[str, Any], runs: Sequence[Mapping[str, Any]] | None
            ) -> SweepResult | None:
    """The sweep result ``runs`` stand for, as :func:`hybrid.sweeps.sweep` over ``G`` would
    return it (index and point its own), or ``None`` when they are not ``G``'s runs."""
    if runs is None or len(runs) != len(G):
        return None
    names = G.names
    out, counts = [], {}
    for i, (row, point) in enumerate(zip(runs, G)):
        got = row.get("point", {})
        if any(got.get(n) != point[n] for n in names) or any(
                n in got and got[n] != v for n, v in base.items()):
            return None
        out.append({**row, "index": i, "point": {n: got[n] for n in names}})
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    return SweepResult(tuple(out), None, len(out), 0, counts)


def _free(grid: Grid) -> tuple[FreeParameter, ...]:
    return tuple(FreeParameter(a.name, sp.Rational(repr(float(min(a.values)))),
                               sp.Rational(repr(float(max(a.values))))) for a in grid.axes)


def crosscheck(H: HybridAutomaton, *, grid: Grid | Sequence[str],
               engines: Sequence[str] = ("exact", "numeric"), reach: ReachResult | None = None,
               base: Mapping[str, Any] | None = None, compare: int | None = None,
               workers: int | None = None, progress: bool | None = None,
               dense: int = DENSE_SAMPLES, time_tolerance: float = TIME_TOLERANCE,
               rtol: float = RTOL, time_tol: float = TIME_TOL, t_end: float = 100.0,
               reach_options: Mapping[str, Any] | None = None,
               prove: bool | ProofOptions = False, cells: CellOptions | None = None,
               executor: Executor | None = None, max_events: int = 10_000,
               runs: Sequence[Mapping[str, Any]] | None = None) -> CrosscheckResult:
    """Cross-validate simulation and symbolic analysis of ``H`` over a sweep.

    Parameters
    ----------
    H : HybridAutomaton
    grid : Grid or sequence of ``NAME=START:STOP:COUNT`` texts
        The sweep (:func:`hybrid.grid.parse_grid`).
    engines : sequence of str
        The first engine runs the whole sweep; the second (if any) reruns ``compare``
        runs for the engine comparison.
    reach : ReachResult, optional
        A reachability result to use instead of computing one.
    base : mapping, optional
        Parameter values common to every run (``--set``).
    compare : int, optional
        How many runs (evenly spread) the second engine reruns; all by default.
    workers, progress :
        As for :func:`hybrid.sweeps.sweep`.
    dense : int
        Interior samples per dwell for the invariant check.
    time_tolerance : float
        Largest event-time difference between the engines.
    rtol, time_tol : float
        The zero band of the condition checks.
    t_end : float
        Horizon of every run (and of the validated runs).
    reach_options : mapping, optional
        Keyword options of :func:`verify.reach.reach`.
    prove : bool or ProofOptions
        Run :func:`verify.validated.validated_runs` over the grid's box (with these
        options; their ``t_end`` is replaced by this one's).
    cells : CellOptions, optional
        Run the proof cell by cell, journaled (:mod:`verify.validated.cells`);
        ``executor`` is where the cells run.
    max_events : int
        Event budget of every run.
    runs : sequence of mappings, optional
        The lines of a sweep already run over the same points with the first engine, the
        same ``t_end`` and ``max_events`` (a report's analyses): used instead of running
        the sweep again when their points are the grid's, in its order (each line's
        ``point`` may hold more parameters, at the values the grid has); otherwise the
        sweep runs.

    Returns
    -------
    CrosscheckResult

    Raises
    ------
    OptionError
        An empty grid, a bad count or tolerance; a journal that cannot be this proof's.
    ModelError
        Unknown parameter names.
    """
    engines = tuple(engines)
    if not engines or len(engines) > 2:
        raise OptionError(f"engines must name one or two engines, got {engines!r}")
    if compare is not None:
        check_integer("compare", compare)
    check_integer("dense", dense)
    G = _grid(H, grid, base)
    base = {k: v for k, v in (base or {}).items() if k not in G.names}
    model = H.with_parameters(base) if base else H
    proof = _proof_options(prove, t_end)
    if proof is not None and cells is not None and cells.journal is not None:
        check_journal(model, _box(G), journal=cells.journal, options=proof,  # refused at once
                      resume=cells.resume, force=cells.force, cells=cells.cells)
    result = _reused(G, base, runs)
    if result is None:
        result = sweep(H, G, base=base, workers=workers, engine=engines[0], t_end=t_end,
                       max_events=max_events, progress=progress)
    runs = result.runs
    sequences = _sequences(H, runs)
    if reach is None:
        points = [s["example"] for s in sequences.values()]
        reach = run_reach(model, free=_free(G), points=points, **dict(reach_options or {}))
    validated, skipped = _prove(model, G, result, proof, cells, workers, progress, executor)
    conditions = FloatConditions(H, rtol=rtol, time_tol=time_tol)
    contradictions, beyond = _contradictions(H, reach, _RunChecker(H, conditions, dense),
                                             runs, validated)
    for s in sequences.values():
        s["status"] = reach.verdict(s["edges"])[0]
    confirmed, not_simulated = _replay(H, reach, base, t_end)
    disagreements, compared = (), 0
    if len(engines) == 2:
        disagreements, compared = _compare(H, G, runs, base, engines[1], compare, workers,
                                           progress, t_end, time_tolerance)
    cov = coverage(H, runs, conditions=conditions)
    cov = _explain(H, cov, reach, confirmed, not_simulated, validated,
                   _box_witnesses(H, cov, validated, base, t_end))
    settings = {"engines": list(engines), "grid": {a.name: [min(a.values), max(a.values),
                                                           len(a.values)] for a in G.axes},
                "base": dict(base), "rtol": rtol, "time_tol": time_tol, "dense": dense,
                "time_tolerance": time_tolerance, "t_end": t_end,
                "compare": compared, "prove": proof is not None, "prove_skipped": skipped}
    return CrosscheckResult(
        H.name, H.variant, settings, len(runs), result.statuses(), tuple(contradictions),
        tuple(disagreements), compared, tuple(sequences.values()), tuple(confirmed),
        tuple(not_simulated), beyond, cov, reach, validated)


def _box(G: Grid) -> dict[str, tuple[float, float]]:
    """The box a grid spans (the validated runs' initial set)."""
    return {a.name: (float(min(a.values)), float(max(a.values))) for a in G.axes}


def _proof_options(prove: bool | ProofOptions, t_end: float) -> ProofOptions | None:
    if prove is False or prove is None:
        return None
    options = ProofOptions() if prove is True else prove
    if not isinstance(options, ProofOptions):
        raise OptionError(f"prove must be a bool or ProofOptions, got {prove!r}")
    return dataclasses.replace(options, t_end=t_end)


def _prove(model: HybridAutomaton, G: Grid, result, proof: ProofOptions | None,
           cells: CellOptions | None, workers, progress, executor
           ) -> tuple[ValidatedRuns | None, str]:
    """The validated runs over the grid's box, or why they were skipped."""
    if proof is None:
        return None, ""
    ended = {"terminal", "t_end"}
    if model.chosen_resets:
        return None, ("validated runs skipped: edge "
                      f"'{model.chosen_resets[0].id}' has a nondeterministic reset, which "
                      "validated runs do not cover")
    if not set(result.statuses()) <= ended:
        return None, ("validated runs skipped: some runs of the sweep end "
                      f"{', '.join(sorted(set(result.statuses()) - ended))}, which a "
                      "validated run cannot follow to its end")
    journaled = {} if cells is None else {
        "cells": cells.cells, "journal": cells.journal, "resume": cells.resume,
        "force": cells.force, "executor": executor, "progress": progress}
    return validated_runs(model, free=_box(G), options=proof, workers=workers,
                          **journaled), ""


def _contradictions(H: HybridAutomaton, reach: ReachResult, checker, runs,
                    validated: ValidatedRuns | None) -> tuple[list, int]:
    """What the runs contradict (a guard, an invariant, a proof) and how many lie beyond
    the reach bounds."""
    contradictions, beyond = [], 0
    unreachable = set(validated.never_fired) if validated else set()
    until = set(validated.stop_at) if validated else set()
    for row in runs:
        found, out = _check_run(H, reach, checker, row)
        contradictions += found
        beyond += out
        if H.initial_mode in until:
            continue
        for k, ev in enumerate(row.get("events", ())):
            if ev["edge"] in unreachable:
                contradictions.append({
                    "kind": "unreachable_edge", "run": row.get("index"),
                    "point": dict(row.get("point", {})), "event": k + 1, "edge": ev["edge"],
                    "message": f"the run fires '{ev['edge']}', which the validated runs "
                               "proved unreachable from the initial set" +
                               (f" before {' or '.join(sorted(until))}" if until else "")})
                break
            if ev["target"] in until:
                break
    return contradictions, beyond



def _sequences(H: HybridAutomaton, runs) -> dict[tuple, dict]:
    out: dict[tuple, dict] = {}
    for row in runs:
        edges = [e["edge"] for e in row.get("events", ())]
        try:
            path, _ = split_self_loops(H.graph, edges)
        except ModelError:
            continue
        entry = out.get(path)
        if entry is None:
            out[path] = {"modes": list(row.get("modes", ())), "edges": list(path), "runs": 1,
                         "status": "", "example": dict(row.get("point", {}))}
        else:
            entry["runs"] += 1
    return out


def _check_run(H, reach: ReachResult, checker: _RunChecker, row) -> tuple[list, int]:
    index, point = row.get("index"), row.get("point", {})
    found = checker.check(index, row, point)
    edges = [e["edge"] for e in row.get("events", ())]
    bad = walk_error(H.graph, row.get("initial_mode") or H.initial_mode, edges)
    if bad is not None:
        found.append({"kind": "not_a_path", "run": index, "point": dict(point),
                      "event": bad[0] + 1, "message": bad[1]})
        return found, 0
    path, counts = split_self_loops(H.graph, edges)
    status, step, _ = reach.verdict(path)
    if status == "infeasible":
        found.append({"kind": "infeasible_sequence", "run": index, "point": dict(point),
                      "edges": list(path), "step": step, "edge": path[step - 1],
                      "message": f"the run takes '{path[step - 1]}' at step {step}, a "
                                 f"prefix that reachability proved impossible"})
    settings = reach.settings
    out = reach.sequence(path) is None or max(counts, default=0) > settings["self_loops"]
    return found, int(out and status != "infeasible")


def _replay(H, reach: ReachResult, base, t_end) -> tuple[list, list]:
    confirmed, missed = [], []
    for s in reach.sequences:
        w = s.witness
        if s.status != "feasible" or w is None:
            continue
        params = dict(base or {}, **{k: float(v) for k, v in w.parameters.items()})
        try:
            trace = simulate(H, parameters=params, initial={k: float(v) for k, v in
                                                              w.initial.items()},
                             mode=w.initial_mode, t_end=t_end)
        except HybridError as exc:
            missed.append({"edges": list(s.edges), "parameters": params,
                           "reason": f"the simulator refused the witness: {exc}"})
            continue
        fired = [e.edge for e in trace.events]
        path, _ = split_self_loops(H.graph, fired)
        entry = {"edges": list(s.edges), "modes": list(s.modes), "parameters": params,
                 "witness_edges": list(w.edges), "simulated_edges": fired}
        if path == s.edges:
            confirmed.append(entry)
            continue
        k = next((i for i, (a, b) in enumerate(zip(path, s.edges)) if a != b),
                 min(len(path), len(s.edges)))
        first = path[k] if k < len(path) else None
        entry.update({"step": k + 1, "expected": s.edges[k] if k < len(s.edges) else None,
                      "fired": first, "status": trace.status,
                      "reason": f"the simulator fired '{first}' where the witness took "
                                f"'{s.edges[k] if k < len(s.edges) else None}'"
                      if first else f"the run ended ({trace.status}) before step {k + 1}"})
        missed.append(entry)
    return confirmed, missed


def _compare(H, G, runs, base, engine, compare, workers, progress, t_end, tol):
    n = len(runs)
    count = n if compare is None else min(compare, n)
    if count == 0:
        return (), 0
    picked = sorted({round(k * (n - 1) / max(count - 1, 1)) for k in range(count)}) \
        if count < n else list(range(n))
    points = [runs[i]["point"] for i in picked]
    other = sweep(H, points, base=base, workers=workers, engine=engine, t_end=t_end,
                  progress=progress).runs
    out = []
    for i, b in zip(picked, other):
        reason = _disagreement(runs[i], b, tol)
        if reason:
            out.append({"run": runs[i]["index"], "point": dict(runs[i]["point"]),
                        "reason": reason})
    return tuple(out), len(picked)


def _disagreement(a, b, tol) -> str:
    if a["status"] != b["status"]:
        return f"status {a['status']} vs {b['status']}"
    ea, eb = a.get("events", ()), b.get("events", ())
    edges_a, edges_b = [e["edge"] for e in ea], [e["edge"] for e in eb]
    if edges_a != edges_b:
        k = next((i for i, (x, y) in enumerate(zip(edges_a, edges_b)) if x != y),
                 min(len(edges_a), len(edges_b)))
        return (f"event {k + 1}: {edges_a[k] if k < len(edges_a) else 'end'} vs "
                f"{edges_b[k] if k < len(edges_b) else 'end'}")
    for k, (x, y) in enumerate(zip(ea, eb)):
        if x["t"] is None or y["t"] is None or not math.isclose(x["t"], y["t"], rel_tol=0,
                                                                abs_tol=tol):
            return f"event {k + 1} ({x['edge']}): t = {x['t']!r} vs {y['t']!r}"
    return ""


def _box_witnesses(H, cov: Coverage, validated: ValidatedRuns | None, base, t_end
                   ) -> dict[str, dict]:
    """Simulated runs that fire edges the sweep missed but some validated box may fire.

    The centre and corners of each such box are simulated; a run that fires the edge is
    its witness (a real run from the initial set).
    """
    if validated is None:
        return {}
    out: dict[str, dict] = {}
    wanted = set(cov.unexercised) & set(validated.fired)
    for b in validated.boxes:
        targets = wanted.difference(out).intersection(e for edges, _ in b.runs for e in edges)
        if not targets:
            continue
        names = list(b.box)
        points = [{n: 0.5 * sum(b.box[n]) for n in names}]
        for corner in range(2 ** len(names)):
            points.append({n: b.box[n][(corner >> i) & 1] for i, n in enumerate(names)})
        for point in points:
            trace = simulate(H, parameters=dict(base or {}, **point), t_end=t_end)
            for e in targets & {ev.edge for ev in trace.events}:
                out[e] = {"kind": "witness", "confirmed": True, "sequence":
                          [ev.edge for ev in trace.events], "parameters": point,
                          "message": "a simulated run from the initial set fires it (found "
                                     "in a box where the validated runs may fire it)"}
            targets -= set(out)
            if not targets:
                break
    return out


def _explain(H, cov: Coverage, reach: ReachResult, confirmed, missed,
             validated: ValidatedRuns | None = None,
             box_witnesses: Mapping[str, dict] | None = None) -> Coverage:
    from dataclasses import replace

    from .checks import CheckContext
    from .findings import Verdict

    witnessed: dict[str, dict] = {}
    for entry, ok in [(c, True) for c in confirmed] + [(m, False) for m in missed]:
        for e in entry["witness_edges"]:
            witnessed.setdefault(e, {"kind": "witness", "confirmed": ok,
                                     "sequence": entry["edges"],
                                     "parameters": entry["parameters"]})
    ends: dict[str, list] = {}
    for prefix, v in reach.verdicts.items():
        ends.setdefault(prefix[-1], []).append(v.status)
    ctx = None
    out = {}
    for e in cov.unexercised:
        if e in witnessed:
            w = witnessed[e]
            out[e] = {**w, "message": "fired by a witness of the reachability, "
                      + ("confirmed by the simulator" if w["confirmed"] else
                         "which the simulator does not follow")}
            continue
        if box_witnesses and e in box_witnesses:
            out[e] = dict(box_witnesses[e])
            continue
        until = validated.stop_at if validated else ()
        if validated is not None and e in validated.never_fired and not until:
            ranges = ", ".join(f"{n} in [{lo:.6g}, {hi:.6g}]"
                               for n, (lo, hi) in validated.free.items())
            out[e] = {"kind": "unreachable", "proof": "validated_runs",
                      "boxes": len(validated.boxes),
                      "message": f"no run from the initial set ({ranges}) fires it: "
                                 f"validated runs over {len(validated.boxes)} boxes cover "
                                 "it, each followed to its end"}
            continue
        statuses = ends.get(e, [])
        if statuses and all(s == "infeasible" for s in statuses) and \
                _all_refuted(reach, e):
            out[e] = {"kind": "unreachable", "proof": "bounded",
                      "message": "every path to it within the bounds "
                      "has a prefix proved impossible from the initial set"}
            continue
        if ctx is None:
            ctx = CheckContext(H, timeout=float(reach.settings["timeout"]))
        edge = H.edge(e)
        verdict, _, _, _ = ctx.search([ctx.domain(edge.source), ctx.fires(e)])
        if verdict is Verdict.HOLDS:
            out[e] = {"kind": "dead", "message": f"its guard cannot hold in the domain of "
                      f"'{edge.source}'"}
        else:
            out[e] = {"kind": "undecided", "message": "no run, witness or proof reaches it "
                      "within the bounds"}
            if until:
                if e in validated.never_fired:
                    out[e]["before"] = {"modes": list(until), "proof": "validated_runs",
                                        "boxes": len(validated.boxes)}
                    out[e]["message"] += (f"; validated runs over {len(validated.boxes)} "
                                          "boxes prove it cannot fire before a run first "
                                          f"enters {' or '.join(until)}")
            elif validated is not None and e in validated.fired:
                boxes = sum(1 for b in validated.boxes
                            if any(e in edges for edges, _ in b.runs))
                out[e]["message"] += (f"; the validated runs may fire it in {boxes} boxes "
                                      "(branches where two events could not be separated), "
                                      "but no simulated run there does")
            elif validated is not None:
                share = 1.0 - validated.volume(decided=False)
                out[e]["message"] += (f"; validated runs decided {100 * share:.1f}% of the "
                                      "initial set" + (" without firing it"
                                                        if e not in validated.fired else ""))
    return replace(cov, explanations=out)


def _all_refuted(reach: ReachResult, edge: str) -> bool:
    """Every enumerated path through ``edge`` has a refuted prefix (and one exists)."""
    through = [s for s in reach.sequences if edge in s.edges]
    return bool(through) and all(s.status == "infeasible" and s.step <= s.edges.index(edge) + 1
                                 for s in through)
