"""Build a :class:`~hybrid.automaton.HybridAutomaton` from flattened SpaceEx components.

Locations become modes (the location name is the mode id), transitions become edges, the
``param``s that are variables and constants become the model's variables and parameters,
and the configuration's ``initially`` gives the initial mode and state. What the toolkit
cannot represent is refused with the file and line: a flow that is not one equation
``x' == ...`` per variable (``x' >= ...`` and other non-deterministic flows), a
non-deterministic ("havoc") assignment (``x' >= ...``, ``x := [a, b]``), an initial set
that is not one state. SpaceEx transitions are *may* transitions unless marked
``asap="true"``: they import as edges with ``urgent=False`` (``may="may"``, the
default), or, on request, as urgent edges (``may="urgent"``) or not at all
(``may="refuse"``).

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
from dataclasses import replace

import sympy as sp

from ..automaton import Auxiliary, Edge, HybridAutomaton, Mode, Parameter, Variable
from ..errors import StructureError
from ..expressions import CONSTANTS, FUNCTIONS, KEYWORDS
from ..sets import Region, Specification, midpoint, region_box
from ..sets import conjuncts as conjuncts_of  # of a condition (syntax.conjuncts: of tokens)
from .components import Component, Location, Text, Transition
from .context import RANGE_OPS, RANGED_CONSTANT, ModelContext
from .errors import SpaceExError
from .flatten import Flat, Instance
from .initial import Initially, initial_originals, initial_state, read_state_set, set_point
from .notes import (Meta, expansion, parse_original, read_analyses, read_auxiliaries,
                    read_bounds, read_note, restore)
from .product import Move, Part, compose, mode_id
from .syntax import conjuncts, parse_tokens, tokenize, tokens_text

__all__ = ["build_automaton", "MAY_POLICIES"]

logger = logging.getLogger(__name__)

MAY_POLICIES = ("may", "urgent", "refuse")
"""What to do with a transition not marked ``asap``: import it as a may-transition (an
edge with ``urgent=False``), as an urgent edge, or refuse it."""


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
def _urgent(text: Text | None) -> bool:
    """``<flow>false</flow>``: an urgent location, where no time may pass."""
    return text is not None and text.value.strip().lower() == "false"


def _flow_tokens(text: Text, where: str, ctx: ModelContext) -> list:
    """The tokens of a flow text; HyST's look-up tables refused by name."""
    if re.search(r"\blut\s*\(", text.value):
        ctx.fail(f"{where}: lut(...) look-up tables (a HyST extension of SpaceEx) are not "
                 "supported: write the table as a piecewise flow over locations", text.line)
    return tokenize(text.value, what=f"{where} flow", source=ctx.source, line=text.line)


def _flow(text: Text, inst: Instance, where: str, ctx: ModelContext) -> dict[sp.Symbol, sp.Basic]:
    if _urgent(text):
        return {}  # the caller makes the invariant false: no time passes
    names = ctx.names(inst)
    if text.value.strip().lower() == "true":   # any rate for every variable: unbounded inputs
        free = sorted({s for s in names.values() if ctx.is_variable(s)}, key=lambda s: s.name)
        return {s: _rate_input(s, (-math.inf, math.inf), where, ctx) for s in free}
    toks = _flow_tokens(text, where, ctx)
    out: dict[sp.Symbol, sp.Basic] = {}
    rates: dict[sp.Symbol, list[float]] = {}
    for part in conjuncts(toks):
        snippet = tokens_text(part, text.value)
        bound = _rate_bound(part, text, names, where, ctx)
        if bound is not None:
            sym, lo, hi = bound
            span = rates.setdefault(sym, [-math.inf, math.inf])
            span[0], span[1] = max(span[0], lo), min(span[1], hi)
            continue
        if any(t.kind == "op" and t.value in RANGE_OPS for t in part) and \
                any(t.kind == "prime" for t in part):
            ctx.fail(f"{where}: non-deterministic flow \"{snippet}\" is not supported (the "
                     "toolkit reads x' == ... and bounds LO <= x' <= HI with numbers)",
                     text.line)
        if len(part) >= 3 and part[0].kind == "name" and part[1].kind == "prime":
            op = part[2].value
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
                     "toolkit reads x' == ... and bounds LO <= x' <= HI with numbers)",
                     text.line)
        else:
            ctx.fail(f"{where}: flow \"{snippet}\" is not an equation x' == ... (put "
                     "constraints on the state in the invariant)", text.line)
    for sym, (lo, hi) in rates.items():
        if sym in out:
            ctx.fail(f"{where}: {sym.name!r} has a flow equation and bounds on its rate",
                     text.line)
        if lo > hi:
            ctx.fail(f"{where}: the rate of {sym.name!r} is bounded to the empty range "
                     f"[{lo:g}, {hi:g}]", text.line)
        out[sym] = _rate_input(sym, (lo, hi), where, ctx)
    return out


def _primed_bound(part, names, ctx: ModelContext) -> tuple[sp.Symbol, list] | None:
    """``(x, [(upper, tokens), ...])`` of a conjunct ``x' <= e``, ``e <= x'``,
    ``a <= x' <= b`` (and ``>=``, ``<``, ``>``): each bound's side and its tokens; None
    for any other conjunct."""
    primes = [k for k, t in enumerate(part) if t.kind == "prime"]
    ops = [k for k, t in enumerate(part) if t.kind == "op" and t.value in RANGE_OPS]
    if len(primes) != 1 or not ops or len(ops) > 2 or part[primes[0] - 1].kind != "name":
        return None
    k = primes[0]
    sym = names.get(part[k - 1].value)
    if sym is None or not ctx.is_variable(sym):
        return None
    pieces = [(0, ops[0])] + [(a + 1, b) for a, b in zip(ops, ops[1:] + [len(part)])]
    spans = [part[a:b] for a, b in pieces]
    if sum(1 for sp_ in spans if len(sp_) == 2 and sp_[1].kind == "prime") != 1:
        return None
    bounds = []
    for j, op_index in enumerate(ops):
        left, right = spans[j], spans[j + 1]
        primed_left = len(left) == 2 and left[1].kind == "prime"
        primed_right = len(right) == 2 and right[1].kind == "prime"
        if not (primed_left or primed_right):
            return None
        below = part[op_index].value in ("<", "<=")
        bounds.append((primed_left == below, right if primed_left else left))  # x' <= v
    return sym, bounds


def _rate_bound(part, text: Text, names, where: str, ctx: ModelContext
                ) -> tuple[sp.Symbol, float, float] | None:
    """``(x, lo, hi)`` of a flow conjunct bounding ``x'`` (:func:`_primed_bound`) by
    numbers (once the constants are known); None for any other conjunct."""
    found = _primed_bound(part, names, ctx)
    if found is None:
        return None
    sym, bounds = found
    lo, hi = -math.inf, math.inf
    for upper, tokens in bounds:
        value = _number(tokens, text, names, f"{where} bound on the rate of {sym.name!r}",
                        ctx)
        lo, hi = (lo, min(hi, value)) if upper else (max(lo, value), hi)
    return sym, lo, hi


def _number(tokens, text: Text, names, what: str, ctx: ModelContext) -> float:
    expr = parse_tokens(tokens, text.value, names, boolean=False, what=what,
                        source=ctx.source, line=text.line)
    values = {sym: sp.Float(v) if isinstance(v, float) else sp.Integer(v)
              for sym, v in ctx.known_values().items()}
    value = expr.xreplace(values)
    if not value.is_number:
        ctx.fail(f"{what}: \"{tokens_text(tokens, text.value)}\" is not a number (a bound on "
                 "a rate must be a number or a constant with a value)", text.line)
    return float(value)


def _rate_input(sym: sp.Symbol, span: tuple[float, float], where: str,
                ctx: ModelContext) -> sp.Symbol:
    """The input standing for a bounded rate ``lo <= x' <= hi``: ``x' == x_rate`` with
    ``x_rate`` an input over ``[lo, hi]`` (one input per variable and range)."""
    for name, (known, _) in ctx.rate_inputs.items():
        if known == sym and ctx.inputs[name] == span:
            return ctx.symbols[name]
    name, k = f"{sym.name}_rate", 1
    while name in ctx.symbols:
        k += 1
        name = f"{sym.name}_rate{k}"
    ctx.symbols[name] = sp.Symbol(name, real=True)
    ctx.inputs[name] = span
    ctx.constants[name] = None
    ctx.rate_inputs[name] = (sym, where)
    return ctx.symbols[name]


def _free_rate(sym: sp.Symbol, where: str, line: int | None, ctx: ModelContext) -> sp.Symbol:
    """The rate of a variable that a location leaves free (no flow equation, which other
    locations give): any rate, as ``flow true`` reads, with a warning saying so."""
    logger.warning("%s%s: %s gives %s no flow equation (SpaceEx leaves its rate free "
                   "there): read as %s' == %s_rate, an input over (-inf, inf) that a run "
                   "holds at 0", ctx.source, f":{line}" if line else "", where, sym.name,
                   sym.name, sym.name)
    return _rate_input(sym, (-math.inf, math.inf), where, ctx)


def _dynamics(parts, ctx: ModelContext) -> tuple[dict, list]:
    """The flows (one component per variable) and the invariants of ``(instance,
    location)`` pairs that run together."""
    flow: dict[sp.Symbol, sp.Basic] = {}
    invariants = []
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
        if _urgent(location.flow):
            invariants.append(sp.false)
    return flow, invariants


def _zero_flows(flow: dict, ctx: ModelContext) -> dict:
    """An urgent mode's flow: the variables no component moves stay still (no time passes
    there anyway)."""
    return {**{s: sp.Integer(0) for s in ctx.symbols.values() if ctx.is_variable(s)}, **flow}


def _mode_dynamics(loc: Location, ctx: ModelContext) -> tuple[dict, sp.Basic]:
    """The flow and invariant of a mode: the location's and the composed components'."""
    flow, invariants = _dynamics([(ctx.flat.main, loc)] + [
        (inst, inst.component.locations[0]) for inst in ctx.flat.extras], ctx)
    flow = {**{s: sp.Integer(0) for s in ctx.discrete}, **flow}
    if sp.false in invariants:
        return _zero_flows(flow, ctx), sp.false
    where = f"location {loc.name or loc.id!r}"
    for sym in list(ctx.symbols.values()):
        if ctx.is_variable(sym) and sym not in flow:
            flow[sym] = _free_rate(sym, where, loc.line, ctx)
    invariant = sp.true if not invariants else invariants[0] if len(invariants) == 1 \
        else sp.And(*invariants)
    return flow, invariant


def _condition(text: Text, inst: Instance, what: str, ctx: ModelContext) -> sp.Basic:
    toks = tokenize(text.value, what=what, source=ctx.source, line=text.line)
    return parse_tokens(toks, text.value, ctx.names(inst), boolean=True, what=what,
                        source=ctx.source, line=text.line)


# -- transitions ---------------------------------------------------------------------------
def _assignment(text: Text, where: str, ctx: ModelContext, inst: Instance | None = None
                ) -> tuple[dict[sp.Symbol, sp.Basic], dict[sp.Symbol, tuple]]:
    """The reset and the nondeterministic choices (``x' >= a & x' <= b``) of a transition."""
    names = ctx.names(inst or ctx.flat.main)
    choose: dict[sp.Symbol, list] = {}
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
        if op == "=" and not primed:
            logger.warning("%s:%d: %s: \"%s\" read as the assignment %s' := ... (as HyST "
                           "reads it; SpaceEx's grammar would make it a condition on the "
                           "state before the jump)", ctx.source, text.line, where, snippet,
                           part[0].value)
        if op == ":=" or op == "=" or (primed and op == "=="):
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
        elif (found := _primed_bound(part, names, ctx)) is not None:
            _choice(found, choose, text, names, f"{where} assignment", ctx)
        elif primed and op in RANGE_OPS:
            ctx.fail(f"{where}: non-deterministic (havoc) assignment \"{snippet}\" is not "
                     "supported (bounds on x' must be expressions of the constants and of the state "
                     "before the jump)",
                     text.line)
        elif sum(t.kind == "prime" for t in part) > 1:
            ctx.fail(f"{where}: \"{snippet}\" constrains several variables after the jump "
                     "together, which is not supported (a nondeterministic reset takes "
                     "bounds on one x' at a time)", text.line)
        elif op in ("==",) + RANGE_OPS:
            ctx.fail(f"{where}: \"{snippet}\" in the assignment is a condition on the state "
                     "before the jump; write it in the guard", text.line)
        else:
            ctx.fail(f"{where}: \"{snippet}\" is not an assignment x' := ...", text.line)
    for sym in choose:
        if sym in out:
            ctx.fail(f"{where}: {sym.name!r} is assigned a value and bounds", text.line)
    return out, {sym: tuple(bounds) for sym, bounds in choose.items()}


def _choice(found, choose: dict, text: Text, names, what: str, ctx: ModelContext) -> None:
    """Add the bounds of a conjunct ``lo <= x' <= hi`` to ``choose`` (one lower and one
    upper bound per variable, expressions of the constants and the state before the jump)."""
    sym, bounds = found
    span = choose.setdefault(sym, [None, None])
    for upper, tokens in bounds:
        expr = parse_tokens(tokens, text.value, names, boolean=False,
                            what=f"{what} bound of {sym.name!r}", source=ctx.source,
                            line=text.line)
        if span[int(upper)] is not None:
            ctx.fail(f"{what}: two {'upper' if upper else 'lower'} bounds on {sym.name}'",
                     text.line)
        span[int(upper)] = expr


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


def _note(note: str, line: int, where: str, ctx: ModelContext) -> tuple[str, Meta]:
    """The free text of a ``<note>`` and the toolkit's data in it."""
    free, data = read_note(note, source=ctx.source, line=line)
    return free, Meta(data, source=ctx.source, line=line, where=where)


def _check_urgency(transitions: tuple[Transition, ...], may: str, ctx: ModelContext) -> None:
    lazy = [t for t in transitions if not t.asap]
    if lazy and may == "refuse":
        ctx.fail("transition is not urgent (asap=\"true\"); SpaceEx may take it at any time "
                 "its guard holds (import it with may=\"may\")", lazy[0].line)
    if lazy and may == "urgent":
        plural = "s" if len(lazy) > 1 else ""
        logger.warning("%s: %d transition%s without asap=\"true\" (line%s %s) imported as "
                       "urgent: the toolkit fires a guard as soon as it holds, SpaceEx may "
                       "also wait", ctx.source, len(lazy), plural, plural,
                       ", ".join(str(t.line) for t in lazy))


def _edge(t: Transition, eid: str, note: tuple[str, Meta], mode_ids: Mapping[str, str],
          names, expanded, may: str, ctx: ModelContext) -> Edge:
    free, meta = note
    where = f"transition {eid!r}"
    for end in (t.source, t.target):
        if end not in mode_ids:
            ctx.fail(f"{where}: no location with id {end!r}", t.line)
    guard = sp.true if t.guard is None else _condition(t.guard, ctx.flat.main,
                                                       f"{where} guard", ctx)
    guard = restore(meta.data.get("guard"), guard, names, expanded, boolean=True,
                    what=f"{where} guard", meta=meta)
    reset, choose = ({}, {}) if t.assignment is None else _assignment(t.assignment, where,
                                                                       ctx)
    originals = meta.get("reset", dict, {})
    reset = {x: restore(originals.get(x.name), r, names, expanded, boolean=False,
                        what=f"{where} reset of {x.name!r}", meta=meta)
             for x, r in reset.items()}
    impulse = parse_original(meta.data.get("impulse"), names, boolean=False,
                             what=f"{where} impulse", meta=meta)
    return Edge(eid, mode_ids[t.source], mode_ids[t.target], guard, reset,
                meta.get("priority", int), meta.text("description", "" if meta else free),
                impulse, urgent=t.asap or may == "urgent", choose=choose)


def _edges(comp: Component, mode_ids: Mapping[str, str], may: str, names, expanded,
           ctx: ModelContext) -> list[Edge]:
    _check_urgency(comp.transitions, may, ctx)
    notes = [_note(t.note, t.line, f"transition at line {t.line}", ctx)
             for t in comp.transitions]
    ids = _edge_ids(comp.transitions, [meta for _, meta in notes])
    return [_edge(t, eid, note, mode_ids, names, expanded, may, ctx)
            for t, eid, note in zip(comp.transitions, ids, notes)]


def _mode(loc: Location, mode_id: str, names, expanded, ctx: ModelContext) -> Mode:
    flow, invariant = _mode_dynamics(loc, ctx)
    free, meta = _note(loc.note, loc.line, f"location {loc.name!r}", ctx)
    originals = meta.get("flow", dict, {})
    flow = {x: restore(originals.get(x.name), f, names, expanded, boolean=False,
                       what=f"location {loc.name!r} flow of {x.name!r}", meta=meta)
            for x, f in flow.items()}
    invariant = restore(meta.data.get("invariant"), invariant, names, expanded, boolean=True,
                        what=f"location {loc.name!r} invariant", meta=meta)
    order = {s: i for i, s in enumerate(ctx.symbols.values())}
    flow = dict(sorted(flow.items(), key=lambda kv: order[kv[0]]))
    return Mode(mode_id, flow, invariant, meta.text("label"),
                meta.get("terminal", bool, False), meta.text("description", "" if meta else free))


def _assigned(flat: Flat, ctx: ModelContext) -> set[str]:
    """The global names some transition assigns (``x' == ...``, ``x := ...``, ``x = ...``)."""
    out: set[str] = set()
    for inst in (*flat.automata, *flat.extras):
        for t in inst.component.transitions:
            if t.assignment is None or "[" in t.assignment.value:  # refused later
                continue
            toks = tokenize(t.assignment.value, what="assignment", source=ctx.source,
                            line=t.assignment.line)
            out.update(inst.names.get(a.value, a.value) for a, b in zip(toks, toks[1:])
                       if a.kind == "name" and (b.kind == "prime" or b.value in (":=", "=")))
    return out


def _inputs(flat: Flat, ctx: ModelContext) -> dict[str, tuple[float, float]]:
    """The variables no location of any component gives a flow equation (SpaceEx's
    inputs: uncontrolled, free within the invariants), with the range the one-variable
    bounds of the invariants give them (intersected over the locations that bound them).
    A variable without a flow anywhere that a transition assigns is no input but a
    *discrete* variable (``ctx.discrete``): it keeps its value between jumps (flow 0)."""
    flowing: set[str] = set()
    for inst in (*flat.automata, *flat.extras):
        for loc in inst.component.locations:
            if loc.flow is None:
                continue
            toks = _flow_tokens(loc.flow, f"location {loc.name or loc.id!r}", ctx)
            flowing.update(inst.names.get(a.value, a.value) for a, b in zip(toks, toks[1:])
                           if a.kind == "name" and b.kind == "prime")
    assigned = _assigned(flat, ctx)
    ctx.discrete = {ctx.symbols[g.name] for g in flat.globals
                    if not g.constant and g.name not in flowing and g.name in assigned}
    free = [g.name for g in flat.globals if not g.constant and g.name not in flowing
            and g.name not in assigned]
    out: dict[str, tuple[float, float]] = {}
    for name in free:
        x = ctx.symbols[name]
        lo, hi = -math.inf, math.inf
        for inst in (*flat.automata, *flat.extras):
            if name not in inst.names.values():
                continue
            for loc in inst.component.locations:
                if loc.invariant is None:
                    continue
                inv = _condition(loc.invariant, inst, f"location {loc.name!r} invariant", ctx)
                a, b = region_box(Region(None, inv), (x,), {})[x]
                lo, hi = max(lo, a), min(hi, b)
        out[name] = (lo, hi)
    return out


def _input_value(span: tuple[float, float]) -> int | float:
    lo, hi = span
    mid = midpoint(lo, hi)
    if math.isfinite(lo) and math.isfinite(hi):
        return int(mid) if mid == int(mid) else mid
    return mid if math.isfinite(lo) or math.isfinite(hi) else 0


def _declarations(flat: Flat, meta: Meta, ctx: ModelContext) -> tuple[list, list]:
    """The model's variables and parameters, with the units and descriptions of the note."""
    variables, parameters = [], []
    for g in flat.globals:
        if ctx.symbols[g.name] in ctx.outputs:
            continue  # an auxiliary now
        kind = "parameters" if g.constant or g.name in ctx.inputs else "variables"
        entry = meta.sub(kind, g.name)
        if g.name in ctx.inputs:
            span, value = ctx.inputs[g.name], ctx.constants[g.name]
            noted = entry.get("input_range", list)
            if noted is not None and len(noted) == 2:  # the toolkit's own export
                span = (-math.inf if noted[0] is None else noted[0],
                        math.inf if noted[1] is None else noted[1])
                value = entry.get("value", (int, float), value)
            parameters.append(Parameter(g.name, ctx.symbols[g.name], value,
                                        entry.text("unit"), entry.text("description"),
                                        entry.text("source") if meta else
                                        RANGED_CONSTANT if ctx.symbols[g.name] in ctx.ranged
                                        else "an uncontrolled variable of the SpaceEx model",
                                        span))
        elif g.constant:
            parameters.append(Parameter(g.name, ctx.symbols[g.name], ctx.constants[g.name],
                                        entry.text("unit"), entry.text("description"),
                                        entry.text("source")))
        else:
            variables.append(Variable(g.name, ctx.symbols[g.name], entry.text("unit"),
                                      read_bounds(entry), entry.text("description")))
    for k, (name, (sym, where)) in enumerate(ctx.rate_inputs.items()):
        lo, hi = ctx.inputs[name]
        parameters.insert(k, Parameter(  # first, where the export writes inputs
            name, ctx.symbols[name], ctx.constants[name], "",
            f"the rate of {sym.name} ({where}: "
            + (f"{lo:g} <= {sym.name}' <= {hi:g})" if math.isfinite(lo) or math.isfinite(hi)
               else "any, flow true)"),
            "a flow inequality of the SpaceEx model", (lo, hi)))
    return variables, parameters


# -- parallel composition ------------------------------------------------------------------
def _part(inst: Instance, ctx: ModelContext) -> tuple[Part, dict[str, str]]:
    """One automaton of a network, parsed (its texts in its own names), and its location
    id -> mode id map."""
    comp = inst.component
    ids = _mode_ids(comp.locations, ctx.source)
    modes = {}
    for loc in comp.locations:
        where = f"automaton {inst.name!r} location {loc.name or loc.id!r}"
        flow = _flow(loc.flow, inst, where, ctx) if loc.flow is not None else {}
        inv = sp.true if loc.invariant is None else \
            _condition(loc.invariant, inst, f"{where} invariant", ctx)
        modes[ids[loc.id]] = (flow, sp.false if _urgent(loc.flow) else inv)
    metas = [Meta({}, source=ctx.source, line=t.line, where="") for t in comp.transitions]
    moves = []
    for t, eid in zip(comp.transitions, _edge_ids(comp.transitions, metas)):
        where = f"automaton {inst.name!r} transition {eid!r}"
        for end in (t.source, t.target):
            if end not in ids:
                ctx.fail(f"{where}: no location with id {end!r}", t.line)
        guard = sp.true if t.guard is None else _condition(t.guard, inst, f"{where} guard",
                                                           ctx)
        reset, choose = ({}, {}) if t.assignment is None else \
            _assignment(t.assignment, where, ctx, inst)
        label = inst.labels.get(t.label.value) if t.label is not None else None
        moves.append(Move(eid, ids[t.source], ids[t.target], label, guard, reset,
                          t.asap or ctx.all_urgent, t.line, choose))
    return Part(inst.name, modes, tuple(moves), frozenset(inst.labels.values())), ids


def _common(ctx: ModelContext) -> tuple[dict, sp.Basic]:
    """The flow and invariant of the one-location components without transitions."""
    flow, invariants = _dynamics([(inst, inst.component.locations[0])
                                  for inst in ctx.flat.extras], ctx)
    return flow, sp.And(*invariants) if invariants else sp.true


def _product(flat: Flat, ctx: ModelContext, initially: Initially, may: str):
    """The composed modes and edges, the initial mode and state, and the size report."""
    parsed = [_part(inst, ctx) for inst in flat.automata]
    for inst in flat.automata:
        _check_urgency(inst.component.transitions, may, ctx)
    modes, state, regions = initial_state(initially, [(inst, ids) for inst, (_, ids)
                                                      in zip(flat.automata, parsed)], ctx)
    P = compose([part for part, _ in parsed], modes, source=ctx.source, common=_common(ctx),
                more=[combo for combo, _ in regions])
    free = {}
    for mode in P.modes:
        if mode.invariant is sp.false:
            continue
        for sym in list(ctx.symbols.values()):
            if ctx.is_variable(sym) and sym not in mode.flow and sym not in ctx.discrete:
                free.setdefault(mode.id, {})[sym] = _free_rate(sym, f"location {mode.id!r}",
                                                               None, ctx)
    order = {s: i for i, s in enumerate(ctx.symbols.values())}
    flows = [_zero_flows(dict(m.flow), ctx) if m.invariant is sp.false else
             {**{s: sp.Integer(0) for s in ctx.discrete}, **m.flow, **free.get(m.id, {})}
             for m in P.modes]
    modes = [Mode(m.id, dict(sorted(f.items(), key=lambda kv: order[kv[0]])),
                  m.invariant, m.label) for m, f in zip(P.modes, flows)]
    logger.info("%s: %s", ctx.source, P.size_text())
    regions = [(mode_id(combo), condition) for combo, condition in regions]
    ctx.combinations = dict(P.combinations)
    return modes, list(P.edges), P.initial, state, regions, P.size_text()


# -- the whole model -----------------------------------------------------------------------
def _forbidden(forbidden: Initially | None, automata, modes: list[Mode],
               ctx: ModelContext) -> Specification:
    """The forbidden set: a region per disjunct and per mode its locations match (no
    ``loc()`` term: any mode)."""
    if forbidden is None:
        return Specification()
    terms = read_state_set(forbidden.text, automata, ctx, what="forbidden states",
                           line=forbidden.line, src=forbidden.source)
    out = []
    for term in terms:
        parts = [sp.Eq(x, v) for x, v in term.values.items()] + term.conditions
        condition = sp.And(*parts) if parts else sp.true
        if all(m is None for m in term.modes):
            out.append(Region(None, condition))
            continue
        for mode in modes:
            ids = ctx.combinations[mode.id] if len(automata) > 1 else (mode.id,)
            if all(want is None or want == got for want, got in zip(term.modes, ids)):
                out.append(Region(mode.id, condition))
    return Specification(tuple(out))


def _start(regions: list[Region], modes: list[Mode], ctx: ModelContext,
           initially: Initially) -> tuple[str, dict]:
    """The initial mode and state of an initial set: the point of the first region whose
    mode's invariant holds there (else of the first region, which must have one)."""
    by_id = {m.id: m for m in modes}
    values = ctx.known_values()
    first = (regions[0].mode, set_point(regions[0], ctx, initially))
    for k, region in enumerate(regions):
        try:
            point = first[1] if k == 0 else set_point(region, ctx, initially)
        except SpaceExError:
            continue  # an empty region of a later disjunct
        if by_id[region.mode].invariant.xreplace({**values, **point}) is sp.true:
            return region.mode, point
    return first


def _ranged_constants(regions: list, flat: Flat, ctx: ModelContext) -> list:
    """Constants without a value that the initial condition bounds (``5 <= c & c <= 7``)
    become inputs over that range (the same in every disjunct), held constant in a run; their
    bounds leave the initial regions, which are then over the state only."""
    todo = [ctx.symbols[g.name] for g in flat.globals
            if g.constant and ctx.constants[g.name] is None]
    if not todo or not regions:
        return regions
    known = ctx.known_values()
    for sym in todo:
        spans = [region_box(Region(None, condition), (sym,), known)[sym]
                 for _, condition in regions]
        lo, hi = spans[0]
        if any(span != spans[0] for span in spans):
            ctx.fail(f"initial condition: the constant {sym.name!r} gets different ranges in "
                     "different disjuncts; the toolkit takes a constant's range when it is "
                     "the same in each", None)
        if math.isfinite(lo) and math.isfinite(hi) and lo <= hi:
            ctx.inputs[sym.name], ctx.constants[sym.name] = (lo, hi), None
            ctx.ranged.add(sym)
    if not ctx.ranged:
        return regions
    return [(combo, sp.And(*[a for a in conjuncts_of(condition)
                             if not (a.free_symbols and a.free_symbols <= ctx.ranged)]))
            for combo, condition in regions]


def _outputs(modes: list[Mode], aux: list, ctx: ModelContext) -> tuple[list, list]:
    """Variables without a flow that every mode's invariant defines by one equation
    ``y == e`` (HyST's outputs, ``y1 == x25``) become auxiliaries ``y = e``; the equation
    leaves the invariants."""
    timed = [m for m in modes if m.invariant is not sp.false]
    for name in [n for n in ctx.inputs if n not in ctx.rate_inputs]:
        y = ctx.symbols[name]
        found = [_definition(m.invariant, y) for m in timed]
        if all(f is None for f in found):
            continue
        if any(f is None for f in found) or len({e for e, _ in found}) > 1:
            where = [m.id for m, f in zip(timed, found) if f is not None]
            ctx.fail(f"{name!r} has no flow and the invariants define it ({name} == ...) in "
                     f"some locations ({', '.join(where)}) but not the same way in every one: "
                     "the toolkit reads an output defined alike everywhere", None)
        expr = found[0][0]
        del ctx.inputs[name], ctx.constants[name]
        ctx.outputs.add(y)
        aux = [*aux, Auxiliary(name, y, expr, "", "an output of the SpaceEx model (its "
                                                  "invariants define it)")]
        rest = {m.id: sp.And(*[c for c in conjuncts_of(m.invariant) if c is not eq])
                for m, (_, eq) in zip(timed, found)}
        modes = [replace(m, invariant=rest.get(m.id, m.invariant)) for m in modes]
    return modes, aux


def _definition(invariant: sp.Basic, y: sp.Symbol) -> tuple[sp.Expr, sp.Basic] | None:
    """``(e, conjunct)`` of a conjunct ``y == e`` (or ``e == y``) without ``y`` in ``e``."""
    for c in conjuncts_of(invariant):
        if isinstance(c, sp.Eq):
            for lhs, rhs in ((c.lhs, c.rhs), (c.rhs, c.lhs)):
                if lhs == y and y not in rhs.free_symbols:
                    return rhs, c
    return None


def build_automaton(flat: Flat, *, source: str, name: str, initially: Initially | None,
                    may: str = "may", forbidden: Initially | None = None,
                    horizon: float | None = None) -> HybridAutomaton:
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
    forbidden : Initially or None
        The configuration's forbidden states (the model's specification).
    horizon : float or None
        The configuration's ``time-horizon`` (the specification's horizon).
    may : {"may", "urgent", "refuse"}
        What to do with transitions not marked ``asap="true"`` (:data:`MAY_POLICIES`).

    Raises
    ------
    SpaceExError
        For every refused construct, naming the file and line.
    """
    if may not in MAY_POLICIES:
        raise ValueError(f"may must be one of {MAY_POLICIES}, got {may!r}")
    _check_names(flat, source)
    comp = flat.main.component
    symbols = {g.name: sp.Symbol(g.name, real=True) for g in flat.globals}
    ctx = ModelContext(source, flat, symbols,
                       {g.name: g.value for g in flat.globals if g.constant})
    ctx.inputs = _inputs(flat, ctx)
    ctx.all_urgent = may == "urgent"
    ctx.constants.update(dict.fromkeys(ctx.inputs))  # a value comes from initially or the range
    if initially is None:
        ctx.fail("no initial condition: give a .cfg file with initially = \"...\" beside the "
                 "model, or an initial condition (--init \"loc(sys)==MODE & x == 0\")", None)
    if flat.is_product:
        free, meta = _note(flat.root.note, flat.root.line, f"component {flat.root.id!r}", ctx)
        names = dict(symbols)
        aux, expanded = read_auxiliaries(meta, names), {}
        modes, edges, mode, state, regions, size = _product(flat, ctx, initially, may)
        free = f"{free.strip()}\n\n{size[0].upper()}{size[1:]}.".strip()
    else:
        free, meta = _note(comp.note, comp.line, f"component {comp.id!r}", ctx)
        names = dict(symbols)
        aux = read_auxiliaries(meta, names)
        expanded = expansion(aux)
        mode_ids = _mode_ids(comp.locations, source)
        modes = [_mode(loc, mode_ids[loc.id], names, expanded, ctx) for loc in comp.locations]
        edges = _edges(comp, mode_ids, may, names, expanded, ctx)
        (mode,), state, regions = initial_state(initially, [(flat.main, mode_ids)], ctx)
        regions = [(combo[0], condition) for combo, condition in regions]
    regions = _ranged_constants(regions, flat, ctx)
    modes, aux = _outputs(modes, aux, ctx)
    for input_name, span in ctx.inputs.items():
        value = ctx.constants[input_name]
        if value is None:
            ctx.constants[input_name] = _input_value(span)
        elif not span[0] <= value <= span[1]:
            ctx.fail(f"initial condition: input {input_name!r} is given {value}, outside its "
                     f"range [{span[0]:g}, {span[1]:g}] (the invariants' bounds)",
                     initially.line, initially.source)
    for g in flat.globals:
        if g.constant and ctx.constants[g.name] is None:
            ctx.fail(f"constant {g.name!r} has no value: map it to a number in a bind or give "
                     f"{g.name} == VALUE in the initial condition", g.line)
    automata = [(inst, _mode_ids(inst.component.locations, source))
                for inst in flat.automata]
    specification = _forbidden(forbidden, automata, modes, ctx)
    if ctx.outputs:  # written out as SpaceEx writes them: in the state
        define = {a.symbol: a.expr for a in aux if a.symbol in ctx.outputs}
        specification = Specification(tuple(Region(r.mode, r.condition.xreplace(define))
                                            for r in specification.forbidden))
        regions = [(m, condition.xreplace(define)) for m, condition in regions]
    if horizon is not None:
        specification = Specification(specification.forbidden, horizon)
    initial_set = [Region(m, condition) for m, condition in regions]
    if initial_set:
        mode, state = _start(initial_set, modes, ctx, initially)
    elif initially.from_cfg:
        state = initial_originals(meta, state, names, expanded, ctx)
    variables, parameters = _declarations(flat, meta, ctx)
    try:
        return HybridAutomaton(
            name=meta.text("name") or name, description=meta.text("description", free),
            variant=meta.get("variant", str), source=source, variables=variables,
            parameters=parameters, auxiliaries=aux, modes=modes, edges=edges,
            initial_mode=mode, initial=state, analyses=read_analyses(meta),
            initial_set=initial_set, specification=specification)
    except StructureError as exc:
        more = f" (and {len(exc.problems) - 1} more)" if len(exc.problems) > 1 else ""
        raise SpaceExError(f"{exc.problems[0]}{more}", source=source) from None
