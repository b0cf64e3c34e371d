"""Simulation engines behind one interface, found by name.

:data:`ENGINES` maps a name to an engine class (see :class:`hybrid.engines.base.Engine`
for the contract): ``"exact"`` (closed-form flows and polynomial roots, numeric
integration where a mode's flow is not nilpotent) and ``"numeric"`` (``solve_ivp``
everywhere).

Example
-------
>>> sorted(ENGINES)
['exact', 'numeric']
>>> get_engine("numeric").__name__
'NumericEngine'
"""
from __future__ import annotations

from ..errors import OptionError
from .base import Engine, Outcome, Tolerances, classify, decide
from .exact import ExactEngine
from .numeric import NumericEngine
from .zeno import accumulation_time

__all__ = ["ENGINES", "get_engine", "Engine", "Outcome", "Tolerances", "ExactEngine",
           "NumericEngine", "classify", "decide", "accumulation_time"]

ENGINES: dict[str, type[Engine]] = {"exact": ExactEngine, "numeric": NumericEngine}
"""Engine name -> class."""


def get_engine(name: str) -> type[Engine]:
    """The engine class registered as ``name``; ``OptionError`` naming the known ones."""
    try:
        return ENGINES[name]
    except (KeyError, TypeError):
        raise OptionError(f"unknown engine {name!r} (known: {', '.join(sorted(ENGINES))})") \
            from None
