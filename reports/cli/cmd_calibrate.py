"""``hybrid calibrate MODEL --targets FILE [--fit NAME]...``: least-squares calibration."""
from __future__ import annotations

from hybrid.calibrate import calibrate, load_targets

from .common import add_init_argument, add_model_argument, load, print_json


def add_arguments(parser) -> None:
    add_model_argument(parser)
    add_init_argument(parser)
    parser.add_argument("--targets", required=True, help="TOML file of targets and fit bounds")
    parser.add_argument("--fit", action="append", metavar="NAME",
                        help="fit only this parameter (repeatable; default: all in the file)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    progress = parser.add_mutually_exclusive_group()
    progress.add_argument("--progress", dest="progress", action="store_true", default=None,
                          help="count the evaluations and show the cost on stderr (default: on "
                          "a terminal)")
    progress.add_argument("--no-progress", dest="progress", action="store_false")


def _fmt(x) -> str:
    return "—" if x is None else f"{x:.6g}"


def run(args) -> int:
    H = load(args.model, init=args.init, cfg=args.cfg)
    spec = load_targets(args.targets)
    from hybrid.jobs import progress_bar
    with progress_bar(None, 0, args.progress, "calibrate", unit="evaluation") as bar:
        def show(count: int, cost: float) -> None:
            bar.update(1)
            bar.set_postfix_str(f"cost {cost:.4g}", refresh=False)
        result = calibrate(H, spec, fit=args.fit, progress=None if bar is None else show)
    if args.json:
        print_json(result.to_json())
        return 0
    print(f"{'parameter':<12} {'start':>12} {'fitted':>12}  unit")
    for name, value in result.values.items():
        print(f"{name:<12} {spec.start[name]:>12.6g} {value:>12.6g}  {H.parameter(name).unit}")
    print()
    print(f"{'target':<48} {'value':>10} {'simulated':>10} {'residual':>9} {'weight':>6}")
    for row in result.rows:
        res = "missing" if row["residual"] is None else f"{row['residual']:.2f}"
        print(f"{row['name'][:48]:<48} {_fmt(row['target']):>10} {_fmt(row['simulated']):>10} "
              f"{res:>9} {row['weight']:>6g}")
    print(f"\ncost {result.cost:.6g} after {result.nfev} evaluations: {result.message}")
    return 0
