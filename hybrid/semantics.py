"""The guard semantics: one contract for the simulator, the checks and the proofs.

A guard or an invariant is a Boolean combination of *atoms* ``f(x) op 0``
(:mod:`hybrid.guards` decomposes conditions into them). This module says when an atom,
and so a condition, holds at an instant of a run; the simulator's engines, the checks'
SMT conditions (:mod:`verify.checks`), the relaxed encoding of bounded model checking
(:mod:`verify.relaxed`) and the validated runs (:mod:`verify.validated`) all take their
rules from here.

**The rules.**

1. *Equality atoms* ``f == 0`` are judged **at the instant**: they hold when ``f`` is at
   zero (:data:`POINTWISE`).
2. *Every other atom* (``< <= > >= !=``) is judged **just after the instant**, by the sign
   ``s`` that ``f`` has there (:func:`holds_just_after`): the sign of ``f`` when it is not
   at zero, else the sign of the first Lie derivative ``L^k f`` (along the mode's flow)
   that is not at zero, and ``s = 0`` when every one up to the jet order is (``f`` is
   identically zero along the flow). ``f < 0`` holds for ``s < 0``, ``f <= 0`` for
   ``s <= 0``, ``f != 0`` for ``s != 0``, and so on: a guard reached on its boundary
   while the flow enters it fires at that instant, a guard on its boundary with the flow
   leaving it does not (a ball just after its bounce), and ``!=`` is false on a surface
   the flow stays on.
3. *At zero* (:func:`is_zero`) means within the band ``|d_k| <= zero_rtol * S_k +
   time_tol * |d_(k+1)|``: ``S_k`` is the sum of the absolute values of the additive terms
   of ``L^k f`` (the scale of what cancels) and ``time_tol`` a time resolution. The
   exact analyses (the checks, the proofs) use the band of width zero; the relaxed
   encoding wraps it in a wider band.
4. *Priorities* (:func:`resolve_priority`): of several enabled edges the lowest priority
   number wins; an edge without one ranks after every numbered edge; edges tied at the
   best rank are a nondeterministic choice.
5. *Three values* (:class:`Truth`): an analysis that knows a value only within bounds
   decides an atom TRUE, FALSE or UNKNOWN, and combines them in Kleene logic
   (:func:`kleene`): ``and`` is FALSE if any part is, ``or`` TRUE if any part is,
   UNKNOWN otherwise when any part is.

Example
-------
>>> holds_just_after("<=", 0), holds_just_after("<", 0), holds_just_after("!=", -1)
(True, False, True)
>>> atom_truth("==", at_zero=True, sign=1)        # pointwise: at zero, whatever next
True
>>> kleene(("and", (("atom", 0), ("atom", 1))), [Truth.TRUE, Truth.UNKNOWN])
<Truth.UNKNOWN: 2>
"""
from __future__ import annotations

import enum
from collections.abc import Sequence

__all__ = ["OPS", "POINTWISE", "Truth", "holds_just_after", "atom_truth", "signs_where",
           "TRUTH_TABLE", "is_zero", "classify_jet", "kleene", "kleene_not",
           "priority_rank", "resolve_priority", "ZERO_RTOL", "TIME_TOL", "JET_ORDER"]

ZERO_RTOL = 1e-9
"""Default relative tolerance of the at-zero test (relative to the scale of the terms)."""
TIME_TOL = 1e-12
"""Default time resolution of the at-zero test, in model time units."""
JET_ORDER = 3
"""Default highest Lie derivative consulted by the just-after rule."""

OPS = ("<", "<=", "==", "!=", ">=", ">")
"""The comparison operators of an atom ``f op 0``."""
POINTWISE = frozenset({"=="})
"""The operators judged at the instant (rule 1); the others just after it (rule 2)."""


class Truth(enum.IntEnum):
    """A truth value of three-valued (Kleene) logic; an ``int`` for array code."""

    FALSE = 0
    TRUE = 1
    UNKNOWN = 2


def holds_just_after(op: str, sign: int) -> bool:
    """Whether ``f op 0`` holds when ``f`` has the sign ``sign`` (-1, 0, +1) just after
    the instant (rule 2; for ``==`` the same rule read as "f stays at zero").

    >>> [op for op in OPS if holds_just_after(op, 1)]
    ['!=', '>=', '>']
    """
    if op == "<":
        return sign < 0
    if op == "<=":
        return sign <= 0
    if op == "==":
        return sign == 0
    if op == "!=":
        return sign != 0
    if op == ">=":
        return sign >= 0
    if op == ">":
        return sign > 0
    raise ValueError(f"unknown comparison {op!r}")


def signs_where(op: str) -> frozenset[int]:
    """The just-after signs at which ``f op 0`` holds (rule 2).

    >>> sorted(signs_where(">=")), sorted(signs_where("!="))
    ([0, 1], [-1, 1])
    """
    return frozenset(s for s in (-1, 0, 1) if holds_just_after(op, s))


def atom_truth(op: str, at_zero: bool, sign: int) -> bool:
    """Truth of ``f op 0`` at an instant, from whether ``f`` is at zero and its sign just
    after (rules 1 and 2).

    >>> atom_truth("<", True, -1), atom_truth("<", True, 0), atom_truth("==", True, 1)
    (True, False, True)
    """
    return at_zero if op in POINTWISE else holds_just_after(op, sign)


TRUTH_TABLE = {op: tuple(tuple(atom_truth(op, z, s) for s in (-1, 0, 1))
                         for z in (False, True)) for op in OPS}
"""``TRUTH_TABLE[op][at_zero][sign + 1]``: :func:`atom_truth` as a lookup."""


def is_zero(value: float, scale: float, slope: float, *, zero_rtol: float = ZERO_RTOL,
            time_tol: float = TIME_TOL) -> bool:
    """The at-zero band of rule 3: ``|value| <= zero_rtol * scale + time_tol * |slope|``.

    >>> is_zero(1e-13, 1.0, 0.0), is_zero(1e-3, 1.0, 0.0)
    (True, False)
    """
    return abs(value) <= zero_rtol * scale + time_tol * abs(slope)


def classify_jet(jet: Sequence[float], scales: Sequence[float], *, zero_rtol: float = ZERO_RTOL,
                 time_tol: float = TIME_TOL, forced_zero: bool = False) -> tuple[bool, int]:
    """At-zero flag and just-after sign of a function from its Lie jet (rules 2 and 3).

    Parameters
    ----------
    jet : sequence of float
        ``f(x), Lf(x), ..., L^(K+1) f(x)``.
    scales : sequence of float
        ``S_0 .. S_K``: term scales of ``f .. L^K f`` at ``x``.
    forced_zero : bool
        The caller knows ``x`` is a root of ``f`` (a located event).

    Returns
    -------
    (bool, int)
        Whether ``f`` is at zero, and the sign (-1, 0, +1) it has just after: the sign of
        ``f`` when not at zero, else of the first derivative not at zero, else 0.

    Example
    -------
    >>> classify_jet([0.0, 3.0, -9.81], [0.0, 3.0])   # h = 0 with v = 3 > 0: rises
    (True, 1)
    """
    for k in range(len(scales)):
        nxt = jet[k + 1] if k + 1 < len(jet) else 0.0
        value = jet[k]
        if (k == 0 and forced_zero) or is_zero(value, scales[k], nxt, zero_rtol=zero_rtol,
                                                time_tol=time_tol):
            continue
        return k > 0, (1 if value > 0 else -1)
    return True, 0


def kleene_not(value: int) -> Truth:
    """Kleene negation: UNKNOWN stays UNKNOWN."""
    return Truth.UNKNOWN if value == Truth.UNKNOWN else Truth(1 - value)


def kleene(tree: tuple, truth: Sequence[int]) -> Truth:
    """Kleene truth of a decomposed condition (:data:`hybrid.guards.Tree`) from the
    three-valued truth of each atom (rule 5).

    >>> kleene(("or", (("atom", 0), ("not", ("atom", 1)))), [Truth.UNKNOWN, Truth.FALSE])
    <Truth.TRUE: 1>
    """
    kind = tree[0]
    if kind == "atom":
        return Truth(truth[tree[1]])
    if kind == "const":
        return Truth.TRUE if tree[1] else Truth.FALSE
    if kind == "not":
        return kleene_not(kleene(tree[1], truth))
    values = [kleene(t, truth) for t in tree[1]]
    if kind == "and":
        return Truth.FALSE if Truth.FALSE in values else \
            Truth.UNKNOWN if Truth.UNKNOWN in values else Truth.TRUE
    return Truth.TRUE if Truth.TRUE in values else \
        Truth.UNKNOWN if Truth.UNKNOWN in values else Truth.FALSE


def priority_rank(edge) -> tuple[bool, int]:
    """The rank of an edge by its ``priority`` (rule 4): lower first, None last.

    >>> from types import SimpleNamespace as E
    >>> sorted([E(priority=None), E(priority=2), E(priority=1)], key=priority_rank)[0].priority
    1
    """
    return (edge.priority is None, edge.priority if edge.priority is not None else 0)


def resolve_priority(edges: Sequence) -> tuple:
    """The enabled edges that rank best (rule 4): one edge when priorities decide, else
    the tie (a nondeterministic choice).

    Example
    -------
    >>> from types import SimpleNamespace as E
    >>> [e.id for e in resolve_priority([E(id="a", priority=2), E(id="b", priority=1)])]
    ['b']
    >>> [e.id for e in resolve_priority([E(id="a", priority=None), E(id="b", priority=None)])]
    ['a', 'b']
    """
    if not edges:
        return ()
    best = min(priority_rank(e) for e in edges)
    return tuple(e for e in edges if priority_rank(e) == best)
