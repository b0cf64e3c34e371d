"""Forbidden sets against boxes: parsing ``--forbidden`` text, deciding a region on a box.

A forbidden set is a union of :class:`hybrid.sets.Region` (a mode or any mode, and a
condition on the state variables, the parameters and the time ``t``).
:func:`parse_forbidden` reads one from text in the model-file grammar
(:mod:`hybrid.expressions`) with ``loc() == MODE`` terms (SpaceEx's ``loc(NAME)`` too):
``"loc() == free & t >= 0.2 | I >= 20"``. :class:`RegionTest` decides a region on a box of
states in three values: ``False`` when no state of the box is in it (a proof that it is
missed), ``True`` when every state is, None otherwise. Each relation is evaluated in affine
arithmetic over the box (:mod:`verify.affine`): exact for linear conditions (up to
rounding, which widens it), an enclosure for the rest.

Example
-------
>>> import numpy as np, sympy as sp
>>> x, t = sp.symbols("x t", real=True)
>>> regions = parse_forbidden("loc() == on & x >= 3 | t >= 5", {"x": x, "t": t}, ["on", "off"])
>>> [(r.mode, r.condition) for r in regions]
[(None, t >= 5), ('on', x >= 3)]
>>> test = RegionTest(regions[1], (x, t), {})
>>> low, high = np.array([[0.0, 2.0], [0.0, 1.0]]), np.array([[4.0, 5.0], [0.0, 1.0]])
>>> test.on_box("on", low), test.on_box("off", high)
(False, False)
>>> test.on_box("on", np.array([[2.0, 4.0], [0.0, 1.0]])) is None
True
"""
from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from hybrid.compiled import lambdify_real
from hybrid.errors import ModelError, ParseError
from hybrid.expressions import parse_expr
from hybrid.sets import Region

from ..affine import FUNCTIONS, Affine

__all__ = ["parse_forbidden", "RegionTest"]

_LOC = re.compile(r"loc\(\s*([A-Za-z_][A-Za-z_0-9.]*)?\s*\)\s*==\s*([A-Za-z_][A-Za-z_0-9.]*)")


def parse_forbidden(text: str, names: Mapping[str, sp.Basic], modes: Sequence[str]
                    ) -> tuple[Region, ...]:
    """The regions of forbidden-set text (see the module docstring).

    ``names`` are the symbols the text may use (state variables, parameters, ``t``);
    ``modes`` the mode ids ``loc()`` may name. A disjunct with no ``loc()`` term is a
    region of every mode; ``!`` or ``~`` before a ``loc()`` term is refused.

    Raises
    ------
    ParseError
        Text outside the grammar, an unknown name or mode (the message names them).
    """
    marks: dict[str, str] = {}

    def mark(m: re.Match) -> str:
        mode = m.group(2)
        if mode not in modes:
            raise ParseError(f"--forbidden: unknown mode '{mode}' in loc() (modes: "
                             f"{', '.join(modes)})", text, m.start(2))
        key = f"loc__{len(marks)}"
        marks[key] = mode
        return f"{key} == 1"

    replaced = _LOC.sub(mark, text.replace("&&", "&").replace("||", "|"))
    if "loc(" in replaced:
        raise ParseError("--forbidden: write a location as loc() == MODE")
    symbols = {k: sp.Symbol(k) for k in marks}
    try:
        expr = parse_expr(replaced, {**names, **symbols}, boolean=True)
    except ParseError as exc:
        raise ParseError(f"--forbidden: {exc}") from None
    regions = []
    for term in sp.Or.make_args(sp.to_dnf(expr)):
        mode, rest = None, []
        for part in sp.And.make_args(term):
            if isinstance(part, sp.Eq) and part.lhs in symbols.values() \
                    and part.rhs == 1:
                if mode is not None and mode != marks[part.lhs.name]:
                    break   # two different locations at once: an empty region
                mode = marks[part.lhs.name]
            elif part.free_symbols & set(symbols.values()):
                raise ParseError("--forbidden: a loc() term may not be negated")
            else:
                rest.append(part)
        else:
            regions.append(Region(mode, sp.And(*rest) if rest else sp.true))
    if not regions:
        raise ModelError(f"--forbidden: '{text}' is an empty set")
    # sympy orders Or's arguments by hash: sort, for the same regions in every process
    return tuple(sorted(regions, key=lambda r: (r.mode or "", sp.default_sort_key(r.condition))))


def strict(condition: sp.Basic) -> sp.Basic:
    """``condition`` with its non-strict inequalities strict: where it holds on a whole
    set, the condition also holds just after every state of it (an open set), which is
    when the simulator's semantics (inequalities judged just after the instant) fires.

    >>> x = sp.Symbol("x", real=True)
    >>> strict((x <= 1) & (x > 0))
    (x > 0) & (x < 1)
    """
    return condition.replace(sp.LessThan, sp.StrictLessThan).replace(
        sp.GreaterThan, sp.StrictGreaterThan)


class RegionTest:
    """One region decided on boxes of ``variables`` (see the module docstring).

    ``values`` gives the parameters their numbers. The condition may use And, Or, Not and
    relations; its relations are compiled once into affine-arithmetic functions.
    """

    def __init__(self, region: Region, variables: Sequence[sp.Symbol], values: Mapping):
        self.region = region
        self.variables = tuple(variables)
        condition = region.condition.xreplace(dict(values))
        unknown = condition.free_symbols - set(self.variables)
        if unknown:
            raise ModelError(f"forbidden set: unknown name(s) "
                             f"{', '.join(sorted(s.name for s in unknown))}")
        self.condition = condition
        self.relations = sorted(condition.atoms(sp.Rel), key=sp.default_sort_key)
        gaps = [r.lhs - r.rhs for r in self.relations]
        self._gaps = lambdify_real(self.variables, gaps, modules=[FUNCTIONS]) if gaps \
            else None
        self._points = lambdify_real(self.variables, gaps, modules=["math"]) if gaps \
            else None

    def applies(self, mode: str) -> bool:
        return self.region.mode is None or self.region.mode == mode

    def on_box(self, mode: str, box: np.ndarray) -> bool | None:
        """False: no state of ``box`` (variables x (low, high)) in ``mode`` is in the
        region; True: all are; None: undecided."""
        if not self.applies(mode):
            return False
        if not self.relations:
            return bool(self.condition)
        n = len(self.variables)
        return self.on_forms(mode, [Affine.symbol(0.5 * (lo + hi), 0.5 * (hi - lo), k, n)
                                    for k, (lo, hi) in enumerate(box)])

    def on_forms(self, mode: str, args) -> bool | None:
        """As :meth:`on_box` for the set of states that affine forms (one per variable,
        :class:`verify.affine.Affine`) enclose: their correlations are kept
        (``x - y`` of two forms with the same symbols is narrow)."""
        if not self.applies(mode):
            return False
        if not self.relations:
            return bool(self.condition)
        values = {}
        for rel, gap in zip(self.relations, self._gaps(*args)):
            lo, hi = gap.interval() if isinstance(gap, Affine) else (gap, gap)
            values[rel] = _relation_truth(rel, lo, hi)
        return _evaluate(self.condition, values)

    def at_point(self, mode: str, point: Sequence[float]) -> bool:
        """Whether the state ``point`` (one number per variable) in ``mode`` is in it."""
        if not self.applies(mode):
            return False
        if not self.relations:
            return bool(self.condition)
        values = {rel: _relation_truth(rel, g, g)
                  for rel, g in zip(self.relations, self._points(*point))}
        return bool(_evaluate(self.condition, values))


def _relation_truth(rel: sp.Rel, lo: float, hi: float) -> bool | None:
    """The truth of ``gap op 0`` for every gap in ``[lo, hi]``: True, False or None."""
    if isinstance(rel, sp.Equality):
        return True if lo == hi == 0 else (False if lo > 0 or hi < 0 else None)
    if isinstance(rel, sp.Unequality):
        return False if lo == hi == 0 else (True if lo > 0 or hi < 0 else None)
    if isinstance(rel, sp.GreaterThan):
        return True if lo >= 0 else (False if hi < 0 else None)
    if isinstance(rel, sp.StrictGreaterThan):
        return True if lo > 0 else (False if hi <= 0 else None)
    if isinstance(rel, sp.LessThan):
        return True if hi <= 0 else (False if lo > 0 else None)
    return True if hi < 0 else (False if lo >= 0 else None)   # StrictLessThan


def _evaluate(expr: sp.Basic, values: Mapping) -> bool | None:
    """Kleene's three-valued logic over And, Or, Not with the relations' truths."""
    if expr in values:
        return values[expr]
    if expr is sp.true or expr is sp.false:
        return bool(expr)
    parts = [_evaluate(a, values) for a in expr.args]
    if isinstance(expr, sp.And):
        return False if False in parts else (None if None in parts else True)
    if isinstance(expr, sp.Or):
        return True if True in parts else (None if None in parts else False)
    if isinstance(expr, sp.Not):
        return None if parts[0] is None else not parts[0]
    raise ModelError(f"forbidden set: cannot decide {expr}")
