"""Time ``verify.check.check`` on every registered model and variant.

Usage::

    python benchmarks/bench_check.py [--repeat 3] [--timeout 2] [MODEL[:VARIANT] ...]

Prints, per model, the best and median wall-clock time over the repeats, the CPU time of
the best run, the number of solver queries and the finding counts. Target: the
synchronizer (``amt_synchronizer``) under 5 s on the project's 2-core machine. Wall time
grows when other processes share the cores; the CPU column shows the work itself.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time

from hybrid.registry import available_models, load_model
from verify.check import check


def references() -> list[str]:
    out = []
    for name, info in available_models().items():
        variants = info.variants
        out += [name] if variants == ("default",) else [f"{name}:{v}" for v in variants]
    return out


def measure(reference: str, repeat: int, timeout: float) -> dict:
    H = load_model(reference)
    walls, cpus, report = [], [], None
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        report = check(H, timeout=timeout)
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    best = min(range(repeat), key=walls.__getitem__)
    counts = {s: sum(1 for f in report.findings if f.severity == s)
              for s in ("error", "warning", "info")}
    return {"model": reference, "best": walls[best], "median": statistics.median(walls),
            "cpu": cpus[best], "queries": report.queries, **counts}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", help="model references (default: all)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=2.0, help="seconds per query")
    args = parser.parse_args(argv)
    rows = [measure(m, args.repeat, args.timeout) for m in (args.models or references())]
    print(f"{'model':<32} {'best s':>7} {'median s':>9} {'cpu s':>6} {'queries':>8} "
          f"{'errors':>7} {'warnings':>9} {'info':>5}")
    for r in rows:
        print(f"{r['model']:<32} {r['best']:7.2f} {r['median']:9.2f} {r['cpu']:6.2f} "
              f"{r['queries']:8d} {r['error']:7d} {r['warning']:9d} {r['info']:5d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
