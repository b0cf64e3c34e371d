"""The state the SpaceEx reader threads through its steps: file, flattened model, symbols.

Example
-------
>>> import sympy as sp
>>> ctx = ModelContext("m.xml", None, {"x": sp.Symbol("x", real=True)}, {})
>>> ctx.is_variable(ctx.symbols["x"])
True
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from .errors import SpaceExError
from .flatten import Flat, Instance

__all__ = ["ModelContext", "RANGE_OPS", "RANGED_CONSTANT"]

RANGED_CONSTANT = "a constant of the SpaceEx model given a range in the initial condition"
"""The ``source`` of the parameter a constant with a range becomes (an input held constant,
written back as a constant with its range)."""

RANGE_OPS = ("<=", ">=", "<", ">")
"""Relations that make a flow, an assignment or an initial condition a range."""


@dataclass
class ModelContext:
    """What every step needs: the file, the flattened model, the symbols, the constants.

    ``constants`` maps each constant's name to its value (None until one is known: the
    initial condition may still give it).
    """

    source: str
    flat: Flat
    symbols: dict[str, sp.Symbol]
    constants: dict[str, int | float | None]
    inputs: dict[str, tuple[float, float]] = field(default_factory=dict)
    """The inputs (variables without a flow equation anywhere) and their ranges; their
    values are in ``constants``: a run holds them constant."""
    discrete: set = field(default_factory=set)
    """Variables without a flow anywhere that transitions assign (flow 0 between jumps)."""
    rate_inputs: dict = field(default_factory=dict)
    """Inputs made for flow inequalities: name -> (variable, where)."""
    outputs: set = field(default_factory=set)
    """Variables without a flow that the invariants define (``y == e``): auxiliaries."""
    ranged: set = field(default_factory=set)
    """Constants the initial condition gives a range, not a value (inputs held constant)."""
    all_urgent: bool = False
    """Import every transition as urgent (``may="urgent"``), not only the ``asap`` ones."""
    combinations: dict[str, tuple[str, ...]] = field(default_factory=dict)
    """For a parallel composition: each mode id's location (mode id) in each automaton."""

    def fail(self, message: str, line: int | None, source: str | None = None) -> None:
        raise SpaceExError(message, source=source or self.source, line=line)

    def names(self, inst: Instance) -> dict[str, sp.Symbol]:
        """The names an instance's texts use, mapped to the global symbols."""
        return {local: self.symbols[glob] for local, glob in inst.names.items()}

    def is_variable(self, symbol: sp.Symbol) -> bool:
        return symbol.name not in self.constants

    def known_values(self) -> dict[sp.Symbol, int | float]:
        """Symbol -> value of the constants whose value is known so far."""
        return {self.symbols[n]: v for n, v in self.constants.items() if v is not None}
