"""Branching over what an instant leaves undecided: completions of the atoms' truth.

When some atoms cannot be decided at an instant for the whole box, a narrow box follows
every way they can be: :func:`completions` assigns the undecided atoms consistently (one
sign per function, so that ``f > 0`` and ``f <= 0`` never hold together), and
:func:`case_signs` gives the signs just after the instant that an assignment which
enables no edge leaves to assume.

Example
-------
>>> from hybrid.semantics import Truth
>>> U = Truth.UNKNOWN
>>> atoms = [(0, ">"), (0, "<="), (1, "==")]
>>> tree = ("and", (("atom", 0), ("atom", 1), ("atom", 2)))
>>> len(list(completions([U, U, U], [tree], atoms)))   # 2 signs of f0 x 2 values of f1 == 0
4
"""
from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence

from hybrid.guards import polarities
from hybrid.semantics import Truth, holds_just_after

from .entry import Entry
from .options import MAX_ASSIGNMENTS

__all__ = ["completions", "case_signs"]

_T, _F, _U = Truth.TRUE, Truth.FALSE, Truth.UNKNOWN


def completions(truth: Sequence[int], trees, atoms, vanish: frozenset = frozenset(),
                limit: int = MAX_ASSIGNMENTS) -> Iterator[list[int] | None]:
    """Every completion of ``truth`` on the undecided atoms of ``trees``.

    The inequality atoms of one function take the values of one sign of it just after
    the instant (+ or -), so that ``f > 0`` and ``f <= 0`` never hold together; a function
    in ``vanish`` (it may be zero all along the flow) also takes the values of that case
    (``<=`` and ``>=`` true, ``<`` and ``>`` false). Each undecided equality atom is true or
    false. Yields a single None when there are more than ``limit`` such choices.
    """
    undecided = sorted({i for tree in trees for i in polarities(tree) if truth[i] == _U})
    units: dict = {}
    for i in undecided:
        f, op = atoms[i]
        key = ("eq", i) if op in ("==", "!=") else ("sign", f)
        units.setdefault(key, []).append(i)
    keys = list(units)
    if len(keys) > limit:
        yield None
        return
    choices = [(True, False) if key[0] == "eq" else
               ((1, -1, 0) if key[1] in vanish else (1, -1)) for key in keys]
    for values in itertools.product(*choices):
        case = list(truth)
        for key, value in zip(keys, values):
            for i in units[key]:
                op = atoms[i][1]
                if key[0] == "eq":
                    case[i] = _T if value else _F
                else:
                    case[i] = _T if holds_just_after(op, value) else _F
        yield case


class _Conflict(Exception):
    """A case that gives one function both signs just after the instant."""

    def __init__(self, may_vanish: bool):
        self.may_vanish = may_vanish


def _inequality_signs(atoms, truth, case, E: Entry, vanish: frozenset
                      ) -> tuple[dict, set[int]]:
    """The signs ``case`` gives the undecided functions through their inequality atoms,
    and the functions with only undecided equalities. Raises :class:`_Conflict` when it
    gives one function both signs (impossible, unless the function may vanish)."""
    signs = dict(E.assumed)
    open_: set[int] = set()
    for i, (f, op) in enumerate(atoms):
        if truth[i] != _U or case[i] == _U:    # decided, or not in the case
            continue
        if op in ("==", "!="):
            open_.add(f)
            continue
        positive = (case[i] == _T) == (op in (">", ">="))
        sgn = 1 if positive else -1
        if signs.get(f, sgn) != sgn:
            # both signs: the function vanishing along the flow, which no sign
            # just after describes
            raise _Conflict(f in vanish)
        signs[f] = sgn
    return signs, open_


def case_signs(atoms, E: Entry, truth, case, vanish: frozenset = frozenset()
               ) -> list | None:
    """The possible just-after signs of the undecided functions under ``case``: a list
    of dicts (function -> sign; empty when the assignment is impossible), or None when
    some function may vanish identically along the flow (no sign just after).

    Inequality atoms fix their function's sign; a function with only undecided
    equality atoms may leave the instant on either side (one dict each)."""
    try:
        signs, open_ = _inequality_signs(atoms, truth, case, E, vanish)
    except _Conflict as conflict:
        return None if conflict.may_vanish else []
    options = [signs]
    for f in sorted(open_ - set(signs)):
        lo, hi = (0.0, 0.0) if E.zero[f] else (E.lo[f, 0], E.hi[f, 0])
        nonzero = any(atoms[i][0] == f and truth[i] == _U and atoms[i][1] == "=="
                      and case[i] == _F for i in range(len(atoms)))
        # f(0) != 0: f leaves on the side it is on
        sides = [sgn for sgn in (1, -1) if not nonzero or (hi > 0 if sgn > 0 else lo < 0)]
        options = [{**o, f: sgn} for o in options for sgn in sides]
    out = []
    for o in options:
        ok = True
        for f, sgn in o.items():
            if f in E.assumed:
                continue
            lo, hi = (0.0, 0.0) if E.zero[f] else (E.lo[f, 0], E.hi[f, 0])
            if (sgn > 0 and hi < 0) or (sgn < 0 and lo > 0):
                ok = False
                break
            if all(E.lo[f, k] <= 0 <= E.hi[f, k]
                   for k in range(1 if E.zero[f] else 0, E.lo.shape[1])):
                return None    # may be identically zero: neither sign just after
        if ok:
            out.append(o)
    return out
