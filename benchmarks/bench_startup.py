"""What a user feels at the command line: start-up, compilation, sweep cost per run.

Each figure is the CPU time of a ``hybrid`` command's whole process tree (the command and
the worker processes it waits for: ``resource.getrusage(RUSAGE_CHILDREN)`` around the
run; the least of three runs), measured three ways side by side in one run:

* ``no cache``: ``--no-cache``, every process compiles the model (the path before the
  compiled-code cache);
* ``cold``: an empty cache folder (compiles and writes the cache);
* ``warm``: the cache folder the cold run left.

Rows: ``hybrid simulate amt_synchronizer --json``; ``hybrid list``; ``hybrid show
bouncing_ball``; the fixed cost of ``hybrid sweep amt_synchronizer`` (a 1-point sweep);
the marginal CPU per engagement of the exact engine (batches of runs as arrays, the
sweep's default), of the same engine one run at a time (``--engine exact-scalar``, the
path before the batch engine) and of the numeric engine (a 1,001-point sweep, 301 for the
numeric engine, minus a 101-point one, over the difference; warm only: without the cache
each sweep compiles the modes it visits, which are not quite the same); the paper's
21 x 100 study with ``--workers 2`` (wall time too), batch and scalar. ``--report`` adds
``hybrid report amt_synchronizer`` (about a minute per column).

Run from the repository root::

    python benchmarks/bench_startup.py            # about 6 minutes on 2 cores
    python benchmarks/bench_startup.py --report   # + the report, about 10 minutes more
"""
from __future__ import annotations

import argparse
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HYBRID = [sys.executable, "-m", "reports.cli"]
REPEAT = 3
"""Each figure is the least of this many runs (this machine's CPU time varies by tens of
per cent from one process to the next)."""
GRID = "dtheta0=-pi/N:pi/N:{n}"


def timed(args: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(CPU seconds of the process tree, wall seconds) of one command; it must succeed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(HYBRID + args, env=env, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"failed: hybrid {' '.join(args)}: {done.stderr.strip()}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall


def sweep(n: int, out: Path, engine: str = "exact", workers: int = 1) -> list[str]:
    return ["sweep", "amt_synchronizer", "--grid", GRID.format(n=n), "--engine", engine,
            "--workers", str(workers), "--out", str(out), "--force", "--no-progress"]


def measure(column: str, work: Path, report: bool) -> dict[str, float]:
    cache = work / "cache"  # the cold column empties it before each row, warm reuses it
    env = {**os.environ, "HYBRID_CACHE_DIR": str(cache)}
    extra = ["--no-cache"] if column == "no cache" else []
    rows: dict[str, float] = {}

    def best(args: list[str], fresh: bool = False) -> tuple[float, float]:
        """The least CPU and wall time of REPEAT runs (a cold run empties the cache first)."""
        times = []
        for _ in range(REPEAT):
            if fresh and column == "cold":
                shutil.rmtree(cache, ignore_errors=True)
            times.append(timed(args + extra, env))
        return min(t[0] for t in times), min(t[1] for t in times)

    def run(name: str, args: list[str], fresh: bool = False) -> tuple[float, float]:
        cpu, wall = best(args, fresh)
        rows[name] = cpu
        return cpu, wall

    run("simulate amt_synchronizer --json", ["simulate", "amt_synchronizer", "--json"],
        fresh=True)
    run("list", ["list"])
    run("show bouncing_ball", ["show", "bouncing_ball"])
    one, _ = run("sweep fixed cost (1 run)", sweep(1, work / "s1.jsonl"), fresh=True)
    for engine, more in (("exact", 1001), ("exact-scalar", 1001), ("numeric", 301)):
        if column != "warm":  # without the cache either sweep compiles what it visits
            rows[f"ms per engagement, {engine}"] = math.nan
            continue
        cpu, _ = best(sweep(more, work / f"s{more}-{engine}.jsonl", engine))
        base, _ = best(sweep(101, work / f"s101-{engine}.jsonl", engine))
        rows[f"ms per engagement, {engine}"] = 1000 * (cpu - base) / (more - 101)
    rows["ratio numeric / exact"] = (rows["ms per engagement, numeric"]
                                     / rows["ms per engagement, exact"])
    if column == "cold":
        shutil.rmtree(cache, ignore_errors=True)
    study = ["sweep", "amt_synchronizer", "--grid", "Fs=100:300:21", "--grid",
             GRID.format(n=100), "--workers", "2", "--out", str(work / "study.jsonl"),
             "--force", "--no-progress"]
    cpu, wall = best(study, fresh=True)
    rows["21 x 100 study --workers 2, CPU"] = cpu
    rows["21 x 100 study --workers 2, wall"] = wall
    cpu, wall = best(study + ["--engine", "exact-scalar"], fresh=True)
    rows["the same, exact-scalar, CPU"] = cpu
    rows["the same, exact-scalar, wall"] = wall
    if report:
        if column == "cold":
            shutil.rmtree(cache, ignore_errors=True)
        out = work / f"report-{column.replace(' ', '-')}"
        cpu, wall = timed(["report", "amt_synchronizer", "-o", str(out)] + extra, env)
        rows["report amt_synchronizer, CPU"] = cpu
        rows["report amt_synchronizer, wall"] = wall
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--report", action="store_true", help="also time hybrid report")
    args = ap.parse_args()
    columns = ("no cache", "cold", "warm")
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        work = Path(tmp)
        results = {}
        for column in columns:
            print(f"measuring: {column} ...", file=sys.stderr, flush=True)
            results[column] = measure(column, work, args.report)
    names = list(results["no cache"])
    width = max(len(n) for n in names)
    print(f"{'seconds of CPU (process tree) unless said':{width}}  "
          + "  ".join(f"{c:>9}" for c in columns) + "  no cache / warm")
    for name in names:
        values = [results[c][name] for c in columns]
        ratio = values[0] / values[2] if values[2] else math.nan
        print(f"{name:{width}}  " + "  ".join(f"{v:9.3f}" for v in values)
              + f"  {ratio:8.1f}x")
    print(f"(python {sys.version.split()[0]}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f} at the end)")


if __name__ == "__main__":
    main()
