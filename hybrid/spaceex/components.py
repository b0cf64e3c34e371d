"""The elements of a SpaceEx model, checked against the ``sspaceex`` schema.

A model is a list of components. A *base* component declares ``param``s (real variables
and constants, synchronisation labels), ``location``s (``invariant``, ``flow``) and
``transition``s (``label``, ``guard``, ``assignment``); a *network* component declares
``param``s and ``bind``s that instantiate other components with ``map``s. Every element and
attribute outside that schema is refused with its line: a construct the toolkit does not
know is never skipped silently. Layout (positions, sizes, placement, the editor's bend
points and links) is accepted and ignored; ``timedriven="false"`` is SpaceEx's default.

Example
-------
>>> from hybrid.spaceex.xmltree import parse_xml
>>> xml = b'''<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex">
...   <component id="clock">
...     <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any"/>
...     <location id="1" name="run"><flow>t' == 1</flow></location>
...   </component>
... </sspaceex>'''
>>> comps = read_components(parse_xml(xml, source="c.xml"), source="c.xml")
>>> comps["clock"].locations[0].flow
Text(value="t' == 1", line=4)
"""
from __future__ import annotations

from dataclasses import dataclass

from .errors import SpaceExError
from .xmltree import Node

__all__ = ["NAMESPACE", "Text", "Param", "Location", "Transition", "Bind", "Component",
           "read_components"]

NAMESPACE = "http://www-verimag.imag.fr/xml-namespaces/sspaceex"
"""The XML namespace of SpaceEx models."""

_LAYOUT = {"x", "y", "width", "height", "placement"}
_ATTRIBUTES = {
    "sspaceex": {"version", "math"},
    "component": {"id"},
    "note": set(),
    "param": {"name", "type", "local", "d1", "d2", "dynamics", "controlled"} | _LAYOUT,
    "location": {"id", "name"} | _LAYOUT,
    "invariant": set(), "flow": set(),
    "transition": {"source", "target", "asap", "bezier", "timedriven"},
    "label": set(), "guard": set(), "assignment": set(),
    "labelposition": _LAYOUT, "middlepoint": _LAYOUT,
    "bind": {"component", "as"} | _LAYOUT,
    "map": {"key"} | _LAYOUT,
}
_CHILDREN = {
    "sspaceex": {"component"},
    "component": {"note", "param", "location", "transition", "bind"},
    "location": {"note", "invariant", "flow"},
    "transition": {"note", "label", "guard", "assignment", "labelposition", "middlepoint",
                   "waypoints"},
    "bind": {"note", "map"},
    "map": {"link"},
}
_DRAWING = {"waypoints", "link"}
"""Elements of the model editor's drawing (bend points, links): accepted, their content
ignored."""
_SINGLE = {"note", "invariant", "flow", "label", "guard", "assignment", "labelposition"}
_REQUIRED = {"component": ("id",), "param": ("name",), "location": ("id",),
             "transition": ("source", "target"), "bind": ("component",), "map": ("key",)}


@dataclass(frozen=True)
class Text:
    """Expression text of an element and the element's line."""

    value: str
    line: int


@dataclass(frozen=True)
class Param:
    """A ``param``: a real variable (``dynamics="any"``), a constant, or a label."""

    name: str
    type: str
    dynamics: str
    local: bool
    line: int
    controlled: bool = True

    @property
    def is_label(self) -> bool:
        return self.type == "label"

    @property
    def is_constant(self) -> bool:
        return self.type == "real" and self.dynamics == "const"


@dataclass(frozen=True)
class Location:
    """A ``location``: its id, name, invariant and flow texts, note and line."""

    id: str
    name: str
    invariant: Text | None
    flow: Text | None
    note: str
    line: int


@dataclass(frozen=True)
class Transition:
    """A ``transition`` between location ids; ``asap`` marks it urgent."""

    source: str
    target: str
    label: Text | None
    guard: Text | None
    assignment: Text | None
    asap: bool
    note: str
    line: int


@dataclass(frozen=True)
class Bind:
    """A ``bind``: an instance ``as`` of ``component`` with ``map``s key -> value text."""

    component: str
    name: str
    maps: tuple[tuple[str, Text], ...]
    note: str
    line: int


@dataclass(frozen=True)
class Component:
    """A base component (locations, transitions) or a network (binds)."""

    id: str
    params: tuple[Param, ...]
    locations: tuple[Location, ...]
    transitions: tuple[Transition, ...]
    binds: tuple[Bind, ...]
    note: str
    line: int

    @property
    def is_network(self) -> bool:
        return bool(self.binds)

    def param(self, name: str) -> Param | None:
        return next((p for p in self.params if p.name == name), None)


def _check(node: Node, source: str) -> None:
    """Refuse unknown elements, attributes and text; require the schema's attributes."""
    if node.namespace not in ("", NAMESPACE):
        raise SpaceExError(f"element <{node.tag}> of namespace {node.namespace!r} is not "
                           "part of a SpaceEx model", source=source, line=node.line)
    if node.tag in _DRAWING:
        return
    known = _ATTRIBUTES[node.tag]
    for name in node.attrib:
        if name not in known:
            raise SpaceExError(f"unknown attribute {name!r} of <{node.tag}> (known: "
                               f"{', '.join(sorted(known)) or 'none'})", source=source,
                               line=node.line)
    for name in _REQUIRED.get(node.tag, ()):
        if not node.attrib.get(name, "").strip():
            raise SpaceExError(f"<{node.tag}> needs a {name!r} attribute", source=source,
                               line=node.line)
    allowed = _CHILDREN.get(node.tag, set())
    seen: set[str] = set()
    for child in node.children:
        if child.tag not in allowed:
            raise SpaceExError(f"unknown element <{child.tag}> in <{node.tag}> (allowed: "
                               f"{', '.join(sorted(allowed)) or 'text only'})",
                               source=source, line=child.line)
        if child.tag in _SINGLE and child.tag in seen:
            raise SpaceExError(f"<{node.tag}> has more than one <{child.tag}>",
                               source=source, line=child.line)
        seen.add(child.tag)
        _check(child, source)
    if node.tag in _CHILDREN and node.tag != "map" and node.text.strip():
        raise SpaceExError(f"unexpected text {node.text.strip()[:30]!r} in <{node.tag}>",
                           source=source, line=node.line)


def _child(node: Node, tag: str) -> Node | None:
    return next((c for c in node.children if c.tag == tag), None)


def _text(node: Node, tag: str) -> Text | None:
    child = _child(node, tag)
    if child is None or not child.text.strip():
        return None
    return Text(child.text.strip(), child.line)


def _note(node: Node) -> str:
    child = _child(node, "note")
    return "" if child is None else child.text


def _flag(node: Node, name: str, default: bool, source: str) -> bool:
    value = node.attrib.get(name)
    if value is None:
        return default
    if value.strip().lower() not in ("true", "false"):
        raise SpaceExError(f"attribute {name!r} of <{node.tag}> must be true or false, got "
                           f"{value!r}", source=source, line=node.line)
    return value.strip().lower() == "true"


def _param(node: Node, source: str) -> Param:
    a = node.attrib
    ptype = a.get("type", "real").strip()
    if ptype not in ("real", "label"):
        raise SpaceExError(f"param {a['name']!r} has type {ptype!r}; only real and label "
                           "parameters are supported", source=source, line=node.line)
    for dim in ("d1", "d2"):
        if a.get(dim, "1").strip() != "1":
            raise SpaceExError(f"param {a['name']!r} is a {a.get('d1', '1')}x"
                               f"{a.get('d2', '1')} matrix; only scalars are supported",
                               source=source, line=node.line)
    dynamics = a.get("dynamics", "any").strip()
    if ptype == "real" and dynamics not in ("any", "const"):
        raise SpaceExError(f"param {a['name']!r} has dynamics {dynamics!r} (expected any "
                           "or const)", source=source, line=node.line)
    return Param(a["name"].strip(), ptype, dynamics, _flag(node, "local", False, source),
                 node.line, _flag(node, "controlled", True, source))


def _component(node: Node, source: str) -> Component:
    params = tuple(_param(c, source) for c in node.children if c.tag == "param")
    locations = tuple(
        Location(c.attrib["id"].strip(), c.attrib.get("name", "").strip(),
                 _text(c, "invariant"), _text(c, "flow"), _note(c), c.line)
        for c in node.children if c.tag == "location")
    for c in node.children:
        if c.tag == "transition" and _flag(c, "timedriven", False, source):
            raise SpaceExError("a time-driven transition (timedriven=\"true\": taken at a "
                               "time, not by a guard) is not supported", source=source,
                               line=c.line)
    transitions = tuple(
        Transition(c.attrib["source"].strip(), c.attrib["target"].strip(), _text(c, "label"),
                   _text(c, "guard"), _text(c, "assignment"),
                   _flag(c, "asap", False, source), _note(c), c.line)
        for c in node.children if c.tag == "transition")
    binds = tuple(
        Bind(c.attrib["component"].strip(), c.attrib.get("as", "").strip()
             or c.attrib["component"].strip(),
             tuple((m.attrib["key"].strip(), Text(m.text.strip(), m.line))
                   for m in c.children if m.tag == "map"), _note(c), c.line)
        for c in node.children if c.tag == "bind")
    comp = Component(node.attrib["id"].strip(), params, locations, transitions, binds,
                     _note(node), node.line)
    if comp.binds and (comp.locations or comp.transitions):
        raise SpaceExError(f"component {comp.id!r} has both locations and binds",
                           source=source, line=node.line)
    _unique(comp, source)
    return comp


def _unique(comp: Component, source: str) -> None:
    for kind, items, key in (("param", comp.params, lambda p: p.name),
                             ("location id", comp.locations, lambda loc: loc.id),
                             ("bind", comp.binds, lambda b: b.name)):
        seen: dict[str, int] = {}
        for item in items:
            if key(item) in seen:
                raise SpaceExError(f"component {comp.id!r}: {kind} {key(item)!r} declared "
                                   f"twice (first at line {seen[key(item)]})", source=source,
                                   line=item.line)
            seen[key(item)] = item.line
    for bind in comp.binds:
        keys: set[str] = set()
        for key, text in bind.maps:
            if key in keys:
                raise SpaceExError(f"bind {bind.name!r} maps {key!r} twice", source=source,
                                   line=text.line)
            keys.add(key)


def read_components(root: Node, *, source: str) -> dict[str, Component]:
    """The components of a parsed SpaceEx file, by id, in file order.

    Raises
    ------
    SpaceExError
        When the root is not ``<sspaceex>``, for unknown elements or attributes, repeated
        ids, matrix or non-real parameters, and components with both locations and binds.
    """
    if root.tag != "sspaceex":
        raise SpaceExError(f"root element is <{root.tag}>, not <sspaceex>: not a SpaceEx "
                           "model", source=source, line=root.line)
    math = root.attrib.get("math", "SpaceEx")
    if math.strip().lower() != "spaceex":
        raise SpaceExError(f"math={math!r} is not supported (expected 'SpaceEx')",
                           source=source, line=root.line)
    _check(root, source)
    out: dict[str, Component] = {}
    for node in root.children:
        comp = _component(node, source)
        if comp.id in out:
            raise SpaceExError(f"component {comp.id!r} declared twice (first at line "
                               f"{out[comp.id].line})", source=source, line=node.line)
        out[comp.id] = comp
    if not out:
        raise SpaceExError("the model has no component", source=source, line=root.line)
    return out
