"""SpaceEx state sets: the initial condition and the forbidden states of a configuration.

A state set is a disjunction (``|``) of conjunctions of ``loc(NAME) == LOCATION``,
``NAME == VALUE`` and conditions on the variables (``x >= 0 & x <= 1``). An initial
condition that is one state (a location per automaton, one value per variable) is the
model's initial point; anything else is its initial *set* (:mod:`hybrid.sets`), one region
per disjunct, and the initial point is a state of its first region (the centre of its
box). ``NAME == VALUE`` for a constant gives the constant its value.

Example
-------
>>> from hybrid.spaceex import loads
>>> xml = '''<sspaceex><component id="c"><param name="x" type="real" dynamics="any"/>
...   <location id="1" name="a"><flow>x' == 1</flow></location>
...   <location id="2" name="b"><flow>x' == -1</flow></location></component></sspaceex>'''
>>> H = loads(xml, init="loc(c) == b & x == 3")
>>> H.initial_mode, dict(H.initial)
('b', {x: 3})
>>> H = loads(xml, init="loc(c) == a & x >= 1 & x <= 2 | loc(c) == b & x == 0")
>>> [(r.mode, r.condition) for r in H.initial_set], dict(H.initial)
([('a', (x >= 1) & (x <= 2)), ('b', Eq(x, 0))], {x: 3/2})
"""
from __future__ import annotations

import itertools
import logging
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import sympy as sp

from .context import RANGE_OPS, ModelContext
from .flatten import Instance
from .notes import Meta, expand, parse_original
from ..errors import ModelError
from ..sets import Region, region_box, region_point
from .syntax import Token, conjuncts, disjuncts, parse_tokens, tokenize, tokens_text

__all__ = ["Initially", "initial_state", "initial_originals", "read_state_set", "StateTerm",
           "set_point"]

logger = logging.getLogger(__name__)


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


MAX_INITIAL_LOCATIONS = 256
"""Most location combinations an initial condition without ``loc()`` terms may leave
open (each becomes a region of the initial set)."""
_DOT = "__dot__"
_LOC = re.compile(r"loc\s*\(\s*([A-Za-z_][A-Za-z0-9_.]*)\s*\)")


def _loc_term(part: list[Token]) -> tuple[str, str] | None:
    """``(NAME, LOCATION)`` of a ``loc(NAME) == LOCATION`` term, or None."""
    values = [t.value for t in part]
    if len(part) >= 5 and values[0] == "loc" and values[1] == "(":
        close = values.index(")") if ")" in values else -1
        if close > 0 and len(values) == close + 3 and values[close + 1] in ("==", "=") \
                and part[close + 2].kind == "name":
            return "".join(values[2:close]).replace(_DOT, "."), values[close + 2]
    return None


_DOTTED = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)+")


def _scoped(name: str, ctx: ModelContext, fail) -> str:
    """The toolkit name of ``INSTANCE.NAME`` (a parameter scoped to an instance; the path
    ``A.B.NAME`` in nested networks), with or without the system's id in front
    (``sys.h2.t``, and ``sys.x`` for the system's own ``x``)."""
    aliases = ctx.flat.aliases
    root = f"{ctx.flat.root.id}."
    rest = name.removeprefix(root)
    found = aliases.get(name) or aliases.get(rest)
    if found is None and rest != name and rest in ctx.symbols:
        found = rest
    if found is None:
        fail(f"{name!r} is not a parameter of an instance of the network")
    return found


def _automaton_of(name: str, automata: Sequence, root: str) -> int | None:
    """The index of the automaton ``loc(name)`` names (its bind name or its path, with or
    without the system's id in front); with one automaton, that one."""
    if len(automata) == 1:
        return 0
    for k, (inst, _) in enumerate(automata):
        if name in (inst.path, inst.name, f"{root}.{inst.path}"):
            return k
    return None


@dataclass
class StateTerm:
    """One disjunct of a SpaceEx state set: the location of each automaton (``None``
    where it is not given), ``NAME == VALUE`` terms and the other conditions."""

    modes: list[str | None]
    values: dict[sp.Symbol, sp.Basic]
    conditions: list[sp.Basic]

    def condition(self, ctx: ModelContext) -> sp.Basic:
        """The conjunction of the terms on variables (constants' values excluded)."""
        parts = [sp.Eq(x, v) for x, v in self.values.items() if ctx.is_variable(x)]
        parts += self.conditions
        return sp.And(*parts) if parts else sp.true


def read_state_set(text: str, automata: Sequence[tuple[Instance, Mapping[str, str]]],
                   ctx: ModelContext, *, what: str, line: int | None, src: str
                   ) -> list[StateTerm]:
    """The disjuncts of a SpaceEx state set (``initially``, ``forbidden``): top-level
    ``|`` of conjunctions of ``loc(NAME) == LOCATION``, ``NAME == VALUE`` and conditions
    on the variables and constants."""
    def fail(message: str) -> None:
        ctx.fail(f"{what}: {message}", line, src)

    text = _LOC.sub(lambda m: f"loc({m.group(1).replace('.', _DOT)})", text)
    text = _DOTTED.sub(lambda m: _scoped(m.group(0), ctx, fail), text)
    toks = tokenize(text, what=what, source=src, line=line)
    names = dict(ctx.symbols)
    names.update({old: ctx.symbols[new] for old, new in ctx.flat.aliases.items()})
    params = {n: s for n, s in names.items() if not ctx.is_variable(s)}
    by_name = [{loc.name: ids[loc.id] for loc in inst.component.locations}
               for inst, ids in automata]
    extras = {inst.name: inst for inst in ctx.flat.extras}
    extras.update({inst.path: inst for inst in ctx.flat.extras})
    terms = []
    for disjunct in disjuncts(toks):
        modes: list[str | None] = [None] * len(automata)
        state: dict[sp.Symbol, sp.Basic] = {}
        conditions: list[sp.Basic] = []
        for part in conjuncts(disjunct):
            snippet = tokens_text(part, text)
            if not part:
                fail("an empty term (two operators in a row?)")
            term = _loc_term(part)
            if term is not None:
                aut, loc = term
                k = _automaton_of(aut, automata, ctx.flat.root.id)
                if k is None:
                    if aut in extras or aut.rsplit(".", 1)[-1] in extras:
                        continue  # a one-location component: nothing to choose
                    fail(f"loc({aut}): {aut!r} is not an automaton of the network (automata: "
                         f"{', '.join(inst.name for inst, _ in automata)})")
                if loc in by_name[k]:
                    if modes[k] is not None and modes[k] != by_name[k][loc]:
                        fail(f"two locations ({modes[k]}, {loc}) in one term")
                    modes[k] = by_name[k][loc]
                elif len(automata) > 1 or not any(loc == inst.component.locations[0].name
                                                  for inst in ctx.flat.extras):
                    fail(f"{loc!r} is not a location of the automaton"
                         f"{' ' + repr(automata[k][0].name) if len(automata) > 1 else ''} "
                         f"(locations: {', '.join(by_name[k])})")
                continue
            if len(part) >= 3 and part[0].kind == "name" and part[1].value in ("==", "=") \
                    and part[0].value in names and not any(t.value in RANGE_OPS
                                                           for t in part[2:]):
                sym = names[part[0].value]
                value = parse_tokens(part[2:], text, params, boolean=False,
                                     what=f"{what}: value of {sym.name!r}", source=src,
                                     line=line)
                if sym in state and state[sym] != value:
                    fail(f"{sym.name!r} is given two values in one term")
                state[sym] = value
                continue
            if len(part) >= 3 and part[0].kind == "name" and part[1].value in ("==", "=") \
                    and part[0].value not in names:
                fail(f"\"{snippet}\": {part[0].value!r} is not a variable or constant of the "
                     f"model (known: {', '.join(sorted(ctx.symbols)) or 'none'})")
            conditions.append(parse_tokens(part, text, names, boolean=True,
                                           what=f"{what}: \"{snippet}\"", source=src,
                                           line=line))
        terms.append(StateTerm(modes, state, conditions))
    return terms


def initial_state(init: Initially, automata: Sequence[tuple[Instance, Mapping[str, str]]],
                  ctx: ModelContext) -> tuple[list[str], dict, list[tuple[list[str], sp.Basic]]]:
    """The initial mode id of each automaton (``(instance, location id -> mode id)``, in
    order), the initial value of each variable, and the initial set: ``[]`` when the
    condition is one state, else its regions as ``(mode ids, condition)`` (the state is
    then ``None``: a point of the set, found once the constants are known)."""
    what = "initial condition"

    def fail(message: str) -> None:
        ctx.fail(f"{what}: {message}", init.line, init.source)

    terms = read_state_set(init.text, automata, ctx, what=what, line=init.line,
                           src=init.source)
    by_name = [{loc.name: ids[loc.id] for loc in inst.component.locations}
               for inst, ids in automata]
    spread = []
    for term in terms:  # no loc() for an automaton: any of its locations (SpaceEx)
        choices = [[m] if m is not None else list(by_name[k].values())
                   for k, m in enumerate(term.modes)]
        if math.prod(len(c) for c in choices) > MAX_INITIAL_LOCATIONS:
            fail(f"the condition leaves more than {MAX_INITIAL_LOCATIONS} combinations of "
                 "locations open; give them with loc(NAME) == LOCATION")
        for combo in itertools.product(*choices):
            spread.append(StateTerm(list(combo), term.values, term.conditions))
        _constants(term.values, ctx, init)
    terms = spread
    first = terms[0]
    variables = [s for s in ctx.symbols.values() if ctx.is_variable(s)]
    if len(terms) == 1 and not first.conditions and all(x in first.values for x in variables):
        return first.modes, _split_initial(first.values, ctx), []
    # a variable the condition leaves free may start anywhere (SpaceEx): an initial set
    return first.modes, None, [(t.modes, t.condition(ctx)) for t in terms]


def _constants(values: dict, ctx: ModelContext, init: Initially) -> None:
    """Move the values of constants in ``values`` into ``ctx.constants``."""
    for sym, value in values.items():
        if ctx.is_variable(sym):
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


def _split_initial(state: dict, ctx: ModelContext) -> dict:
    """The values of the variables in ``state`` (the constants' are left out)."""
    return {sym: value for sym, value in state.items() if ctx.is_variable(sym)}


def set_point(region: Region, ctx: ModelContext, init: Initially) -> dict:
    """A state of the initial region (:func:`hybrid.sets.region_point`), as exact numbers
    where the decimal text is short (the centre of ``[0, 1]`` is ``1/2``)."""
    variables = [s for s in ctx.symbols.values() if ctx.is_variable(s)]
    values = ctx.known_values()
    try:
        point = region_point(region, variables, values)
    except ModelError as exc:
        ctx.fail(f"initial condition: {exc}", init.line, init.source)
    box = region_box(region, variables, values)
    out = {}
    for x, v in point.items():
        lo, hi = box[x]
        if math.isfinite(lo) and math.isfinite(hi) and v == (lo + hi) / 2:
            out[x] = (sp.Rational(repr(lo)) + sp.Rational(repr(hi))) / 2  # the exact centre
        else:
            out[x] = sp.Rational(repr(v)) if len(repr(v)) <= 12 else sp.Float(v)
    return out


def initial_originals(meta: Meta, state: dict, names, expanded, ctx: ModelContext) -> dict:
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
