"""Following the runs of one box: mode after mode, event after event.

:class:`BoxRunner` holds what does not change from box to box (the automaton with the free
parameters as state variables, its modes' compiled forms, the facts' universe) and runs a
box (:meth:`BoxRunner.run`): a stack of :class:`verify.validated.records.Frame`, each
advanced to its mode's next events (:mod:`verify.validated.crossings` finds them) until
every run ends (a terminal or stop mode, the horizon, a tie of edges) or one cannot be
followed (:class:`verify.validated.records.Undecided`).

Example
-------
>>> from hybrid.registry import load_model
>>> runner = BoxRunner(load_model("water_tank"), {"w": (0.6, 0.7)}, t_end=4.0,
...                    max_events=400)
>>> [(leaf.edges, leaf.status) for leaf in runner.run([(0.6, 0.7)])]
[(('to_tank2',), 'horizon')]
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from hybrid.automaton import HybridAutomaton
from hybrid.semantics import Truth, kleene

from ..affine import ULP, Affine
from ..initial_set import FreeParameter, free_model
from .crossings import Crossings
from .facts import Facts
from .forms import ModeForms, compile_affine
from .options import GUARD_CACHE, MAX_BRANCHES
from .polynomials import lift, restrict
from .records import (Checkpoint, Continue, ContinueAt, Fire, Frame, Leaf,
                      Nondeterministic, Undecided, Visit)

__all__ = ["BoxRunner"]


class BoxRunner:
    """The runs of the boxes of one initial set (see the module docstring).

    Parameters
    ----------
    H : HybridAutomaton
        The automaton; every mode reached needs a polynomial closed form.
    free : mapping
        The free parameters and their intervals.
    t_end, max_events : float, int
        The horizon, and the most transitions of one run.
    stop_at : frozenset of str
        Modes where runs stop, as if terminal.
    record : int
        When positive, every stretch of flow of a run is kept in :attr:`visits` as a
        :class:`verify.validated.records.Visit` with this many time pieces (flowpipes).
    """

    def __init__(self, H: HybridAutomaton, free: Mapping[str, tuple[float, float]], *,
                 t_end: float, max_events: int, stop_at: frozenset = frozenset(),
                 record: int = 0):
        self.original = H
        self.free_names = tuple(free)
        fp = [FreeParameter(n, sp.Rational(repr(float(lo))), sp.Rational(repr(float(hi))))
              for n, (lo, hi) in free.items()]
        self.H = free_model(H, fp)
        self.state = self.H.state_symbols
        self.m = len(fp)
        subs = {p.symbol: v for p, v in zip(
            self.H.parameters, self.H.parameter_substitution(exact=True).values())}
        self.t_end, self.max_events = float(t_end), int(max_events)
        self.stop_at = frozenset(stop_at)
        self.branch, self.symbols, self.progress = False, self.m, 0
        self.checkpoints: list[Checkpoint] = []
        self.record, self.visits = int(record), []
        self._modes: dict[str, ModeForms] = {}
        self.facts = Facts(self.H, subs)
        init = [self.facts.numeric(H.expand(H.initial[v.symbol])) for v in H.variables]
        self.initial_exprs = dict(zip(H.state_symbols, init))
        self.initial_fn = compile_affine(self.state, init)
        self.free_index = [self.state.index(self.H.names[n]) for n in self.free_names]
        self.crossings = Crossings(self)

    def mode(self, mode_id: str) -> ModeForms:
        """The compiled forms of a mode (compiled on first use)."""
        if mode_id not in self._modes:
            self._modes[mode_id] = ModeForms(self.H, mode_id, self.facts)
        return self._modes[mode_id]

    def zero_vector(self, mode: ModeForms, facts: frozenset) -> np.ndarray:
        """Which of the mode's functions are exactly zero given the facts."""
        return np.array(self.facts.zero_vector(mode.id, mode.uids, facts), dtype=bool)

    def guards(self, mode: ModeForms, truth) -> list[int]:
        """The three-valued truth of each out-edge's guard from its atoms' truth."""
        key = tuple(truth)
        found = mode.guard_cache.get(key)
        if found is None:
            found = [kleene(tree, key) for _, tree in mode.edges]
            if len(mode.guard_cache) < GUARD_CACHE:
                mode.guard_cache[key] = found
        return list(found)

    # -- one box ------------------------------------------------------------------------
    def initial(self, box: Sequence[tuple[float, float]]) -> tuple[list[Affine], frozenset]:
        """The initial state over ``box`` and its facts."""
        m = self.m
        free = [Affine.symbol(0.5 * (lo + hi), 0.5 * (hi - lo), k, m)
                for k, (lo, hi) in enumerate(box)]
        args = [Affine.constant(0.0, m) for _ in self.state]
        for k, i in enumerate(self.free_index):
            args[i] = free[k]
        values = [lift(v, m) for v in self.initial_fn(*args)]
        return values + free, self.facts.initial(self.initial_exprs)

    def run(self, box: Sequence[tuple[float, float]], branch: bool = False,
            start: Checkpoint | None = None) -> list[Leaf]:
        """The runs of one box (one unless ``branch``).

        With ``branch``, events of different triggers that cannot be separated on the box
        are both followed (an over-approximation: each branch's enclosure covers the
        parameters where its event comes first). ``start`` is a checkpoint of a run of an
        enclosing box (:attr:`checkpoints`): the run resumes there, its enclosures
        restricted to ``box``. Every mode entry of a run that has not branched is kept in
        ``checkpoints``.

        Raises
        ------
        Undecided
            When some run of the box cannot be followed.
        """
        self.symbols, self.branch, self.progress = self.m, branch, 0
        self.checkpoints = []
        self.visits = list(start.visits) if start is not None else []
        if start is None:
            state, facts = self.initial(box)
            stack = [Frame(state, self.mode(self.H.initial_mode), facts, (), (0.0, 0.0),
                           None, frozenset())]
        else:
            self.symbols = start.symbols
            frame = start.frame
            stack = [frame._replace(state=[restrict(x, start.box, box) for x in frame.state],
                                    assumed=None)]
        leaves: list[Leaf] = []
        steps = 0
        while stack:
            frame = stack.pop()
            while frame is not None:
                frame, steps = self._advance(box, frame, stack, leaves, steps)
        return leaves

    def _advance(self, box, frame: Frame, stack: list, leaves: list, steps: int
                 ) -> tuple[Frame | None, int]:
        """One step of a run: the frame that follows (None when this run ended)."""
        mode = frame.mode
        self.progress = max(self.progress, len(frame.edges))
        if not leaves and not stack and frame.assumed is None:
            self.checkpoints.append(Checkpoint(list(box), frame, self.symbols,
                                               tuple(self.visits)))
        if mode.terminal or mode.id in self.stop_at:
            self._visit(frame, None, "terminal" if mode.terminal else "stopped")
            leaves.append(Leaf(frame.edges, "terminal" if mode.terminal else "stopped", ""))
            return None, steps
        steps += 1
        if len(frame.edges) >= self.max_events or steps > 4 * self.max_events:
            raise Undecided(f"more than {self.max_events} transitions (Zeno?)", split=False)
        events = self.crossings.next_events(mode, frame.state, frame.facts,
                                            self.t_end - frame.window[0], frame.assumed,
                                            frame.sides)
        if events is None:
            self._visit(frame, self.t_end - frame.window[0], "horizon")
            leaves.append(Leaf(frame.edges, "horizon", ""))
            return None, steps
        if len(leaves) + len(stack) + len(events) > MAX_BRANCHES:
            raise Undecided(f"more than {MAX_BRANCHES} branches")
        nexts = [n for n in (self._follow(frame, ev, leaves) for ev in events)
                 if n is not None]
        if not nexts:
            return None, steps
        stack += nexts[1:]
        return nexts[0], steps

    def _follow(self, frame: Frame, ev, leaves: list) -> Frame | None:
        """The frame an event leads to (None for a tie of edges, which ends the run)."""
        mode = frame.mode
        if isinstance(ev, Nondeterministic):
            leaves.append(Leaf(frame.edges, "nondeterministic", ev.edges))
            return None
        if isinstance(ev, Continue):   # no edge at the entry instant, on one side
            return frame._replace(assumed=ev.signs)
        if isinstance(ev, ContinueAt):   # a crossing that enables no edge there
            self._visit(frame, ev.tau, "continue", ev.state)
            kept = self.facts.persistent(mode.id, frame.facts) | {mode.uids[ev.trigger]}
            return Frame([lift(v, self.m) for v in ev.state], mode, kept, frame.edges,
                         self.later(frame.window, ev.tau, frame.edges, leaves), ev.signs,
                         ev.order)
        assert isinstance(ev, Fire)
        self._visit(frame, ev.tau, ev.edge.id, ev.state)
        instant = ev.tau.radius == 0 and ev.tau.c == 0
        carried = self.facts.carry(ev.edge, (frame.sides if instant else frozenset())
                                   | ev.order)
        post = [lift(v, self.m) for v in mode.resets[ev.edge.id](*ev.state)]
        kept = frame.facts if instant else self.facts.persistent(mode.id, frame.facts)
        if ev.trigger is not None:
            kept = kept | {mode.uids[ev.trigger]}
        return Frame(post, self.mode(ev.edge.target), self.facts.after(ev.edge, kept),
                     frame.edges + (ev.edge.id,),
                     self.later(frame.window, ev.tau, frame.edges, leaves), None, carried)

    def _visit(self, frame: Frame, tau, end: str, exit_state=None) -> None:
        """Record the stretch of ``frame``'s visit up to ``tau`` (an affine form, a number:
        the time left to the horizon, or None: an instant) when recording, and the state
        it ends in."""
        if not self.record:
            return
        if tau is None:
            hi, pieces = 0.0, 1
        else:
            hi = tau.interval()[1] if isinstance(tau, Affine) else float(tau)
            hi = max(0.0, min(hi, self.t_end - frame.window[0]))
            pieces = self.record if hi > 0 else 1
        lo = max(0.0, tau.interval()[0]) if isinstance(tau, Affine) else hi
        edges = np.linspace(0.0, hi, pieces + 1)
        times = np.stack([frame.window[0] + edges[:-1], frame.window[1] + edges[1:]], axis=1)
        if hi > 0:
            degree, flat = frame.mode.state_coefficients(frame.state)
            boxes = piece_boxes([lift(c, self.symbols) for c in flat], degree, edges)
        else:
            boxes = np.array([[_interval(v) for v in frame.state]])
        out = None if exit_state is None else \
            np.array([_interval(lift(v, self.symbols)) for v in exit_state])
        forms, zeros = None, ()
        if end == "stopped":
            forms = tuple(lift(v, self.symbols) for v in frame.state)
            zeros = tuple(sorted((self.facts.universe[i] for i in frame.facts),
                                 key=sp.default_sort_key))
        self.visits.append(Visit(frame.mode.id, frame.edges, end, (min(lo, hi), hi), times,
                                 boxes, out, forms, zeros))

    def later(self, window: tuple, tau: Affine, edges: tuple, leaves: list) -> tuple:
        """The time window after an event ``tau`` past ``window`` (lowest, highest over
        the box); where it may lie beyond the horizon the run may also end before the
        event, with ``edges`` (a leaf)."""
        lo, hi = tau.interval()
        out = (window[0] + max(0.0, lo), window[1] + max(0.0, hi))
        if out[1] > self.t_end and Leaf(edges, "horizon", "") not in leaves:
            leaves.append(Leaf(edges, "horizon", ""))
        return out

    def resume_point(self, axis: int) -> Checkpoint | None:
        """The latest checkpoint of the last run whose state does not depend on free
        parameter ``axis`` yet (but for the parameter itself): halves of the box split
        along ``axis`` can resume there with nothing recomputed."""
        own = set(self.free_index)
        for point in reversed(self.checkpoints):
            if all(i in own or axis >= x.g.shape[0] or x.g[axis] == 0
                   for i, x in enumerate(point.frame.state)):
                return point
        return None

    def fires(self, fire: list, tau: Affine, state, trigger):
        """The event of a set of enabled edges: the one priorities choose, or a tie."""
        from hybrid.semantics import resolve_priority
        best = resolve_priority(fire)
        if len(best) > 1:
            return Nondeterministic(", ".join(e.id for e in best))
        return Fire(best[0], tau, state, trigger, frozenset())


def _interval(v: Affine) -> tuple[float, float]:
    """An affine form's enclosure; an exact constant (no radius) as itself."""
    return (v.c, v.c) if v.radius == 0 else v.interval()


def piece_boxes(coefficients: list[Affine], degree: int, edges: np.ndarray) -> np.ndarray:
    """Boxes (pieces x variables x (low, high)) enclosing ``sum_k c_k tau**k`` for every
    ``tau`` of each piece ``[edges[p], edges[p + 1]]`` (``tau >= 0``), for each variable's
    affine coefficients ``c`` (``degree`` of them, lowest power first, variable after
    variable): the value at the piece's midpoint in affine arithmetic (the correlations
    kept), plus the largest slope over the piece (interval arithmetic) times the half-width.
    Every sum is widened by a few units in the last place of its magnitude.

    >>> x = [Affine.constant(1.0, 1), Affine.constant(2.0, 1)]      # 1 + 2 tau
    >>> b = piece_boxes(x, 2, np.array([0.0, 0.5, 1.0]))
    >>> [[round(float(v), 9) for v in row] for row in b[:, 0, :]]
    [[1.0, 2.0], [2.0, 3.0]]
    """
    m = max(c.g.shape[0] for c in coefficients)
    n = len(coefficients) // degree
    centre = np.array([c.c for c in coefficients]).reshape(n, degree)
    gens = np.array([np.pad(c.g, (0, m - c.g.shape[0])) for c in coefficients]
                    ).reshape(n, degree, m)
    rem = np.array([c.r for c in coefficients]).reshape(n, degree)
    rad = np.abs(gens).sum(axis=2) + rem                     # each coefficient's radius
    a, b = edges[:-1], edges[1:]
    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    powers = mid[:, None] ** np.arange(degree)[None, :]      # pieces x degree
    c_mid = powers @ centre.T                                # pieces x variables
    g_mid = np.einsum("pk,vkm->pvm", powers, gens)
    r_mid = powers @ rem.T
    # slope sum_k k c_k tau^(k-1) over [a, b]: |c_k| bound times k b^(k-1) (tau >= 0)
    k = np.arange(1, degree)
    slope_pow = k[None, :] * b[:, None] ** (k - 1)[None, :]  # pieces x (degree - 1)
    slope = slope_pow @ (np.abs(centre[:, 1:]) + rad[:, 1:]).T if degree > 1 \
        else np.zeros_like(c_mid)
    spread = np.abs(g_mid).sum(axis=2) + r_mid + slope * half[:, None]
    magnitude = np.abs(powers) @ (np.abs(centre) + rad).T + slope * half[:, None]
    # the rounding of the sums above, of the midpoint and of the half-width (an ulp of the
    # piece's end times the slope), generously
    spread = spread + 32 * (degree + 1) * ULP * (magnitude + slope * b[:, None])
    exact = spread == 0   # exact zeros stay exact (no rounding happened)
    lo = np.where(exact, c_mid, np.nextafter(c_mid - spread, -np.inf))
    hi = np.where(exact, c_mid, np.nextafter(c_mid + spread, np.inf))
    return np.stack([lo, hi], axis=2)


def is_true(v) -> bool:
    return v == Truth.TRUE
