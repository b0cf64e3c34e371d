"""Helpers shared by the subcommands: loading a model reference, writing output safely."""
from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

from hybrid.automaton import HybridAutomaton
from hybrid.registry import load_model

__all__ = ["UsageError", "load", "add_model_argument", "add_init_argument", "print_json",
           "write_atomic"]


class UsageError(Exception):
    """Bad command-line input that argparse cannot see (exit status 2)."""


def load(reference: str, *, init: str | None = None) -> HybridAutomaton:
    """Load a model reference; errors propagate as one-line ``HybridError``.

    ``init`` is the ``--init`` option: an initial condition for SpaceEx model files.
    """
    return load_model(reference) if init is None else load_model(reference, init=init)


def add_model_argument(parser) -> None:
    """The positional MODEL argument every subcommand takes."""
    parser.add_argument("model", help="NAME[:VARIANT], a .py file with build(), or a model file")


def add_init_argument(parser) -> None:
    """The ``--init`` option of the subcommands that load a model."""
    parser.add_argument("--init", metavar="CONDITION", default=None,
                        help="initial condition of a SpaceEx .xml model, in the syntax of "
                             "the .cfg's initially (e.g. \"loc(sys)==fall & h == 10 & "
                             "v == 0\"); replaces the .cfg beside it")


def print_json(data: Any) -> None:
    """Print JSON to stdout with a stable key order."""
    json.dump(data, sys.stdout, indent=2, ensure_ascii=False, allow_nan=False)
    sys.stdout.write("\n")


def write_atomic(path: str | os.PathLike, content: str | bytes) -> None:
    """Write a file in one step: a temporary beside it, then a rename. No partial files."""
    path = Path(path)
    if path.parent and not path.parent.exists():
        raise UsageError(f"{path}: directory {path.parent} does not exist")
    mode = "wb" if isinstance(content, bytes) else "w"
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as fh:
            fh.write(content)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
