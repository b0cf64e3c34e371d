"""Parallel composition of SpaceEx automata: the product, built from the initial locations.

A SpaceEx network may instantiate several automata. They run together: a *location* of
the composition is one location of each automaton, its flow is the union of their flows
(a variable's flow comes from the one automaton that gives it; two different equations
for one variable are refused) and its invariant is the conjunction of theirs. A
transition without a label, or whose label no other automaton knows, moves its automaton
alone; a transition with label ``a`` moves together with one transition labelled ``a`` of
every other automaton whose alphabet holds ``a`` (its declared labels and the ones its
transitions use), and cannot move when one of them has none: the guard is the
conjunction, the resets the union (a variable two parts assign differently is refused),
and the joint transition is urgent when a part is.

Only the location combinations reachable from the initial one through these moves are
built (guards are not evaluated: a combination whose guards can never hold is kept), up
to :data:`MAX_PRODUCT_MODES`; the size is reported in the model's description.

Example
-------
>>> import sympy as sp
>>> x = sp.Symbol("x", real=True)
>>> a = Part("a", {"off": ({x: 1}, sp.true), "on": ({}, sp.true)},
...          (Move("go", "off", "on", "sync", x >= 1, {}, True, 3),), {"sync"})
>>> b = Part("b", {"wait": ({}, sp.true), "done": ({}, sp.true)},
...          (Move("go", "wait", "done", "sync", sp.true, {}, True, 9),), {"sync"})
>>> P = compose([a, b], ("off", "wait"), source="net.xml")
>>> [m.id for m in P.modes], [(e.id, e.source, e.target) for e in P.edges]
(['off__wait', 'on__done'], [('sync', 'off__wait', 'on__done')])
>>> P.size_text().split(": ")[1]
'2 of 4 location combinations reachable from the initial one, 1 joint transition'
"""
from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import sympy as sp

from ..automaton import Edge, Mode
from .errors import SpaceExError

__all__ = ["Part", "Move", "Product", "compose", "MAX_PRODUCT_MODES"]

MAX_PRODUCT_MODES = 10_000
"""Most location combinations a composition may reach (each becomes a mode)."""


@dataclass(frozen=True)
class Move:
    """A transition of one automaton, parsed: ids of its ends (mode ids of that automaton),
    its global label (or ``None``), guard, reset, urgency and line."""

    id: str
    source: str
    target: str
    label: str | None
    guard: sp.Basic
    reset: Mapping[sp.Symbol, sp.Basic]
    urgent: bool
    line: int
    choose: Mapping[sp.Symbol, tuple] = field(default_factory=dict)


@dataclass(frozen=True)
class Part:
    """One automaton of the composition: its modes (id -> (flow, invariant)) in file
    order, its transitions and its alphabet (global label names)."""

    name: str
    modes: Mapping[str, tuple[Mapping[sp.Symbol, sp.Basic], sp.Basic]]
    moves: tuple[Move, ...]
    alphabet: frozenset[str] | set[str]


@dataclass(frozen=True)
class Product:
    """The composed modes and edges, and what the size report needs."""

    parts: tuple[Part, ...]
    modes: tuple[Mode, ...]
    edges: tuple[Edge, ...]
    initial: str
    combinations: Mapping[str, tuple[str, ...]] | None = None
    """Each mode id's location combination (a mode id of each part)."""

    def size_text(self) -> str:
        total = math.prod(len(p.modes) for p in self.parts)
        names = ", ".join(p.name for p in self.parts)
        return (f"parallel composition of {len(self.parts)} automata ({names}): "
                f"{len(self.modes)} of {total} location combinations reachable from the "
                f"initial one, {len(self.edges)} joint transition"
                f"{'' if len(self.edges) == 1 else 's'}")


def mode_id(combination: Sequence[str]) -> str:
    """The mode id of a location combination: the automata's mode ids joined by ``__``."""
    return "__".join(combination)


def _fail(message: str, source: str, line: int | None) -> None:
    raise SpaceExError(message, source=source, line=line)


def _mode(parts: Sequence[Part], combo: tuple[str, ...], common: tuple[Mapping, sp.Basic],
          source: str) -> Mode:
    flow: dict[sp.Symbol, sp.Basic] = dict(common[0])
    owner: dict[sp.Symbol, str] = {x: "a component without transitions" for x in flow}
    invariants = [] if common[1] is sp.true else [common[1]]
    for part, loc in zip(parts, combo):
        f, inv = part.modes[loc]
        for x, rhs in f.items():
            if x in flow and flow[x] != rhs and sp.simplify(flow[x] - rhs) != 0:
                _fail(f"location {mode_id(combo)!r}: {x.name!r} has different flow equations "
                      f"in automata {owner[x]!r} and {part.name!r}", source, None)
            flow.setdefault(x, rhs)
            owner.setdefault(x, part.name)
        if inv is not sp.true:
            invariants.append(inv)
    invariant = sp.And(*invariants) if invariants else sp.true
    return Mode(mode_id(combo), flow, invariant, ", ".join(combo))


def _joint(parts: Sequence[Part], moves: Sequence[tuple[int, Move]], source: str
           ) -> tuple[sp.Basic, dict]:
    reset: dict[sp.Symbol, sp.Basic] = {}
    by: dict[sp.Symbol, str] = {}
    for i, mv in moves:
        for x, value in mv.reset.items():
            if x in reset and reset[x] != value:
                _fail(f"transition {mv.id!r} of {parts[i].name!r} assigns {x.name!r} "
                      f"{value}, and {by[x]} assigns it {reset[x]} in the same joint "
                      "transition", source, mv.line)
            reset[x] = value
            by[x] = f"{mv.id!r} of {parts[i].name!r}"
    guards = [mv.guard for _, mv in moves if mv.guard is not sp.true]
    return (sp.And(*guards) if guards else sp.true), reset


def _moves(parts: Sequence[Part], combo: tuple[str, ...]) -> list[list[tuple[int, Move]]]:
    """Every joint move from ``combo``: lists of ``(automaton index, move)``."""
    out: list[list[tuple[int, Move]]] = []
    labels: dict[str, None] = {}
    for i, (part, loc) in enumerate(zip(parts, combo)):
        for mv in part.moves:
            if mv.source != loc:
                continue
            if mv.label is None or not any(mv.label in q.alphabet for j, q in
                                           enumerate(parts) if j != i):
                out.append([(i, mv)])
            else:
                labels.setdefault(mv.label, None)
    for label in labels:
        choices = []
        for i, (part, loc) in enumerate(zip(parts, combo)):
            if label in part.alphabet:
                choices.append([(i, mv) for mv in part.moves
                                if mv.source == loc and mv.label == label])
        if all(choices):
            out.extend(list(c) for c in itertools.product(*choices))
    return out


def compose(parts: Sequence[Part], initial: Sequence[str], *, source: str,
            common: tuple[Mapping, sp.Basic] = ({}, sp.true),
            limit: int = MAX_PRODUCT_MODES, more: Sequence[Sequence[str]] = ()) -> Product:
    """The product of ``parts`` reachable from the location combination ``initial`` (and
    from those of ``more``: the other regions of an initial set); ``common`` is a flow
    and an invariant added to every mode (the components with one location and no
    transition).

    Raises
    ------
    SpaceExError
        For two different flow equations of one variable, a variable two parts of a
        joint transition assign differently, and more than ``limit`` reachable location
        combinations.
    """
    parts = tuple(parts)
    start = tuple(initial)
    seen = dict.fromkeys([start, *(tuple(c) for c in more)])
    queue = deque(seen)
    modes, pending = [], []
    while queue:
        combo = queue.popleft()
        modes.append(_mode(parts, combo, common, source))
        for joint in _moves(parts, combo):
            target = list(combo)
            for i, mv in joint:
                target[i] = mv.target
            target = tuple(target)
            pending.append((combo, target, joint))
            if target not in seen:
                if len(seen) >= limit:
                    _fail(f"the parallel composition of {len(parts)} automata reaches more "
                          f"than {limit} location combinations; the toolkit builds each as "
                          "a mode", source, None)
                seen[target] = None
                queue.append(target)
    bases = [_base(parts, joint) for _, _, joint in pending]
    counts = {b: bases.count(b) for b in set(bases)}
    numbers: dict[str, int] = {}
    edges = []
    for (combo, target, joint), base in zip(pending, bases):
        guard, reset = _joint(parts, joint, source)
        choose = {x: b for _, mv in joint for x, b in mv.choose.items()}
        for x in choose:
            if x in reset or sum(x in mv.choose for _, mv in joint) > 1:
                _fail(f"joint transition {'+'.join(mv.id for _, mv in joint)!r} assigns "
                      f"{x.name!r} twice", source, joint[0][1].line)
        if counts[base] > 1:
            numbers[base] = numbers.get(base, 0) + 1
            eid = f"{base}_{numbers[base]}"
        else:
            eid = base
        what = " + ".join(f"{parts[i].name}.{mv.id}" for i, mv in joint)
        edges.append(Edge(eid, mode_id(combo), mode_id(target), guard, reset,
                          description=f"{what} from ({', '.join(combo)})",
                          urgent=any(mv.urgent for _, mv in joint), choose=choose))
    return Product(parts, tuple(modes), tuple(edges), mode_id(start),
                   {mode_id(c): c for c in seen})


def _base(parts: Sequence[Part], joint: Sequence[tuple[int, Move]]) -> str:
    """An edge's name before numbering: the label of a joint move, else automaton_move."""
    label = joint[0][1].label
    if len(joint) > 1 or (label is not None and label.isidentifier()):
        return label if label and label.isidentifier() else "_".join(m.id for _, m in joint)
    i, mv = joint[0]
    return f"{parts[i].name}_{mv.id}" if f"{parts[i].name}_{mv.id}".isidentifier() else \
        f"a{i}_{mv.id}"
