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
import importlib

_WHERE = {
    "Analysis": "automaton", "Auxiliary": "automaton", "Edge": "automaton",
    "HybridAutomaton": "automaton", "Mode": "automaton", "Parameter": "automaton",
    "Variable": "automaton", "ModelBuilder": "builder", "HybridError": "errors",
    "ModelError": "errors", "ModelNotFound": "errors", "ParseError": "errors",
    "Problem": "errors", "StructureError": "errors", "parse_expr": "expressions",
    "to_text": "expressions", "available_models": "registry", "load_model": "registry",
    "simulate": "simulation", "sweep": "sweeps", "Trace": "trace", "Event": "trace",
}
"""Public name -> the submodule that defines it: imported on first use, so that
``import hybrid`` (and ``hybrid --help``) costs nothing until something is needed."""

__all__ = list(_WHERE)


def __getattr__(name: str):
    if name in _WHERE:
        value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hybrid' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
