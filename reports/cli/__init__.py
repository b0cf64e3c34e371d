"""The ``hybrid`` command line: a thin layer over the library.

Each subcommand is a module of this package defining ``add_arguments(parser)`` and
``run(args) -> int``; its one-line help is in :data:`COMMANDS`. Errors in the user's input
print one line on stderr and exit with status 2; no traceback.

Example
-------
>>> main(["list"])  # doctest: +SKIP
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from hybrid.code_cache import NO_CACHE_ENV
from hybrid.errors import HybridError

from .common import SafeOutput, UsageError, printable

__all__ = ["main", "COMMANDS"]

COMMANDS: dict[str, str] = {
    "list": "list the registered models",
    "show": "show a model's variables, parameters, modes and edges",
    "check": "check a model formally (z3): determinism, coverage, resets, flows, graph, Zeno",
    "reach": "enumerate mode sequences and decide them with bounded model checking (z3)",
    "simulate": "simulate a model and print its events, status and metrics",
    "sweep": "simulate a model over a parameter grid or Monte-Carlo samples (JSONL output, "
             "resumable, parallel)",
    "summary": "the distributions of a sweep file's metrics: histograms, case probabilities "
               "with confidence intervals",
    "crosscheck": "cross-validate simulation and reachability over a sweep (jumps, sequences, "
                  "engines)",
    "verify": "decide whether a run from the initial set can reach the forbidden set "
              "(flowpipes: safe, unsafe with a replayed run, or unknown)",
    "calibrate": "fit parameters to event times and state values of a targets file",
    "report": "write the full report of a model: index.html, report.md, report.json, sweep.jsonl",
    "export": "export a model as JSON, SpaceEx XML (with its .cfg) or Graphviz DOT",
}
"""Subcommand -> its one-line help, in the order ``hybrid --help`` lists them; each is the
module ``reports.cli.cmd_NAME``, imported only when that subcommand runs."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line: ``hybrid simulate: error: ... (see --help)``."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of ``hybrid``; with ``command``, the arguments of that subcommand only
    (its module is imported then, and no other: ``hybrid --help`` imports none)."""
    parser = _Parser(
        prog="hybrid", description="Declare, check, simulate and report on hybrid automata.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, text in COMMANDS.items():
        p = sub.add_parser(name, help=text, description=text)
        p.add_argument("--no-cache", action="store_true",
                       help="neither read nor write the compiled-code cache "
                            "($HYBRID_CACHE_DIR, else ~/.cache/hybrid-verify; "
                            "docs/performance.md)")
        if command is None or name == command:
            module = importlib.import_module(f"{__name__}.cmd_{name}")
            module.add_arguments(p)
            p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 findings, 2 bad input;
    ``verify``: 3 unknown)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    command = argv[0] if argv and argv[0] in COMMANDS else ""
    args = build_parser(command).parse_args(argv)
    if args.no_cache:  # in the environment, so that worker processes inherit it
        os.environ[NO_CACHE_ENV] = "1"
    stdout = sys.stdout
    sys.stdout = SafeOutput(stdout)
    try:
        return int(args._run(args) or 0)
    except (HybridError, UsageError) as exc:
        print(printable(f"hybrid {args.command}: error: {exc}"), file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except OSError as exc:  # a file that cannot be read or written: the user's to fix
        where = f"{exc.filename}: " if exc.filename else ""
        print(printable(f"hybrid {args.command}: error: {where}{exc.strerror or exc}"),
              file=sys.stderr)
        return 2
    except MemoryError:  # the limits should make this unreachable: still one line
        print(f"hybrid {args.command}: error: out of memory (the model or the options ask "
              "for more than this machine has)", file=sys.stderr)
        return 2
    except RecursionError:
        print(f"hybrid {args.command}: error: an expression is nested too deeply to "
              "process", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hybrid {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        sys.stdout = stdout


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
