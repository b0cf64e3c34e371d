"""The JSON model format: load and save automata as data, never as code.

The schema is documented in docs/model-format.md. Expressions are strings read by the
restricted parser of :mod:`hybrid.expressions`; nothing in a file reaches ``eval``,
``exec`` or ``sympify``. Files larger than :data:`MAX_BYTES`, nested deeper than
:data:`MAX_NESTING`, or with keys the schema does not know are refused with a message that
names the file and the place.

Example
-------
>>> from hybrid.registry import load_model
>>> H = load_model("bouncing_ball")
>>> text = dumps(H)
>>> loads(text) == H
True
"""
from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from typing import Any

import sympy as sp

from .automaton import Analysis, Auxiliary, Edge, HybridAutomaton, Mode, Parameter, Variable
from .errors import ModelError, ParseError, StructureError
from .expressions import parse_expr, to_text
from .io import read_text, write_atomic
from .sets import Region, Specification

__all__ = ["load", "loads", "dump", "dumps", "to_dict", "from_dict", "FORMAT", "VERSION",
           "MAX_BYTES", "MAX_NESTING"]

FORMAT = "hybrid-automaton"
VERSION = 1
MAX_BYTES = 4 * 1024 * 1024
"""Largest model file accepted (4 MiB)."""
MAX_NESTING = 12
"""Deepest nesting of JSON objects and arrays accepted."""

_TOP_KEYS = {"format", "version", "name", "description", "variant", "variables",
             "parameters", "auxiliaries", "modes", "edges", "initial", "analyses",
             "specification"}
_VARIABLE_KEYS = {"name", "unit", "bounds", "description"}
_PARAMETER_KEYS = {"name", "value", "unit", "description", "source", "input_range"}
_AUX_KEYS = {"name", "expr", "unit", "description"}
_MODE_KEYS = {"id", "label", "flow", "invariant", "terminal", "description"}
_EDGE_KEYS = {"id", "source", "target", "guard", "reset", "priority", "impulse",
              "description", "urgent", "choose"}
_INITIAL_KEYS = {"mode", "state", "set"}
_REGION_KEYS = {"mode", "condition"}
_SPECIFICATION_KEYS = {"forbidden", "horizon"}
_ANALYSIS_KEYS = {"name", "title", "grid", "metrics", "x", "group", "description"}


# -- saving ------------------------------------------------------------------------------
def to_dict(H: HybridAutomaton) -> dict[str, Any]:
    """The JSON-ready dictionary of an automaton (keys in schema order)."""
    def emap(m: Mapping) -> dict[str, str]:
        return {str(k): to_text(v) for k, v in m.items()}

    out: dict[str, Any] = {"format": FORMAT, "version": VERSION, "name": H.name}
    if H.description:
        out["description"] = H.description
    if H.variant:
        out["variant"] = H.variant
    out["variables"] = [{"name": v.name, "unit": v.unit, "bounds": list(v.bounds),
                         "description": v.description} for v in H.variables]
    out["parameters"] = [{"name": p.name, "value": p.value, "unit": p.unit,
                          "description": p.description,
                          **({"source": p.source} if p.source else {}),
                          **({"input_range": [b if math.isfinite(b) else None
                                              for b in p.input_range]}
                             if p.is_input else {})}
                         for p in H.parameters]
    if H.auxiliaries:
        out["auxiliaries"] = [{"name": a.name, "expr": to_text(a.expr), "unit": a.unit,
                               "description": a.description} for a in H.auxiliaries]
    out["modes"] = [{"id": m.id, "label": m.label, "flow": emap(m.flow),
                     "invariant": to_text(m.invariant), "terminal": m.terminal,
                     "description": m.description} for m in H.modes]
    out["edges"] = [{"id": e.id, "source": e.source, "target": e.target,
                     "guard": to_text(e.guard), "reset": emap(e.reset),
                     "priority": e.priority,
                     "impulse": None if e.impulse is None else to_text(e.impulse),
                     "description": e.description, "urgent": e.urgent,
                     **({"choose": {str(x): [None if b is None else to_text(b) for b in bounds]
                                    for x, bounds in e.choose.items()}} if e.choose else {})}
                    for e in H.edges]
    out["initial"] = {"mode": H.initial_mode, "state": emap(H.initial)}
    if H.initial_set:
        out["initial"]["set"] = _regions(H.initial_set)
    if H.specification:
        out["specification"] = {"forbidden": _regions(H.specification.forbidden)}
    if H.specification.horizon is not None:
        out.setdefault("specification", {})["horizon"] = H.specification.horizon
    if H.analyses:
        out["analyses"] = [{"name": a.name, "title": a.title, "grid": dict(a.grid),
                            "metrics": list(a.metrics), "x": a.x, "group": a.group,
                            "description": a.description} for a in H.analyses]
    return out


def _regions(regions) -> list[dict[str, Any]]:
    return [{"mode": r.mode, "condition": to_text(r.condition)} for r in regions]


def dumps(H: HybridAutomaton) -> str:
    """The automaton as JSON text (indented, stable key order)."""
    return json.dumps(to_dict(H), indent=2, ensure_ascii=False) + "\n"


def dump(H: HybridAutomaton, path: str | os.PathLike) -> None:
    """Write the automaton to ``path`` atomically (no partial file on failure)."""
    write_atomic(path, dumps(H))


# -- loading -----------------------------------------------------------------------------
class _Reader:
    """Walks the decoded JSON, checking types and keys; errors name file and place."""

    def __init__(self, source: str):
        self.source = source
        self._parsed: dict = {}  # generated models repeat their expressions many times

    def fail(self, where: str, message: str) -> None:
        raise ModelError(f"{self.source}: {where}: {message}")

    def obj(self, value: Any, where: str, keys: set[str], required: set[str]) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"expected an object, got {type(value).__name__}")
        unknown = sorted(set(value) - keys)
        if unknown:
            self.fail(where, f"unknown key {unknown[0]!r} (allowed: {', '.join(sorted(keys))})")
        missing = sorted(required - set(value))
        if missing:
            self.fail(where, f"missing key {missing[0]!r}")
        return value

    def array(self, value: Any, where: str) -> list:
        if not isinstance(value, list):
            self.fail(where, f"expected an array, got {type(value).__name__}")
        return value

    def string(self, value: Any, where: str, *, optional: bool = False) -> str:
        if value is None and optional:
            return ""
        if not isinstance(value, str):
            self.fail(where, f"expected a string, got {type(value).__name__}")
        return value

    def number(self, value: Any, where: str, *, optional: bool = False):
        if value is None and optional:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"expected a number, got {json.dumps(value)[:40]}")
        if isinstance(value, int) and value.bit_length() > 1023:
            self.fail(where, "number outside the range of a double")
        return value

    def expr(self, text: Any, where: str, names: Mapping[str, sp.Basic], *, boolean: bool):
        text = self.string(text, where)
        key = (text, boolean, id(names))
        hit = self._parsed.get(key)
        if hit is not None and hit[0] is names:
            return hit[1]
        try:
            expr = parse_expr(text, names, boolean=boolean)
        except ParseError as exc:
            self.fail(where, str(exc))
        self._parsed[key] = (names, expr)
        return expr


def _check_nesting(text: str, source: str) -> None:
    depth, in_string, escaped = 0, False, False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > MAX_NESTING:
                raise ModelError(f"{source}: nested deeper than {MAX_NESTING} levels")
        elif ch in "]}":
            depth -= 1


def loads(text: str, *, source: str = "<string>") -> HybridAutomaton:
    """Build an automaton from JSON text; raises ``ModelError`` naming ``source``.

    A leading byte-order mark (as some Windows editors write) is ignored.
    """
    text = text.removeprefix("\ufeff")
    if len(text.encode("utf-8", errors="replace")) > MAX_BYTES:
        raise ModelError(f"{source}: file larger than {MAX_BYTES // (1024 * 1024)} MiB")
    _check_nesting(text, source)
    try:
        data = json.loads(text, parse_constant=_refuse_constant, parse_float=_finite_float,
                          object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise ModelError(f"{source}: not valid JSON: {exc.msg} at line {exc.lineno} "
                         f"column {exc.colno}") from None
    except ValueError as exc:
        raise ModelError(f"{source}: {exc}") from None
    return from_dict(data, source=source)


def _refuse_constant(name: str):
    raise ValueError(f"non-finite number {name} is not allowed")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"number {text[:40]} is outside the range of a double")
    return value


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r} in one object")
        out[key] = value
    return out


def load(path: str | os.PathLike) -> HybridAutomaton:
    """Load a JSON model file (see docs/model-format.md).

    The file must be a regular file of at most :data:`MAX_BYTES` bytes of UTF-8 (a
    leading byte-order mark is allowed); :func:`hybrid.io.read_text` reads it.
    """
    text = read_text(path, max_bytes=MAX_BYTES, what="model file")
    return loads(text, source=str(path))


def from_dict(data: Any, *, source: str = "<dict>") -> HybridAutomaton:
    """Build an automaton from the decoded JSON structure."""
    r = _ModelReader(source)
    top = r.obj(data, "top level", _TOP_KEYS, {"format", "name", "variables", "modes",
                                                "initial"})
    if top["format"] != FORMAT:
        r.fail("format", f"expected {FORMAT!r}, got {top['format']!r}")
    version = top.get("version", VERSION)
    if version != VERSION:
        r.fail("version", f"this toolkit reads version {VERSION}, got {version!r}")
    name = r.string(top["name"], "name")
    variables = [r.variable(v, i) for i, v in enumerate(r.array(top["variables"],
                                                                  "variables"))]
    parameters = [r.parameter(p, i) for i, p in enumerate(r.array(top.get("parameters", []),
                                                                    "parameters"))]
    auxiliaries = r.auxiliaries(r.array(top.get("auxiliaries", []), "auxiliaries"))
    modes = [r.mode(m, i) for i, m in enumerate(r.array(top["modes"], "modes"))]
    edges = [r.edge(e, i) for i, e in enumerate(r.array(top.get("edges", []), "edges"))]
    init = r.obj(top["initial"], "initial", _INITIAL_KEYS, {"mode", "state"})
    analyses = [r.analysis(a, i) for i, a in enumerate(r.array(top.get("analyses", []),
                                                                "analyses"))]
    initial_set = r.regions(init.get("set", []), "initial.set")
    spec = r.obj(top.get("specification", {}), "specification", _SPECIFICATION_KEYS, set())
    forbidden = r.regions(spec.get("forbidden", []), "specification.forbidden")
    horizon = r.number(spec.get("horizon"), "specification.horizon", optional=True)
    if horizon is not None and not horizon > 0:
        r.fail("specification.horizon", f"must be a positive number of time units, got "
               f"{horizon}")
    try:
        return HybridAutomaton(
            name=name, description=r.string(top.get("description"), "description",
                                             optional=True),
            variant=r.string(top.get("variant"), "variant", optional=True) or None,
            source=source, variables=variables, parameters=parameters,
            auxiliaries=auxiliaries, modes=modes, edges=edges,
            initial_mode=r.string(init["mode"], "initial.mode"),
            initial=r.emap(init["state"], "initial.state"), analyses=analyses,
            initial_set=initial_set,
            specification=Specification(tuple(forbidden),
                                        None if horizon is None else float(horizon)))
    except StructureError as exc:
        # still a StructureError (``hybrid check`` reports each problem), naming the file
        exc.args = (f"{source}: {exc}",)
        raise exc from None


class _ModelReader(_Reader):
    """Reads the parts of a model document; ``names`` collects the symbols declared so far
    (variables, then parameters, then auxiliaries: the expressions may use them)."""

    def __init__(self, source: str):
        super().__init__(source)
        self.names: dict[str, sp.Symbol] = {}

    def optional(self, value: Any, where: str) -> str:
        return self.string(value, where, optional=True)

    def variable(self, v: Any, i: int) -> Variable:
        where = f"variables[{i}]"
        v = self.obj(v, where, _VARIABLE_KEYS, {"name"})
        vname = self.string(v["name"], f"{where}.name")
        bounds = v.get("bounds", [None, None])
        if not isinstance(bounds, list) or len(bounds) != 2:
            self.fail(f"{where}.bounds", "expected [lower, upper] (null for none)")
        lo, hi = (self.number(b, f"{where}.bounds", optional=True) for b in bounds)
        sym = sp.Symbol(vname, real=True)
        self.names[vname] = sym
        return Variable(vname, sym, self.optional(v.get("unit"), f"{where}.unit"), (lo, hi),
                        self.optional(v.get("description"), f"{where}.description"))

    def parameter(self, p: Any, i: int) -> Parameter:
        where = f"parameters[{i}]"
        p = self.obj(p, where, _PARAMETER_KEYS, {"name", "value"})
        pname = self.string(p["name"], f"{where}.name")
        sym = sp.Symbol(pname, real=True)
        self.names.setdefault(pname, sym)
        span = None
        if p.get("input_range") is not None:
            raw = self.array(p["input_range"], f"{where}.input_range")
            if len(raw) != 2:
                self.fail(f"{where}.input_range", "expected [low, high]")
            span = tuple(self.number(b, f"{where}.input_range") if b is not None
                         else (-math.inf, math.inf)[k] for k, b in enumerate(raw))
        return Parameter(pname, sym, self.number(p["value"], f"{where}.value"),
                         self.optional(p.get("unit"), f"{where}.unit"),
                         self.optional(p.get("description"), f"{where}.description"),
                         self.optional(p.get("source"), f"{where}.source"), span)

    def auxiliaries(self, raw: list) -> list[Auxiliary]:
        """Every auxiliary's name first (they may use each other), then the expressions."""
        aux_names = []
        for i, a in enumerate(raw):
            a = self.obj(a, f"auxiliaries[{i}]", _AUX_KEYS, {"name", "expr"})
            aname = self.string(a["name"], f"auxiliaries[{i}].name")
            self.names.setdefault(aname, sp.Symbol(aname, real=True))
            aux_names.append(aname)
        out = []
        for i, (a, aname) in enumerate(zip(raw, aux_names)):
            where = f"auxiliaries[{i}]"
            out.append(Auxiliary(aname, sp.Symbol(aname, real=True),
                                 self.expr(a["expr"], f"{where}.expr", self.names,
                                           boolean=False),
                                 self.optional(a.get("unit"), f"{where}.unit"),
                                 self.optional(a.get("description"), f"{where}.description")))
        return out

    def regions(self, value: Any, where: str) -> list[Region]:
        """A list of ``{"mode": ..., "condition": ...}`` (a union of regions)."""
        out = []
        for i, item in enumerate(self.array(value, where)):
            at = f"{where}[{i}]"
            item = self.obj(item, at, _REGION_KEYS, {"condition"})
            mode = item.get("mode")
            out.append(Region(None if mode is None else self.string(mode, f"{at}.mode"),
                              self.expr(item["condition"], f"{at}.condition", self.names,
                                        boolean=True)))
        return out

    def emap(self, value: Any, where: str) -> dict:
        """An object of variable: expression (a flow, a reset, the initial state)."""
        if not isinstance(value, dict):
            self.fail(where, f"expected an object of variable: expression, got "
                      f"{type(value).__name__}")
        out = {}
        for key, text in value.items():
            if key not in self.names:
                self.fail(f"{where}.{key}", f"undefined symbol {key!r}")
            out[self.names[key]] = self.expr(text, f"{where}.{key}", self.names, boolean=False)
        return out

    def mode(self, m: Any, i: int) -> Mode:
        where = f"modes[{i}]"
        m = self.obj(m, where, _MODE_KEYS, {"id", "flow"})
        mid = self.string(m["id"], f"{where}.id")
        where = f"mode '{mid}'"
        terminal = m.get("terminal", False)
        if not isinstance(terminal, bool):
            self.fail(f"{where}.terminal", "expected true or false")
        return Mode(mid, self.emap(m["flow"], f"{where}.flow"),
                    self.expr(m.get("invariant", "true"), f"{where}.invariant", self.names,
                              boolean=True),
                    self.optional(m.get("label"), f"{where}.label"), terminal,
                    self.optional(m.get("description"), f"{where}.description"))

    def edge(self, e: Any, i: int) -> Edge:
        where = f"edges[{i}]"
        e = self.obj(e, where, _EDGE_KEYS, {"id", "source", "target"})
        eid = self.string(e["id"], f"{where}.id")
        where = f"edge '{eid}'"
        priority = e.get("priority")
        if priority is not None and (isinstance(priority, bool) or not isinstance(priority, int)):
            self.fail(f"{where}.priority", "expected an integer or null")
        impulse = e.get("impulse")
        urgent = e.get("urgent", True)
        if not isinstance(urgent, bool):
            self.fail(f"{where}.urgent", "expected true (fires as soon as the guard holds) "
                                         "or false (a may-transition)")
        return Edge(eid, self.string(e["source"], f"{where}.source"),
                    self.string(e["target"], f"{where}.target"),
                    self.expr(e.get("guard", "true"), f"{where}.guard", self.names,
                              boolean=True),
                    self.emap(e.get("reset", {}), f"{where}.reset"), priority,
                    self.optional(e.get("description"), f"{where}.description"),
                    None if impulse is None else
                    self.expr(impulse, f"{where}.impulse", self.names, boolean=False),
                    urgent, self.choose(e.get("choose", {}), f"{where}.choose"))

    def choose(self, value: Any, where: str) -> dict:
        """An object of variable: [low, high] (expressions, null for unbounded)."""
        if not isinstance(value, dict):
            self.fail(where, "expected an object of variable: [low, high]")
        out = {}
        for key, bounds in value.items():
            if key not in self.names:
                self.fail(f"{where}.{key}", f"undefined symbol {key!r}")
            if not isinstance(bounds, list) or len(bounds) != 2:
                self.fail(f"{where}.{key}", "expected [low, high] (null: unbounded)")
            out[self.names[key]] = tuple(
                None if b is None else self.expr(b, f"{where}.{key}", self.names,
                                                 boolean=False) for b in bounds)
        return out

    def analysis(self, a: Any, i: int) -> Analysis:
        where = f"analyses[{i}]"
        a = self.obj(a, where, _ANALYSIS_KEYS, {"name", "title", "grid", "metrics", "x"})
        grid = a["grid"]
        if not isinstance(grid, dict) or not all(isinstance(v, str) for v in grid.values()):
            self.fail(f"{where}.grid", "expected an object of parameter: \"START:STOP:COUNT\"")
        metrics = self.array(a["metrics"], f"{where}.metrics")
        return Analysis(self.string(a["name"], f"{where}.name"),
                        self.string(a["title"], f"{where}.title"), grid,
                        tuple(self.string(x, f"{where}.metrics") for x in metrics),
                        self.string(a["x"], f"{where}.x"),
                        self.optional(a.get("group"), f"{where}.group") or None,
                        self.optional(a.get("description"), f"{where}.description"))
