"""Throughput of the exact engine, the numeric engine and a plain solve_ivp loop.

Runs, side by side in one process, the same parameter sweep of a built-in model through
``simulate(engine="exact")``, ``simulate_batch`` (the batch exact engine, all runs in one
call; its traces are checked equal to the scalar ones), ``simulate(engine="numeric")``
and (for the bouncing ball and the water tank) a hand-written ``scipy.integrate.solve_ivp``
event loop that computes the same events and nothing else, then prints runs per second
and the ratios. Compilation is done once before timing and reported separately. With
``--sweep`` it also times ``hybrid.sweep`` (JSON lines, process pool) on the model's grid.

Usage::

    python benchmarks/bench_engines.py                       # ball, tank, synchronizer
    python benchmarks/bench_engines.py --model bouncing_ball --runs 2000
    python benchmarks/bench_engines.py --model amt_synchronizer --sweep --workers 2

Timings are the best of ``--repeat`` passes (the machine may be shared).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hybrid.batch import simulate_batch  # noqa: E402
from hybrid.compiled import compile_automaton  # noqa: E402
from hybrid.grid import parse_grid  # noqa: E402
from hybrid.registry import load_model  # noqa: E402
from hybrid.simulation import simulate  # noqa: E402
from hybrid.sweeps import sweep  # noqa: E402

GRIDS = {
    "bouncing_ball": ["h0=1:10:{n}"],
    "water_tank": ["x10=0.1:2:{n}"],
    "thermostat": ["x0=18.5:21.5:{n}"],
    "amt_synchronizer": ["Fs=100:300:21", "dtheta0=-pi/N:pi/N:{m}"],
}


# -- hand-written baselines: the same events, nothing else --------------------------
def plain_ball(p, n_events, t_end):
    g, e = p["g"], p["e"]

    def hit(t, y):
        return y[0]
    hit.terminal, hit.direction = True, -1
    t, y, times = 0.0, [p["h0"], p["v0"]], []
    while len(times) < n_events and t < t_end:
        sol = solve_ivp(lambda t, y: [y[1], -g], (t, t_end), y, method="DOP853",
                        rtol=1e-12, atol=1e-12, events=hit)
        if sol.status != 1:
            break
        t = sol.t_events[0][0]
        h, v = sol.y_events[0][0]
        times.append(t)
        y = [0.0, -e * v]
    return times


def plain_tank(p, n_events, t_end):
    w, v1, v2, r1, r2 = p["w"], p["v1"], p["v2"], p["r1"], p["r2"]

    def low2(t, y):
        return y[1] - r2

    def low1(t, y):
        return y[0] - r1
    for ev in (low1, low2):
        ev.terminal, ev.direction = True, -1
    t, y, mode, times = 0.0, [p["x10"], p["x20"]], 1, []
    while len(times) < n_events and t < t_end:
        if mode == 1:
            sol = solve_ivp(lambda t, y: [w - v1, -v2], (t, t_end), y, method="DOP853",
                            rtol=1e-12, atol=1e-12, events=low2)
        else:
            sol = solve_ivp(lambda t, y: [-v1, w - v2], (t, t_end), y, method="DOP853",
                            rtol=1e-12, atol=1e-12, events=low1)
        if sol.status != 1:
            break
        t, y = sol.t_events[0][0], list(sol.y_events[0][0])
        times.append(t)
        mode = 3 - mode
    return times


BASELINES = {"bouncing_ball": plain_ball, "water_tank": plain_tank}


def interleaved(tasks, repeat):
    """Best time of each task over ``repeat`` rounds; the tasks alternate within a round,
    so that a change of load on a shared machine affects them alike."""
    seconds = {label: float("inf") for label in tasks}
    outputs = {}
    for _ in range(repeat):
        for label, fn in tasks.items():
            start = time.perf_counter()
            outputs[label] = fn()
            seconds[label] = min(seconds[label], time.perf_counter() - start)
    return seconds, outputs


def bench_model(name, runs, repeat, numeric_runs):
    H = load_model(name)
    start = time.perf_counter()
    compile_automaton(H)
    compile_s = time.perf_counter() - start
    n = runs if name != "amt_synchronizer" else 100
    texts = [t.format(n=n, m=max(1, runs // 21)) for t in GRIDS[name]]
    points = list(parse_grid(H, texts))
    sub = points[:numeric_runs] if numeric_runs else points
    params = [dict(H.parameter_values, **pt) for pt in points]
    simulate(H, parameters=params[0], engine="numeric")

    def run(engine, chosen):
        return [simulate(H, parameters=p, engine=engine) for p in chosen]

    baseline = BASELINES.get(name)
    traces = run("exact", params)
    tasks = {"exact": lambda: run("exact", params),
             "exact batch": lambda: simulate_batch(H, params),
             "numeric": lambda: run("numeric", params[:len(sub)])}
    if baseline is not None:
        tasks["plain solve_ivp"] = lambda: [baseline(p, len(tr.events), 100.0)
                                            for p, tr in zip(params, traces)]
    seconds, outputs = interleaved(tasks, repeat)
    for point, a, b in zip(points, traces, outputs["numeric"]):
        worst = max((abs(x.t - y.t) for x, y in zip(a.events, b.events)), default=0.0)
        if [e.edge for e in a.events] != [e.edge for e in b.events] or worst > 1e-9:
            print(f"  warning: engines disagree at {point}", file=sys.stderr)
    if [tr.to_json() for tr in outputs["exact batch"]] != [tr.to_json() for tr in traces]:
        print("  warning: the batch engine's traces differ from the scalar ones",
              file=sys.stderr)
    for tr, ts in zip(traces, outputs.get("plain solve_ivp", ())):
        if len(ts) != len(tr.events) or any(abs(a - e.t) > 1e-9 for a, e in zip(ts, tr.events)):
            print("  warning: plain loop differs", file=sys.stderr)
    rows = [(label, len(sub) if label == "numeric" else len(params), seconds[label])
            for label in tasks]
    t_exact = seconds["exact"]
    events = sum(len(tr.events) for tr in traces) / len(traces)
    print(f"\n{name}: {len(params)} runs ({', '.join(texts)}), {events:.1f} events/run, "
          f"compile {compile_s:.2f} s")
    rate_exact = len(params) / t_exact
    print(f"  {'engine':<16} {'runs':>6} {'seconds':>9} {'runs/s':>10} {'exact is':>10}")
    for label, count, secs in rows:
        rate = count / secs
        print(f"  {label:<16} {count:>6} {secs:>9.3f} {rate:>10.1f} "
              f"{rate_exact / rate:>9.1f}x")
    return rate_exact


def bench_sweep(name, workers):
    H = load_model(name)
    texts = [t.format(n=2100, m=100) for t in GRIDS[name]]
    grid = parse_grid(H, texts)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sweep.jsonl"
        start = time.perf_counter()
        result = sweep(name, grid, out=out, workers=workers, progress=False)
        seconds = time.perf_counter() - start
        size = out.stat().st_size
    print(f"\nsweep {name} ({', '.join(texts)}): {len(result)} runs on {workers} worker(s) in "
          f"{seconds:.2f} s = {len(result) / seconds:.0f} runs/s (JSONL {size / 1e6:.1f} MB, "
          f"compilation included); statuses {result.statuses()}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", action="append", choices=sorted(GRIDS))
    parser.add_argument("--runs", type=int, default=500)
    parser.add_argument("--numeric-runs", type=int, default=0,
                        help="time the numeric engine on the first N runs only")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sweep", action="store_true", help="also time hybrid.sweeps")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args(argv)
    models = args.model or ["bouncing_ball", "water_tank", "amt_synchronizer"]
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, {os.cpu_count()} CPUs; "
          f"best of {args.repeat}")
    for name in models:
        numeric_runs = args.numeric_runs or (200 if name == "amt_synchronizer" else 0)
        bench_model(name, args.runs, args.repeat, numeric_runs)
        if args.sweep and name == "amt_synchronizer":
            bench_sweep(name, args.workers)
    return 0


if __name__ == "__main__":
    sys.exit(main())
