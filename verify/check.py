"""Run the well-formedness checks on an automaton: :func:`check` returns a :class:`CheckReport`.

Example
-------
>>> from hybrid.registry import load_model
>>> report = check(load_model("bouncing_ball"))
>>> report.ok, [(f.check, f.kind, f.severity) for f in report.findings]
(True, [('zeno', 'zeno', 'warning')])
"""
from __future__ import annotations

import logging
from collections.abc import Iterable

from hybrid.automaton import HybridAutomaton
from hybrid.errors import ModelError, StructureError

from .checks import CHECKS, CheckContext
from .checks.structure import from_problems
from .findings import CheckReport
from .smt import DIGITS

__all__ = ["check", "report_structure_error", "DEFAULT_TIMEOUT"]

log = logging.getLogger(__name__)

DEFAULT_TIMEOUT = 2.0
"""Seconds per solver query."""


def _selected(checks: Iterable[str] | None) -> tuple[str, ...]:
    if checks is None:
        return tuple(CHECKS)
    wanted = list(dict.fromkeys(checks))
    unknown = [c for c in wanted if c not in CHECKS]
    if unknown:
        raise ModelError(f"unknown check {unknown[0]!r} (checks: {', '.join(CHECKS)})")
    return tuple(c for c in CHECKS if c in wanted)


def check(H: HybridAutomaton, *, timeout: float = DEFAULT_TIMEOUT,
          checks: Iterable[str] | None = None, digits: int = DIGITS) -> CheckReport:
    """Run the well-formedness checks on ``H``.

    Parameters
    ----------
    H : HybridAutomaton
        The model; its parameters are substituted as exact Rationals and remaining
        constants (``pi``, ``tan(alpha)``) rounded to ``digits`` significant digits.
    timeout : float
        Seconds per solver query; a query that times out gives an ``unknown`` finding.
    checks : iterable of str, optional
        Names from :data:`verify.checks.CHECKS`; all by default. They run in the
        registry's order whatever the order given.
    digits : int
        Significant digits of rationalised constants.

    Returns
    -------
    CheckReport
        Findings in check order, then model order; ``report.ok`` when none is an error.

    Raises
    ------
    ModelError
        For an unknown check name or a non-positive time-out.
    """
    names = _selected(checks)
    ctx = CheckContext(H, timeout=timeout, digits=digits)
    findings = []
    for name in names:
        found = CHECKS[name](ctx)
        log.info("check %s: %d findings", name, len(found))
        findings += found
    settings = {"timeout": ctx.timeout, "digits": digits}
    return CheckReport(H.name, H.variant, tuple(findings), names, settings, ctx.queries)


def report_structure_error(exc: StructureError, *, variant: str | None = None) -> CheckReport:
    """The report of a model the core refused to build: one error per structural problem.

    Example
    -------
    >>> from hybrid.errors import Problem, StructureError
    >>> exc = StructureError("m", [Problem("edge 'g1'", "target mode 'x' is not declared")])
    >>> r = report_structure_error(exc)
    >>> r.ok, r.findings[0].edges, r.findings[0].message
    (False, ('g1',), "edge 'g1': target mode 'x' is not declared")
    """
    return CheckReport(exc.name, variant, tuple(from_problems(exc.problems)), ("structure",))
