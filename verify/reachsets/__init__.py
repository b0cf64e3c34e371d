"""Set-based reachability: flowpipes from initial sets, and safety verdicts.

The question the field's tools answer (SpaceEx, CORA, JuliaReach, ARCH-COMP): can any run
that starts in a *set* of initial states reach a forbidden set? :func:`verify_safety`
answers ``safe`` (a proof), ``unsafe`` (a run replayed by both simulation engines) or
``unknown`` (with where the reach set meets the forbidden set).

The modules, one topic each: :mod:`.start` (the initial set as boxes, and the automaton
that starts there), :mod:`.flowpipe` (the set types: segments of boxes over time pieces),
:mod:`.polynomial` (flowpipes of piecewise-polynomial flows, exact in time),
:mod:`.linear` and :mod:`.zonotope` (affine flows: Taylor steps on zonotopes), :mod:`.linearised`
(polynomial flows linearised step by step), :mod:`.relational` (zonotope jump sets),
:mod:`.regions` (forbidden sets against boxes), :mod:`.falsify` (counterexamples),
:mod:`.verdict` (the public function). docs/reachsets.md gives the method and its
soundness argument.

Example
-------
>>> from hybrid.registry import load_model
>>> r = verify_safety(load_model("gearbox:GRBX02"))
>>> r.verdict, sorted(r.pipe.modes())
('safe', ['free', 'meshed'])
"""
from .flowpipe import Flowpipe, Segment
from .polynomial import flowpipe
from .regions import RegionTest, parse_forbidden
from .start import Start, start_model, starts
from .verdict import VERDICTS, SafetyResult, verify_safety

__all__ = ["verify_safety", "SafetyResult", "VERDICTS", "flowpipe", "Flowpipe", "Segment",
           "Start", "starts", "start_model", "parse_forbidden", "RegionTest"]
