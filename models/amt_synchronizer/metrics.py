"""Metrics of a synchronizer run (the ``metrics`` of its trace) and the case rules.

- ``t_sum``: engaging duration, the time the sleeve reaches the self-locking position
  (entry into Σ15); ``None`` when the run does not get there.
- ``I_max``: the largest chamfer impact impulse ΔI1 + ΔI2 (N·s, ring or clutch-gear
  chamfers; slot-wall and end-stop impulses are not chamfer impacts), ``I_max_source``:
  ``"ring"`` or ``"clutch"``.
- ``clutch_impacts``: restitution impacts on clutch-gear chamfers (g42, g43). The last,
  slow impact that the persistent-contact rule makes plastic (g42s, g43s) is not counted.
- ``ring_case`` (Sect. 2.1, cases 1-5): 1 when cone contact finds sleeve and gear
  synchronous (g4), 2 when the sleeve is faster (g3); otherwise (g2) the first of these
  events decides: the lug boss reaches the lower slot wall before any chamfer contact → 5;
  first contact on the lower ring chamfer (L, the ring ahead by more than half a tooth) → 4;
  on the upper chamfer (U) or passing exactly aligned → 3.
- ``clutch_case`` (Sect. 2.2, Fig. 8, ways 1-5), from the chamfer contacts after the
  sleeve's last arrival at the clutch gear: none → 3; first contact on chamfer L: 1 when
  only L is touched, 2 when U is touched later; first on chamfer U: 5 when only U, 4 when L
  is touched later (the Sect. 4.1 example: U first, the gear then overtakes the sleeve).
"""
from __future__ import annotations

__all__ = ["declare", "t_sum", "I_max", "I_max_source", "clutch_impacts", "ring_case",
           "clutch_case"]

RING = {"g5", "g6", "g7", "g8", "g9", "g10", "g14", "g15", "g16", "g17", "g18", "g19", "g23",
        "g24", "g30", "g31", "g33", "g34", "g36", "g37"}
RING_L = {"g5", "g6", "g7", "g17", "g18", "g19", "g23", "g31", "g33", "g34"}
CLUTCH = {"g42", "g43"}
CLUTCH_L = {"g42", "g42s"}
CLUTCH_U = {"g43", "g43s"}
ARRIVALS = {"g13", "g22", "g28", "g40", "g41"}
WALLS = {"g12", "g21", "g25", "g26"}


def t_sum(trace):
    for ev in trace.events:
        if ev.target == "S15":
            return ev.t
    return None


def _chamfer_impacts(trace):
    return [ev for ev in trace.events if ev.edge in RING or ev.edge in CLUTCH
            or ev.edge in CLUTCH_L or ev.edge in CLUTCH_U]


def _largest(trace):
    impacts = [ev for ev in _chamfer_impacts(trace) if ev.impulse is not None]
    return max(impacts, key=lambda ev: (ev.impulse, -ev.t), default=None)


def I_max(trace):
    ev = _largest(trace)
    return None if ev is None else ev.impulse


def I_max_source(trace):
    ev = _largest(trace)
    if ev is None:
        return None
    return "ring" if ev.edge in RING else "clutch"


def clutch_impacts(trace):
    return sum(1 for ev in trace.events if ev.edge in CLUTCH)


def ring_case(trace):
    edges = [ev.edge for ev in trace.events]
    if "g4" in edges[:3]:
        return 1
    if "g3" in edges[:3]:
        return 2
    if "g2" not in edges:
        return None
    for e in edges[edges.index("g2") + 1:]:
        if e in WALLS:
            return 5
        if e in RING:
            return 4 if e in RING_L else 3
        if e in ARRIVALS:
            return 3
    return None


def clutch_case(trace):
    edges = [ev.edge for ev in trace.events]
    arrivals = [i for i, e in enumerate(edges) if e in ARRIVALS]
    if not arrivals:
        return None
    touched = [e for e in edges[arrivals[-1] + 1:] if e in CLUTCH_L or e in CLUTCH_U]
    if not touched:
        return 3
    first_lower = touched[0] in CLUTCH_L
    both = any(e in CLUTCH_U for e in touched) and any(e in CLUTCH_L for e in touched)
    if first_lower:
        return 2 if both else 1
    return 4 if both else 5


def declare(builder) -> None:
    """Declare the metrics on a model builder."""
    for name in __all__[1:]:
        builder.metric(name, globals()[name])
