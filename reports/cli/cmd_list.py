"""``hybrid list``: the registered models, their variants and a one-line summary."""
from __future__ import annotations

from hybrid.registry import available_models

from .common import print_json


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON")


def run(args) -> int:
    models = available_models()
    if args.json:
        print_json({name: {"variants": list(info.variants), "summary": info.summary,
                           "module": info.module} for name, info in models.items()})
        return 0
    width = max((len(n) for n in models), default=0)
    for name, info in models.items():
        variants = "" if info.variants in ((), ("default",)) else \
            f"  [{', '.join(info.variants)}]"
        print(f"{name:<{width}}  {info.summary}{variants}")
    return 0
