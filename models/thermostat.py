"""Thermostat: a room heated by a heater that a thermostat switches with hysteresis.

Source: T. A. Henzinger, "The theory of hybrid automata", LICS 1996, Fig. 1 (the
thermostat automaton): with the heater off the temperature decays as dx/dt = −K·x, with it
on it approaches h as dx/dt = K·(h − x); the heater is switched on below x_on and off above
x_off, and the invariants x ≥ x_min (off) and x ≤ x_max (on) force the switch.

The flows are linear, not nilpotent: the exact engine integrates them numerically and the
trace says so.

Parameters
----------
K : 1/s
    Heat-exchange rate constant (0.1).
h : °C
    Temperature the heater drives the room towards (30).
x_on, x_off : °C
    Switch-on and switch-off thresholds (19, 21).
x_min, x_max : °C
    Invariant bounds of the two modes (18, 22).
x0 : °C
    Initial temperature (20); the heater starts off.
"""
from hybrid import ModelBuilder

VARIANTS = ("default",)


def build(variant=None):
    b = ModelBuilder("thermostat", description=__doc__.splitlines()[0])
    x = b.variable("x", "degC", description="room temperature")
    K = b.parameter("K", 0.1, "1/s", "heat-exchange rate constant")
    h = b.parameter("h", 30.0, "degC", "temperature the heater drives the room towards")
    x_on = b.parameter("x_on", 19.0, "degC", "switch-on threshold")
    x_off = b.parameter("x_off", 21.0, "degC", "switch-off threshold")
    x_min = b.parameter("x_min", 18.0, "degC", "lowest temperature with the heater off")
    x_max = b.parameter("x_max", 22.0, "degC", "highest temperature with the heater on")
    x0 = b.parameter("x0", 20.0, "degC", "initial temperature")
    b.mode("off", flow={x: -K * x}, invariant=x >= x_min, label="heater off")
    b.mode("on", flow={x: K * (h - x)}, invariant=x <= x_max, label="heater on")
    b.edge("turn_on", "off", "on", guard=x <= x_on, description="temperature fell to x_on")
    b.edge("turn_off", "on", "off", guard=x >= x_off, description="temperature rose to x_off")
    b.initial("off", {x: x0})
    b.metric("switches", lambda trace: len(trace.events))
    return b.build()
