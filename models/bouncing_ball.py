"""Bouncing ball: a ball falls under gravity and bounces with a coefficient of restitution.

Source: the standard example of hybrid-systems texts, e.g. J. Lygeros, S. Sastry,
C. Tomlin, "Hybrid Systems: Foundations, advanced topics and applications" (2012), §2.2,
and K. H. Johansson et al., "On the regularization of Zeno hybrid automata", Systems &
Control Letters 38 (1999). With 0 < e < 1 the impact times accumulate at the Zeno time
t_Z = t_1 + 2·e·v_1 / (g·(1 − e)), where t_1 and v_1 are the first impact's time and speed.

Parameters
----------
g : m/s^2
    Gravitational acceleration (9.81).
e : 1
    Coefficient of restitution: rebound speed over impact speed (0.8).
h0 : m
    Initial height (10).
v0 : m/s
    Initial vertical velocity, positive upwards (0).
"""
from hybrid import ModelBuilder

VARIANTS = ("default",)


def build(variant=None):
    b = ModelBuilder("bouncing_ball", description=__doc__.splitlines()[0])
    h = b.variable("h", "m", description="height above the floor")
    v = b.variable("v", "m/s", description="vertical velocity, positive upwards")
    g = b.parameter("g", 9.81, "m/s^2", "gravitational acceleration")
    e = b.parameter("e", 0.8, "1", "coefficient of restitution (rebound/impact speed)")
    h0 = b.parameter("h0", 10.0, "m", "initial height")
    v0 = b.parameter("v0", 0.0, "m/s", "initial vertical velocity")
    b.mode("fall", flow={h: v, v: -g}, invariant=h >= 0, label="falling",
           description="free flight under gravity")
    b.edge("bounce", "fall", "fall", guard=(h <= 0) & (v <= 0), reset={v: -e * v},
           impulse=-(1 + e) * v, description="impact with the floor (impulse per unit mass)")
    b.initial("fall", {h: h0, v: v0})
    b.metric("impacts", lambda trace: sum(1 for ev in trace.events if ev.edge == "bounce"))
    return b.build()
