"""The initial condition of a SpaceEx model: ``loc(NAME) == LOCATION & x == VALUE & ...``.

The toolkit starts a run from one state, so the condition must give the initial location
(unless there is only one) and one value per variable; it may also give the values of
constants. Ranges and disjunctions are refused, naming the file and the line.

Example
-------
>>> from hybrid.spaceex import loads
>>> xml = '''<sspaceex><component id="c"><param name="x" type="real" dynamics="any"/>
...   <location id="1" name="a"><flow>x' == 1</flow></location>
...   <location id="2" name="b"><flow>x' == -1</flow></location></component></sspaceex>'''
>>> H = loads(xml, init="loc(c) == b & x == 3")
>>> H.initial_mode, dict(H.initial)
('b', {x: 3})
"""
from __future__ import annotations

import logging
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import sympy as sp

from .context import RANGE_OPS, ModelContext
from .flatten import Instance
from .notes import Meta, expand, parse_original
from .syntax import Token, conjuncts, parse_tokens, tokenize, tokens_text

__all__ = ["Initially", "initial_state", "initial_originals"]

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
    """The toolkit name of ``INSTANCE.NAME`` (a parameter scoped to an instance)."""
    aliases = ctx.flat.aliases
    root = f"{ctx.flat.root.id}."
    found = aliases.get(name) or aliases.get(name.removeprefix(root))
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


def initial_state(init: Initially, automata: Sequence[tuple[Instance, Mapping[str, str]]],
                  ctx: ModelContext) -> tuple[list[str], dict[sp.Symbol, sp.Basic]]:
    """The initial mode id of each automaton (``(instance, location id -> mode id)``, in
    order) and the initial value of each variable."""
    text, line, src, what = init.text, init.line, init.source, "initial condition"

    def fail(message: str) -> None:
        ctx.fail(f"{what}: {message}", line, src)

    text = _LOC.sub(lambda m: f"loc({m.group(1).replace('.', _DOT)})", text)
    text = _DOTTED.sub(lambda m: _scoped(m.group(0), ctx, fail), text)
    toks = tokenize(text, what=what, source=src, line=line)
    if any(t.value in ("|", "||") for t in toks):
        fail("a disjunction of initial sets is not supported")
    names = dict(ctx.symbols)
    names.update({old: ctx.symbols[new] for old, new in ctx.flat.aliases.items()})
    params = {n: s for n, s in names.items() if not ctx.is_variable(s)}
    by_name = [{loc.name: ids[loc.id] for loc in inst.component.locations}
               for inst, ids in automata]
    extras = {inst.name: inst for inst in ctx.flat.extras}
    extras.update({inst.path: inst for inst in ctx.flat.extras})
    modes: list[str | None] = [None] * len(automata)
    state = {}
    for part in conjuncts(toks):
        snippet = tokens_text(part, text)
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
                    fail(f"two initial locations ({modes[k]}, {loc})")
                modes[k] = by_name[k][loc]
            elif len(automata) > 1 or not any(loc == inst.component.locations[0].name
                                              for inst in ctx.flat.extras):
                fail(f"{loc!r} is not a location of the automaton"
                     f"{' ' + repr(automata[k][0].name) if len(automata) > 1 else ''} "
                     f"(locations: {', '.join(by_name[k])})")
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
        if ranged is not None and any(t.value in RANGE_OPS for t in part):
            fail(f"\"{snippet}\" gives a range for {ranged!r}; the toolkit starts a run from "
                 f"one state: give {ranged} == VALUE")
        if len(part) >= 3 and part[0].kind == "name" and part[1].value in ("==", "="):
            fail(f"\"{snippet}\": {part[0].value!r} is not a variable or constant of the "
                 f"model (known: {', '.join(sorted(ctx.symbols)) or 'none'})")
        fail(f"expected loc(...) == LOCATION or NAME == VALUE, got \"{snippet}\"")
    for k, mode in enumerate(modes):
        if mode is None:
            if len(by_name[k]) != 1:
                which = f" of {automata[k][0].name!r}" if len(automata) > 1 else ""
                fail(f"no initial location{which}; add loc("
                     f"{automata[k][0].name if len(automata) > 1 else 'NAME'}) == LOCATION")
            modes[k] = next(iter(by_name[k].values()))
    return modes, _split_initial(state, ctx, init)


def _split_initial(state: dict, ctx: ModelContext, init: Initially) -> dict:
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
