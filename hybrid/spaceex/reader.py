"""Build a :class:`~hybrid.automaton.HybridAutomaton` from flattened SpaceEx components.

Locations become modes (the location name is the mode id), transitions become edges, the
``param``s that are variables and constants become the model's variables and parameters,
and the configuration's ``initially`` gives the initial mode and state. What the toolkit
cannot represent is refused with the file and line: a flow that is not one equation
``x' == ...`` per variable (``x' >= ...`` and other non-deterministic flows), a
non-deterministic ("havoc") assignment (``x' >= ...``, ``x := [a, b]``), an initial set
that is not one state. SpaceEx transitions are *may* transitions unless marked
``asap="true"``; the toolkit's guards are urgent, so a non-urgent transition is imported
as urgent with a logged warning, or refused with ``may="refuse"``.

Example
-------
>>> from hybrid.spaceex import loads
>>> xml = '''<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex">
...  <component id="tank"><param name="x" type="real" dynamics="any"/>
...   <location id="1" name="drain"><invariant>x &gt;= 0</invariant>
...    <flow>x' == -1</flow></location></component></sspaceex>'''
>>> H = loads(xml, init="x == 5", source="tank.xml")
>>> H.mode("drain").flow, H.initial
(mappingproxy({x: -1}), mappingproxy({x: 5}))
"""
from __future__ import annotations

import logging
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

import sympy as sp

from ..automaton import Analysis, Auxiliary, Edge, HybridAutomaton, Mode, Parameter, Variable
from ..errors import StructureError
from ..expressions import CONSTANTS, FUNCTIONS, KEYWORDS
from .components import Component, Location, Text, Transition
from .errors import SpaceExError
from .flatten import Flat, Instance
from .notes import Meta, expand, parse_original, read_note, restore
from .syntax import Token, conjuncts, parse_tokens, tokenize, tokens_text

__all__ = ["build_automaton", "Initially", "MAY_POLICIES"]

logger = logging.getLogger(__name__)

MAY_POLICIES = ("urgent", "refuse")
"""What to do with a transition not marked ``asap``: import it as urgent, or refuse it."""
_RANGE_OPS = ("<=", ">=", "<", ">")


@dataclass(frozen=True)
class Initially:
    """An initial condition in SpaceEx syntax and where it comes from.

    ``source`` and ``line`` locate it for messages (the .cfg file and the line of
    ``initially``, or the model file and None for an ``--init`` option); ``from_cfg`` says
    whether it is the configuration's (only then may the model's toolkit note replace the
    configured numbers by the symbolic values they were computed from).
    """

    text: str
    source: str
    line: int | None = None
    from_cfg: bool = False


@dataclass
class _Ctx:
    """What every step needs: the file, the flattened model, the symbols."""

    source: str
    flat: Flat
    symbols: dict[str, sp.Symbol]
    constants: dict[str, int | float | None]

    def fail(self, message: str, line: int | None, source: str | None = None) -> None:
        raise SpaceExError(message, source=source or self.source, line=line)

    def names(self, inst: Instance) -> dict[str, sp.Symbol]:
        """The names an instance's texts use, mapped to the global symbols."""
        return {local: self.symbols[glob] for local, glob in inst.names.items()}

    def is_variable(self, symbol: sp.Symbol) -> bool:
        return symbol.name not in self.constants


def _check_names(flat: Flat, source: str) -> None:
    reserved = KEYWORDS | set(FUNCTIONS) | set(CONSTANTS) | {"loc"}
    for g in flat.globals:
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", g.name) or g.name in reserved:
            raise SpaceExError(f"the name {g.name!r} cannot be used in the toolkit (names "
                               "start with a letter and are not a function or keyword)",
                               source=source, line=g.line)


def _mode_ids(locations: tuple[Location, ...], source: str) -> dict[str, str]:
    """Location id -> mode id (the location name, made an identifier)."""
    out: dict[str, str] = {}
    for loc in locations:
        mid = re.sub(r"\W", "_", loc.name) or f"loc{loc.id}"
        if not mid.isidentifier():
            mid = f"loc_{mid}"
        if mid in out.values():
            raise SpaceExError(f"two locations are named {mid!r}", source=source, line=loc.line)
        out[loc.id] = mid
    return out


# -- flows ---------------------------------------------------------------------------------
def _flow(text: Text, inst: Instance, where: str, ctx: _Ctx) -> dict[sp.Symbol, sp.Basic]:
    names = ctx.names(inst)
    toks = tokenize(text.value, what=f"{where} flow", source=ctx.source, line=text.line)
    out: dict[sp.Symbol, sp.Basic] = {}
    for part in conjuncts(toks):
        snippet = tokens_text(part, text.value)
        if len(part) >= 3 and part[0].kind == "name" and part[1].kind == "prime":
            op = part[2].value
            if op in _RANGE_OPS:
                ctx.fail(f"{where}: non-deterministic flow \"{snippet}\" is not supported "
                         "(the toolkit needs one equation x' == ... per variable)", text.line)
            if op not in ("==", "="):
                ctx.fail(f"{where}: flow \"{snippet}\" is not an equation x' == ...",
                         text.line)
            sym = names.get(part[0].value)
            if sym is None or not ctx.is_variable(sym):
                kind = "an undeclared name" if sym is None else "a constant"
                ctx.fail(f"{where}: flow of {part[0].value!r}, which is {kind}", text.line)
            if sym in out:
                ctx.fail(f"{where}: two flow equations for {part[0].value!r} (the toolkit "
                         "needs one equation per variable)", text.line)
            out[sym] = parse_tokens(part[3:], text.value, names, boolean=False,
                                    what=f"{where} flow of {part[0].value!r}",
                                    source=ctx.source, line=text.line)
        elif any(t.kind == "prime" for t in part):
            ctx.fail(f"{where}: non-deterministic flow \"{snippet}\" is not supported (the "
                     "toolkit needs one equation x' == ... per variable)", text.line)
        else:
            ctx.fail(f"{where}: flow \"{snippet}\" is not an equation x' == ... (put "
                     "constraints on the state in the invariant)", text.line)
    return out


def _mode_dynamics(loc: Location, mode_id: str, ctx: _Ctx) -> tuple[dict, sp.Basic]:
    """The flow and invariant of a mode: the location's and the composed components'."""
    flow: dict[sp.Symbol, sp.Basic] = {}
    invariants = []
    parts = [(ctx.flat.main, loc)] + [(inst, inst.component.locations[0])
                                      for inst in ctx.flat.extras]
    for inst, location in parts:
        where = f"location {location.name or location.id!r}"
        if location.flow is not None:
            for sym, rhs in _flow(location.flow, inst, where, ctx).items():
                if sym in flow:
                    ctx.fail(f"{where}: {sym.name!r} has flow equations in two components",
                             location.flow.line)
                flow[sym] = rhs
        if location.invariant is not None:
            invariants.append(_condition(location.invariant, inst, f"{where} invariant", ctx))
    for sym in ctx.symbols.values():
        if ctx.is_variable(sym) and sym not in flow:
            ctx.fail(f"location {loc.name or loc.id!r}: no flow equation for {sym.name!r} "
                     f"(SpaceEx leaves it unconstrained; write {sym.name}' == 0 to keep it "
                     "constant)", loc.line)
    invariant = sp.true if not invariants else invariants[0] if len(invariants) == 1 \
        else sp.And(*invariants)
    return flow, invariant


def _condition(text: Text, inst: Instance, what: str, ctx: _Ctx) -> sp.Basic:
    toks = tokenize(text.value, what=what, source=ctx.source, line=text.line)
    return parse_tokens(toks, text.value, ctx.names(inst), boolean=True, what=what,
                        source=ctx.source, line=text.line)


# -- transitions ---------------------------------------------------------------------------
def _assignment(text: Text, where: str, ctx: _Ctx) -> dict[sp.Symbol, sp.Basic]:
    names = ctx.names(ctx.flat.main)
    if "[" in text.value:
        ctx.fail(f"{where}: non-deterministic assignment \"{text.value}\" (a variable "
                 "assigned a range) is not supported", text.line)
    toks = tokenize(text.value, what=f"{where} assignment", source=ctx.source, line=text.line)
    out: dict[sp.Symbol, sp.Basic] = {}
    for part in conjuncts(toks):
        snippet = tokens_text(part, text.value)
        primed = len(part) > 1 and part[1].kind == "prime"
        i = 2 if primed else 1
        op = part[i].value if len(part) > i and part[0].kind == "name" else None
        if op == ":=" or (primed and op in ("==", "=")):
            sym = names.get(part[0].value)
            if sym is None or not ctx.is_variable(sym):
                kind = "an undeclared name" if sym is None else "a constant"
                ctx.fail(f"{where}: assignment to {part[0].value!r}, which is {kind}",
                         text.line)
            if sym in out:
                ctx.fail(f"{where}: {part[0].value!r} is assigned twice (a range or a "
                         "non-deterministic assignment is not supported)", text.line)
            out[sym] = parse_tokens(part[i + 1:], text.value, names, boolean=False,
                                    what=f"{where} assignment of {part[0].value!r}",
                                    source=ctx.source, line=text.line)
        elif primed and op in _RANGE_OPS:
            ctx.fail(f"{where}: non-deterministic (havoc) assignment \"{snippet}\" is not "
                     "supported (assign one value: x' := ...)", text.line)
        elif op in ("==", "=") + _RANGE_OPS:
            ctx.fail(f"{where}: \"{snippet}\" in the assignment is a condition on the state "
                     "before the jump; write it in the guard", text.line)
        else:
            ctx.fail(f"{where}: \"{snippet}\" is not an assignment x' := ...", text.line)
    return out


def _edge_ids(transitions: tuple[Transition, ...], notes: list[Meta]) -> list[str]:
    labels = [re.sub(r"\W", "_", t.label.value) if t.label else "" for t in transitions]
    out = []
    for k, (t, label, meta) in enumerate(zip(transitions, labels, notes), start=1):
        if meta.text("id"):
            out.append(meta.text("id"))
        elif label and labels.count(label) == 1 and label.isidentifier():
            out.append(label)
        else:
            out.append(f"{label}_{k}" if label and f"{label}_{k}".isidentifier() else f"t{k}")
    return out


def _edges(comp: Component, mode_ids: Mapping[str, str], may: str, names, expanded,
           ctx: _Ctx) -> list[Edge]:
    notes = []
    for t in comp.transitions:
        _, data = read_note(t.note, source=ctx.source, line=t.line)
        notes.append(Meta(data, source=ctx.source, line=t.line,
                          where=f"transition at line {t.line}"))
    lazy = [t for t in comp.transitions if not t.asap]
    if lazy and may == "refuse":
        ctx.fail("transition is not urgent (asap=\"true\"); SpaceEx may take it at any time "
                 "its guard holds, the toolkit only as soon as it holds", lazy[0].line)
    if lazy:
        logger.warning("%s: %d transition%s without asap=\"true\" (line%s %s) imported as "
                       "urgent: the toolkit fires a guard as soon as it holds, SpaceEx may "
                       "also wait", ctx.source, len(lazy), "s" if len(lazy) > 1 else "",
                       "s" if len(lazy) > 1 else "", ", ".join(str(t.line) for t in lazy))
    edges = []
    for t, eid, meta in zip(comp.transitions, _edge_ids(comp.transitions, notes), notes):
        where = f"transition {eid!r}"
        for end in (t.source, t.target):
            if end not in mode_ids:
                ctx.fail(f"{where}: no location with id {end!r}", t.line)
        guard = sp.true if t.guard is None else _condition(t.guard, ctx.flat.main,
                                                           f"{where} guard", ctx)
        reset = {} if t.assignment is None else _assignment(t.assignment, where, ctx)
        guard = restore(meta.data.get("guard"), guard, names, expanded, boolean=True,
                        what=f"{where} guard", meta=meta)
        originals = meta.get("reset", dict, {})
        reset = {x: restore(originals.get(x.name), r, names, expanded, boolean=False,
                            what=f"{where} reset of {x.name!r}", meta=meta)
                 for x, r in reset.items()}
        impulse = meta.data.get("impulse")
        if impulse is not None:
            impulse = parse_original(impulse, names, boolean=False, what=f"{where} impulse",
                                     meta=meta)
        edges.append(Edge(eid, mode_ids[t.source], mode_ids[t.target], guard, reset,
                          meta.get("priority", int), meta.text("description")
                          or read_note(t.note, source=ctx.source, line=t.line)[0], impulse))
    return edges


# -- initial condition ---------------------------------------------------------------------
def _loc_term(part: list[Token]) -> str | None:
    """The location name of a ``loc(NAME) == LOCATION`` term, or None."""
    values = [t.value for t in part]
    if len(part) >= 5 and values[0] == "loc" and values[1] == "(":
        close = values.index(")") if ")" in values else -1
        if close > 0 and len(values) == close + 3 and values[close + 1] in ("==", "=") \
                and part[close + 2].kind == "name":
            return values[close + 2]
    return None


def _initial(init: Initially, mode_ids: Mapping[str, str],
             ctx: _Ctx) -> tuple[str, dict[sp.Symbol, sp.Basic]]:
    text, line, src, what = init.text, init.line, init.source, "initial condition"

    def fail(message: str) -> None:
        ctx.fail(f"{what}: {message}", line, src)

    toks = tokenize(text, what=what, source=src, line=line)
    if any(t.value in ("|", "||") for t in toks):
        fail("a disjunction of initial sets is not supported")
    names = dict(ctx.symbols)
    params = {n: s for n, s in names.items() if not ctx.is_variable(s)}
    by_name = {loc.name: mode_ids[loc.id] for loc in ctx.flat.main.component.locations}
    extra_locs = {inst.component.locations[0].name for inst in ctx.flat.extras}
    mode, state = None, {}
    for part in conjuncts(toks):
        snippet = tokens_text(part, text)
        loc = _loc_term(part)
        if loc is not None:
            if loc in by_name:
                if mode is not None and mode != by_name[loc]:
                    fail(f"two initial locations ({mode}, {loc})")
                mode = by_name[loc]
            elif loc not in extra_locs:
                fail(f"{loc!r} is not a location of the automaton (locations: "
                     f"{', '.join(by_name)})")
            continue
        if len(part) >= 3 and part[0].kind == "name" and part[1].value in ("==", "=") \
                and part[0].value in names:
            sym = names[part[0].value]
            if sym in state:
                fail(f"{sym.name!r} is given two initial values")
            state[sym] = parse_tokens(part[2:], text, params, boolean=False,
                                      what=f"{what}: value of {sym.name!r}", source=src,
                                      line=line)
            continue
        ranged = next((t.value for t in part if t.kind == "name" and t.value in names), None)
        if ranged is not None and any(t.value in _RANGE_OPS for t in part):
            fail(f"\"{snippet}\" gives a range for {ranged!r}; the toolkit starts a run from "
                 f"one state: give {ranged} == VALUE")
        fail(f"expected loc(...) == LOCATION or NAME == VALUE, got \"{snippet}\"")
    if mode is None:
        if len(by_name) != 1:
            fail("no initial location; add loc(NAME) == LOCATION")
        mode = next(iter(by_name.values()))
    return mode, _split_initial(state, ctx, init)


def _split_initial(state: dict, ctx: _Ctx, init: Initially) -> dict:
    """Move values of constants from the initial state into ``ctx.constants``."""
    out = {}
    for sym, value in state.items():
        if ctx.is_variable(sym):
            out[sym] = value
            continue
        if not value.is_number:
            ctx.fail(f"initial condition: the value of constant {sym.name!r} must be a "
                     "number", init.line, init.source)
        number = int(value) if isinstance(value, sp.Integer) else float(value)
        old = ctx.constants[sym.name]
        if old is not None and old != number:
            ctx.fail(f"initial condition: constant {sym.name!r} is {old} in the model and "
                     f"{number} here", init.line, init.source)
        ctx.constants[sym.name] = number
    for sym in ctx.symbols.values():
        if ctx.is_variable(sym) and sym not in out:
            ctx.fail(f"initial condition: no initial value for {sym.name!r}", init.line,
                     init.source)
    return out


# -- model-level note ----------------------------------------------------------------------
def _auxiliaries(meta: Meta, names: dict[str, sp.Symbol]) -> list[Auxiliary]:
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


def _expansion(aux: list[Auxiliary]) -> dict[sp.Symbol, sp.Basic]:
    done: dict[sp.Symbol, sp.Basic] = {}
    for _ in range(len(aux) + 1):
        done = {a.symbol: expand(a.expr, done) for a in aux}
    return done


def _analyses(meta: Meta) -> list[Analysis]:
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


def _bounds(meta: Meta) -> tuple:
    bounds = meta.get("bounds", list, [None, None])
    if len(bounds) != 2 or not all(b is None or (isinstance(b, (int, float))
                                                 and not isinstance(b, bool)) for b in bounds):
        meta.fail("bounds", "[lower, upper] (null for none)")
    return tuple(bounds)


# -- the whole model -----------------------------------------------------------------------
def build_automaton(flat: Flat, *, source: str, name: str, initially: Initially | None,
                    may: str = "urgent") -> HybridAutomaton:
    """The automaton of a flattened SpaceEx model.

    Parameters
    ----------
    flat : Flat
        The flattened model (:func:`hybrid.spaceex.flatten.flatten`).
    source : str
        The file name, for messages.
    name : str
        The model name when the file's toolkit note gives none.
    initially : Initially or None
        The SpaceEx initial condition and where it comes from.
    may : {"urgent", "refuse"}
        What to do with transitions not marked ``asap="true"``.

    Raises
    ------
    SpaceExError
        For every refused construct, naming the file and line.
    """
    if may not in MAY_POLICIES:
        raise ValueError(f"may must be one of {MAY_POLICIES}, got {may!r}")
    _check_names(flat, source)
    comp = flat.main.component
    free, data = read_note(comp.note, source=source, line=comp.line)
    meta = Meta(data, source=source, line=comp.line, where=f"component {comp.id!r}")
    symbols = {g.name: sp.Symbol(g.name, real=True) for g in flat.globals}
    ctx = _Ctx(source, flat, symbols, {g.name: g.value for g in flat.globals if g.constant})
    names = dict(symbols)
    aux = _auxiliaries(meta, names)
    expanded = _expansion(aux)
    mode_ids = _mode_ids(comp.locations, source)
    modes = [_mode(loc, mode_ids[loc.id], names, expanded, ctx) for loc in comp.locations]
    edges = _edges(comp, mode_ids, may, names, expanded, ctx)
    if initially is None:
        ctx.fail("no initial condition: give a .cfg file with initially = \"...\" beside the "
                 "model, or an initial condition (--init \"loc(sys)==MODE & x == 0\")", None)
    mode, state = _initial(initially, mode_ids, ctx)
    for cname, value in ctx.constants.items():
        if value is None:
            g = next(g for g in flat.globals if g.name == cname)
            ctx.fail(f"constant {cname!r} has no value: map it to a number in a bind or give "
                     f"{cname} == VALUE in the initial condition", g.line)
    if initially.from_cfg:
        state = _initial_originals(meta, state, names, expanded, ctx)
    variables = [Variable(g.name, symbols[g.name], meta.sub("variables", g.name).text("unit"),
                          _bounds(meta.sub("variables", g.name)),
                          meta.sub("variables", g.name).text("description"))
                 for g in flat.globals if not g.constant]
    parameters = [Parameter(g.name, symbols[g.name], ctx.constants[g.name],
                            meta.sub("parameters", g.name).text("unit"),
                            meta.sub("parameters", g.name).text("description"))
                  for g in flat.globals if g.constant]
    try:
        return HybridAutomaton(
            name=meta.text("name") or name, description=meta.text("description", free),
            variant=meta.get("variant", str), source=source, variables=variables,
            parameters=parameters, auxiliaries=aux, modes=modes, edges=edges,
            initial_mode=mode, initial=state, analyses=_analyses(meta))
    except StructureError as exc:
        more = f" (and {len(exc.problems) - 1} more)" if len(exc.problems) > 1 else ""
        raise SpaceExError(f"{exc.problems[0]}{more}", source=source) from None


def _mode(loc: Location, mode_id: str, names, expanded, ctx: _Ctx) -> Mode:
    flow, invariant = _mode_dynamics(loc, mode_id, ctx)
    _, data = read_note(loc.note, source=ctx.source, line=loc.line)
    meta = Meta(data, source=ctx.source, line=loc.line, where=f"location {loc.name!r}")
    originals = meta.get("flow", dict, {})
    flow = {x: restore(originals.get(x.name), f, names, expanded, boolean=False,
                       what=f"location {loc.name!r} flow of {x.name!r}", meta=meta)
            for x, f in flow.items()}
    invariant = restore(meta.data.get("invariant"), invariant, names, expanded, boolean=True,
                        what=f"location {loc.name!r} invariant", meta=meta)
    order = {s: i for i, s in enumerate(ctx.symbols.values())}
    flow = dict(sorted(flow.items(), key=lambda kv: order[kv[0]]))
    free = read_note(loc.note, source=ctx.source, line=loc.line)[0]
    return Mode(mode_id, flow, invariant, meta.text("label"), bool(meta.get("terminal", bool,
                                                                           False)),
                meta.text("description", free if not data else ""))


def _initial_originals(meta: Meta, state: dict, names, expanded, ctx: _Ctx) -> dict:
    """The note's symbolic initial values, where they evaluate to the configured ones."""
    init = meta.sub("initial", "state") if "initial" in meta.data else None
    if init is None or not init.data:
        return state
    values = {s: ctx.constants[s.name] for s in ctx.symbols.values() if not ctx.is_variable(s)}
    out = {}
    for x, value in state.items():
        expr = parse_original(init.data.get(x.name), names, boolean=False,
                              what=f"initial value of {x.name!r}", meta=meta)
        if expr is None:
            out[x] = value
            continue
        full = expand(expr, expanded)
        if full == value or _same_number(full.xreplace(values), value.xreplace(values)):
            out[x] = expr
        else:
            logger.warning("%s: the initial value of %r (%s) differs from the toolkit note "
                           "(%s); using the configured value", ctx.source, x.name, value, full)
            out[x] = value
    return out


def _same_number(a: sp.Basic, b: sp.Basic) -> bool:
    try:
        fa, fb = float(a), float(b)
    except (TypeError, ValueError):
        return False
    return math.isclose(fa, fb, rel_tol=1e-12, abs_tol=1e-300)
