"""The next events of a mode visit: the scan of the dwell time and the certified crossings.

From a mode entry, :meth:`Crossings.next_events` decides the guards at the entry instant
(branching over what stays undecided there), then scans the dwell time in pieces on which
every guard is decided for the whole box, gallops to the first piece on which some guard
may hold, and there needs a *trigger* for each edge that may fire: an undecided atom whose
function keeps the guard false until it crosses zero, monotonically. The crossing time is
enclosed as an affine form and verified on both sides (:func:`polynomials.root`); the
guards are decided at the state there; with branching on, both orders of two crossings,
a parabola that may touch zero at its vertex, and every assignment of atoms undecided at
an instant are followed. What cannot be decided raises
:class:`verify.validated.records.Undecided`.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from hybrid.guards import polarities
from hybrid.semantics import Truth, holds_just_after, kleene

from ..affine import Affine
from .cases import case_signs, completions
from .entry import (Entry, entry, first_step, instant_truth, may_vanish, piece_truth,
                    ranges, sides_known, weights)
from .options import GROWTHS, ROOT_TIGHTENINGS, SHRINKS, TOUCH_BISECTIONS
from .polynomials import (bends_across, derivative_range, interval_time, is_parabola,
                          lift, poly_interval, root, sign_of, vertex)
from .records import Advance, Continue, ContinueAt, Fire, Undecided

__all__ = ["Crossings"]

_T, _F, _U = Truth.TRUE, Truth.FALSE, Truth.UNKNOWN


class _Crossing(NamedTuple):
    """What one trigger's crossing (or touch) leads to: the outcomes (sets of edges that
    fire, or signs to assume), the time, the state there and the trigger."""

    outcomes: list
    tau: Affine | None
    state: list | None
    trigger: int


def _edges_of(mode, enabled) -> str:
    return ", ".join(e.id for (e, _), v in zip(mode.edges, enabled) if v != _F)


class Crossings:
    """The event finding of a :class:`verify.validated.runner.BoxRunner`."""

    def __init__(self, runner):
        self.runner = runner

    @property
    def m(self) -> int:
        return self.runner.m

    # -- from an entry ------------------------------------------------------------------
    def next_events(self, mode, X, facts: frozenset, t_left: float,
                    assumed: Mapping[int, int] | None = None,
                    sides: frozenset = frozenset()) -> list | None:
        """The next events of a visit from its entry state ``X``, or None when the horizon
        comes first."""
        runner = self.runner
        E = entry(mode, X, runner.zero_vector(mode, facts), self.m)
        sides_known(E, mode, sides)
        E.facts = facts
        E.assumed = dict(assumed or {})
        # the instant of entry: inequality atoms just after, equality atoms at the point
        # (a branch that continues a visit has had its instant: ``assumed`` is not None)
        truth = instant_truth(mode, E, 0.0)
        enabled = runner.guards(mode, truth) if assumed is None else [_F] * len(mode.edges)
        if any(v == _U for v in enabled):
            events = self._entry_cases(mode, E, X, truth, enabled) if runner.branch else None
            if events is None:
                w = weights(E, sorted({f for (f, _), v in zip(mode.atoms, truth) if v == _U}),
                            self.m)
                raise Undecided(f"mode {mode.id}: a guard is undecided at entry "
                                f"({_edges_of(mode, enabled)})", w)
            return events
        if any(v == _T for v in enabled):
            fire = [e for (e, _), v in zip(mode.edges, enabled) if v == _T]
            return [runner.fires(fire, Affine.constant(0.0, self.m), X, None)]
        return self._scan(mode, E, X, t_left)

    def _scan(self, mode, E: Entry, X, t_left: float) -> list | None:
        """Gallop over the dwell time to the first piece on which some guard may hold,
        bisect to where that starts, and certify the events there."""
        a, h = 0.0, first_step(E, t_left)
        while a < t_left:
            b = min(a + h, t_left)
            enabled = self.runner.guards(mode, piece_truth(mode, E, *ranges(E, a, b)))
            if all(v == _F for v in enabled):
                a, h = b, h * 2
                continue
            a, b = self._bisect(mode, E, a, b)
            truth = piece_truth(mode, E, *ranges(E, a, b))
            enabled = self.runner.guards(mode, truth)
            if all(v == _F for v in enabled):   # the wider piece overestimated
                a, h = b, max(b - a, 1e-9)
                continue
            try:
                event = self._certify(mode, E, X, a, b, t_left)
            except Undecided as exc:
                functions = [j for j in range(len(mode.functions))
                             if any(truth[i] == _U for i, (f, _) in enumerate(mode.atoms)
                                    if f == j)]
                raise exc.within(f"mode {mode.id}: cannot separate the events of "
                                 f"{_edges_of(mode, enabled)} near t+{a:.9g}",
                                 weights(E, functions, self.m)) from None
            if isinstance(event, Advance):
                a, h = event.t, max(event.t - a, 1e-9)
                continue
            return event
        return None

    def _bisect(self, mode, E: Entry, a: float, b: float) -> tuple[float, float]:
        """Narrow ``[a, b]`` to where some guard may start to hold (no guard holds before)."""
        for _ in range(SHRINKS):
            if b - a <= 1e-7 * max(b, 1e-9):
                break
            mid = 0.5 * (a + b)
            if all(v == _F for v in self.runner.guards(
                    mode, piece_truth(mode, E, *ranges(E, a, mid)))):
                a = mid
            else:
                b = mid
        return a, b

    def _entry_cases(self, mode, E: Entry, X, truth, enabled) -> list | None:
        """Branches at an entry instant where some guard is undecided, or None.

        Each assignment of the undecided atoms (true or false just after the instant)
        either enables edges, which fire at once (priorities choose), or none: the run
        then continues in the mode with each undecided function's sign just after entry
        assumed. Together the branches cover every parameter of the box, so following all
        of them over-approximates the box's runs.
        """
        trees = [tree for (_, tree), v in zip(mode.edges, enabled) if v == _U]
        try:
            found = self._outcomes(mode, E, truth, trees, mode.edges, "entry")
        except Undecided:
            return None
        if not found:
            return None
        zero = Affine.constant(0.0, self.m)
        return [Continue(o) if isinstance(o, dict) else self.runner.fires(o, zero, X, None)
                for o in found]

    def _outcomes(self, mode, E: Entry, truth, trees, edges, where: str,
                  fire_only: bool = False) -> list:
        """The distinct outcomes of every assignment of the atoms of ``trees`` undecided in
        ``truth`` (:func:`completions`): the list of ``edges`` it enables, or, where it
        enables none, the signs just after the instant to assume (dicts; left out with
        ``fire_only``). Raises Undecided when that cannot be decided."""
        out, seen = [], set()
        vanish = may_vanish(E)
        for case in completions(truth, trees, mode.atoms, vanish):
            if case is None:
                raise Undecided(f"too many atoms undecided at {where}")
            fire = [e for e, tree in edges if kleene(tree, case) == _T]
            if fire:
                options = [fire]
            elif fire_only:
                continue
            else:
                options = case_signs(mode.atoms, E, truth, case, vanish)
                if options is None:
                    raise Undecided(f"a guard is undecided at {where}")
            for o in options:   # no sign options: the assignment contradicts the state
                key = tuple(sorted(o.items())) if isinstance(o, dict) else \
                    tuple(sorted(e.id for e in o))
                if key not in seen:
                    seen.add(key)
                    out.append(o)
        return out

    # -- a piece where a guard may hold -------------------------------------------------
    def _certify(self, mode, E: Entry, X, a: float, b: float, t_left: float):
        """The first events after ``a``, if trigger atoms decide them.

        ``[a, b]`` is the first piece on which some guard may hold. Each edge that may
        fire there needs a *trigger*: an undecided atom's function whose value at ``a``
        keeps the guard false whatever the other undecided atoms do. ``[a, b]`` grows
        until every trigger has crossed zero for every parameter of the box; at each
        crossing the guards are decided at the exit state (the trigger just after its
        zero). One trigger gives one event (priorities choose among its edges); with
        branching on, several triggers, or edges still undecided at the crossing, give
        one branch each. :class:`Advance` when the crossings enable nothing.
        """
        signs: dict[int, int] = {}
        groups, vertices, b = self._grow(mode, E, a, b, t_left, signs)
        crossings = []
        for f, edges in groups.items():
            found = self._crossing(mode, E, X, a, b, f, edges, signs, vertices,
                                   single=len(groups) == 1)
            if isinstance(found, Advance):
                return found
            crossings += found
        if not crossings:
            raise Undecided("no progress")
        return self._first(mode, crossings, signs)

    def _grow(self, mode, E: Entry, a: float, b: float, t_left: float, signs: dict):
        """Grow ``[a, b]`` until every trigger has crossed (or a parabola trigger turned
        back): the triggers with their edges, their vertices, and the end of the piece."""
        for _ in range(GROWTHS):
            truth = piece_truth(mode, E, *ranges(E, a, b))
            enabled = self.runner.guards(mode, truth)
            candidates = [(e, tree) for (e, tree), v in zip(mode.edges, enabled) if v != _F]
            groups = self._triggers(mode, E, candidates, truth, a, signs)
            if groups is None:
                raise Undecided("an edge that may fire has no trigger")
            if len(groups) > 1 and not self.runner.branch:
                raise Undecided("two triggers cross in the same piece")
            vertices = {f: vertex(E.forms[f], signs[f]) for f in groups} \
                if self.runner.branch else {}
            if all(sign_of(*poly_interval(E.forms[f], b)) == -signs[f]
                   or (vertices.get(f) is not None and vertices[f].interval()[1] <= b)
                   for f in groups):
                return groups, vertices, b
            if b >= t_left:
                raise Undecided("a trigger may cross after the horizon")
            b = min(a + 2 * (b - a), t_left)
        raise Undecided("a trigger does not cross")

    def _crossing_time(self, E: Entry, f: int, a: float, b: float, sa: int
                       ) -> tuple[Affine | None, str]:
        """Trigger ``f``'s crossing time, when it is unique and verified, else None and
        why not."""
        forms = E.forms[f]
        dlo, dhi = derivative_range(forms, a, b)
        crossed = sign_of(*poly_interval(forms, b)) == -sa
        unique = dlo > 0 or dhi < 0 or bends_across(forms, sa)
        why = ("a trigger is not monotone where it crosses" if crossed and not unique else
               "the crossing time cannot be enclosed")
        if not (crossed and unique):
            return None, why
        tau = root(forms, a, b, sa, -sa, self.runner.symbols,
                   from_zero=a == 0.0 and f in E.assumed,
                   tighten=ROOT_TIGHTENINGS if self.runner.record else 0)
        if tau is None and self.runner.branch:
            # the unique crossing lies in (a, c] for the earliest c past it
            c = b
            for _ in range(TOUCH_BISECTIONS):
                mid = 0.5 * (a + c)
                if mid <= a or sign_of(*poly_interval(forms, mid)) != -sa:
                    break
                c = mid
            tau = interval_time(a, c, self.runner.symbols)
        return tau, why

    def _crossing(self, mode, E: Entry, X, a: float, b: float, f: int, edges, signs,
                  vertices, single: bool) -> list | Advance:
        """The crossings of trigger ``f``'s group (a touch may add one)."""
        sa = signs[f]
        tau, why = self._crossing_time(E, f, a, b, sa)
        touch = vertices.get(f) if tau is None else None
        base: dict = {}
        out = []
        if touch is not None:
            # a trigger that turns back at its vertex: where it stays on its side it never
            # crosses in this visit (one branch); elsewhere it crosses between a and the
            # vertex, just after it on the other side (another)
            out.append(_Crossing([{**E.assumed, f: 2 * sa}], None, None, f))
            out += self._touching(mode, E, X, f, sa, touch, edges)
            tau = interval_time(a, touch.interval()[1], self.runner.symbols)
            base = {f: -sa}
        elif tau is None:
            later = self._past_vertex(E, f, sa, a, b) if single else None
            if later is not None:     # it turns before it crosses: scan on from there
                return Advance(later)
            raise Undecided(why)
        self.runner.symbols = max(self.runner.symbols, tau.g.shape[0])
        Y = [lift(v, self.m) for v in mode.phi(*X, tau)]
        EY = self._entry_at(mode, E, Y, f)
        EY.assumed = dict(base)
        at = instant_truth(mode, EY, 0.0)
        sure = [e for e, tree in edges if kleene(tree, at) == _T]
        maybe = [(e, tree) for e, tree in edges if kleene(tree, at) == _U]
        if not maybe:
            # the edges that hold fire; if none does, the visit goes on from the
            # crossing (the trigger now on its other side)
            outcomes = [sure] if sure else [dict(base)]
        elif not self.runner.branch:
            raise Undecided("a guard is undecided at its trigger's crossing")
        else:
            # one branch per set of edges some assignment of the undecided atoms enables;
            # an assignment enabling none goes on past the crossing
            outcomes = self._outcomes(mode, EY, at, [tree for _, tree in maybe], edges,
                                      "its trigger's crossing")
        out.append(_Crossing(outcomes, tau, Y, f))
        return out

    def _entry_at(self, mode, E: Entry, Y, f: int) -> Entry:
        """The visit's values at a crossing of trigger ``f`` (it is a fact there)."""
        facts = self.runner.facts.persistent(mode.id, E.facts) | {mode.uids[f]}
        return entry(mode, Y, self.runner.zero_vector(mode, facts), self.m)

    def _first(self, mode, crossings: list, signs: dict) -> list:
        """The events of the crossings that may come first (a branch whose event comes
        after another one for every parameter is not first)."""
        out = []
        for c in crossings:
            if c.tau is None:     # a trigger that never crosses: the visit again from entry
                out.append(Continue(c.outcomes[0]))
                continue
            if any(o.tau is not None and o.tau is not c.tau and
                   (c.tau - o.tau).interval()[0] > 0 for o in crossings):
                continue
            # where this crossing comes first, the triggers of the other branches are
            # still on their side (not those whose crossing enables nothing: they may
            # have crossed already)
            order = frozenset((mode.uids[o.trigger], signs[o.trigger] * mode.orient[o.trigger])
                              for o in crossings if o.trigger != c.trigger)
            for fire in c.outcomes:
                if isinstance(fire, dict):
                    out.append(ContinueAt(fire, c.tau, c.state, c.trigger, order))
                else:
                    ev = self.runner.fires(fire, c.tau, c.state, c.trigger)
                    out.append(ev._replace(order=order) if isinstance(ev, Fire) else ev)
        return out

    def _past_vertex(self, E: Entry, f: int, sign: int, a: float, b: float) -> float | None:
        """The latest vertex time of a parabola trigger that turns inside ``(a, b)``, if it
        stays on its side ``sign`` until then (nothing it holds back fires before)."""
        forms = E.forms[f]
        if not is_parabola(forms):
            return None
        lo, hi = forms[2].interval()
        if lo <= 0 <= hi:
            return None
        vlo, vhi = (-forms[1] / (forms[2] * 2.0)).interval()
        if not (a < vlo and vhi < b):
            return None
        rlo, rhi = ranges(E, a, vhi)
        if (sign > 0 and rlo[f] > 0) or (sign < 0 and rhi[f] < 0):
            return vhi
        return None

    def _touching(self, mode, E: Entry, X, f: int, sa: int, touch: Affine, edges) -> list:
        """Events where trigger ``f`` just touches zero at its vertex and goes back to its
        side ``sa``: the edges of its group that some assignment enables at that instant
        (assignments that enable none are the branch where it never crosses)."""
        self.runner.symbols = max(self.runner.symbols, touch.g.shape[0])
        Y = [lift(v, self.m) for v in mode.phi(*X, touch)]
        EY = self._entry_at(mode, E, Y, f)
        EY.assumed = {f: sa}
        at = instant_truth(mode, EY, 0.0)
        if all(kleene(tree, at) == _F for _, tree in edges):
            return []
        if not self.runner.branch:
            raise Undecided("a trigger may touch zero and enable an edge there")
        outcomes = self._outcomes(mode, EY, at, [tree for _, tree in edges], edges,
                                  "a touch", fire_only=True)
        return [_Crossing(outcomes, touch, Y, f)] if outcomes else []

    @staticmethod
    def _triggers(mode, E: Entry, candidates, truth, a: float, signs
                  ) -> dict[int, list] | None:
        """Trigger function -> the candidate edges it holds back, or None when some
        candidate has none. ``signs`` collects each trigger's sign at ``a``."""
        groups: dict[int, list] = {}
        for e, tree in candidates:
            functions = sorted({mode.atoms[i][0] for i in polarities(tree) if truth[i] == _U})
            chosen = None
            for f in functions:
                if a == 0.0 and f in E.assumed:
                    signs[f] = int(np.sign(E.assumed[f]))
                elif E.zero[f] and a == 0.0:
                    continue
                if f not in signs:
                    signs[f] = _sign_at(E, f, a)
                if signs[f] == 0:
                    continue
                if kleene(tree, _held(mode, truth, f, signs[f])) == _F:
                    chosen = f
                    break
            if chosen is None:
                return None
            groups.setdefault(chosen, []).append((e, tree))
        return groups


def _sign_at(E: Entry, f: int, a: float) -> int:
    """The sign of function ``f`` at ``a`` for the whole box: from its affine form, else
    (when the affine remainder hides it) from the interval enclosure of the coefficients;
    both enclose every value, so either sign is proved."""
    sign = sign_of(*poly_interval(E.forms[f], a))
    if sign == 0:
        lo, hi = ranges(E, a, a)
        sign = sign_of(lo[f], hi[f])
    return sign


def _held(mode, truth, f: int, sign: int) -> list:
    """The atoms' truth with function ``f`` on its side ``sign`` (before it crosses):
    its inequalities by that sign, its equalities false, its ``!=`` true."""
    held = list(truth)
    for i, (g, op) in enumerate(mode.atoms):
        if g == f:
            held[i] = (_T if holds_just_after(op, sign) else _F) \
                if op not in ("==", "!=") else (_F if op == "==" else _T)
    return held
