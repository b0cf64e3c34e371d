"""Validated runs over the synchronizer's initial set: boxes, decided share, time (not a test).

Usage::

    python benchmarks/bench_validated.py                          # a 0.5 N x 1e-4 rad box
    python benchmarks/bench_validated.py --whole --max-boxes 12000 --workers 2
    python benchmarks/bench_validated.py --whole --stop-at S13    # until the clutch gear
    python benchmarks/bench_validated.py --line 100               # Fs = 100 N, every dtheta0
    python benchmarks/bench_validated.py --cell 70                # one cell of the journaled proof

The whole initial set is Fs in [100, 300] N and dtheta0 in [-pi/N, pi/N]. Prints the
boxes run, whether every box was decided, the share of the initial set left undecided,
the edges that fire in decided boxes, those that fire in none, the commonest reasons a
box stayed undecided, and the seconds.
"""
from __future__ import annotations

import argparse
import collections
import math
import time

from hybrid import load_model
from verify.validated import DEFAULT_MAX_BOXES, validated_runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--whole", action="store_true",
                        help="the whole initial set instead of a small box")
    parser.add_argument("--max-boxes", type=int, default=DEFAULT_MAX_BOXES)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--stop-at", action="append", default=[], metavar="MODE",
                        help="stop the runs where they first enter MODE")
    parser.add_argument("--line", type=float, metavar="FS",
                        help="Fs fixed at FS newtons, every tooth position")
    parser.add_argument("--cell", type=int, metavar="INDEX",
                        help="one cell of the 64 x 64 grid of the whole set that `hybrid "
                             "crosscheck --prove --journal` explores (dtheta0 major, Fs minor)")
    args = parser.parse_args()
    if args.cell is not None:
        return _cell(args.cell, args.max_boxes)
    H = load_model("amt_synchronizer")
    N = H.parameter_values["N"]
    whole = {"Fs": (100.0, 300.0), "dtheta0": (-math.pi / N, math.pi / N)}
    if args.line is not None:
        H = H.with_parameters({**H.parameter_values, "Fs": args.line})
        free = {"dtheta0": whole["dtheta0"]}
    else:
        free = whole if args.whole else {"Fs": (100.0, 100.5), "dtheta0": (0.0, 1e-4)}
    start = time.perf_counter()
    r = validated_runs(H, free=free, max_boxes=args.max_boxes, workers=args.workers,
                       stop_at=args.stop_at)
    took = time.perf_counter() - start
    until = f" until {' or '.join(args.stop_at)}" if args.stop_at else ""
    fixed = f" at Fs = {args.line} N" if args.line is not None else ""
    print(f"validated runs {free}{fixed}{until}: boxes run {r.settings['boxes_run']}, boxes kept "
          f"{len(r.boxes)}, complete {r.complete}, undecided share "
          f"{100 * r.volume(decided=False):.4f} %, {took:.0f} s")
    print(f"fire in decided boxes ({len(r.fired)}): {' '.join(sorted(r.fired))}")
    print(f"sequences ({len(r.sequences)}): "
          + "; ".join(" ".join(s) for s in list(r.sequences)[:4])
          + (" ..." if len(r.sequences) > 4 else ""))
    silent = [e for e in r.edge_ids if e not in r.fired]
    print(f"fire in no decided box ({len(silent)}): {' '.join(silent)}")
    reasons = collections.Counter(b.reason.split(" near ")[0] for b in r.undecided)
    for reason, n in reasons.most_common(5):
        print(f"    {n:>6} undecided: {reason}")


def _cell(index: int, max_boxes: int) -> None:
    from verify.validated import ProofOptions
    from verify.validated.cells import DEFAULT_CELLS, cell_boxes
    from verify.validated.explore import explore
    H = load_model("amt_synchronizer")
    N = H.parameter_values["N"]
    bounds = {"dtheta0": (-math.pi / N, math.pi / N), "Fs": (100.0, 300.0)}
    cell = cell_boxes(bounds, DEFAULT_CELLS)[index]
    options = ProofOptions(t_end=100.0, max_boxes=max_boxes)
    start = time.perf_counter()
    boxes, count = explore(H, bounds, cell, options)
    took = time.perf_counter() - start
    area = math.prod(hi - lo for lo, hi in cell)
    left = sum(math.prod(hi - lo for lo, hi in b.box.values()) for b in boxes if not b.decided)
    print(f"cell {index} {dict(zip(bounds, cell))}: boxes run {count}, complete "
          f"{left == 0}, undecided share {100 * left / area:.2f} %, {took:.0f} s")


if __name__ == "__main__":
    main()
