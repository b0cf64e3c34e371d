"""Pretty printing of expressions, modes, edges and automata (Unicode and LaTeX)."""
from __future__ import annotations

import re

import pytest
import sympy as sp
from matplotlib.mathtext import MathTextParser

from conftest import ball_builder
from hybrid.errors import OptionError
from hybrid.printing import format_automaton, format_edge, format_mode, latex, pretty
from hybrid.registry import load_model

W, X1 = sp.Symbol("omega_slv", real=True), sp.Symbol("x1", real=True)


@pytest.mark.parametrize("expr, text", [
    (W >= X1, "ωₛₗᵥ ≥ x₁"),
    ((W <= 0) & (X1 > 1), "ωₛₗᵥ ≤ 0 ∧ x₁ > 1"),
    (sp.Or(W < 0, sp.Eq(X1, 2)), "x₁ = 2 ∨ ωₛₗᵥ < 0"),
    (sp.Not((W > 1) & (X1 > 1)), "¬(ωₛₗᵥ > 1 ∧ x₁ > 1)"),
    (-W * X1, "-ωₛₗᵥ⋅x₁"),
    (sp.Abs(W - X1), "│ωₛₗᵥ - x₁│"),
])
def test_pretty_is_one_line_of_unicode(expr, text):
    assert pretty(expr) == text


def test_pretty_falls_back_to_one_line_for_fractions_and_powers():
    # sympy's 2-D layout would take several lines; tables need one
    for expr in (W / 2, W**2, sp.sqrt(W) / 3):
        assert pretty(expr) == sp.sstr(expr)
        assert "\n" not in pretty(expr)


@pytest.mark.parametrize("expr, text", [
    (W >= X1, r"\omega_{slv} \geq x_{1}"),
    (W / 2, r"\frac{\omega_{slv}}{2}"),
    ((W <= 0) & (X1 > 1), r"\omega_{slv} \leq 0 \wedge x_{1} > 1"),
])
def test_latex_uses_sympys_printer(expr, text):
    assert latex(expr) == text


def test_format_mode_unicode():
    H = load_model("thermostat")
    assert format_mode(H.mode("on")) == ("on (heater on)\n"
                                        "  dx/dt = K⋅(h - x)\n"
                                        "  invariant: x ≤ xₘₐₓ")


def test_format_mode_marks_terminal_modes():
    b, s = ball_builder()
    b.mode("rest", flow={s["h"]: 0, s["v"]: 0}, label="at rest", terminal=True)
    text = format_mode(b.build().mode("rest"))
    assert text.splitlines()[0] == "rest (at rest)  [terminal]"
    assert "  invariant: True" in text


def test_format_edge_unicode_with_reset_priority_and_impulse():
    b, s = ball_builder()
    b.edge("stop_now", "fall", "fall", guard=(s["h"] <= 0) & (s["v"] > -1), reset={s["v"]: 0},
           priority=0, impulse=-s["v"])
    assert format_edge(b.build().edge("stop_now")) == ("stop_now: fall → fall  [priority 0]\n"
                                                      "  guard: h ≤ 0 ∧ v > -1\n"
                                                      "  reset: v := 0\n"
                                                      "  impulse: -v")


def test_format_edge_without_reset_has_no_reset_line():
    H = load_model("thermostat")
    assert format_edge(H.edge("turn_on")) == "turn_on: off → on\n  guard: x ≤ xₒₙ"


def test_latex_of_mode_and_edge():
    H = load_model("thermostat")
    assert format_mode(H.mode("on"), style="latex") == (
        r"\text{on}\ (\text{heater on}):\quad \dot{x} = K \left(h - x\right);\quad "
        r"\text{inv: } x \leq x_{max}")
    assert format_edge(H.edge("turn_on"), style="latex") == (
        r"\text{turn\_on}:\ \text{off} \to \text{on};\quad x \leq x_{on}")
    B = load_model("bouncing_ball")
    assert format_edge(B.edge("bounce"), style="latex") == (
        r"\text{bounce}:\ \text{fall} \to \text{fall};\quad h \leq 0 \wedge v \leq 0;\quad "
        r"v' := - e v")


def test_latex_escapes_special_characters_in_ids_and_labels():
    # regression: "\text{turn_on}" is a LaTeX error (an underscore outside math mode)
    b, s = ball_builder()
    b.mode("free_fall", flow={s["h"]: s["v"], s["v"]: -s["g"]}, label="50% & more #1")
    b.edge("g_1", "fall", "free_fall", guard=s["h"] <= 0)
    H = b.build()
    mode_tex = format_mode(H.mode("free_fall"), style="latex")
    edge_tex = format_edge(H.edge("g_1"), style="latex")
    assert mode_tex.startswith(r"\text{free\_fall}\ (\text{50\% \& more \#1})")
    assert edge_tex.startswith(r"\text{g\_1}:\ \text{fall} \to \text{free\_fall}")
    for tex in (mode_tex, edge_tex):
        for group in re.findall(r"\\text\{((?:[^{}\\]|\\.)*)\}", tex):
            assert re.search(r"(?<!\\)[_%&#]", group) is None, group
        MathTextParser("path").parse(f"${tex}$")  # well-formed for a TeX-like parser


def test_unknown_style_is_refused():
    H = load_model("thermostat")
    with pytest.raises(OptionError, match="style must be 'unicode' or 'latex', got 'html'"):
        format_mode(H.mode("on"), style="html")
    with pytest.raises(ValueError):
        format_edge(H.edge("turn_on"), style="html")


def test_format_automaton_of_the_bouncing_ball():
    text = format_automaton(load_model("bouncing_ball"))
    assert text.splitlines() == [
        "bouncing_ball — Bouncing ball: a ball falls under gravity and bounces with a "
        "coefficient of restitution.",
        "variables: h [m], v [m/s]",
        "parameters:",
        "  g = 9.81 m/s^2  (gravitational acceleration)",
        "  e = 0.8 1  (coefficient of restitution (rebound/impact speed))",
        "  h0 = 10 m  (initial height)",
        "  v0 = 0 m/s  (initial vertical velocity)",
        "initial: fall, h = h₀, v = v₀",
        "modes:",
        "  fall (falling)",
        "    dh/dt = v",
        "    dv/dt = -g",
        "    invariant: h ≥ 0",
        "edges:",
        "  bounce: fall → fall",
        "    guard: h ≤ 0 ∧ v ≤ 0",
        "    reset: v := -e⋅v",
        "    impulse: v⋅(-e - 1)",
    ]


def test_format_automaton_lists_auxiliaries():
    text = format_automaton(load_model("tests/data/json/heater.json"))
    assert "auxiliaries:\n  loss = a⋅(T - Tₒᵤₜ)" in text
