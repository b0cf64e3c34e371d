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

__all__ = ["table", "modes_table", "edges_table", "parameters_table", "auxiliaries_table",
           "findings_table"]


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
                 ([f"`{m.id}`", m.label, _flow(H, m), pretty(m.invariant),
                   "yes" if m.terminal else ""] for m in H.modes))


def edges_table(H: HybridAutomaton) -> str:
    """Edges with ends, guard, reset, priority and description."""
    def reset(e):
        return "; ".join(f"{pretty(x)}′ := {pretty(r)}" for x, r in e.reset.items()) or "—"
    return table(["id", "from → to", "guard", "reset", "priority", "description"],
                 ([f"`{e.id}`", f"{e.source} → {e.target}", pretty(e.guard), reset(e),
                   "" if e.priority is None else e.priority, e.description] for e in H.edges))


def parameters_table(H: HybridAutomaton) -> str:
    """Parameters with value, unit, description and source."""
    return table(["name", "value", "unit", "description", "source"],
                 ([f"`{p.name}`", f"{p.value:.6g}", p.unit, p.description, p.source]
                  for p in H.parameters))


def auxiliaries_table(H: HybridAutomaton) -> str:
    """Auxiliary expressions with their definitions."""
    return table(["name", "definition", "unit", "description"],
                 ([f"`{a.name}`", pretty(a.expr), a.unit, a.description] for a in H.auxiliaries))


def findings_table(findings: Iterable[dict], *, extra: dict[str, callable] | None = None) -> str:
    """Check findings (the ``findings`` of ``hybrid check --json``) as a table.

    ``extra`` adds columns: header -> function of the finding.
    """
    extra = extra or {}
    return table(["check", "severity", "mode", "edges", "message", *extra],
                 ([f["check"], f["severity"], f.get("mode") or "", ", ".join(f.get("edges") or []),
                   _short(f["message"]), *[fn(f) for fn in extra.values()]] for f in findings))


def _short(message: str, limit: int = 220) -> str:
    return message if len(message) <= limit else message[:limit - 1] + "…"
