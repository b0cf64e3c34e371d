"""Write an automaton as a SpaceEx model (XML) and configuration (``.cfg``).

The model is a base component named after the automaton, holding the variables
(``dynamics="any"``), the parameters (``dynamics="const"``), one label per edge, a location
per mode and a transition per edge, and a network component ``system`` that instantiates it
with every parameter mapped to its value. An urgent edge is a transition marked
``asap="true"``, a may-transition (``urgent=False``) one without it. Expressions are written with auxiliaries
expanded, so any SpaceEx tool reads the real dynamics; the ``<note>`` elements carry what
SpaceEx has no place for (see :mod:`hybrid.spaceex.notes`), so that importing the file gives
back an automaton equal to the original.

Example
-------
>>> from hybrid.registry import load_model
>>> out = to_spaceex_files(load_model("bouncing_ball"))
>>> print([line.strip() for line in out.xml.splitlines() if "<flow>" in line][0])
<flow>h' == v &amp; v' == -g</flow>
>>> print(out.cfg.splitlines()[-2])
initially = "loc(bouncing_ball)==fall & h == 10.0 & v == 0.0"
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import sympy as sp

from ..automaton import Edge, HybridAutomaton, Mode
from ..errors import ModelError
from ..expressions import to_text
from .cfg import format_cfg
from .components import NAMESPACE
from .context import RANGED_CONSTANT
from .notes import make_note
from .syntax import to_spaceex

__all__ = ["SpaceExFiles", "to_spaceex_files", "SYSTEM"]

SYSTEM = "system"
"""Id of the network component the exporter writes (the ``system`` of the .cfg)."""


@dataclass(frozen=True)
class SpaceExFiles:
    """The text of an exported model (``xml``) and of its configuration (``cfg``)."""

    xml: str
    cfg: str


def _number_text(value: int | float, where: str) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        raise ModelError(f"{where}: value {value} cannot be written to SpaceEx")
    return repr(float(value)) if isinstance(value, float) else str(int(value))


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attrib: str) -> ET.Element:
    node = ET.SubElement(parent, tag, attrib)
    if text is not None:
        node.text = text
    return node


def _params(comp: ET.Element, H: HybridAutomaton, *, labels: bool, constants: bool) -> None:
    real = {"type": "real", "local": "false", "d1": "1", "d2": "1"}
    for v in H.variables:
        _sub(comp, "param", name=v.name, **real, dynamics="any", controlled="true")
    for p in H.parameters:  # inputs: uncontrolled variables without a flow equation
        if p.is_input and p.source != RANGED_CONSTANT:
            _sub(comp, "param", name=p.name, **real, dynamics="any", controlled="false")
    for p in H.parameters:  # constants; those with a range get it in the cfg
        if (constants and not p.is_input) or p.source == RANGED_CONSTANT:
            _sub(comp, "param", name=p.name, **real, dynamics="const", controlled="true")
    if labels:
        for e in H.edges:
            _sub(comp, "param", name=e.id, type="label", local="false")


def _originals(H: HybridAutomaton, items: Mapping[str, Any]) -> dict[str, Any]:
    """``name -> text`` of the expressions whose expansion differs from themselves."""
    out = {}
    for key, expr in items.items():
        if expr is not None and H.expand(expr) != expr:
            out[key] = to_text(expr)
    return out


def _present(**fields: Any) -> dict[str, Any]:
    """The fields that are set (not empty, not None)."""
    return {key: value for key, value in fields.items() if value not in ("", None)}


def _input_meta(p) -> dict[str, Any]:
    """An input's range (``None`` for an unbounded side) and the value runs hold."""
    if not p.is_input:
        return {}
    return {"input_range": [b if math.isfinite(b) else None for b in p.input_range],
            "value": p.value}


def _model_meta(H: HybridAutomaton) -> dict[str, Any]:
    meta: dict[str, Any] = {"version": 1, "name": H.name}
    if H.description:
        meta["description"] = H.description
    if H.variant:
        meta["variant"] = H.variant
    meta["variables"] = {v.name: _present(unit=v.unit, description=v.description,
                                          bounds=None if v.bounds == (None, None)
                                          else list(v.bounds)) for v in H.variables}
    meta["parameters"] = {p.name: _present(unit=p.unit, description=p.description,
                                           source=p.source, **_input_meta(p))
                          for p in H.parameters}
    if H.auxiliaries:
        meta["auxiliaries"] = [{"name": a.name, "expr": to_text(a.expr), "unit": a.unit,
                                "description": a.description} for a in H.auxiliaries]
    meta["initial"] = {"mode": H.initial_mode,
                       "state": {x.name: to_text(v) for x, v in H.initial.items()}}
    if H.analyses:
        meta["analyses"] = [{"name": a.name, "title": a.title, "grid": dict(a.grid),
                             "metrics": list(a.metrics), "x": a.x, "group": a.group,
                             "description": a.description} for a in H.analyses]
    return meta


def _location(comp: ET.Element, H: HybridAutomaton, mode: Mode, number: int) -> None:
    loc = _sub(comp, "location", id=str(number), name=mode.id)
    meta: dict[str, Any] = {}
    if mode.label != mode.id:
        meta["label"] = mode.label
    if mode.terminal:
        meta["terminal"] = True
    if mode.description:
        meta["description"] = mode.description
    flow = _originals(H, {x.name: f for x, f in mode.flow.items()})
    if flow:
        meta["flow"] = flow
    meta.update({"invariant": text for text in
                 _originals(H, {"invariant": mode.invariant}).values()})
    if meta:
        _sub(loc, "note", make_note(mode.description, meta))
    if mode.invariant != sp.true:
        _sub(loc, "invariant", to_spaceex(H.expand(mode.invariant)))
    _sub(loc, "flow", " & ".join(f"{v.name}' == {to_spaceex(H.expand(mode.flow[v.symbol]))}"
                                 for v in H.variables))


def _transition(comp: ET.Element, H: HybridAutomaton, edge: Edge, ids: Mapping[str, int]):
    ends = {"source": str(ids[edge.source]), "target": str(ids[edge.target])}
    node = _sub(comp, "transition", **ends, **({"asap": "true"} if edge.urgent else {}))
    meta: dict[str, Any] = {"id": edge.id}
    if edge.priority is not None:
        meta["priority"] = edge.priority
    if edge.impulse is not None:
        meta["impulse"] = to_text(edge.impulse)
    if edge.description:
        meta["description"] = edge.description
    meta.update({"guard": text for text in _originals(H, {"guard": edge.guard}).values()})
    reset = _originals(H, {x.name: r for x, r in edge.reset.items()})
    if reset:
        meta["reset"] = reset
    _sub(node, "note", make_note(edge.description, meta))
    _sub(node, "label", edge.id)
    if edge.guard != sp.true:
        _sub(node, "guard", to_spaceex(H.expand(edge.guard)))
    parts = [f"{x.name} := {to_spaceex(H.expand(r))}" for x, r in edge.reset.items()]
    for x, (lo, hi) in edge.choose.items():  # a nondeterministic reset: bounds on x'
        parts += [f"{x.name}' {op} {to_spaceex(H.expand(b))}"
                  for op, b in ((">=", lo), ("<=", hi)) if b is not None]
    if parts:
        _sub(node, "assignment", " & ".join(parts))


def _value_text(value: sp.Basic, where: str) -> str:
    if not value.is_number:
        raise ModelError(f"{where}: initial value {value} is not a number")
    if not value.is_Rational:
        number = float(value)
        if not math.isfinite(number):
            raise ModelError(f"{where}: initial value {value} is not finite")
        value = sp.Float(number)
    return to_spaceex(value)


def _state_set(H: HybridAutomaton, regions, base_id: str, values) -> str:
    """A union of regions in the syntax of ``initially`` (parameters by their values)."""
    terms = []
    for r in regions:
        parts = [f"loc({base_id})=={r.mode}"] if r.mode is not None else []
        if r.condition is not sp.true:
            parts.append(to_spaceex(H.expand(r.condition).xreplace(values)))
        terms.append(" & ".join(parts) or "true")
    return " | ".join(terms)


def to_spaceex_files(H: HybridAutomaton) -> SpaceExFiles:
    """The SpaceEx model and configuration of an automaton.

    Returns
    -------
    SpaceExFiles
        ``xml``: the model; ``cfg``: ``system``, ``initially`` (the initial mode and the
        initial values, or the initial set, with the parameters' values substituted), the
        ``forbidden`` set when the model has one, and ``output-variables``.

    Raises
    ------
    ModelError
        When a parameter or initial value is not a finite number.
    """
    base_id = H.name if H.name != SYSTEM else f"{H.name}_automaton"
    root = ET.Element("sspaceex", {"xmlns": NAMESPACE, "version": "0.2", "math": "SpaceEx"})
    comp = _sub(root, "component", id=base_id)
    _sub(comp, "note", make_note(H.description, _model_meta(H)))
    _params(comp, H, labels=True, constants=True)
    ids = {m.id: i for i, m in enumerate(H.modes, start=1)}
    for mode in H.modes:
        _location(comp, H, mode, ids[mode.id])
    for edge in H.edges:
        _transition(comp, H, edge, ids)
    net = _sub(root, "component", id=SYSTEM)
    _params(net, H, labels=True, constants=False)
    bind = _sub(net, "bind", component=base_id, **{"as": base_id})
    for v in H.variables:
        _sub(bind, "map", v.name, key=v.name)
    for p in H.parameters:
        if p.is_input:
            _sub(bind, "map", p.name, key=p.name)
        else:
            _sub(bind, "map", _number_text(p.value, f"parameter '{p.name}'"), key=p.name)
    for e in H.edges:
        _sub(bind, "map", e.id, key=e.id)
    ET.indent(root, space="  ")
    xml = '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode")
    values = H.parameter_substitution()
    initially = " & ".join(
        [f"loc({base_id})=={H.initial_mode}"]
        + [f"{x.name} == {_value_text(H.expand(H.initial[x.symbol]).xreplace(values), x.name)}"
           for x in H.variables])
    if H.initial_set:
        initially = _state_set(H, H.initial_set, base_id, values)
    ranged = [f"{_number_text(lo, p.name)} <= {p.name} & {p.name} <= {_number_text(hi, p.name)}"
              for p in H.parameters if p.source == RANGED_CONSTANT
              for lo, hi in [p.input_range]]
    if ranged:
        initially = " | ".join(f"{term} & {' & '.join(ranged)}"
                               for term in initially.split(" | "))
    settings = [("system", SYSTEM), ("initially", initially)]
    if H.specification:
        settings.append(("forbidden", _state_set(H, H.specification.forbidden, base_id,
                                                 values)))
    if H.specification.horizon is not None:
        settings.append(("time-horizon", H.specification.horizon))
    cfg = format_cfg(settings + [("output-variables", ",".join(v.name for v in H.variables))],
                     comment=f"SpaceEx configuration of model '{H.name}', written by the "
                             "hybrid toolkit.\nAdd the analysis options (scenario, "
                             "time-horizon, sampling-time, ...) your tool needs.")
    return SpaceExFiles(xml + "\n", cfg)
