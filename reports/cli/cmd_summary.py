"""``hybrid summary FILE.jsonl``: the distributions of a sweep's metrics.

Reads the sweep file line by line (``hybrid sweep ... --out FILE``, either ``--fields``)
and prints, for each numeric metric, the mean with its 95 % confidence interval, the
deviation, quantiles and extremes; for each categorical metric (strings, and the metrics
named by ``--case``) the probability of each value with its 95 % Wilson interval.
``--plot`` draws the histograms and the case probabilities; ``--json`` prints the summary
as JSON (histograms included).
"""
from __future__ import annotations

import json
import math

from hybrid.summary import summarize

from .cmd_simulate import plot_format
from .common import UsageError, write_atomic


def add_arguments(parser) -> None:
    parser.add_argument("file", metavar="FILE.jsonl", help="a sweep's output (--out)")
    parser.add_argument("--metric", action="append", metavar="NAME",
                        help="a metric to summarise (repeatable; default: all)")
    parser.add_argument("--case", action="append", default=[], metavar="NAME",
                        help="a metric to count by value, such as clutch_case (repeatable)")
    parser.add_argument("--bins", type=int, default=50, metavar="N",
                        help="histogram bins (default 50)")
    parser.add_argument("--plot", metavar="FILE", help="draw the histograms (.svg or .png)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")


def _g(x: float) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.6g}"


def run(args) -> int:
    fmt = plot_format(args.plot)
    if args.bins < 1:
        raise UsageError("--bins must be at least 1")
    s = summarize(args.file, metrics=args.metric, cases=args.case, bins=args.bins)
    if fmt is not None:
        from reports.figures import figure_bytes, plot_summary
        try:
            fig = plot_summary(s, title=f"{args.file}: {s.runs:,} runs")
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        write_atomic(args.plot, figure_bytes(fig, fmt))
    if args.json:
        print(json.dumps(s.to_json(), indent=1, allow_nan=False, default=_g))
        return 0
    statuses = ", ".join(f"{n:,} {k}" for k, n in s.statuses.items())
    print(f"{args.file}: {s.runs:,} runs "
          f"({statuses})")
    if s.numeric:
        print(f"{'metric':<22} {'n':>9} {'mean':>11} {'mean 95 %':>25} {'std':>10} "
              f"{'min':>10} {'5 %':>10} {'50 %':>10} {'95 %':>10} {'max':>10}")
        for m in s.numeric.values():
            q = m.quantiles
            print(f"{m.name:<22} {m.n:>9,} {_g(m.mean):>11} "
                  f"{'[' + _g(m.low) + ', ' + _g(m.high) + ']':>25} {_g(m.std):>10} "
                  f"{_g(m.minimum):>10} {_g(q.get('5%')):>10} {_g(q.get('50%')):>10} "
                  f"{_g(q.get('95%')):>10} {_g(m.maximum):>10}")
    for c in s.cases.values():
        print(f"{c.name} (of {c.n:,} runs):")
        for value, (k, p, lo, hi) in c.values.items():
            print(f"  {value:<12} {k:>9,}  {100 * p:6.2f} %  95 % [{100 * lo:.2f}, "
                  f"{100 * hi:.2f}] %")
    return 0
