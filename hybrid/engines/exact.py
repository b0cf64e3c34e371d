"""The exact engine: closed-form flows and polynomial roots, no step size.

In a mode with a closed form (:class:`hybrid.compiled.ExactForm`) every atom function
along the flow is a polynomial in the time since entry, ``tau``. The candidate instants
are the roots of these polynomials in ``(time_tol, t_stop - t0]``
(:func:`hybrid.roots.real_roots`; roots crossing in the direction that can neither enable
a guard nor leave the invariant are skipped). At each candidate, in time order, the state
is evaluated from its polynomials and :func:`hybrid.engines.base.decide` says whether an
edge is enabled or the invariant is left. Modes without a closed form are handed to the
numeric engine; the trace lists them in ``numeric_modes``.

Example
-------
>>> from hybrid.registry import load_model
>>> from hybrid.compiled import compile_automaton
>>> from hybrid.engines.base import Tolerances
>>> C = compile_automaton(load_model("bouncing_ball"))
>>> out = ExactEngine(C, Tolerances()).segment(C.modes[0], 0.0, (10.0, 0.0), C.defaults, 100.0)
>>> out.kind, round(out.t, 12), out.enabled
('event', 1.427843122927, (0,))
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..compiled import CompiledMode
from ..roots import derivative, polyval, real_roots
from ..trace import Segment
from .base import Engine, Outcome, decide
from .numeric import NumericEngine

__all__ = ["ExactEngine", "PolynomialPiece"]


class PolynomialPiece:
    """Dense output of an exact segment: ``x_i(t) = sum_k c_ik (t - t0)^k``."""

    __slots__ = ("coeffs", "layout", "t0")

    def __init__(self, coeffs: Sequence[float], layout, t0: float):
        self.coeffs = coeffs
        self.layout = layout
        self.t0 = t0

    def variable(self, k: int) -> list[float]:
        """The coefficients of variable ``k`` in powers of ``t - t0``, lowest order first
        (empty: the variable is zero)."""
        offset, count = self.layout[k]
        return list(self.coeffs[offset:offset + count])

    def __call__(self, t: np.ndarray) -> np.ndarray:
        tau = np.asarray(t, dtype=float) - self.t0
        cols = [np.polyval(self.coeffs[o:o + n][::-1], tau) if n else np.zeros_like(tau)
                for o, n in self.layout]
        return np.stack(cols, axis=-1)


def _state_at(coeffs: Sequence[float], layout, tau: float) -> tuple[float, ...]:
    return tuple([polyval(coeffs[o:o + n], tau) for o, n in layout])


class ExactEngine(Engine):
    """Closed form where the flow is nilpotent, numeric integration elsewhere."""

    name = "exact"

    def __init__(self, compiled, tolerances):
        super().__init__(compiled, tolerances)
        self._numeric = NumericEngine(compiled, tolerances)

    def segment(self, mode: CompiledMode, t0: float, x0: tuple[float, ...],
                p: Sequence[float], t_stop: float) -> Outcome:
        if mode.exact is None:
            return self._numeric.segment(mode, t0, x0, p, t_stop)
        at_entry = self.entry(mode, t0, x0, p, "exact")
        if at_entry is not None:
            return at_entry
        form = mode.exact
        sc = form.state_coeffs(x0, p)
        candidates = self._candidates(mode, form.atom_coeffs(x0, p), t_stop - t0)
        tol = self.tol.time_tol
        i = 0
        while i < len(candidates):
            tau = candidates[i][0]
            group = set()
            while i < len(candidates) and candidates[i][0] - tau <= tol:
                group.add(candidates[i][1])
                i += 1
            x = _state_at(sc, form.state_layout, tau)
            enabled, inv_ok = decide(mode, x, p, self.tol, group)
            if enabled or not inv_ok:
                piece = Segment(mode.id, t0, t0 + tau, "exact",
                                PolynomialPiece(sc, form.state_layout, t0))
                if enabled:
                    return Outcome("event", t0 + tau, x, "exact", enabled, (piece,))
                return Outcome("blocked", t0 + tau, x, "exact", (), (piece,),
                               f"the flow leaves the invariant of mode '{mode.id}' and no "
                               "guard is enabled")
        x = _state_at(sc, form.state_layout, t_stop - t0)
        piece = Segment(mode.id, t0, t_stop, "exact", PolynomialPiece(sc, form.state_layout, t0))
        return Outcome("horizon", t_stop, x, "exact", (), (piece,))

    def _candidates(self, mode: CompiledMode, ac: Sequence[float], horizon: float):
        """Roots ``(tau, function)`` of the atom polynomials, ascending."""
        out = []
        lo, rtol = self.tol.time_tol, self.tol.zero_rtol
        directions = mode.directions
        for j, (o, n) in enumerate(mode.exact.atom_layout):
            if n < 2:
                continue
            c = ac[o:o + n]
            if n == 2 or (n == 3 and c[2] == 0.0):  # linear: inline, the common case
                if c[1] == 0.0:
                    continue
                r = -c[0] / c[1]
                if lo < r <= horizon and c[1] * directions[j] >= 0:
                    out.append((r, j))
                continue
            direction = directions[j]
            for r in real_roots(c, lo, horizon):
                if direction and _wrong_way(c, r, direction, rtol):
                    continue
                out.append((r, j))
        out.sort()
        return out


def _wrong_way(c: Sequence[float], r: float, direction: int, rtol: float) -> bool:
    """True when ``p`` crosses zero at ``r`` clearly against ``direction``."""
    if len(c) == 2:
        slope, scale = c[1], abs(c[1])
    elif len(c) == 3:
        slope, scale = c[1] + 2.0 * c[2] * r, abs(c[1]) + 2.0 * abs(c[2] * r)
    else:
        d = derivative(c)
        slope, scale = polyval(d, r), sum(abs(dk) * abs(r) ** k for k, dk in enumerate(d))
    return slope * direction < 0 and abs(slope) > rtol * scale
