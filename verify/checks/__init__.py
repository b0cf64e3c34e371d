"""The well-formedness checks, one module per check, in the order they run.

Each module defines ``NAME`` and ``run(ctx) -> list[Finding]`` over a
:class:`verify.checks._base.CheckContext`. :data:`CHECKS` maps names to the functions;
:func:`verify.check.check` runs them.

Example
-------
>>> list(CHECKS)
['structure', 'determinism', 'coverage', 'resets', 'flows', 'graph', 'zeno']
"""
from __future__ import annotations

from collections.abc import Callable
from types import MappingProxyType

from . import coverage, determinism, flows, graph, resets, structure, zeno
from ._base import CheckContext, prepare
from ._semantics import just_after

__all__ = ["CHECKS", "CheckContext", "prepare", "just_after"]

CHECKS: MappingProxyType[str, Callable] = MappingProxyType({
    m.NAME: m.run for m in (structure, determinism, coverage, resets, flows, graph, zeno)})
"""Check name -> ``run(ctx)``, in running order."""
