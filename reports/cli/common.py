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

__all__ = ["UsageError", "load", "print_json", "write_atomic"]


class UsageError(Exception):
    """Bad command-line input that argparse cannot see (exit status 2)."""


def load(reference: str) -> HybridAutomaton:
    """Load a model reference; errors propagate as one-line ``HybridError``."""
    return load_model(reference)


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
