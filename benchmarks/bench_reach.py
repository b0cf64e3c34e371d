"""Timing of reachability and cross-validation on the synchronizer (not a test).

Usage::

    python benchmarks/bench_reach.py            # reach, default bounds, with and without --free
    python benchmarks/bench_reach.py --crosscheck dtheta0=-pi/N:pi/N:100 Fs=100:300:21

Prints the counts (graph paths, feasible, infeasible, unknown), solver queries and
seconds of each configuration.
"""
from __future__ import annotations

import argparse
import time

from hybrid import load_model
from verify.crosscheck import crosscheck
from verify.reach import reach

FREE = ("dtheta0=-pi/N:pi/N", "Fs=100:300")


def bench_reach(model: str) -> None:
    H = load_model(model)
    for label, free in (("defaults", ()), ("free " + " ".join(FREE), FREE)):
        start = time.perf_counter()
        r = reach(H, free=list(free) or None)
        took = time.perf_counter() - start
        print(f"reach {model} [{label}]: {r.counts} queries={r.queries} {took:.1f} s")


def bench_crosscheck(model: str, grid: list[str]) -> None:
    start = time.perf_counter()
    r = crosscheck(load_model(model), grid=grid, progress=False)
    took = time.perf_counter() - start
    print(f"crosscheck {model} {' '.join(grid)}: runs={r.runs} ok={r.ok} "
          f"contradictions={len(r.contradictions)} "
          f"disagreements={len(r.engine_disagreements)}/{r.engines_compared} "
          f"sequences={len(r.simulated_sequences)} coverage={r.coverage.percent()} "
          f"{took:.1f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="amt_synchronizer")
    parser.add_argument("--crosscheck", nargs="+", metavar="AXIS")
    args = parser.parse_args()
    if args.crosscheck:
        bench_crosscheck(args.model, args.crosscheck)
    else:
        bench_reach(args.model)


if __name__ == "__main__":
    main()
