"""``hybrid show MODEL``: the automaton as text, JSON (DESIGN.md keys) or Graphviz DOT."""
from __future__ import annotations

import sys

from hybrid.automaton import HybridAutomaton
from hybrid.dot import to_dot
from hybrid.model_json import to_dict
from hybrid.printing import format_automaton

from .common import add_init_argument, add_model_argument, load, print_json


def add_arguments(parser) -> None:
    add_model_argument(parser)
    parser.add_argument("--format", choices=("text", "json", "dot"), default="text")
    add_init_argument(parser)


def describe(H: HybridAutomaton) -> dict:
    """The ``show --format json`` document: parameters keyed by name (DESIGN.md)."""
    data = to_dict(H)
    data["parameters"] = {p.name: {"value": p.value, "unit": p.unit, "description": p.description,
                                   **({"source": p.source} if p.source else {})}
                          for p in H.parameters}
    data["graph"] = {"modes": len(H.modes), "edges": len(H.edges),
                     "self_loops": sum(1 for e in H.edges if e.is_self_loop)}
    return data


def run(args) -> int:
    H = load(args.model, init=args.init, cfg=args.cfg)
    if args.format == "json":
        print_json(describe(H))
    elif args.format == "dot":
        sys.stdout.write(to_dot(H))
    else:
        print(format_automaton(H))
    return 0
