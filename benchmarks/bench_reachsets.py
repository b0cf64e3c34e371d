"""The ARCH gearbox benchmark (GRBX01, GRBX02) with ``hybrid verify``, beside the anchors.

For each instance, under the simulator's urgent reading and under SpaceEx's may reading
(``--semantics may``): the wall time and the CPU time of the whole ``hybrid verify
gearbox:INSTANCE --json`` process (start-up and imports included; the least of three runs,
warm compiled-code cache, Python's bytecode cache on as it is by default: the children run
without ``PYTHONDONTWRITEBYTECODE``, which some shells set and which makes every run compile
the toolkit's modules again, about 0.15 s), the time ``verify_safety`` itself reports, the verdict, the
number of boxes (sets) of the flowpipe, the enclosures of the impulse ``I`` and of the
meshing time, and the range 1,000 simulations from the box reach, with how far each
enclosure sticks out of it. Beside them, the times the ARCH-COMP 2026 report gives for
CORA and JuliaReach (../shared/benchmarks/gearbox.md), **measured on the participants'
machines, not this one**, and the ratio of ours to theirs.

Run from the repository root::

    python benchmarks/bench_reachsets.py            # about 40 s
"""
from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

from hybrid.registry import load_model
from hybrid.simulation import simulate

HYBRID = [sys.executable, "-m", "reports.cli"]
REPEAT = 3
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
"""The children's environment: Python's default bytecode cache, as a user's shell has it."""
RUNS = 1000
ANCHORS = {"GRBX01": {"CORA": 2.28, "JuliaReach": 2.89},
           "GRBX02": {"CORA": 2.44, "JuliaReach": 3.15}}
"""Seconds, ARCH-COMP 2026 linear-dynamics report, on the participants' machines."""


def timed(args: list[str]) -> tuple[float, float, str]:
    """(CPU seconds of the process tree, wall seconds, stdout) of one command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(HYBRID + args, capture_output=True, text=True, check=False,
                          env=ENV)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 1, 3):
        raise SystemExit(f"failed: hybrid {' '.join(args)}: {done.stderr.strip()}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall, done.stdout


def simulated_ranges(instance: str, start: dict) -> dict[str, tuple[float, float]]:
    """The range of I and of the meshing time over 1,000 runs from random points."""
    H = load_model(f"gearbox:{instance}")
    rng = np.random.default_rng(1)
    I, t = [], []
    for _ in range(RUNS):
        x = {n: float(rng.uniform(lo, hi)) for n, (lo, hi) in start.items()}
        tr = simulate(H, initial=x, t_end=0.3)
        I.append(tr.final["I"])
        t.append(tr.t_end)
    return {"I": (min(I), max(I)), "t": (min(t), max(t))}


def main() -> None:
    timed(["verify", "gearbox", "--json"])   # fill the compiled-code and bytecode caches
    print(f"{'instance':<8} {'reading':<7} {'verdict':<7} {'wall s':>7} {'CPU s':>6} "
          f"{'verify s':>8} {'sets':>5}  {'CORA s*':>7} {'ratio':>6}  {'JuliaReach s*':>13} "
          f"{'ratio':>6}")
    details, reached = [], {}
    for semantics in ("urgent", "may"):
        for instance, anchor in ANCHORS.items():
            args = ["verify", f"gearbox:{instance}", "--json", "--semantics", semantics]
            runs = [timed(args) for _ in range(REPEAT)]
            cpu = min(r[0] for r in runs)
            wall = min(r[1] for r in runs)
            out = json.loads(runs[0][2])
            print(f"{instance:<8} {semantics:<7} {out['verdict']:<7} {wall:>7.2f} {cpu:>6.2f} "
                  f"{out['seconds']:>8.3f} {out['sets']:>5}  {anchor['CORA']:>7.2f} "
                  f"{wall / anchor['CORA']:>6.2f}  {anchor['JuliaReach']:>13.2f} "
                  f"{wall / anchor['JuliaReach']:>6.2f}")
            start = {n: tuple(v) for n, v in out["initial"][0]["state"].items() if v[1] > v[0]}
            if instance not in reached:
                reached[instance] = simulated_ranges(instance, start)
            details.append((instance, semantics, out["modes"]["meshed"]["bounds"]))
    print("* on the ARCH-COMP participants' machines, not this one; ratio: our wall time "
          "over theirs. urgent: the simulator's reading (every edge fires as soon as its "
          "guard holds); may: SpaceEx's (may-transitions)")
    print()
    print(f"{'instance':<8} {'reading':<7} {'':<6} {'enclosure':>25} "
          f"{f'{RUNS} simulations':>25} {'out low':>8} {'out high':>8}")
    for instance, semantics, bounds in details:
        for name, label in (("I", "I"), ("t", "t_mesh")):
            lo, hi = bounds[name]
            a, b = reached[instance][name]
            span = b - a
            print(f"{instance:<8} {semantics:<7} {label:<6} [{lo:.9f}, {hi:.9f}] "
                  f"[{a:.9f}, {b:.9f}] {100 * (a - lo) / span:>7.1f}% "
                  f"{100 * (hi - b) / span:>7.1f}%")


if __name__ == "__main__":
    main()
