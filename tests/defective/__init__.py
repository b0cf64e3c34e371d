"""A library of small automata, each with one defect or one trap for the checker.

Every module defines ``build(variant=None)`` (so ``hybrid check tests/defective/NAME.py``
works) and a docstring saying what the checker must find. :data:`DEFECTIVE` lists the
models with a defect, :data:`CORRECT` the tricky models that must give no error.
"""
from __future__ import annotations

from pathlib import Path

from hybrid.registry import load_model

HERE = Path(__file__).parent

DEFECTIVE = ("overlap", "overlap_priority", "coverage_hole", "blocked", "reset_outside",
             "reset_bounds", "flow_equality", "graph_defects", "livelock_self_loop",
             "livelock_two_modes", "unsupported_sin", "initial_outside", "pi_guards")
CORRECT = ("impact_family", "ball_contact_only", "equality_guard", "coupled_equal_flows",
           "division_guard", "boundary_touch", "pitch_shift")
HARD = ("hard_nonlinear",)
"""Models whose queries need more than a few milliseconds (time-out tests)."""


def load(name: str):
    """The automaton of ``tests/defective/NAME.py``."""
    return load_model(str(HERE / f"{name}.py"))


def path(name: str) -> str:
    return str(HERE / f"{name}.py")


def exact_model(name: str):
    """The model with parameters as exact Rationals (constants such as pi kept symbolic)."""
    return load(name).concrete(exact=True)


def at(H, values) -> dict:
    """``{symbol: value}`` of a witness state (names -> Rationals) for ``expr.xreplace``."""
    return {H.variable(k).symbol: v for k, v in values.items()}


def holds(expr, substitution) -> bool:
    """True when ``expr`` is exactly true at the substituted state."""
    import sympy as sp

    value = expr.xreplace(substitution)
    if value not in (sp.true, sp.false):
        value = sp.simplify(value)
    return value is sp.true


def flow_rate(H, mode: str, expr, substitution):
    """d(expr)/dt along the flow of ``mode`` at the state (exact, computed by sympy)."""
    import sympy as sp

    m = H.mode(mode)
    rate = sum(sp.diff(expr, x) * f for x, f in m.flow.items())
    return sp.nsimplify(sp.sympify(rate).xreplace(substitution))
