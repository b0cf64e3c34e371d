"""Gearbox: the sleeve tooth of a synchronizer meshing with the clutch gear (ARCH GRBX).

Source: H. Chen, S. Mitra, G. Tian, "Motor-Transmission Drive System: a Benchmark Example
for Safety Verification", ARCH 2015 (doi 10.29007/ct87), the clutch-gear phase of the
synchronizer model (``amt_synchronizer``) reduced to a planar impact problem; an ARCH-COMP
benchmark of the linear-dynamics category (GRBX01, GRBX02) since 2017.

The tip of a sleeve tooth at (px, py) moves inside the wedge between two gear-tooth flanks
that meet at the origin (px axial, negative before meshing; py the arc length at radius
Rs). The shifting force pushes it forward, the resisting moment of the second gear turns
it sideways; at a flank it rebounds with the coefficient of restitution ζ and the impulse
of the impact adds to ``I``. Once px reaches Δp the sleeve has meshed: the velocities
stop and their momentum is added to ``I``. The safety property: every run meshes before
t = 0.2 s with an accumulated impulse below 20 N·s.

Where a flank meets the meshing depth both an impact's guard and the meshing guard hold
(``hybrid check`` finds the overlap in the benchmark as published); here the meshing has
priority: the sleeve has reached the depth.

Variants ``GRBX01`` (default) and ``GRBX02`` differ in the initial box of (px, py);
``GRBX01-I16`` asks for an impulse below 16 N·s, which the runs exceed (a variant made
unsafe on purpose, for the counterexample path of ``hybrid verify``).

Parameters
----------
Fs : N
    Shifting force on the sleeve (70).
Tf : N m
    Resisting moment on the second gear (1).
ms, mg2 : kg
    Sleeve and second-gear masses (3.2, 18.1).
Jg2 : kg m^2
    Second-gear inertia (0.7).
Rs : m
    Sleeve radius (0.08).
theta : rad
    Included angle of the gear teeth (36° = π/5).
dp : m
    Axial position at which the sleeve has meshed (−0.003).
zeta : 1
    Coefficient of restitution (0.9).

Runs start by default at the centre of the variant's box (``hybrid simulate``); ``hybrid
verify`` starts them from every point of it.
"""
import sympy as sp

from hybrid import ModelBuilder

VARIANTS = ("GRBX01", "GRBX02", "GRBX01-I16")

BOXES = {"GRBX01": ((-0.0168, -0.0166), (0.0029, 0.0031)),
         "GRBX02": ((-0.01675, -0.01665), (0.00285, 0.00315))}
"""The initial boxes of (px, py) of the benchmark instances, in metres."""

HORIZON = 0.2
"""Every run must mesh before this time (s)."""


def build(variant=None):
    variant = variant or VARIANTS[0]
    if variant not in VARIANTS:
        raise ValueError(f"gearbox: unknown variant '{variant}' (known: {', '.join(VARIANTS)})")
    box = BOXES["GRBX01" if variant == "GRBX01-I16" else variant]
    impulse_bound = 16 if variant == "GRBX01-I16" else 20
    b = ModelBuilder("gearbox", description=__doc__.splitlines()[0], variant=variant)
    vx = b.variable("vx", "m/s", description="axial velocity of the sleeve tooth tip")
    vy = b.variable("vy", "m/s", description="circumferential velocity of the tooth tip")
    px = b.variable("px", "m", description="axial position of the tip (meshed at dp)")
    py = b.variable("py", "m", description="arc position of the tip at radius Rs")
    I = b.variable("I", "N*s", description="accumulated impact impulse")
    t = b.variable("t", "s", description="time since the start of the meshing")
    Fs = b.parameter("Fs", 70.0, "N", "shifting force on the sleeve")
    Tf = b.parameter("Tf", 1.0, "N*m", "resisting moment on the second gear")
    ms = b.parameter("ms", 3.2, "kg", "sleeve mass")
    mg2 = b.parameter("mg2", 18.1, "kg", "second-gear mass")
    Jg2 = b.parameter("Jg2", 0.7, "kg*m^2", "second-gear inertia")
    Rs = b.parameter("Rs", 0.08, "m", "sleeve radius")
    theta = b.parameter("theta", float(sp.pi / 5), "rad", "included angle of the gear teeth")
    dp = b.parameter("dp", -0.003, "m", "axial position at which the sleeve has meshed")
    zeta = b.parameter("zeta", 0.9, "1", "coefficient of restitution")

    s, c = sp.sin(theta), sp.cos(theta)
    D = ms * c**2 + mg2 * s**2
    b.mode("free", flow={vx: Fs / ms, vy: -Rs * Tf / Jg2, px: vx, py: vy, I: 0, t: 1},
           invariant=(px <= dp) & (py >= sp.tan(theta) * px) & (py <= -sp.tan(theta) * px),
           description="the tooth tip moves between the two flanks")
    b.mode("meshed", flow={vx: 0, vy: 0, px: 0, py: 0, I: 0, t: 0}, terminal=True,
           description="the sleeve has meshed with the clutch gear")
    upper = vx * s + vy * c
    b.edge("impact_upper", "free", "free",
           guard=(py >= -sp.tan(theta) * px) & (upper > 0),
           reset={vx: ((ms * c**2 - zeta * mg2 * s**2) * vx - (zeta + 1) * mg2 * s * c * vy) / D,
                  vy: (-(zeta + 1) * ms * s * c * vx + (mg2 * s**2 - zeta * ms * c**2) * vy) / D,
                  I: I + (zeta + 1) * ms * mg2 * upper / D},
           impulse=(zeta + 1) * ms * mg2 * upper / D,
           description="the tip hits the upper flank and rebounds")
    lower = vx * s - vy * c
    b.edge("impact_lower", "free", "free",
           guard=(py <= sp.tan(theta) * px) & (lower > 0),
           reset={vx: ((ms * c**2 - zeta * mg2 * s**2) * vx + (zeta + 1) * mg2 * s * c * vy) / D,
                  vy: ((zeta + 1) * ms * s * c * vx + (mg2 * s**2 - zeta * ms * c**2) * vy) / D,
                  I: I + (zeta + 1) * ms * mg2 * lower / D},
           impulse=(zeta + 1) * ms * mg2 * lower / D,
           description="the tip hits the lower flank and rebounds")
    b.edge("mesh", "free", "meshed", guard=px >= dp, priority=1,
           reset={vx: 0, vy: 0, I: I + ms * (sp.Abs(vx) + sp.Abs(vy))},
           impulse=ms * (sp.Abs(vx) + sp.Abs(vy)),
           description="the sleeve reaches the meshing depth: its momentum is absorbed")
    centre = [(sp.Rational(repr(lo)) + sp.Rational(repr(hi))) / 2 for lo, hi in box]
    b.initial("free", {vx: 0, vy: 0, px: centre[0], py: centre[1], I: 0, t: 0})
    b.initial_set("free", (px >= box[0][0]) & (px <= box[0][1])
                  & (py >= box[1][0]) & (py <= box[1][1])
                  & sp.Eq(vx, 0) & sp.Eq(vy, 0) & sp.Eq(I, 0) & sp.Eq(t, 0))
    b.forbidden("free", t >= HORIZON)
    b.forbidden(None, I >= impulse_bound)
    b.horizon(HORIZON)   # the competition's time horizon: a run still in free then is forbidden
    b.metric("impacts", lambda trace: sum(1 for ev in trace.events
                                          if ev.edge.startswith("impact")))
    b.metric("I", lambda trace: trace.final["I"])
    b.metric("t_mesh", lambda trace: trace.t_end if trace.final_mode == "meshed" else None)
    return b.build()
