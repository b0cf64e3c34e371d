"""Rigid-body impacts with the Poisson coefficient of restitution, derived symbolically.

A contact between rigid bodies is described by the bodies' velocity variables, their masses
or moments of inertia, and how each velocity enters the contact's normal velocity
``u = Σ lever_i · v_i`` (positive while the bodies approach). A normal impulse ``ΔI``
(positive: pushing the bodies apart) changes each velocity by ``-lever_i · ΔI / inertia_i``
(Newton's second law for impulses, Newton's third law through the signs of the levers).

Poisson's hypothesis splits the impact in two phases (Chen & Tian 2016, Sect. 3.3):

- compression: ``ΔI1`` brings the normal velocity to zero, ``ΔI1 = u / W`` with the
  contact's effective inverse mass ``W = Σ lever_i² / inertia_i`` (equation (4));
- recovery: ``ΔI2 = ζ · ΔI1`` (equation (5)).

The post-impact velocities follow from the total impulse ``ΔI1 + ΔI2``. For a contact that
should bring one body to a target velocity (the synchronizing impulse ``ΔI3`` of the
synchro ring), :func:`synchronizing_impulse` gives the impulse that does it.

Example
-------
The paper's worked case, the sleeve on the lower tooth chamfer of the clutch gear:

>>> import sympy as sp
>>> v, ws, wg = sp.symbols("v_slv omega_slv omega_gr", real=True)
>>> m, J, Jin, r, a, z = sp.symbols("m_slv J Jin r alpha zeta", positive=True)
>>> hit = poisson_impact([Body(v, m, sp.sin(a)), Body(ws, J, -r * sp.cos(a)),
...                       Body(wg, Jin, r * sp.cos(a))], z)
>>> hit.normal_velocity
omega_gr*r*cos(alpha) - omega_slv*r*cos(alpha) + v_slv*sin(alpha)
>>> sp.simplify(hit.normal_velocity.xreplace(hit.compressed))
0
>>> sp.simplify(hit.normal_velocity.xreplace(hit.post) + z * hit.normal_velocity)
0
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import sympy as sp

__all__ = ["Body", "Impact", "poisson_impact", "apply_impulse", "synchronizing_impulse",
           "contact_force", "constrained_accelerations"]


@dataclass(frozen=True)
class Body:
    """One velocity variable taking part in a contact.

    Parameters
    ----------
    velocity : sympy Symbol
        The state variable (``v_slv``, ``omega_gr``).
    inertia : sympy expression
        Its mass or moment of inertia (``m_slv``, ``J_syn + J_out``).
    lever : sympy expression
        ``∂u/∂velocity``: how this velocity enters the contact's normal velocity
        (``sin(alpha_gr)`` for the sleeve's axial speed, ``±r_gr·cos(alpha_gr)`` for a
        rotation).
    """

    velocity: sp.Symbol
    inertia: sp.Expr
    lever: sp.Expr


@dataclass(frozen=True)
class Impact:
    """The symbolic outcome of a Poisson impact: impulses and post-impact velocities.

    Attributes
    ----------
    normal_velocity : expression
        ``u``, the approach speed along the contact normal before the impact.
    inverse_mass : expression
        ``W = Σ lever² / inertia``.
    compression, recovery, impulse : expressions
        ``ΔI1 = u / W``, ``ΔI2 = ζ·ΔI1`` and the total ``ΔI1 + ΔI2``.
    compressed, post : mappings velocity -> expression
        Velocities at the end of compression and after recovery (the reset map).
    """

    normal_velocity: sp.Expr
    inverse_mass: sp.Expr
    compression: sp.Expr
    recovery: sp.Expr
    impulse: sp.Expr
    compressed: Mapping[sp.Symbol, sp.Expr] = field(default_factory=dict)
    post: Mapping[sp.Symbol, sp.Expr] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "compressed", MappingProxyType(dict(self.compressed)))
        object.__setattr__(self, "post", MappingProxyType(dict(self.post)))


def apply_impulse(bodies: Iterable[Body], impulse: sp.Expr) -> dict[sp.Symbol, sp.Expr]:
    """Velocities after a normal impulse ``impulse`` (positive pushes the bodies apart).

    Example
    -------
    >>> import sympy as sp
    >>> v, m, I = sp.symbols("v m I", real=True)
    >>> apply_impulse([Body(v, m, 1)], I)
    {v: -I/m + v}
    """
    return {b.velocity: b.velocity - b.lever * impulse / b.inertia for b in bodies}


def poisson_impact(bodies: Iterable[Body], zeta: sp.Expr) -> Impact:
    """Derive compression and recovery impulses and post-impact velocities.

    Parameters
    ----------
    bodies : iterable of Body
        The velocities in contact and how each enters the normal velocity.
    zeta : expression
        Poisson's coefficient of restitution (``ΔI2 = ζ·ΔI1``), 0 ≤ ζ ≤ 1.

    Returns
    -------
    Impact
        With ``normal_velocity.xreplace(post) == -zeta * normal_velocity``.
    """
    bodies = tuple(bodies)
    u = sp.Add(*[b.lever * b.velocity for b in bodies])
    W = sp.Add(*[b.lever ** 2 / b.inertia for b in bodies])
    dI1 = u / W
    dI2 = zeta * dI1
    return Impact(u, W, dI1, dI2, dI1 + dI2, apply_impulse(bodies, dI1),
                  apply_impulse(bodies, dI1 + dI2))


def synchronizing_impulse(body: Body, target: sp.Expr) -> sp.Expr:
    """The normal impulse that brings ``body``'s velocity to ``target``.

    Solves ``velocity - lever·ΔI/inertia = target`` for ``ΔI``; a negative result means
    no impact (impulses are positive) can do it.

    Example
    -------
    >>> import sympy as sp
    >>> w, wg, J, c = sp.symbols("w w_g J c", real=True)
    >>> synchronizing_impulse(Body(w, J, -c), wg)
    J*(-w + w_g)/c
    """
    return sp.simplify((body.velocity - target) * body.inertia / body.lever)


def contact_force(bodies: Iterable[Body], accelerations: Mapping[sp.Symbol, sp.Expr]) -> sp.Expr:
    """The normal force that keeps a sliding contact closed (normal velocity stays zero).

    ``accelerations`` are the bodies' accelerations without the contact. The force ``N``
    (positive: pushing apart) makes ``du/dt = Σ lever_i·(a_i − lever_i·N/inertia_i) = 0``,
    so ``N = Σ lever_i·a_i / W``. A negative value means the contact opens.

    Example
    -------
    >>> import sympy as sp
    >>> v, m, F = sp.symbols("v m F", positive=True)
    >>> contact_force([Body(v, m, 1)], {v: F / m})
    F
    """
    bodies = tuple(bodies)
    W = sp.Add(*[b.lever ** 2 / b.inertia for b in bodies])
    return sp.Add(*[b.lever * accelerations[b.velocity] for b in bodies]) / W


def constrained_accelerations(bodies: Iterable[Body], accelerations: Mapping[sp.Symbol, sp.Expr],
                              force: sp.Expr) -> dict[sp.Symbol, sp.Expr]:
    """Accelerations with the contact force ``force`` applied (see :func:`contact_force`).

    Example
    -------
    >>> import sympy as sp
    >>> v, m, F, N = sp.symbols("v m F N", positive=True)
    >>> constrained_accelerations([Body(v, m, 1)], {v: F / m}, N)
    {v: F/m - N/m}
    """
    return {b.velocity: accelerations[b.velocity] - b.lever * force / b.inertia for b in bodies}
