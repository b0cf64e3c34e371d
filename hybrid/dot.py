"""The mode graph in Graphviz DOT: modes as nodes, edges labelled by id, self-loops kept.

Example
-------
>>> from hybrid.registry import load_model
>>> print(to_dot(load_model("thermostat")).splitlines()[0])
digraph "thermostat" {
"""
from __future__ import annotations

from .automaton import HybridAutomaton

__all__ = ["to_dot"]


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def to_dot(H: HybridAutomaton, *, rankdir: str = "LR") -> str:
    """DOT text of the automaton's mode graph (left-to-right by default)."""
    lines = [f"digraph {_quote(H.name)} {{", f"  rankdir={rankdir};",
             '  node [shape=box, style=rounded, fontname="Helvetica"];',
             '  edge [fontname="Helvetica", fontsize=10];']
    for m in H.modes:
        attrs = [f"label={_quote(m.label if m.label == m.id else m.id + chr(10) + m.label)}"]
        if m.terminal:
            attrs.append("peripheries=2")
        if m.id == H.initial_mode:
            attrs.append("penwidth=2")
        lines.append(f"  {_quote(m.id)} [{', '.join(attrs)}];")
    for e in H.edges:
        lines.append(f"  {_quote(e.source)} -> {_quote(e.target)} [label={_quote(e.id)}];")
    lines.append("}")
    return "\n".join(lines) + "\n"
