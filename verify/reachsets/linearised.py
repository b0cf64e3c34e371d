"""Polynomial flows by conservative linearisation: an affine flow per step, and a proved
bound on what it leaves out.

For a mode whose flow ``x' = f(x)`` is polynomial but not affine (van der Pol's
``y' = mu (1 - x**2) y - x``), each time step of the affine method (:mod:`.linear`) is
taken with the flow linearised at the centre ``c`` of the current set:
``x' = A x + b + u`` with ``A = Df(c)``, ``b = f(c) - A c`` and the *input*
``u = f(x) - A x - b``, which is bounded over a box ``B`` that contains every state of the
step: ``f`` evaluated in affine arithmetic over ``B`` (one noise symbol per coordinate) has
``Df(c)`` as its linear part and bounds the rest by its remainder (a Lagrange remainder,
with rounding), so ``|u_i| <= U_i`` on ``B``. The input's effect over a step of length
``s`` is at most ``s exp(|A| s) max U`` in each coordinate; it is added to the step's
Taylor remainder, so that every set and box of :mod:`.linear` stays an enclosure.

``B`` is found by the usual a-priori argument: start from the step's box with no input,
bound ``U`` over a slightly larger box ``B``, compute the step's box with that bound, and
accept ``B`` when the step's box lies inside it (a run that left ``B`` during the step
would, up to the instant it leaves, be one of the runs enclosed, which lie inside ``B``:
a contradiction). Five tries that fail leave the flowpipe incomplete (an overflow), never
a proof.

Example
-------
>>> from hybrid.builder import ModelBuilder
>>> from verify.reachsets.start import starts
>>> from verify.reachsets.linear import linear_flowpipe
>>> b = ModelBuilder("decay")
>>> x = b.variable("x")
>>> b.mode("m", flow={x: -x**3})
>>> b.initial("m", {x: 1})
>>> H = b.build()
>>> pipe, runs = linear_flowpipe(H, starts(H, {"x": (0.9, 1.1)})[0], horizon=1.0)
>>> runs.complete, runs.linearised
(True, True)
>>> lo, hi = pipe.bounds()["x"]    # the runs decay from [0.9, 1.1] to about [0.55, 0.6]
>>> 0.5 < lo < 0.56 and 1.1 <= hi < 1.11
True
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import sympy as sp

from hybrid.compiled import lambdify_real
from hybrid.errors import ModelError

from ..affine import ULP, Affine
from ..validated.forms import compile_affine
from .zonotope import Zonotope

__all__ = ["Linearisation", "polynomial_flow", "A_PRIORI_TRIES"]

A_PRIORI_TRIES = 5
"""Enlargements of the a-priori box of a step before the step is given up."""


def polynomial_flow(H, mode_id: str, columns: Sequence[sp.Symbol], values) -> list[sp.Expr]:
    """The mode's flow over ``columns`` (0 where none) with the parameters' values in.

    Raises
    ------
    ModelError
        When a rate is not a polynomial of the state with numeric coefficients.
    """
    mode = H.mode(mode_id)
    out = []
    for x in columns:
        f = mode.flow.get(x)
        f = sp.Integer(0) if f is None else sp.expand(H.expand(f).xreplace(values))
        try:
            poly = sp.Poly(f, *columns)
        except sp.PolynomialError:
            poly = None
        if poly is None or not all(c.is_number for c in poly.coeffs()):
            raise ModelError(f"mode '{mode_id}': the flow of '{x}' is not affine, nor a "
                             f"polynomial of the state ({f})")
        out.append(f)
    return out


class Linearisation:
    """A polynomial flow's linearisation, step by step (see the module docstring)."""

    def __init__(self, flow: Sequence[sp.Expr], columns: Sequence[sp.Symbol]):
        self.n = len(columns)
        jac = [[sp.diff(f, y) for y in columns] for f in flow]
        self._f = lambdify_real(columns, list(flow), modules=["math"])
        self._jac = lambdify_real(columns, [e for row in jac for e in row], modules=["math"])
        self._affine = compile_affine(columns, list(flow))

    def at(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``A = Df(c)`` and ``b = f(c) - A c``."""
        A = np.array(self._jac(*c), dtype=float).reshape(self.n, self.n)
        b = np.array(self._f(*c), dtype=float) - A @ c
        return A, b

    def input_bound(self, A: np.ndarray, b: np.ndarray, box: np.ndarray) -> float:
        """``max_i sup |f_i(x) - (A x + b)_i|`` over ``box`` (variables x (low, high))."""
        n = self.n
        mid = 0.5 * (box[:, 0] + box[:, 1])
        rad = 0.5 * (box[:, 1] - box[:, 0])
        args = [Affine.symbol(float(mid[i]), float(rad[i]), i, n) for i in range(n)]
        worst = 0.0
        for i, v in enumerate(self._affine(*args)):
            if not isinstance(v, Affine):
                v = Affine.constant(float(v), n)
            # f_i - (A x + b)_i: the linear parts cancel up to A's mismatch with the form's
            lin = A[i] @ mid + b[i]
            gap = np.abs(v.g - A[i] * rad).sum() + v.r + abs(v.c - lin)
            bound = float(gap) * (1 + 8 * ULP) + 8 * ULP * (abs(v.c) + abs(lin))
            if not math.isfinite(bound):
                return math.inf
            worst = max(worst, bound)
        return worst


def a_priori(step_box, Z: Zonotope, input_error) -> tuple[float, np.ndarray] | None:
    """The input's error bound for a step from ``Z`` and the step's box, from an a-priori
    box that contains the step (``step_box(error)`` gives the step's box with an extra
    error, ``input_error(box)`` the bound valid over a box); None after
    :data:`A_PRIORI_TRIES` failures."""
    piece = step_box(0.0)
    for _ in range(A_PRIORI_TRIES):
        width = piece[:, 1] - piece[:, 0]
        grow = 0.1 * width + 1e-9 * (1.0 + np.abs(piece).max(axis=1))
        B = np.stack([piece[:, 0] - grow, piece[:, 1] + grow], axis=1)
        error = input_error(B)
        if not math.isfinite(error):
            return None
        piece = step_box(error)
        if np.isfinite(piece).all() and (piece[:, 0] > B[:, 0]).all() \
                and (piece[:, 1] < B[:, 1]).all():
            return error, piece
    return None
