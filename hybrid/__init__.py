"""hybrid: declare, load and simulate hybrid automata.

The core of the toolkit: the automaton (:mod:`hybrid.automaton`), the declaration API
(:class:`ModelBuilder`), the restricted expression parser (:mod:`hybrid.expressions`), the
JSON model format (:mod:`hybrid.model_json`) and model references (:mod:`hybrid.registry`).

Example
-------
>>> from hybrid import load_model
>>> H = load_model("bouncing_ball")
>>> [m.id for m in H.modes], [e.id for e in H.edges]
(['fall'], ['bounce'])
"""
from .automaton import Analysis, Auxiliary, Edge, HybridAutomaton, Mode, Parameter, Variable
from .builder import ModelBuilder
from .errors import HybridError, ModelError, ModelNotFound, ParseError, Problem, StructureError
from .expressions import parse_expr, to_text
from .registry import available_models, load_model
from .simulation import simulate
from .sweeps import sweep
from .trace import Event, Trace

__all__ = [
    "Analysis", "Auxiliary", "Edge", "HybridAutomaton", "Mode", "Parameter", "Variable",
    "ModelBuilder", "HybridError", "ModelError", "ModelNotFound", "ParseError", "Problem",
    "StructureError", "parse_expr", "to_text", "available_models", "load_model",
    "simulate", "sweep", "Trace", "Event",
]
