"""Helpers shared by the subcommands: loading a model reference, writing output safely."""
from __future__ import annotations

import json
import sys
from typing import TYPE_CHECKING, Any

from hybrid.io import write_atomic

if TYPE_CHECKING:  # pragma: no cover
    from hybrid.automaton import HybridAutomaton

__all__ = ["UsageError", "load", "add_model_argument", "add_init_argument", "print_json",
           "write_atomic", "printable", "SafeOutput"]


class UsageError(Exception):
    """Bad command-line input that argparse cannot see (exit status 2)."""


def load(reference: str, *, init: str | None = None, cfg: str | None = None
         ) -> "HybridAutomaton":
    """Load a model reference; errors propagate as one-line ``HybridError``.

    ``init`` and ``cfg`` are the ``--init`` and ``--cfg`` options: an initial condition
    and a configuration file for SpaceEx model files. A registered model (no file of that
    name exists) comes from the process's cache (:func:`hybrid.jobs.worker_model`), so
    that a sweep or a cross-check that loads the same reference again builds it once; a
    model file is read afresh (it may have been edited since).
    """
    options = {k: v for k, v in (("init", init), ("cfg", cfg)) if v is not None}
    if not options and not _names_a_file(reference):
        from hybrid.jobs import worker_model
        return worker_model(reference)
    from hybrid.registry import load_model
    return load_model(reference, **options)


def _names_a_file(reference: str) -> bool:
    """Whether ``reference`` (``PATH`` or ``PATH:VARIANT``) names an existing file."""
    from pathlib import Path
    head = reference.rpartition(":")[0] if ":" in reference else reference
    return any(Path(p).exists() for p in (reference, head) if p)


def add_model_argument(parser) -> None:
    """The positional MODEL argument every subcommand takes."""
    parser.add_argument("model", help="NAME[:VARIANT] of a registered model, a model file "
                        "(.json, SpaceEx .xml), or a .py file defining build(); a .py file "
                        "is run as Python code, so name only files you trust")


def add_init_argument(parser) -> None:
    """The ``--init`` and ``--cfg`` options of the subcommands that load a SpaceEx model
    in their own process."""
    parser.add_argument("--init", metavar="CONDITION", default=None,
                        help="initial condition of a SpaceEx .xml model, in the syntax of "
                             "the .cfg's initially (e.g. \"loc(sys)==fall & h == 10 & "
                             "v == 0\"); replaces the .cfg's")
    parser.add_argument("--cfg", metavar="FILE", default=None,
                        help="configuration of a SpaceEx .xml model (default: the .cfg "
                             "with the model's name beside it)")


def print_json(data: Any) -> None:
    """Print JSON to stdout with a stable key order."""
    json.dump(data, sys.stdout, indent=2, ensure_ascii=False, allow_nan=False)
    sys.stdout.write("\n")


_CONTROL = {c: f"\\x{c:02x}" for c in (*range(0x00, 0x20), *range(0x7f, 0xa0))
            if c not in (0x09, 0x0a)}


def printable(text: str) -> str:
    """``text`` with control characters (ANSI escape sequences, carriage returns, C1
    controls) shown as ``\\xNN`` instead of acting on the terminal; tab and newline stay.

    >>> printable("red\\x1b[31m text")
    'red\\\\x1b[31m text'
    """
    return text.translate(_CONTROL)


class SafeOutput:
    """A text stream that writes through :func:`printable`: what a model says (a
    description, a unit) can never move the cursor, recolour or retitle the terminal."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        self._stream.write(printable(text))
        return len(text)

    def writelines(self, lines) -> None:
        for line in lines:
            self.write(line)

    def __getattr__(self, name):
        return getattr(self._stream, name)
