"""The million-engagement Monte-Carlo of issue 17: killed once, resumed, checked.

Runs, from the command line as a user would,

    hybrid sweep amt_synchronizer --sample 'dtheta0=uniform:-pi/N:pi/N' \\
        --sample 'Fs=normal:150:10' --runs RUNS --seed 2026 --fields metrics \\
        --out DIR/mc.jsonl --workers 2

kills its whole process group with SIGKILL after ``--kill-after`` seconds, runs the same
command with ``--resume`` to the end, and prints

* the wall time of each part and their sum (the figure the issue's 10 minutes are about),
  and the CPU time of the resumed part's process tree (the killed part's workers are not
  waited for by anyone, so their CPU time cannot be read);
* the peak resident memory of the process tree, summed over its processes from
  ``/proc/PID/status`` every ``--every`` seconds;
* the file's check: every index from 0 to RUNS - 1 exactly once, and ``--replay`` runs
  (evenly spaced) simulated again one by one with ``hybrid.simulate`` giving the same
  point, status and metrics.

Run from the repository root (about 8 minutes on 2 cores, plus 2 for the replay)::

    python benchmarks/bench_monte_carlo.py --out /tmp/mc1m
    hybrid summary /tmp/mc1m/mc.jsonl --case clutch_case --metric t_sum --metric I_max \\
        --plot docs/monte-carlo-1m.png

A smaller study for a quick look: ``--runs 50000 --kill-after 10``.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

SEED = 2026


def command(out: Path, runs: int) -> list[str]:
    return [sys.executable, "-m", "reports.cli", "sweep", "amt_synchronizer",
            "--sample", "dtheta0=uniform:-pi/N:pi/N", "--sample", "Fs=normal:150:10",
            "--runs", str(runs), "--seed", str(SEED), "--fields", "metrics",
            "--out", str(out), "--workers", "2", "--no-progress"]


def tree_rss_kb(root: int) -> int:
    """Resident memory (kB) of ``root`` and every process descending from it."""
    parents: dict[int, int] = {}
    rss: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            text = Path(f"/proc/{entry}/status").read_text()
        except OSError:
            continue
        fields = dict(line.split(":", 1) for line in text.splitlines() if ":" in line)
        parents[int(entry)] = int(fields.get("PPid", "0"))
        rss[int(entry)] = int(fields.get("VmRSS", "0 kB").split()[0])
    tree, grew = {root}, True
    while grew:
        more = {p for p, pp in parents.items() if pp in tree} - tree
        tree |= more
        grew = bool(more)
    return sum(rss.get(p, 0) for p in tree)


class Watch:
    """Polls a process tree's resident memory in a thread; ``peak`` is the largest sum."""

    def __init__(self, pid: int, every: float):
        self.pid, self.every, self.peak = pid, every, 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            self.peak = max(self.peak, tree_rss_kb(self.pid))
            self._stop.wait(self.every)

    def stop(self) -> int:
        self._stop.set()
        self._thread.join()
        return self.peak


def part(args: list[str], kill_after: float | None, every: float) -> tuple[float, float, int]:
    """(wall seconds, CPU seconds of the waited tree, peak tree RSS kB) of one command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.Popen(args, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    watch = Watch(proc.pid, every)
    try:
        out, err = proc.communicate(timeout=kill_after)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
    wall = time.perf_counter() - t0
    peak = watch.stop()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if kill_after is None and proc.returncode != 0:
        raise SystemExit(f"the resumed sweep failed: {err.strip()}")
    last = (out or err or "").strip().splitlines()
    print(last[-1] if last else f"(killed after {wall:.0f} s)", file=sys.stderr)
    return wall, cpu, peak


def check(path: Path, runs: int, replay: int) -> tuple[int, int]:
    """(lines checked, runs replayed); raises SystemExit on a missing, doubled or
    different run."""
    from hybrid import load_model, simulate
    seen = bytearray(runs)
    stride = max(1, runs // max(1, replay))
    chosen: dict[int, dict] = {}
    with path.open(encoding="utf-8") as f:
        next(f)  # the journal's header
        for n, line in enumerate(f, start=2):
            row = json.loads(line)
            i = row["index"]
            if seen[i]:
                raise SystemExit(f"{path}: run {i} appears twice (line {n})")
            seen[i] = 1
            if i % stride == 0:
                chosen[i] = row
    if not all(seen):
        raise SystemExit(f"{path}: {seen.count(0)} runs missing, the first {seen.index(0)}")
    H = load_model("amt_synchronizer")
    for i, row in chosen.items():
        tr = simulate(H, parameters={**H.parameter_values, **row["point"]})
        again = json.loads(json.dumps({"status": tr.status, "metrics": tr.metrics}))
        if again != {"status": row["status"], "metrics": row["metrics"]}:
            raise SystemExit(f"{path}: run {i} simulated again differs: {again} != {row}")
    return runs, len(chosen)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1_000_000)
    ap.add_argument("--kill-after", type=float, default=180.0,
                    help="seconds before the first part is killed (default 180)")
    ap.add_argument("--every", type=float, default=1.0, help="memory poll period, s")
    ap.add_argument("--replay", type=int, default=101, help="runs simulated again")
    ap.add_argument("--out", type=Path, required=True, help="a folder for mc.jsonl")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "mc.jsonl"
    path.unlink(missing_ok=True)
    base = command(path, args.runs)
    print("$ hybrid", " ".join(base[3:]), file=sys.stderr)
    w1, _, m1 = part(base, args.kill_after, args.every)
    with path.open(encoding="utf-8") as f:
        first = sum(1 for _ in f) - 1
    w2, c2, m2 = part(base + ["--resume"], None, args.every)
    lines, replayed = check(path, args.runs, args.replay)
    print(f"runs                        {args.runs:>12,}")
    print(f"written before the kill     {first:>12,}")
    print(f"wall, killed part (s)       {w1:>12.1f}")
    print(f"wall, resumed part (s)      {w2:>12.1f}")
    print(f"wall, total (s)             {w1 + w2:>12.1f}")
    print(f"CPU, resumed part (s)       {c2:>12.1f}")
    print(f"peak tree RSS (MB)          {max(m1, m2) / 1024:>12.0f}")
    print(f"file: every index once      {lines:>12,}  ({path.stat().st_size / 1e6:.0f} MB)")
    print(f"replayed one by one, equal  {replayed:>12,}")
    print(f"(python {sys.version.split()[0]}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f} at the end)")


if __name__ == "__main__":
    main()
