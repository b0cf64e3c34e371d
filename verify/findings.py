"""Result types of the well-formedness checks: verdicts, witnesses, findings, reports.

A check asks the solver questions whose answer has three values (:class:`Verdict`): the
property *holds*, it *fails* (with a witness state), or it is *unknown* (a time-out, z3
``unknown``, or an expression the encoding does not support). Every failure and every
unknown becomes a :class:`Finding`; a :class:`CheckReport` collects them.

Example
-------
>>> import sympy as sp
>>> w = Witness.of(mode="fall", edge="bounce", state={"h": sp.Integer(0), "v": sp.Rational(-3, 4)})
>>> f = Finding("determinism", "error", "overlap", "fall", ("a", "b"), "both fire", w)
>>> r = CheckReport("demo", None, (f,), ("determinism",))
>>> r.ok, f.to_dict()["witness"]["state"], f.to_dict()["witness"]["state_float"]["v"]
(False, {'h': '0', 'v': '-3/4'}, -0.75)
"""
from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import sympy as sp

__all__ = ["Verdict", "SEVERITIES", "Witness", "Finding", "CheckReport"]

SEVERITIES = ("error", "warning", "info")
"""Severities in decreasing order of gravity."""


class Verdict(enum.Enum):
    """The three-valued answer to one property."""

    HOLDS = "holds"
    FAILS = "fails"
    UNKNOWN = "unknown"


def _state_map(state: Mapping[str, sp.Rational] | None) -> Mapping[str, sp.Rational] | None:
    if state is None:
        return None
    return MappingProxyType({str(k): sp.Rational(v) for k, v in state.items()})


def _exact_text(value: sp.Rational) -> str:
    return str(value.p) if value.q == 1 else f"{value.p}/{value.q}"


@dataclass(frozen=True)
class Witness:
    """A concrete state that exhibits a finding.

    Attributes
    ----------
    mode : str or None
        The mode the state belongs to (the source mode for an edge).
    edge : str or None
        The edge concerned, if any.
    state : mapping of str to sympy.Rational
        The state (pre-state for an edge), exact, keyed by variable name.
    post : mapping of str to sympy.Rational, optional
        The state after the edge's reset (after the whole cycle for a cycle).
    exact : bool
        False when the solver's model was an irrational algebraic number and the state is
        a rational approximation (30 digits) that may miss a boundary.
    """

    mode: str | None
    edge: str | None
    state: Mapping[str, sp.Rational]
    post: Mapping[str, sp.Rational] | None = None
    exact: bool = True

    @classmethod
    def of(cls, *, mode: str | None = None, edge: str | None = None,
           state: Mapping[str, Any], post: Mapping[str, Any] | None = None,
           exact: bool = True) -> "Witness":
        """Build a witness, normalising the values to sympy Rationals."""
        return cls(mode, edge, _state_map(state), _state_map(post), exact)

    def substitution(self, symbols: Mapping[str, sp.Symbol], *,
                     post: bool = False) -> dict[sp.Symbol, sp.Rational]:
        """``{symbol: value}`` for ``expr.xreplace``; ``symbols`` maps names to symbols."""
        values = self.post if post else self.state
        if values is None:
            return {}
        return {symbols[name]: value for name, value in values.items()}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: exact values as ``"p/q"`` text and floats for display."""
        out: dict[str, Any] = {"mode": self.mode, "edge": self.edge, "exact": self.exact,
                               "state": {k: _exact_text(v) for k, v in self.state.items()},
                               "state_float": {k: float(v) for k, v in self.state.items()}}
        if self.post is not None:
            out["post"] = {k: _exact_text(v) for k, v in self.post.items()}
            out["post_float"] = {k: float(v) for k, v in self.post.items()}
        return out


@dataclass(frozen=True)
class Finding:
    """One result of a check that a modeller should read.

    Attributes
    ----------
    check : str
        The check that produced it (``"determinism"``).
    severity : str
        ``"error"``, ``"warning"`` or ``"info"``.
    kind : str
        What was found, a short code (``"overlap"``, ``"coverage-hole"``, ``"unknown"``).
    mode : str or None
        The mode concerned.
    edges : tuple of str
        The edges concerned, in model order (cycle order for cycles).
    message : str
        A sentence a modeller understands.
    witness : Witness or None
        A concrete state that reproduces it, when the finding is about states.
    """

    check: str
    severity: str
    kind: str
    mode: str | None
    edges: tuple[str, ...]
    message: str
    witness: Witness | None = None

    def __post_init__(self):
        if self.severity not in SEVERITIES:
            raise ValueError(f"severity must be one of {SEVERITIES}, got {self.severity!r}")
        object.__setattr__(self, "edges", tuple(self.edges))

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of DESIGN.md: ``check severity mode edges message witness``."""
        return {"check": self.check, "severity": self.severity, "kind": self.kind,
                "mode": self.mode, "edges": list(self.edges), "message": self.message,
                "witness": None if self.witness is None else self.witness.to_dict()}


@dataclass(frozen=True)
class CheckReport:
    """All findings of one :func:`verify.check.check` run.

    Attributes
    ----------
    model : str
        Model name; ``variant`` its variant.
    findings : tuple of Finding
        In check order, then model order.
    checks : tuple of str
        The checks that ran.
    settings : mapping
        How the checks ran (time-out per query, digits of rationalised constants).
    queries : int
        Solver queries made.
    """

    model: str
    variant: str | None
    findings: tuple[Finding, ...]
    checks: tuple[str, ...]
    settings: Mapping[str, Any] = field(default_factory=dict)
    queries: int = 0

    def __post_init__(self):
        object.__setattr__(self, "findings", tuple(self.findings))
        object.__setattr__(self, "checks", tuple(self.checks))
        object.__setattr__(self, "settings", MappingProxyType(dict(self.settings)))

    @property
    def ok(self) -> bool:
        """True when no finding is an error."""
        return not self.errors

    @property
    def errors(self) -> tuple[Finding, ...]:
        return tuple(f for f in self.findings if f.severity == "error")

    @property
    def warnings(self) -> tuple[Finding, ...]:
        return tuple(f for f in self.findings if f.severity == "warning")

    def by_check(self, name: str) -> tuple[Finding, ...]:
        """The findings of one check."""
        return tuple(f for f in self.findings if f.check == name)

    def to_dict(self) -> dict[str, Any]:
        """The ``hybrid check --json`` document (keys ``ok`` and ``findings``, and more)."""
        return {"ok": self.ok, "model": self.model, "variant": self.variant,
                "checks": list(self.checks), "settings": dict(self.settings),
                "queries": self.queries,
                "counts": {s: sum(1 for f in self.findings if f.severity == s)
                           for s in SEVERITIES},
                "findings": [f.to_dict() for f in self.findings]}
