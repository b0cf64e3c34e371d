"""Water tanks: one inflow switched between two leaking tanks (the classic Zeno example).

Source: R. Alur, T. A. Henzinger, "Modularity for timed and hybrid systems" (1997), and
K. H. Johansson, M. Egerstedt, J. Lygeros, S. Sastry, "On the regularization of Zeno
hybrid automata", Systems & Control Letters 38 (1999), Example 1. Tank i leaks at the
constant rate v_i; the inflow w fills tank 1 in mode ``fill1`` and tank 2 in ``fill2``;
the inflow switches to a tank when its level falls to r_i. With w < v1 + v2 (the
defaults) the switches accumulate: the automaton is Zeno, at
t_Z = (x1(0) + x2(0) − r1 − r2) / (v1 + v2 − w) after the first switch into the cycle.

The flows are constant: both engines integrate them exactly.

Parameters
----------
w : m^3/s
    Inflow rate (0.75).
v1, v2 : m^3/s
    Leak rates of tanks 1 and 2 (0.5 each).
r1, r2 : m^3
    Levels below which the inflow switches to tank 1 or 2 (0 each).
x10, x20 : m^3
    Initial volumes (1 each); the inflow starts into tank 1.
"""
from hybrid import ModelBuilder

VARIANTS = ("default",)


def build(variant=None):
    b = ModelBuilder("water_tank", description=__doc__.splitlines()[0])
    x1 = b.variable("x1", "m^3", bounds=(0, None), description="volume in tank 1")
    x2 = b.variable("x2", "m^3", bounds=(0, None), description="volume in tank 2")
    w = b.parameter("w", 0.75, "m^3/s", "inflow rate")
    v1 = b.parameter("v1", 0.5, "m^3/s", "leak rate of tank 1")
    v2 = b.parameter("v2", 0.5, "m^3/s", "leak rate of tank 2")
    r1 = b.parameter("r1", 0.0, "m^3", "level of tank 1 that calls for the inflow")
    r2 = b.parameter("r2", 0.0, "m^3", "level of tank 2 that calls for the inflow")
    x10 = b.parameter("x10", 1.0, "m^3", "initial volume of tank 1")
    x20 = b.parameter("x20", 1.0, "m^3", "initial volume of tank 2")
    b.mode("fill1", flow={x1: w - v1, x2: -v2}, invariant=x2 >= r2, label="filling tank 1")
    b.mode("fill2", flow={x1: -v1, x2: w - v2}, invariant=x1 >= r1, label="filling tank 2")
    b.edge("to_tank2", "fill1", "fill2", guard=x2 <= r2, description="tank 2 ran low")
    b.edge("to_tank1", "fill2", "fill1", guard=x1 <= r1, description="tank 1 ran low")
    b.initial("fill1", {x1: x10, x2: x20})
    b.metric("switches", lambda trace: len(trace.events))
    return b.build()
