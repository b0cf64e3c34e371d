"""What both engines share: tolerances, the outcome of a segment, and the event decision.

An engine advances the state through one mode until the first instant at which an edge is
enabled (an *event*), the invariant is left with no edge enabled (*blocked*), or the
horizon is reached. The decision at an instant is the same for every engine
(:func:`decide`): the Lie jets of the mode's atom functions are evaluated at the state,
each function is classified (at zero or not, sign just after) by
:func:`hybrid.semantics.classify_jet`, and the guards and the invariant are evaluated from the
atoms' truth. Engines differ only in how they find the candidate instants.

Contract of an engine class (see :class:`Engine`): ``Engine(compiled, tolerances)``, then
``segment(mode, t0, x0, p, t_stop) -> Outcome``; ``name`` is the registry name.

Example
-------
>>> from hybrid.registry import load_model
>>> from hybrid.compiled import compile_automaton
>>> C = compile_automaton(load_model("bouncing_ball"))
>>> fall = C.modes[0]
>>> decide(fall, (0.0, 2.0), C.defaults, Tolerances())   # leaving the floor: no event
((), True)
>>> decide(fall, (0.0, -2.0), C.defaults, Tolerances())  # arriving: bounce, h >= 0 ends
((0,), False)
"""
from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from typing import NamedTuple

from ..compiled import CompiledAutomaton, CompiledMode
from ..errors import OptionError
from ..guards import evaluate
from ..semantics import JET_ORDER, TIME_TOL, ZERO_RTOL, classify_jet, is_zero
from ..trace import Segment

__all__ = ["Tolerances", "Outcome", "Engine", "DomainError", "classify", "decide",
           "domain_reason"]


class DomainError(ArithmeticError):
    """A model function evaluated where it has no real value, with the instant and state.

    Raised by an engine from inside an integration (where the instant is the solver's,
    not the start of the segment); the driver turns it into status ``error`` with a
    message naming the mode, the time and the state.
    """

    def __init__(self, what: str, t: float, x: Sequence[float], cause: BaseException):
        self.what, self.t, self.x, self.cause = what, float(t), tuple(map(float, x)), cause
        super().__init__(f"{what} at t={self.t:.12g}: {domain_reason(cause)}")


def domain_reason(exc: BaseException) -> str:
    """What a numerical exception of a model function means, in a modeller's words.

    >>> domain_reason(ValueError("math domain error"))
    'no real value (a square root or fractional power of a negative number?)'
    """
    if isinstance(exc, ZeroDivisionError):
        return "division by zero"
    if isinstance(exc, OverflowError):
        return "a value overflows a double"
    if isinstance(exc, ValueError) and "domain" in str(exc):
        return "no real value (a square root or fractional power of a negative number?)"
    return f"{type(exc).__name__}: {exc}"


@dataclass(frozen=True)
class Tolerances:
    """Numerical options of a run.

    Attributes
    ----------
    zero_rtol, time_tol : float
        The at-zero test of :mod:`hybrid.guards` (relative to the term scale; time
        resolution in model time units).
    jet_order : int
        Highest Lie derivative the just-after rule consults.
    ode_method, ode_rtol, ode_atol :
        ``solve_ivp`` method and tolerances of the numeric engine.
    zeno_cycles : int
        Repetitions of an event cycle with a constant shrink ratio that declare Zeno.
    zeno_ratio_tol : float
        How far the cycle-duration ratios may differ and still count as constant.
    """

    zero_rtol: float = ZERO_RTOL
    time_tol: float = TIME_TOL
    jet_order: int = JET_ORDER
    ode_method: str = "DOP853"
    ode_rtol: float = 1e-12
    ode_atol: float = 1e-12
    zeno_cycles: int = 4
    zeno_ratio_tol: float = 1e-6

    def __post_init__(self):
        for name in ("zero_rtol", "time_tol", "ode_rtol", "ode_atol", "zeno_ratio_tol"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise OptionError(f"tolerance {name} must be a finite number >= 0, "
                                  f"got {value!r}")
        for name, low in (("jet_order", 1), ("zeno_cycles", 3)):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < low:
                raise OptionError(f"{name} must be an integer >= {low}, got {value!r}")


class Outcome(NamedTuple):
    """How a segment ended (an immutable record).

    ``kind`` is ``"event"`` (``enabled`` lists the enabled edges' indices), ``"blocked"``,
    ``"horizon"`` or ``"error"``; ``t`` and ``x`` are the time and state there;
    ``method`` is ``"exact"`` or ``"numeric"``.
    """

    kind: str
    t: float
    x: tuple[float, ...]
    method: str
    enabled: tuple[int, ...] = ()
    segments: tuple[Segment, ...] = ()
    message: str = ""


def classify(mode: CompiledMode, x: Sequence[float], p: Sequence[float], tol: Tolerances,
             forced: Collection[int] = ()) -> tuple[list[bool], list[int]]:
    """At-zero flags and just-after signs of every atom function of ``mode`` at ``x``.

    ``forced`` lists functions known to be at a root (the located event).
    """
    jets = mode.jets(x, p)
    width, nd = mode.jet_width, mode.jet_order + 2
    n = len(mode.functions)
    zero, sign = [False] * n, [0] * n
    for j in range(n):
        zero[j], sign[j] = _classify(jets, j * width, nd, width, tol.zero_rtol, tol.time_tol,
                                     j in forced)
    return zero, sign


def _classify(jets, base: int, nd: int, width: int, rtol: float, ttol: float,
              forced: bool) -> tuple[bool, int]:
    """At-zero flag and just-after sign of the function whose jet starts at ``base``
    (:func:`hybrid.semantics.classify_jet`, with its first test done here: most functions
    are not at zero)."""
    f = jets[base]
    if not forced and not is_zero(f, jets[base + nd], jets[base + 1], zero_rtol=rtol,
                                  time_tol=ttol):
        return False, (1 if f > 0 else -1)
    return classify_jet(jets[base:base + nd], jets[base + nd:base + width], zero_rtol=rtol,
                        time_tol=ttol, forced_zero=forced)


def decide(mode: CompiledMode, x: Sequence[float], p: Sequence[float], tol: Tolerances,
           forced: Collection[int] = ()) -> tuple[tuple[int, ...], bool]:
    """Edges enabled at ``x`` (compiled edge indices) and whether the invariant holds.

    Both by the just-after rule of :mod:`hybrid.guards`; equality atoms of the invariant
    are not considered (they are not events).
    """
    if not mode.functions:
        enabled = tuple(e for e, g in zip(mode.edges, mode.guards) if evaluate(g, ()))
        return enabled, evaluate(mode.invariant, ())
    truth = _LazyTruth(mode, mode.jets(x, p), tol, forced)
    enabled = tuple(e for e, g in zip(mode.edges, mode.guard_fns) if g(truth))
    return enabled, mode.invariant_fn(truth)


class _LazyTruth:
    """Atom truths of one decision, each function classified on first use only."""

    __slots__ = ("jets", "tables", "forced", "width", "nd", "rtol", "ttol", "atoms", "memo")

    def __init__(self, mode: CompiledMode, jets, tol: Tolerances, forced: Collection[int]):
        self.jets, self.tables, self.forced = jets, mode.truth_tables, forced
        self.width, self.nd = mode.jet_width, mode.jet_order + 2
        self.rtol, self.ttol = tol.zero_rtol, tol.time_tol
        self.atoms: list = [None] * len(mode.atoms)
        self.memo: dict[int, tuple[bool, int]] = {}

    def __getitem__(self, k: int) -> bool:
        value = self.atoms[k]
        if value is None:
            j, table = self.tables[k]
            cls = self.memo.get(j)
            if cls is None:
                cls = self.memo[j] = self._classify(j)
            value = self.atoms[k] = table[cls[0]][cls[1] + 1]
        return value

    def _classify(self, j: int) -> tuple[bool, int]:
        return _classify(self.jets, j * self.width, self.nd, self.width, self.rtol,
                         self.ttol, j in self.forced)


class Engine:
    """Base of the engines: holds the compiled automaton and the tolerances.

    Subclasses set ``name`` and implement :meth:`segment`.
    """

    name = "base"

    def __init__(self, compiled: CompiledAutomaton, tolerances: Tolerances):
        self.compiled = compiled
        self.tol = tolerances

    def segment(self, mode: CompiledMode, t0: float, x0: tuple[float, ...],
                p: Sequence[float], t_stop: float) -> Outcome:
        """Advance from ``(t0, x0)`` in ``mode`` to the first event, block or ``t_stop``."""
        raise NotImplementedError

    def entry(self, mode: CompiledMode, t0: float, x0: tuple[float, ...],
              p: Sequence[float], method: str) -> Outcome | None:
        """The outcome at the entry instant when an edge fires or the invariant fails."""
        enabled, inv_ok = decide(mode, x0, p, self.tol)
        if enabled:
            return Outcome("event", t0, x0, method, enabled)
        if not inv_ok:
            return Outcome("blocked", t0, x0, method,
                           message=f"the invariant of mode '{mode.id}' fails at once on "
                                   "entry (the state is outside it, or on its boundary with "
                                   "the flow leaving) and no guard is enabled")
        return None
