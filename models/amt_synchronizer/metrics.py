"""Metrics of a synchronizer run (the ``metrics`` of its trace) and the case rules.

- ``t_sum``: engaging duration, the time the sleeve reaches the self-locking position
  (entry into Σ15); ``None`` when the run does not get there.
- ``I_max``: the largest chamfer impact impulse ΔI1 + ΔI2 (N·s, ring or clutch-gear
  chamfers; slot-wall and end-stop impulses are not chamfer impacts), ``I_max_source``:
  ``"ring"`` or ``"clutch"``.
- ``clutch_impacts``: restitution impacts on clutch-gear chamfers (g42, g43). The last,
  slow impact that the persistent-contact rule makes plastic (g42s, g43s) is not counted.
- ``retreat_behind_x1``: how far (m) the sleeve gets behind x1 while the cone carries
  torque (Σ3-Σ12), 0 if never: the printed Table 1 has no guard that ends the cone contact
  when the sleeve goes back behind the sliding block's reach (D19).
- ``reverse_miss``: after a first clutch contact on the obverse chamfer, how close (rad,
  around the gear) the sleeve's tooth comes to the reverse chamfer before it engages; 0 or
  less when it touches it (case 2 or 5), ``None`` when the first contact is not obverse. The
  case-2 boundary of Sect. 4.2 is where it reaches 0, so a calibration can aim at it.
- ``ring_case`` (Sect. 2.1, cases 1-5): 1 when cone contact finds sleeve and gear
  synchronous (g4), 2 when the sleeve is faster (g3); otherwise (g2) the first of these
  events decides: the lug boss reaches the lower slot wall before any chamfer contact → 5;
  first contact on the lower ring chamfer (L, the ring ahead by more than half a tooth) → 4;
  on the upper chamfer (U) or passing exactly aligned → 3.
- ``clutch_case`` (Sect. 2.2, Fig. 8, the paper's five ways :data:`CLUTCH_WAYS`), from the
  chamfer contacts after the sleeve's last arrival at the clutch gear. The sign of
  ω_slv − ω_gr at the arrival names the chamfers: the one the relative rotation turns the
  sleeve towards is the *reverse* chamfer (an impact there speeds the slower part up), the
  other the *obverse* one (with ω_slv > ω_gr, as in the paper's example: U reverse, L
  obverse). No contact → 3; only the obverse chamfer → 1; obverse first, reverse later → 2;
  only the reverse chamfer → 4; reverse first, obverse later → 5.

Example
-------
>>> clutch_way_of(["U", "U", "U"], dw=4.2)           # Sect. 4.1: impacts all on U
4
>>> clutch_way_of(["L", "U"], dw=4.2), clutch_way_of(["U", "L"], dw=4.2)
(2, 5)
>>> clutch_way_of(["U"], dw=-1.0), CLUTCH_WAYS[1]   # the mirror: U is now the obverse chamfer
(1, 'obverse contacting')
"""
from __future__ import annotations

import math

from hybrid.roots import derivative, polyval, real_roots

__all__ = ["declare", "t_sum", "I_max", "I_max_source", "clutch_impacts", "ring_case",
           "clutch_case", "retreat_behind_x1", "reverse_miss"]

CLUTCH_WAYS = {
    1: "obverse contacting",
    2: "obverse contacting + forward + reverse contacting",
    3: "aligned (no chamfer contact)",
    4: "reverse contacting",
    5: "reverse contacting + backward + obverse contacting",
}
"""The five interaction ways of sleeve and clutch gear (Fig. 8a-e), by ``clutch_case``."""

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


CHAMFER = RING | CLUTCH | CLUTCH_L | CLUTCH_U


def _chamfer_impacts(trace):
    return [ev for ev in trace.events if ev.edge in CHAMFER]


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


CONE_TORQUE_MODES = {"S3", "S4", "S5", "S6", "S7", "S8", "S9", "S10", "S11", "S12"}


def retreat_behind_x1(trace):
    x1 = trace.parameters["x1"]
    k = trace.variables.index("x_slv")
    deepest = 0.0
    for seg in trace.segments:
        if seg.mode in CONE_TORQUE_MODES:
            deepest = max(deepest, x1 - seg.extent(k)[0])
    return deepest


ENGAGE = {"g47", "g47l", "g47u"}
CLUTCH_PHASE_MODES = {"S13", "slide_lower", "slide_upper"}


def _clutch_phase(trace):
    """The sleeve's last arrival at the clutch gear and the chamfer contacts after it
    (``None`` when it never arrives)."""
    events = trace.events
    arrivals = [i for i, ev in enumerate(events) if ev.edge in ARRIVALS]
    if not arrivals:
        return None
    last = arrivals[-1]
    return events[last], [ev for ev in events[last + 1:] if ev.edge in CLUTCH_L | CLUTCH_U]


def reverse_miss(trace):
    phase = _clutch_phase(trace)
    if phase is None:
        return None
    arrival, contacts = phase
    events = trace.events
    dw = arrival.post["omega_slv"] - arrival.post["omega_gr"]
    reverse = "U" if dw >= 0 else "L"
    if not contacts or ("U" if contacts[0].edge in CLUTCH_U else "L") == reverse:
        return None
    start = contacts[0].t
    end = next((ev.t for ev in events if ev.edge in ENGAGE and ev.t >= start), trace.t_end)
    p = trace.parameters
    half, k = math.pi / p["N"], math.tan(p["alpha_gr"]) / p["r_gr"]
    ix, its, itg = (trace.variables.index(n) for n in ("x_slv", "theta_slv", "theta_gr"))
    closest = math.inf
    for seg in trace.segments:
        if seg.mode not in CLUTCH_PHASE_MODES or seg.t1 < start or seg.t0 > end:
            continue
        closest = min(closest, _closest_gap(seg, (ix, its, itg), p["x6"], half, k, reverse))
    touched = any(ev.edge in (CLUTCH_U if reverse == "U" else CLUTCH_L) for ev in contacts)
    if touched:
        return min(0.0, closest)
    return None if closest == math.inf else closest


def _closest_gap(seg, columns, x6, half, k, reverse) -> float:
    """The least gap (rad) to the reverse chamfer's wall, ``half - k·depth ∓ psi``, on
    ``seg`` while the sleeve is in the clutch gear (depth = x - x6 >= 0; infinity if it
    never is). Exact for a closed-form piece (the gap polynomial at the ends of the part
    inside, at the depth's roots and at the gap's critical points), else 200 samples.

    >>> from hybrid.engines.exact import PolynomialPiece
    >>> from hybrid.trace import Segment
    >>> piece = PolynomialPiece([1.0, 0.0, 0.0, 1.0], [(0, 1), (1, 1), (2, 2)], 0.0)
    >>> seg = Segment("S13", 0.0, 2.0, "exact", piece)   # x = 1, theta_slv = 0, theta_gr = t
    >>> _closest_gap(seg, (0, 1, 2), 0.5, 1.0, 0.0, "U")    # 1 - (0 - t), least at t = 0
    1.0
    """
    ix, its, itg = columns
    sign = -1.0 if reverse == "U" else 1.0
    variable = getattr(seg.evaluate, "variable", None)
    if variable is None:
        _, states = seg.sample(200, variables=columns)
        depth = states[:, 0] - x6
        inside = depth >= 0
        if not inside.any():
            return math.inf
        gap = half - k * depth[inside] + sign * (states[inside, 1] - states[inside, 2])
        return float(gap.min())
    cx, cs, cg = (list(variable(i)) for i in columns)
    n = max(len(cx), len(cs), len(cg), 1)
    cx, cs, cg = (c + [0.0] * (n - len(c)) for c in (cx, cs, cg))
    depth = [cx[0] - x6, *cx[1:]]
    gap = [sign * (s - g) - k * d for s, g, d in zip(cs, cg, depth)]
    gap[0] += half
    lo, hi = seg.t0 - seg.evaluate.t0, seg.t1 - seg.evaluate.t0
    ends = [tau for tau in (lo, hi, *real_roots(derivative(gap), lo, hi))
            if polyval(depth, tau) >= 0.0]
    ends += real_roots(depth, lo, hi)   # where the sleeve enters or leaves the gear
    return min((polyval(gap, tau) for tau in ends), default=math.inf)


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


def clutch_way_of(walls, dw: float) -> int:
    """The way (1-5) of the chamfer contacts ``walls`` ("L"/"U", in order) when the sleeve
    arrived turning ``dw = ω_slv − ω_gr`` faster than the gear (:data:`CLUTCH_WAYS`)."""
    if not walls:
        return 3
    reverse = "U" if dw >= 0 else "L"
    first_reverse = walls[0] == reverse
    both = len(set(walls)) == 2
    if first_reverse:
        return 5 if both else 4
    return 2 if both else 1


def clutch_case(trace):
    phase = _clutch_phase(trace)
    if phase is None:
        return None
    arrival, contacts = phase
    walls = ["L" if ev.edge in CLUTCH_L else "U" for ev in contacts]
    return clutch_way_of(walls, arrival.post["omega_slv"] - arrival.post["omega_gr"])


def declare(builder) -> None:
    """Declare the metrics on a model builder."""
    for name in __all__[1:]:
        builder.metric(name, globals()[name])
