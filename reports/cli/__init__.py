"""The ``hybrid`` command line: a thin layer over the library.

Each subcommand is a module of this package defining ``HELP``, ``add_arguments(parser)``
and ``run(args) -> int``. Errors in the user's input print one line on stderr and exit
with status 2; no traceback.

Example
-------
>>> main(["list"])  # doctest: +SKIP
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys

from hybrid.errors import HybridError

from .common import SafeOutput, UsageError, printable

__all__ = ["main", "COMMANDS"]

COMMANDS = ("list", "show", "check", "reach", "simulate", "sweep", "crosscheck", "calibrate",
            "report", "export")
"""Subcommands in the order ``hybrid --help`` lists them; module ``reports.cli.cmd_NAME``."""


def _modules():
    for name in COMMANDS:
        module_name = f"{__name__}.cmd_{name}"
        if importlib.util.find_spec(module_name) is not None:
            yield name, importlib.import_module(module_name)


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line: ``hybrid simulate: error: ... (see --help)``."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="hybrid", description="Declare, check, simulate and report on hybrid automata.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, module in _modules():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 findings, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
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
