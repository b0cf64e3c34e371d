"""Pretty printing of modes and edges, in Unicode and LaTeX (sympy's printers).

Example
-------
>>> from hybrid.registry import load_model
>>> H = load_model("bouncing_ball")
>>> print(format_edge(H.edge("bounce")))
bounce: fall → fall
  guard: h ≤ 0 ∧ v ≤ 0
  reset: v := -e⋅v
  impulse: v⋅(-e - 1)
"""
from __future__ import annotations

import functools

import sympy as sp

from .automaton import Edge, HybridAutomaton, Mode
from .errors import OptionError

__all__ = ["pretty", "latex", "format_mode", "format_edge", "format_automaton"]


@functools.lru_cache(maxsize=4096)
def pretty(expr: sp.Basic) -> str:
    """One-line Unicode rendering of an expression (``ω_slv ≥ x₁``).

    Cached: a model that repeats an expression in many modes prints it once.
    """
    text = sp.pretty(expr, use_unicode=True, wrap_line=False, num_columns=10_000)
    return text if "\n" not in text else sp.sstr(expr)


def latex(expr: sp.Basic) -> str:
    """LaTeX of an expression, via ``sympy.latex``."""
    return sp.latex(expr)


def _sym(x: sp.Symbol) -> str:
    return pretty(x)


_LATEX_SPECIAL = {"\\": r"\textbackslash{}", "_": r"\_", "{": r"\{", "}": r"\}", "&": r"\&",
                  "%": r"\%", "$": r"\$", "#": r"\#", "^": r"\^{}", "~": r"\~{}"}


def _latex_text(text: str) -> str:
    r"""Upright text in math mode, LaTeX specials escaped: ``\text{turn\_on}``."""
    return r"\text{" + "".join(_LATEX_SPECIAL.get(ch, ch) for ch in text) + "}"


def _check_style(style: str) -> None:
    if style not in ("unicode", "latex"):
        raise OptionError(f"style must be 'unicode' or 'latex', got {style!r}")


def format_mode(mode: Mode, *, style: str = "unicode") -> str:
    """A mode's label, flow and invariant, one item per line (``style``: unicode/latex)."""
    _check_style(style)
    if style == "latex":
        flows = ", ".join(rf"\dot{{{sp.latex(x)}}} = {sp.latex(f)}" for x, f in mode.flow.items())
        return (rf"{_latex_text(mode.id)}\ ({_latex_text(mode.label)}):\quad {flows};\quad "
                rf"\text{{inv: }} {sp.latex(mode.invariant)}")
    lines = [f"{mode.id} ({mode.label})" + ("  [terminal]" if mode.terminal else "")]
    for x, f in mode.flow.items():
        lines.append(f"  d{_sym(x)}/dt = {pretty(f)}")
    lines.append(f"  invariant: {pretty(mode.invariant)}")
    return "\n".join(lines)


def format_edge(edge: Edge, *, style: str = "unicode") -> str:
    """An edge's ends, guard, reset and impulse, one item per line."""
    _check_style(style)
    if style == "latex":
        resets = ", ".join(rf"{sp.latex(x)}' := {sp.latex(r)}" for x, r in edge.reset.items())
        return (rf"{_latex_text(edge.id)}:\ {_latex_text(edge.source)} \to "
                rf"{_latex_text(edge.target)};\quad {sp.latex(edge.guard)}"
                + (rf";\quad {resets}" if resets else ""))
    lines = [f"{edge.id}: {edge.source} → {edge.target}"
             + (f"  [priority {edge.priority}]" if edge.priority is not None else "")
             + ("" if edge.urgent else "  [may: taken at any instant its guard holds]")]
    lines.append(f"  guard: {pretty(edge.guard)}")
    if edge.reset:
        lines.append("  reset: " + "; ".join(f"{_sym(x)} := {pretty(r)}"
                                             for x, r in edge.reset.items()))
    for x, (lo, hi) in edge.choose.items():
        lines.append(f"  choose: {_sym(x)} := any value in "
                     f"[{'-∞' if lo is None else pretty(lo)}, {'∞' if hi is None else pretty(hi)}]")
    if edge.impulse is not None:
        lines.append(f"  impulse: {pretty(edge.impulse)}")
    return "\n".join(lines)


def format_automaton(H: HybridAutomaton) -> str:
    """The whole automaton as readable text: variables, parameters, modes, edges."""
    out = [f"{H.name}" + (f":{H.variant}" if H.variant else "") + (f" — {H.description}"
                                                                    if H.description else "")]
    out.append("variables: " + ", ".join(f"{v.name} [{v.unit}]" if v.unit else v.name
                                         for v in H.variables))
    if H.parameters:
        out.append("parameters:")
        out += [f"  {p.name} = {p.value:g} {p.unit}".rstrip()
                + (f"  (input in [{p.input_range[0]:g}, {p.input_range[1]:g}], held "
                   "constant in a run)" if p.is_input else "")
                + (f"  ({p.description})" if p.description else "") for p in H.parameters]
    if H.auxiliaries:
        out.append("auxiliaries:")
        out += [f"  {a.name} = {pretty(a.expr)}" for a in H.auxiliaries]
    out.append(f"initial: {H.initial_mode}, " + ", ".join(
        f"{_sym(x)} = {pretty(v)}" for x, v in H.initial.items()))
    if H.initial_set:
        out.append(f"initial set ({len(H.initial_set)} region"
                   f"{'s' if len(H.initial_set) > 1 else ''}; runs start from the state "
                   "above):")
        out += [f"  {r.mode}: {pretty(r.condition)}" for r in H.initial_set]
    if H.specification:
        out.append("forbidden:")
        out += [f"  {r.mode or 'any mode'}: {pretty(r.condition)}"
                for r in H.specification.forbidden]
    out.append("modes:")
    out += ["  " + line for m in H.modes for line in format_mode(m).splitlines()]
    out.append("edges:")
    out += ["  " + line for e in H.edges for line in format_edge(e).splitlines()]
    return "\n".join(out)
