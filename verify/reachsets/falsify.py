"""Counterexamples: simulated runs from the initial set that enter the forbidden set.

:func:`candidates` lists initial points to try, most promising first (the centres and
corners of the boxes whose flowpipe meets the forbidden set, then points drawn from the
whole initial set with a fixed seed, so that the same question gets the same answer);
:func:`first_hit` finds where a simulated run first enters the forbidden set (its events'
states and its segments sampled densely); :func:`replay` runs a point with both engines
and keeps it only when both enter the forbidden set: a counterexample is never reported
on the word of one integrator.

Example
-------
>>> from hybrid.registry import load_model
>>> from verify.reachsets.start import starts
>>> from verify.reachsets.regions import parse_forbidden, RegionTest
>>> H = load_model("gearbox")
>>> (s,) = starts(H)
>>> tests = region_tests(H, parse_forbidden("I >= 16", H.names, ["free", "meshed"]))
>>> found = replay(H, candidates([s], [s], 4)[0], tests, horizon=0.3, max_jumps=50)
>>> found["hit"]["mode"], found["hit"]["t"] > 0.14, sorted(found["replays"])
('meshed', True, ['exact', 'numeric'])
"""
from __future__ import annotations

import functools
import itertools
from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from hybrid.automaton import HybridAutomaton
from hybrid.jobs import model_reference, run_unordered, worker_model
from hybrid.simulation import simulate
from hybrid.trace import Trace

from .regions import RegionTest
from .start import Start

__all__ = ["Point", "candidates", "first_hit", "replay", "replay_first", "region_tests",
           "time_symbol", "SAMPLES_PER_SEGMENT", "SEED"]

SAMPLES_PER_SEGMENT = 64
"""States sampled along each segment of a simulated run."""
SEED = 20261223
"""The seed of the random initial points (fixed: the same question, the same points)."""
MAX_DRAWS = 20
"""Random draws per point wanted (draws outside a polyhedral initial region are dropped)."""

Point = tuple[str, dict[str, float], dict[str, float]]
"""An initial point: mode, state values, free parameter values (names -> numbers)."""


def time_symbol(H: HybridAutomaton) -> sp.Symbol:
    """The symbol ``t`` of regions: the state variable ``t`` if the model has one, else
    the global time."""
    return H.names.get("t", sp.Symbol("t", real=True))


def region_tests(H: HybridAutomaton, regions) -> tuple[list[RegionTest], bool]:
    """A test per region over the state variables (and ``t`` when it is not one of
    them: then the second value is True and ``t`` is the last column)."""
    t = time_symbol(H)
    extra = t not in H.state_symbols
    variables = H.state_symbols + ((t,) if extra else ())
    values = H.parameter_substitution()
    return [RegionTest(r, variables, values) for r in regions], extra


def candidates(all_starts: Sequence[Start], near: Sequence[Start], count: int) -> list[Point]:
    """Up to ``count`` initial points: the centre and corners of each box of ``near``
    (those whose flowpipe meets the forbidden set), then seeded random points spread over
    ``all_starts`` (in proportion to their volume)."""
    out: list[Point] = []

    def add(s: Start, values: dict[str, float]) -> None:
        point = _point(s, values)
        if s.holds(point[1]):   # a corner of a polyhedron's box may lie outside it
            out.append(point)
    for s in near:
        add(s, {n: 0.5 * (lo + hi) for n, (lo, hi) in s.free.items()})
        free = list(s.free.items())
        if len(free) <= 10:
            for ends in itertools.product((0, 1), repeat=len(free)):
                add(s, {n: iv[e] for (n, iv), e in zip(free, ends)})
        if len(out) >= count:
            return out[:count]
    rng = np.random.default_rng(SEED)
    volumes = np.array([_volume(s) for s in all_starts], dtype=float)
    weights = volumes / volumes.sum() if volumes.sum() > 0 else None
    for _ in range(MAX_DRAWS * count):
        if len(out) >= count:
            break
        s = all_starts[int(rng.choice(len(all_starts), p=weights))]
        add(s, {n: float(rng.uniform(lo, hi)) for n, (lo, hi) in s.free.items()})
    return out


def _volume(s: Start) -> float:
    return float(np.prod([hi - lo for lo, hi in s.free.values()])) if s.free else 0.0


def _point(s: Start, free_values: dict[str, float]) -> Point:
    params = {n: free_values.get(n, lo) for n, (lo, _) in s.parameters.items()}
    state = {n: free_values.get(n, lo) for n, (lo, _) in s.state.items()}
    state.update(s.values_at(params))   # initial values the model computes from them
    return s.mode, state, params


def first_hit(trace: Trace, tests: Sequence[RegionTest], t_extra: bool) -> dict | None:
    """Where ``trace`` first enters a forbidden region: ``{t, mode, state}``, or None."""
    names = trace.variables

    def check(mode: str, t: float, x) -> dict | None:
        point = list(x) + ([t] if t_extra else [])
        if any(test.at_point(mode, point) for test in tests):
            return {"t": float(t), "mode": mode,
                    "state": {n: float(v) for n, v in zip(names, x)}}
        return None

    found = check(trace.initial_mode, 0.0, [trace.initial[n] for n in names])
    if found:
        return found
    for seg in trace.segments:
        for t, x in zip(*seg.sample(SAMPLES_PER_SEGMENT)):
            found = check(seg.mode, t, x)
            if found:
                return found
    for ev in trace.events:
        found = check(ev.target, ev.t, [ev.post[n] for n in names])
        if found:
            return found
    # the final state is at t_end, except for a Zeno run: there t_end is the estimated
    # accumulation time and the final state the one after the last event
    t_final = trace.events[-1].t if trace.status == "zeno" and trace.events else trace.t_end
    return check(trace.final_mode, t_final, [trace.final[n] for n in names])


def replay(H: HybridAutomaton, point: Point, tests: tuple[list[RegionTest], bool], *,
           horizon: float, max_jumps: int) -> dict | None:
    """The counterexample of ``point`` when the runs of both engines from it enter the
    forbidden set: ``initial``, ``mode``, ``parameters``, the exact run's ``events`` (up
    to the hit), its
    first forbidden state ``hit``, and each engine's ``replays`` (time, mode); else None."""
    mode, state, params = point
    found, replays, events = None, {}, []
    for engine in ("exact", "numeric"):
        trace = simulate(H, parameters=params, initial=state, mode=mode, t_end=horizon,
                         engine=engine, max_events=max_jumps)
        hit = first_hit(trace, *tests)
        if hit is None:
            return None
        replays[engine] = {"t": hit["t"], "mode": hit["mode"], "status": trace.status}
        if engine == "exact":
            found, events = hit, [e.to_json() for e in trace.events if e.t <= hit["t"]]
    return {"initial": dict(state), "mode": mode, "parameters": dict(params),
            "events": events, "hit": found, "replays": replays}


def replay_first(H: HybridAutomaton, points: Sequence[Point], regions, *, horizon: float,
                 max_jumps: int, workers: int = 1) -> tuple[dict | None, int]:
    """The counterexample of the first of ``points`` (in their order) that has one
    (:func:`replay`), and how many points were tried up to it. With ``workers > 1`` the
    points are replayed in batches of ``4 * workers`` on a process pool, and the first
    counterexample of the first batch that has one is taken: the same answer as one
    process gives.

    >>> from hybrid.registry import load_model
    >>> from verify.reachsets.start import starts
    >>> from verify.reachsets.regions import parse_forbidden
    >>> H = load_model("gearbox")
    >>> (s,) = starts(H)
    >>> regions = parse_forbidden("I >= 16", H.names, ["free", "meshed"])
    >>> found, tried = replay_first(H, candidates([s], [s], 3), regions, horizon=0.3,
    ...                             max_jumps=50)
    >>> tried, found["hit"]["mode"]
    (1, 'meshed')
    """
    ref = model_reference(H) if workers > 1 and len(points) > 1 else None
    if ref is None:
        tests = region_tests(H, regions)
        for k, point in enumerate(points):
            found = replay(H, point, tests, horizon=horizon, max_jumps=max_jumps)
            if found:
                return found, k + 1
        return None, len(points)
    values = dict(H.parameter_values)
    batch = 4 * workers
    for first in range(0, len(points), batch):
        chunk = points[first:first + batch]
        results: dict[int, dict | None] = {}
        run_unordered(((k, _replay_job, (ref, values, tuple(regions), p, horizon, max_jumps))
                       for k, p in enumerate(chunk)), results.__setitem__, workers=workers)
        for k in range(len(chunk)):
            if results[k]:
                return results[k], first + k + 1
    return None, len(points)


@functools.lru_cache(maxsize=4)
def _worker_setup(ref: str, values: tuple, regions: tuple):
    H = worker_model(ref).with_parameters(dict(values))
    return H, region_tests(H, regions)


def _replay_job(ref: str, values: Mapping, regions: tuple, point: Point, horizon: float,
                max_jumps: int) -> dict | None:
    """One point's replay in a worker process (the model loaded once per process)."""
    H, tests = _worker_setup(ref, tuple(sorted(values.items())), regions)
    return replay(H, point, tests, horizon=horizon, max_jumps=max_jumps)
