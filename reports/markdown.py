"""Markdown tables of a model: modes, edges, parameters, auxiliaries, check findings.

Expressions are shown in sympy's one-line Unicode form (``ω_slv - ω_gr < -ε_ω``).

Example
-------
>>> from hybrid.registry import load_model
>>> print(parameters_table(load_model("bouncing_ball")).splitlines()[2])
| `g` | 9.81 | m/s^2 | gravitational acceleration |  |
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence

from hybrid.automaton import HybridAutomaton
from hybrid.printing import pretty

__all__ = ["table", "escape", "code", "modes_table", "edges_table", "parameters_table",
           "auxiliaries_table", "findings_table"]


_MARKUP = str.maketrans({"&": "&amp;", "<": "&lt;", ">": "&gt;", "\\": "\\\\",
                         "`": "\\`", "*": "\\*", "_": "\\_", "[": "\\[", "]": "\\]",
                         "#": "\\#"})


def escape(text: object) -> str:
    """Text from a model (a description, a unit, a label) as literal Markdown.

    HTML is neutralised (``<script>`` shows as text, it never runs in a viewer that
    renders raw HTML) and Markdown punctuation is backslash-escaped, so the text reads as
    written; line breaks and other control characters become spaces.

    >>> print(escape("<img src=x onerror=alert(1)> *not bold* [link](javascript:x)"))
    &lt;img src=x onerror=alert(1)&gt; \\*not bold\\* \\[link\\](javascript:x)
    """
    text = "".join(" " if ord(ch) < 32 or 0x7f <= ord(ch) < 0xa0 else ch for ch in str(text))
    return text.translate(_MARKUP)


def code(text: object) -> str:
    """An identifier as a Markdown code span (backticks in it dropped)."""
    return f"`{str(text).replace('`', '')}`"


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _flow(H: HybridAutomaton, mode) -> str:
    parts = []
    for v in H.variables:
        f = mode.flow[v.symbol]
        if f == 0:
            continue
        if f in H.state_symbols:  # dx/dt = v: kinematics, shown once in the docs
            continue
        parts.append(f"d{pretty(v.symbol)}/dt = {pretty(f)}")
    return "; ".join(parts) or "(kinematics only)"


def modes_table(H: HybridAutomaton) -> str:
    """Modes with label, the non-trivial flows, invariant and terminal flag."""
    return table(["id", "label", "flow (besides dx/dt = v, dθ/dt = ω; 0 omitted)", "invariant",
                  "terminal"],
                 ([code(m.id), escape(m.label), escape(_flow(H, m)),
                   escape(pretty(m.invariant)), "yes" if m.terminal else ""] for m in H.modes))


def edges_table(H: HybridAutomaton) -> str:
    """Edges with ends, guard, reset, priority and description."""
    def reset(e):
        return "; ".join(f"{pretty(x)}′ := {pretty(r)}" for x, r in e.reset.items()) or "—"
    return table(["id", "from → to", "guard", "reset", "priority", "description"],
                 ([code(e.id), f"{e.source} → {e.target}", escape(pretty(e.guard)),
                   escape(reset(e)), "" if e.priority is None else e.priority,
                   escape(e.description)] for e in H.edges))


def parameters_table(H: HybridAutomaton) -> str:
    """Parameters with value, unit, description and source."""
    return table(["name", "value", "unit", "description", "source"],
                 ([code(p.name), f"{p.value:.6g}", escape(p.unit), escape(p.description),
                   escape(p.source)] for p in H.parameters))


def auxiliaries_table(H: HybridAutomaton) -> str:
    """Auxiliary expressions with their definitions."""
    return table(["name", "definition", "unit", "description"],
                 ([code(a.name), escape(pretty(a.expr)), escape(a.unit), escape(a.description)]
                  for a in H.auxiliaries))


def findings_table(findings: Iterable[dict], *, extra: dict[str, callable] | None = None) -> str:
    """Check findings (the ``findings`` of ``hybrid check --json``) as a table.

    ``extra`` adds columns: header -> function of the finding.
    """
    extra = extra or {}
    return table(["check", "severity", "mode", "edges", "message", *extra],
                 ([f["check"], f["severity"], escape(f.get("mode") or ""),
                   escape(", ".join(f.get("edges") or [])), escape(_short(f["message"])),
                   *[fn(f) for fn in extra.values()]] for f in findings))


def _short(message: str, limit: int = 220) -> str:
    return message if len(message) <= limit else message[:limit - 1] + "…"
