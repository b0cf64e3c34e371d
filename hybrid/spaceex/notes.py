"""What SpaceEx cannot say, carried in ``<note>`` elements so that a round trip is exact.

SpaceEx has no place for units, descriptions, edge ids and priorities, impulses, mode
labels, terminal flags or auxiliary expressions. The exporter writes them into the
``<note>`` of the component, location or transition they belong to: the human-readable
description first, then one line ``hybrid-toolkit: {...}`` of JSON. SpaceEx, HyST and the
other tools treat notes as comments, so the file stays a plain SpaceEx model. Where the
SpaceEx text is written with auxiliaries expanded, the note also keeps the original
expression; on import the original is used only if it expands to exactly what the SpaceEx
text says (so a model edited in another tool is read as the SpaceEx text says, with a
warning).

Example
-------
>>> note = make_note("impact with the floor", {"id": "bounce", "priority": 1})
>>> print(note)
impact with the floor
hybrid-toolkit: {"id": "bounce", "priority": 1}
>>> read_note(note, source="ball.xml", line=12)
('impact with the floor', {'id': 'bounce', 'priority': 1})
"""
from __future__ import annotations

import json
import logging
from collections.abc import Mapping
from typing import Any

import sympy as sp

from ..automaton import Analysis, Auxiliary
from ..errors import ModelError, ParseError
from ..expressions import parse_expr
from ..model_json import _check_nesting
from .errors import SpaceExError

__all__ = ["MARKER", "make_note", "read_note", "Meta", "expand", "parse_original", "restore",
           "read_auxiliaries", "expansion", "read_analyses", "read_bounds"]

MARKER = "hybrid-toolkit:"
"""The prefix of the line of a note that carries the toolkit's data."""

logger = logging.getLogger(__name__)


def make_note(description: str, meta: Mapping[str, Any]) -> str:
    """Note text: the description, then the marker line with ``meta`` as JSON (if any)."""
    text = description.strip()
    if not meta:
        return text
    line = f"{MARKER} {json.dumps(dict(meta), ensure_ascii=False)}"
    return f"{text}\n{line}" if text else line


def read_note(note: str, *, source: str, line: int) -> tuple[str, dict[str, Any] | None]:
    """Split a note into its free text and the toolkit's data (None if it has none).

    Raises
    ------
    SpaceExError
        When the marker line is not a JSON object.
    """
    lines = note.splitlines()
    for i, row in enumerate(lines):
        if row.strip().startswith(MARKER):
            payload = row.strip()[len(MARKER):]
            try:
                _check_nesting(payload, source)
                meta = json.loads(payload, parse_constant=_refuse)
            except (ValueError, ModelError) as exc:
                raise SpaceExError(f"the {MARKER} line of a note is not valid JSON ({exc})",
                                   source=source, line=line) from None
            if not isinstance(meta, dict):
                raise SpaceExError(f"the {MARKER} line of a note is not a JSON object",
                                   source=source, line=line)
            return "\n".join(lines[:i] + lines[i + 1:]).strip(), meta
    return note.strip(), None


def _refuse(name: str):
    raise ValueError(f"non-finite number {name}")


class Meta:
    """Typed access to a note's data; a wrong type is refused naming the file and line."""

    def __init__(self, data: Mapping[str, Any] | None, *, source: str, line: int, where: str):
        self.data = dict(data or {})
        self.source, self.line, self.where = source, line, where

    def __bool__(self) -> bool:
        return bool(self.data)

    def fail(self, key: str, expected: str) -> None:
        raise SpaceExError(f"{self.where}: toolkit note field {key!r} must be {expected}, "
                           f"got {json.dumps(self.data.get(key))[:40]}", source=self.source,
                           line=self.line)

    def get(self, key: str, kind: type | tuple, default: Any = None) -> Any:
        value = self.data.get(key, default)
        if value is None:
            return default
        if isinstance(value, bool) and kind is not bool and bool not in (
                kind if isinstance(kind, tuple) else (kind,)):
            self.fail(key, _kind_name(kind))
        if not isinstance(value, kind):
            self.fail(key, _kind_name(kind))
        return value

    def text(self, key: str, default: str = "") -> str:
        return self.get(key, str, default)

    def sub(self, key: str, name: str) -> "Meta":
        """The nested object ``data[key][name]`` (empty if absent)."""
        table = self.get(key, dict, {})
        entry = table.get(name)
        if entry is not None and not isinstance(entry, dict):
            self.fail(key, "an object of objects")
        return Meta(entry, source=self.source, line=self.line, where=self.where)


def _kind_name(kind) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    names = {str: "a string", dict: "an object", list: "an array", bool: "true or false",
             int: "an integer", float: "a number"}
    return " or ".join(names.get(k, k.__name__) for k in kinds)


def expand(expr: sp.Basic, aux: Mapping[sp.Symbol, sp.Basic]) -> sp.Basic:
    """Replace auxiliary symbols by their (already fully expanded) definitions."""
    return expr.xreplace(dict(aux)) if aux and hasattr(expr, "xreplace") else expr


def parse_original(original: Any, names: Mapping[str, sp.Basic], *, boolean: bool, what: str,
                   meta: Meta) -> sp.Basic | None:
    """Parse an expression a note keeps (toolkit grammar); None, with a warning, if unreadable."""
    if original is None:
        return None
    if not isinstance(original, str):
        meta.fail(what, "expression text")
    try:
        return parse_expr(original, names, boolean=boolean)
    except ParseError as exc:
        logger.warning("%s:%s: %s: the toolkit note's expression is unreadable (%s); using "
                       "the SpaceEx text", meta.source, meta.line, what, exc)
        return None


def restore(original: Any, spaceex: sp.Basic, names: Mapping[str, sp.Basic],
            aux: Mapping[sp.Symbol, sp.Basic], *, boolean: bool, what: str,
            meta: Meta) -> sp.Basic:
    """The note's original expression if it expands to the SpaceEx one, else the latter.

    Parameters
    ----------
    original : str or None
        The expression text the note keeps (toolkit grammar), or None.
    spaceex : sympy expression
        What the SpaceEx text says.
    names, aux
        The model's names (auxiliaries included) and the expanded auxiliaries.
    """
    expr = parse_original(original, names, boolean=boolean, what=what, meta=meta)
    if expr is None:
        return spaceex
    full = expand(expr, aux)
    same = full == spaceex or (not boolean and sp.simplify(full - spaceex) == 0)
    if not same:
        logger.warning("%s:%s: %s: the SpaceEx text (%s) differs from the toolkit note (%s); "
                       "using the SpaceEx text", meta.source, meta.line, what, spaceex, full)
        return spaceex
    return expr


# -- the model-level note -------------------------------------------------------------------
def read_auxiliaries(meta: Meta, names: dict[str, sp.Symbol]) -> list[Auxiliary]:
    raw = meta.get("auxiliaries", list, [])
    entries = []
    for i, a in enumerate(raw):
        entry = Meta(a if isinstance(a, dict) else None, source=meta.source, line=meta.line,
                     where=f"{meta.where} auxiliary {i}")
        if not isinstance(a, dict) or not entry.text("name").isidentifier():
            meta.fail("auxiliaries", "an array of {name, expr, unit, description}")
        names[entry.text("name")] = sp.Symbol(entry.text("name"), real=True)
        entries.append(entry)
    out = []
    for entry in entries:
        expr = parse_original(entry.text("expr"), names, boolean=False,
                              what=f"auxiliary {entry.text('name')!r}", meta=entry)
        if expr is None:
            continue
        out.append(Auxiliary(entry.text("name"), names[entry.text("name")], expr,
                             entry.text("unit"), entry.text("description")))
    return out


def expansion(aux: list[Auxiliary]) -> dict[sp.Symbol, sp.Basic]:
    done: dict[sp.Symbol, sp.Basic] = {}
    for _ in range(len(aux) + 1):
        done = {a.symbol: expand(a.expr, done) for a in aux}
    return done


def read_analyses(meta: Meta) -> list[Analysis]:
    out = []
    for i, a in enumerate(meta.get("analyses", list, [])):
        entry = Meta(a if isinstance(a, dict) else None, source=meta.source, line=meta.line,
                     where=f"{meta.where} analysis {i}")
        grid = entry.get("grid", dict, {})
        metrics = entry.get("metrics", list, [])
        if not all(isinstance(v, str) for v in grid.values()) or \
                not all(isinstance(m, str) for m in metrics):
            meta.fail("analyses", "analyses with text grids and metric names")
        out.append(Analysis(entry.text("name"), entry.text("title"), grid, tuple(metrics),
                            entry.text("x"), entry.get("group", str), entry.text("description")))
    return out


def read_bounds(meta: Meta) -> tuple:
    bounds = meta.get("bounds", list, [None, None])
    if len(bounds) != 2 or not all(b is None or (isinstance(b, (int, float))
                                                 and not isinstance(b, bool)) for b in bounds):
        meta.fail("bounds", "[lower, upper] (null for none)")
    return tuple(bounds)
