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
from collections.abc import Mapping
from dataclasses import dataclass

import sympy as sp

from .context import RANGE_OPS, ModelContext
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


def _loc_term(part: list[Token]) -> str | None:
    """The location name of a ``loc(NAME) == LOCATION`` term, or None."""
    values = [t.value for t in part]
    if len(part) >= 5 and values[0] == "loc" and values[1] == "(":
        close = values.index(")") if ")" in values else -1
        if close > 0 and len(values) == close + 3 and values[close + 1] in ("==", "=") \
                and part[close + 2].kind == "name":
            return values[close + 2]
    return None


def initial_state(init: Initially, mode_ids: Mapping[str, str],
             ctx: ModelContext) -> tuple[str, dict[sp.Symbol, sp.Basic]]:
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
        if ranged is not None and any(t.value in RANGE_OPS for t in part):
            fail(f"\"{snippet}\" gives a range for {ranged!r}; the toolkit starts a run from "
                 f"one state: give {ranged} == VALUE")
        fail(f"expected loc(...) == LOCATION or NAME == VALUE, got \"{snippet}\"")
    if mode is None:
        if len(by_name) != 1:
            fail("no initial location; add loc(NAME) == LOCATION")
        mode = next(iter(by_name.values()))
    return mode, _split_initial(state, ctx, init)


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
