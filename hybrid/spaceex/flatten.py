"""Flatten a SpaceEx network into one automaton and the components composed with it.

A network component instantiates components with ``bind``s. Each ``map`` of a bind gives
a parameter of the instantiated component either a *number* (the parameter becomes a
constant of the toolkit model with that value, under its own name) or the *name* of a
parameter of the network (a renaming); an unmapped parameter keeps its name; labels are
renamed the same way. Networks may nest. Names are scoped as in SpaceEx: a constant that
two binds map to different numbers, and a ``local="true"`` parameter or label of a base
component or of a network, belong to their instance (every bind of the component has its
own copy, which the instances inside a network share), and the instance's bind name is
put in front of them when the plain name is taken (``osc2_c``; then the bind names of the
enclosing networks, ``f8b_f4a_x1``, then a number). A local parameter yields its plain name
to any name shared through the network, wherever in the file that one occurs; its
``INSTANCE.NAME`` (``f8b.f4a.x1``) is in :attr:`Flat.aliases`. Several real automata
(more than one location, or any transition) are composed in parallel by
:mod:`hybrid.spaceex.product`; single-location components without transitions (a clock, a
block of constants) are composed exactly: their flows and invariants are added to every
mode.

Example
-------
>>> from hybrid.spaceex.components import read_components
>>> from hybrid.spaceex.xmltree import parse_xml
>>> xml = b'''<sspaceex>
...  <component id="osc"><param name="x" type="real" dynamics="any"/>
...   <param name="k" type="real" dynamics="const"/>
...   <location id="1" name="run"><flow>x' == -k*x</flow></location></component>
...  <component id="sys"><param name="y" type="real" dynamics="any"/>
...   <bind component="osc" as="o"><map key="x">y</map><map key="k">0.5</map></bind>
...  </component></sspaceex>'''
>>> flat = flatten(read_components(parse_xml(xml, source="s.xml"), source="s.xml"), "sys",
...                source="s.xml")
>>> dict(flat.main.names), [(g.name, g.constant, g.value) for g in flat.globals]
({'x': 'y', 'k': 'k'}, [('y', False, None), ('k', True, 0.5)])
"""
from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import sympy as sp

from .components import Bind, Component, Text
from .errors import SpaceExError
from .syntax import parse_spaceex

__all__ = ["Instance", "Global", "Flat", "flatten", "MAX_BIND_DEPTH"]

MAX_BIND_DEPTH = 32
"""Deepest nesting of networks accepted."""
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass(frozen=True)
class Instance:
    """A base component as instantiated: ``names`` maps its real params to global names,
    ``labels`` its labels (declared or used by a transition) to global label names."""

    path: str
    component: Component
    names: Mapping[str, str]
    line: int
    labels: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "names", MappingProxyType(dict(self.names)))
        object.__setattr__(self, "labels", MappingProxyType(dict(self.labels)))

    @property
    def name(self) -> str:
        """The instance's bind name (the last part of its path)."""
        return self.path.rsplit(".", 1)[-1]

    @property
    def is_automaton(self) -> bool:
        return len(self.component.locations) > 1 or bool(self.component.transitions)


@dataclass(frozen=True)
class Global:
    """A name of the flattened model: a variable or a constant (with its value, if mapped)."""

    name: str
    constant: bool
    value: int | float | None
    line: int


@dataclass(frozen=True)
class Flat:
    """The flattened model: the automaton, the composed components, the global names."""

    root: Component
    main: Instance
    extras: tuple[Instance, ...]
    globals: tuple[Global, ...]
    automata: tuple[Instance, ...] = ()
    """Every instance with more than one location or a transition (``main`` first); more
    than one is a parallel composition."""
    aliases: Mapping[str, str] = field(default_factory=dict)
    """SpaceEx names the toolkit writes differently (``_tt`` -> ``u_tt``), and the names
    ``INSTANCE.NAME`` of the parameters scoped to an instance (``h2.c`` -> ``h2_c``; in
    nested networks the instance's path, ``f8b.f4a.x1``)."""

    @property
    def is_product(self) -> bool:
        return len(self.automata) > 1


@dataclass
class _State:
    components: Mapping[str, Component]
    source: str
    globals: dict[str, Global] = field(default_factory=dict)
    instances: list[Instance] = field(default_factory=list)
    order: dict[str, None] = field(default_factory=dict)
    labels: set[str] = field(default_factory=set)

    def fail(self, message: str, line: int | None) -> None:
        raise SpaceExError(message, source=self.source, line=line)

    def scoped(self, path: str, name: str, taken) -> str:
        """``name`` of the instance at ``path``, prefixed with the bind name (then with the
        bind names of the enclosing networks too, then with a number after it) so that it
        is not in ``taken``."""
        parts = [re.sub(r"[^A-Za-z0-9_]", "_", part) for part in path.split(".")]
        for k in range(1, len(parts) + 1):
            out = "_".join([*parts[-k:], name])
            if out not in taken:
                return out
        base = f"{parts[-1]}_{name}"
        out, k = f"{base}2", 3
        while out in taken:
            out, k = f"{base}{k}", k + 1
        return out

    aliases: dict[str, str] = field(default_factory=dict)  # SpaceEx name -> toolkit name

    def taken(self) -> set[str]:
        return set(self.globals) | self.labels | set(self.aliases.values())

    def toolkit_name(self, name: str) -> str:
        """``name``, or for a name the toolkit's grammar cannot write (``_tt``: names start
        with a letter) the same name with ``u`` in front, made unique."""
        if name[0].isalpha():
            return name
        if name not in self.aliases:
            out, k = f"u{name}", 2
            while out in self.taken() or out in self.order:
                out, k = f"u{k}{name}", k + 1
            self.aliases[name] = out
        return self.aliases[name]

    def use(self, name: str, constant: bool, value, line: int, where: str) -> None:
        old = self.globals.get(name)
        if old is None:
            self.globals[name] = Global(name, constant, value, line)
            return
        shown = name.removeprefix(_LOCAL)
        if old.constant != constant:
            kinds = ("a constant", "a variable")
            self.fail(f"{where}: {shown!r} is {kinds[not constant]} here but "
                      f"{kinds[not old.constant]} at line {old.line}", line)
        if (old.value is None) != (value is None) or (value is not None and old.value != value):
            self.fail(f"{where}: constant {shown!r} gets the value {value} here and "
                      f"{old.value} at line {old.line}; give the two constants different "
                      "names", line)

    def name_locals(self) -> dict[str, str]:
        """The toolkit names of the instances' local parameters (keys: their
        :func:`_local` placeholders), in the order of first use: the plain name if no
        shared name, label or earlier local has it, else :meth:`scoped`. Records each
        ``INSTANCE.NAME`` in ``aliases``."""
        taken = {n for n in self.globals if not n.startswith(_LOCAL)} | self.labels
        taken |= set(self.aliases.values())
        out: dict[str, str] = {}
        for key in self.order:
            if not key.startswith(_LOCAL):
                continue
            path, name = key.removeprefix(_LOCAL).rsplit(".", 1)
            final = self.toolkit_name(name)
            if final in taken:
                final = self.scoped(path, name, taken)
            taken.add(final)
            out[key] = self.aliases[f"{path}.{name}"] = final
        return out


_LOCAL = "\0"
"""The first character of the provisional name of an instance's local parameter (XML text
cannot hold it, so no SpaceEx name starts with it)."""


def _local(path: str, name: str) -> str:
    """The provisional name of the local parameter ``name`` of the instance at ``path``;
    :meth:`_State.name_locals` names it once every shared name is known."""
    return f"{_LOCAL}{path}.{name}"


def _number(text: Text, key: str, bind: Bind, state: _State) -> int | float:
    value = parse_spaceex(text.value, {}, boolean=False,
                          what=f"bind {bind.name!r}: map of {key!r}", source=state.source,
                          line=text.line)
    if not value.is_number or not value.is_real:
        state.fail(f"bind {bind.name!r}: map of {key!r} must be a parameter name or a "
                   f"number, got {text.value!r}", text.line)
    return int(value) if isinstance(value, sp.Integer) else float(value)


def _base(comp: Component, env: dict[str, str], labels: dict[str, str], path: str,
          line: int, state: _State) -> None:
    names: dict[str, str] = {}
    for p in comp.params:
        if p.is_label:
            continue
        name = env[p.name]
        if not name.startswith(_LOCAL):  # a local one is named once all are known
            name = state.toolkit_name(name)
        known = state.globals.get(name)
        if known is None or known.value is None:
            state.use(name, p.is_constant, None, p.line, f"component {comp.id!r}")
        state.order[name] = None
        names[p.name] = name
    own = dict(labels)
    for p in comp.params:
        if p.is_label and p.local:
            own[p.name] = state.scoped(path, p.name, state.taken())
    for t in comp.transitions:  # a label a transition uses without declaring it
        if t.label is not None and t.label.value not in own:
            own[t.label.value] = labels.get(t.label.value, t.label.value)
    state.labels.update(own.values())
    state.instances.append(Instance(path, comp, names, line, own))


def _visit(comp: Component, env: dict[str, str], labels: dict[str, str], path: str,
           line: int, stack: tuple, state: _State) -> None:
    if not comp.is_network:
        _base(comp, env, labels, path, line, state)
        return
    if len(stack) >= MAX_BIND_DEPTH:
        state.fail(f"networks nested deeper than {MAX_BIND_DEPTH} levels", comp.line)
    for bind in comp.binds:
        child = state.components.get(bind.component)
        if child is None:
            state.fail(f"bind {bind.name!r} instantiates unknown component "
                       f"{bind.component!r}", bind.line)
        if child.id in stack or child.id == comp.id:
            state.fail(f"bind {bind.name!r}: component {child.id!r} instantiates itself",
                       bind.line)
        maps = dict(bind.maps)
        for key, text in bind.maps:
            if child.param(key) is None:
                state.fail(f"bind {bind.name!r} maps {key!r}, which component {child.id!r} "
                           "does not declare", text.line)
        child_env: dict[str, str] = {}
        child_labels: dict[str, str] = {}
        child_path = f"{path}.{bind.name}" if stack else bind.name
        for p in child.params:
            text = maps.get(p.name)
            if p.is_label:
                if text is not None and not _NAME.fullmatch(text.value):
                    state.fail(f"bind {bind.name!r} maps label {p.name!r} to "
                               f"{text.value!r}, which is not a label name", text.line)
                key = p.name if text is None else text.value
                child_labels[p.name] = labels.get(key, key)
                if p.local and text is None and child.is_network:  # the instance's own
                    child_labels[p.name] = state.scoped(child_path, p.name, state.taken())
                    state.labels.add(child_labels[p.name])
            elif text is None and p.local:  # the instance's own (its parts share it)
                child_env[p.name] = _local(child_path, p.name)
            elif text is None:
                child_env[p.name] = env.get(p.name, p.name)
            elif _NAME.fullmatch(text.value):
                if comp.param(text.value) is None:
                    state.fail(f"bind {bind.name!r} maps {p.name!r} to {text.value!r}, which "
                               f"component {comp.id!r} does not declare", text.line)
                child_env[p.name] = env.get(text.value, text.value)
            else:
                value = _number(text, p.name, bind, state)
                name = state.toolkit_name(p.name)
                old = state.globals.get(name)
                if old is not None and (not old.constant or old.value != value):
                    name = state.scoped(child_path, p.name, state.taken())  # per component
                state.aliases[f"{child_path}.{p.name}"] = name
                state.use(name, True, value, text.line, f"bind {bind.name!r}")
                child_env[p.name] = name
        _visit(child, child_env, child_labels, child_path, bind.line, stack + (comp.id,),
               state)


def flatten(components: Mapping[str, Component], root_id: str, *, source: str) -> Flat:
    """Flatten the component ``root_id`` (a base component or a network).

    Raises
    ------
    SpaceExError
        For an unknown or self-instantiating component, a map of an undeclared parameter,
        a map that is neither a name nor a number, a name that is a variable in one place
        and a constant in another, a component without locations, naming the line.
    """
    if root_id not in components:
        raise SpaceExError(f"system component {root_id!r} is not in the model (components: "
                           f"{', '.join(components)})", source=source)
    root = components[root_id]
    state = _State(components, source)
    env = {p.name: p.name for p in root.params if not p.is_label}
    labels = {p.name: p.name for p in root.params if p.is_label}
    _visit(root, env, labels, root.id, root.line, (), state)
    for inst in state.instances:
        if not inst.component.locations:
            state.fail(f"component {inst.component.id!r} has no location", inst.line)
    final = state.name_locals()
    instances = [Instance(inst.path, inst.component,
                          {k: final.get(v, v) for k, v in inst.names.items()}, inst.line,
                          inst.labels) for inst in state.instances]
    automata = tuple(inst for inst in instances if inst.is_automaton)
    main = automata[0] if automata else instances[0]
    extras = tuple(inst for inst in instances if inst not in automata and inst is not main)
    names = [replace(state.globals[name], name=final.get(name, name)) for name in state.order]
    return Flat(root, main, extras, tuple(names), automata or (main,),
                MappingProxyType(state.aliases))
