"""Conditions as atoms: decomposition, evaluation and the Lie jets of atom functions.

A guard or an invariant is rewritten into a Boolean combination of *atoms* ``f(x) op 0``
(``op`` one of ``< <= == != >= >``) whose functions are free of ``Abs``, ``Min`` and
``Max`` (eliminated by case splitting), so that along a polynomial flow every atom is a
polynomial in time. When an atom holds at an instant (pointwise for equalities, just
after the instant for the rest, the at-zero band, priorities) is the contract of
:mod:`hybrid.semantics`; this module gives it the atoms (:class:`AtomTable`), evaluates
decomposed conditions from the atoms' truth (:func:`evaluate`, :func:`compile_tree`) and
derives the Lie jets and term scales the at-zero test needs (:func:`lie_jet`).

Example
-------
>>> import sympy as sp
>>> from hybrid.semantics import atom_truth, classify_jet
>>> h, v = sp.symbols("h v", real=True)
>>> table = AtomTable([h, v])
>>> tree = table.add((h <= 0) & (v <= 0))
>>> [(str(table.functions[a.function]), a.op) for a in table.atoms]
[('h', '<='), ('v', '<=')]
>>> z, s = classify_jet([0.0, 3.0, -9.81], [0.0, 3.0], zero_rtol=1e-9, time_tol=1e-12)
>>> z, s    # h = 0 with v = 3 > 0: at zero, positive just after
(True, 1)
>>> evaluate(tree, [atom_truth("<=", True, 1), atom_truth("<=", False, 1)])
False
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from operator import itemgetter

import sympy as sp
from sympy.core.relational import Relational
from sympy.logic.boolalg import BooleanFalse, BooleanTrue

from .errors import ModelError
from .semantics import JET_ORDER

__all__ = ["Atom", "AtomTable", "Tree", "decompose", "evaluate", "compile_tree",
           "polarities", "term_scale", "lie_jet"]

_FLIP = {"<": ">", "<=": ">=", "==": "==", "!=": "!=", ">=": "<=", ">": "<"}

Tree = tuple
"""A decomposed condition: ``("const", bool)``, ``("atom", k)``, ``("not", tree)``,
``("and", (trees...))`` or ``("or", (trees...))``; ``k`` indexes :attr:`AtomTable.atoms`."""


@dataclass(frozen=True)
class Atom:
    """The atom ``functions[function] op 0`` of an :class:`AtomTable`."""

    function: int
    op: str


class AtomTable:
    """Decomposes conditions into atoms over one shared table of functions.

    Functions are shared between atoms: ``x - 1 <= 0`` and ``1 - x < 0`` use one function
    (the second with the flipped operator), so that along a flow each function's roots are
    computed once.

    Parameters
    ----------
    state : iterable of Symbol
        The state variables; ``Abs``/``Min``/``Max`` are split only where their arguments
        depend on them.
    """

    def __init__(self, state: Iterable[sp.Symbol]):
        self.state = frozenset(state)
        self.functions: list[sp.Expr] = []
        self.atoms: list[Atom] = []
        self._fn_index: dict[sp.Expr, int] = {}
        self._atom_index: dict[tuple[int, str], int] = {}

    def add(self, condition: sp.Basic, *, where: str = "condition") -> Tree:
        """Decompose ``condition`` (a sympy Boolean) and return its tree.

        Raises
        ------
        ModelError
            For a Boolean function other than And/Or/Not/Implies, or a non-condition.
        """
        if isinstance(condition, bool):
            return ("const", condition)
        if isinstance(condition, BooleanTrue):
            return ("const", True)
        if isinstance(condition, BooleanFalse):
            return ("const", False)
        if isinstance(condition, Relational):
            return self._relation(condition.lhs - condition.rhs, condition.rel_op)
        if isinstance(condition, sp.And):
            return ("and", tuple(self.add(a, where=where) for a in condition.args))
        if isinstance(condition, sp.Or):
            return ("or", tuple(self.add(a, where=where) for a in condition.args))
        if isinstance(condition, sp.Not):
            return ("not", self.add(condition.args[0], where=where))
        if isinstance(condition, sp.Implies):
            a, b = condition.args
            return ("or", (("not", self.add(a, where=where)), self.add(b, where=where)))
        raise ModelError(f"{where}: unsupported condition {condition} "
                         f"({type(condition).__name__})")

    def _relation(self, f: sp.Expr, op: str) -> Tree:
        piece = self._piecewise(f)
        if piece is None:
            return ("atom", self._atom(f, op))
        branches = []
        for case, replacement in _cases(piece):
            branches.append(("and", (self.add(case), self._relation(
                f.xreplace({piece: replacement}), op))))
        return ("or", tuple(branches))

    def _piecewise(self, f: sp.Expr) -> sp.Basic | None:
        pieces = [a for a in f.atoms(sp.Abs, sp.Min, sp.Max) if a.free_symbols & self.state]
        inner = [a for a in pieces
                 if not any(b is not a and a.has(b) for b in pieces)]
        return min(inner, key=sp.default_sort_key) if inner else None

    def _atom(self, f: sp.Expr, op: str) -> int:
        f = sp.expand(f) if f.is_polynomial(*self.state) else f
        if f in self._fn_index:
            j = self._fn_index[f]
        elif -f in self._fn_index:
            j, op = self._fn_index[-f], _FLIP[op]
        else:
            j = self._fn_index[f] = len(self.functions)
            self.functions.append(f)
        key = (j, op)
        if key not in self._atom_index:
            self._atom_index[key] = len(self.atoms)
            self.atoms.append(Atom(j, op))
        return self._atom_index[key]


def _cases(piece: sp.Basic) -> list[tuple[sp.Basic, sp.Expr]]:
    """Case split of one Abs/Min/Max: ``[(condition, replacement), ...]``."""
    if isinstance(piece, sp.Abs):
        g = piece.args[0]
        return [(g >= 0, g), (g < 0, -g)]
    first, rest = piece.args[0], piece.args[1:]
    other = rest[0] if len(rest) == 1 else type(piece)(*rest)
    if isinstance(piece, sp.Max):
        return [(first >= other, first), (first < other, other)]
    return [(first <= other, first), (first > other, other)]


def decompose(condition: sp.Basic, state: Iterable[sp.Symbol]) -> tuple[Tree, AtomTable]:
    """Decompose one condition; returns its tree and the table of its atoms.

    Example
    -------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> tree, table = decompose(sp.Abs(x) <= 1, [x])
    >>> [(str(table.functions[a.function]), a.op) for a in table.atoms]
    [('x', '>='), ('x - 1', '<='), ('x', '<'), ('-x - 1', '<=')]
    """
    table = AtomTable(state)
    return table.add(condition), table


def evaluate(tree: Tree, truth: Sequence[bool]) -> bool:
    """Truth of a decomposed condition given the truth of each atom (short-circuit)."""
    kind = tree[0]
    if kind == "atom":
        return truth[tree[1]]
    if kind == "and":
        for t in tree[1]:
            if not evaluate(t, truth):
                return False
        return True
    if kind == "or":
        for t in tree[1]:
            if evaluate(t, truth):
                return True
        return False
    if kind == "not":
        return not evaluate(tree[1], truth)
    return bool(tree[1])


def compile_tree(tree: Tree) -> Callable[[Sequence[bool]], bool]:
    """A function ``truth -> bool`` equivalent to ``evaluate(tree, truth)``, but faster.

    Example
    -------
    >>> f = compile_tree(("or", (("atom", 0), ("not", ("atom", 1)))))
    >>> f([False, True]), f([False, False])
    (False, True)
    """
    kind = tree[0]
    if kind == "atom":
        return itemgetter(tree[1])
    if kind == "const":
        value = bool(tree[1])
        return lambda truth: value
    if kind == "not":
        inner = compile_tree(tree[1])
        return lambda truth: not inner(truth)
    parts = tuple(compile_tree(t) for t in tree[1])
    if len(parts) == 1:
        return parts[0]
    if len(parts) == 2:
        a, b = parts
        if kind == "and":
            return lambda truth: a(truth) and b(truth)
        return lambda truth: a(truth) or b(truth)
    if kind == "and":
        def conjunction(truth):
            for part in parts:
                if not part(truth):
                    return False
            return True
        return conjunction

    def disjunction(truth):
        for part in parts:
            if part(truth):
                return True
        return False
    return disjunction


def polarities(tree: Tree, sign: int = 1) -> dict[int, set[int]]:
    """Atom index -> signs (+1, -1) of its occurrences: -1 under an odd number of ``not``.

    Example
    -------
    >>> polarities(("and", (("atom", 0), ("not", ("atom", 1)))))
    {0: {1}, 1: {-1}}
    """
    out: dict[int, set[int]] = {}
    kind = tree[0]
    if kind == "atom":
        out.setdefault(tree[1], set()).add(sign)
    elif kind in ("and", "or"):
        for t in tree[1]:
            for k, s in polarities(t, sign).items():
                out.setdefault(k, set()).update(s)
    elif kind == "not":
        out = polarities(tree[1], -sign)
    return out


def term_scale(expr: sp.Expr) -> sp.Expr:
    """Sum of the absolute values of the additive terms of ``expr`` (expanded).

    Example
    -------
    >>> import sympy as sp
    >>> a, b = sp.symbols("a b", real=True)
    >>> term_scale(a - 2*b + 1)
    Abs(a) + 2*Abs(b) + 1
    """
    expanded = sp.expand(expr)
    return sp.Add(*[sp.Abs(t) for t in sp.Add.make_args(expanded)])


def lie_jet(f: sp.Expr, flow: Mapping[sp.Symbol, sp.Expr], order: int = JET_ORDER
            ) -> tuple[tuple[sp.Expr, ...], tuple[sp.Expr, ...]]:
    """Lie derivatives ``f, Lf, ..., L^(order+1) f`` and the term scales ``S_0..S_order``.

    Example
    -------
    >>> import sympy as sp
    >>> h, v, g = sp.symbols("h v g", real=True)
    >>> derivs, scales = lie_jet(h, {h: v, v: -g}, order=1)
    >>> derivs, scales
    ((h, v, -g), (Abs(h), Abs(v)))
    """
    from .closed_form import expand_bounded, lie_derivative

    derivs = [f]
    for k in range(order + 1):
        derivs.append(expand_bounded(lie_derivative(derivs[-1], flow),
                                     what=f"Lie derivative {k + 1} of {_short(f)}"))
    return tuple(derivs), tuple(term_scale(d) for d in derivs[:order + 1])


def _short(expr: sp.Expr, width: int = 60) -> str:
    text = str(expr)
    return text if len(text) <= width else text[:width - 3] + "..."
