"""Every point where the ``corrected`` variant departs from the printed paper, with its reason.

Each row names the edges and modes it touches and the checks whose findings on the
``as_published`` variant it explains; docs/amt-synchronizer.md renders the table and maps
each finding of ``hybrid check amt_synchronizer:as_published`` to its rows.
"""
from __future__ import annotations

__all__ = ["DEVIATIONS", "Deviation", "explaining"]

from dataclasses import dataclass


@dataclass(frozen=True)
class Deviation:
    id: str
    printed: str
    model: str
    reason: str
    edges: frozenset[str] = frozenset()
    modes: frozenset[str] = frozenset()
    checks: frozenset[str] = frozenset()
    """Checks whose findings on the published variant this row explains."""


def _d(id, printed, model, reason, edges=(), modes=(), checks=()):
    return Deviation(id, printed, model, reason, frozenset(edges), frozenset(modes),
                     frozenset(checks))


CHAMFER_EDGES = ("g5", "g6", "g7", "g8", "g9", "g10", "g14", "g15", "g16", "g17", "g18", "g19",
                 "g23", "g24", "g42", "g43")

DEVIATIONS: tuple[Deviation, ...] = (
    _d("D1", "chamfer guards g5-g10, g23, g24 (Table 1) and g42, g43 (Table 2) use tan(θgr)",
       "tan(αgr), in these guards and their mirrors g14-g19",
       "θgr is the clutch gear's angle, a state variable; the chamfer slope is the tooth chamfer "
       "angle αgr of Appendix A. With tan(θgr) the contact depth would change as the gear turns "
       "and be undefined at θgr = π/2; the guard is also no longer polynomial in the state.",
       CHAMFER_EDGES, ("S3", "S4", "S5", "S13"),
       ("structure", "determinism", "coverage", "resets", "graph", "zeno")),
    _d("D2", "slot walls at θsyn = θslv ± π/N in g12, g25, g26, g27, g29, g30, g31",
       "± π/(2N), as in I6, I7, I9 (and the mirrors g21, I8, I10)",
       "Sect. 2.1: the slot is one tooth thickness wider than the lug boss, so θslv − θsyn ranges "
       "over [−π/(2N), π/(2N)]; the invariants I6, I7, I9 agree. With π/N the edges into Σ6, Σ7, "
       "Σ8 land outside their target invariants, and g29-g31 can never fire inside I6 (Σ6 "
       "becomes a trap).",
       ("g12", "g21", "g25", "g26", "g27", "g29", "g30", "g31"), ("S5", "S6", "S7", "S8"),
       ("resets", "graph", "coverage", "determinism", "zeno")),
    _d("D3", "g6, g9: ΔI1 ≤ ΔI3 ≤ ΔI1 + ΔI2 while g5, g8 have ΔI3 ≤ ΔI1",
       "ΔI1 < ΔI3 ≤ ΔI1 + ΔI2 (and the mirrors g15, g18)",
       "at ΔI3 = ΔI1 both g5 and g6 (g8 and g9) hold: two next steps. The published variant's "
       "checker cannot decide it while D1 makes the guards transcendental.",
       ("g5", "g6", "g8", "g9", "g14", "g15", "g17", "g18"), ("S3", "S4"), ("determinism",)),
    _d("D4", "(15): ω̇syn = (−Tfg + cos(αgr)·rgr·N1)/(Jin + Jsyn)",
       "−cos(αgr)·rgr·N1 (and the mirror in Σ12)",
       "the chamfer force acts on sleeve and ring in opposite directions (Newton's third law); "
       "(16) for N1 is derived with the minus sign. With the printed plus, the flow of Σ11 "
       "violates its own invariant I11: the Lie derivative of (ωslv − ωsyn)·rgr − vslv·tan(αgr) "
       "is −17.6 m·rad/s² at the default parameters.",
       (), ("S11", "S12"), ("flows",)),
    _d("D5", "g4 (v′syn := 0) and g46 (no reset) enter Σ5 with ωsyn = ωslv",
       "also ω′syn := ωgr",
       "I5 requires ωsyn = ωgr, but the guards only give |ωslv − ωgr| ≤ εω: the reset lands "
       "outside I5 whenever 0 < |ωslv − ωgr| ≤ εω (εω → 0⁺ makes the two equal in the limit).",
       ("g4", "g46"), ("S2", "S5", "S13"), ("resets",)),
    _d("D6", "g40, g41: only ω′syn := ωslv",
       "also θ′syn := θslv",
       "I13 requires θslv = θsyn; Table 1 has no position constraint in Σ11/Σ12 that would "
       "imply it at xslv ≥ x5, so the reset lands outside I13.",
       ("g40", "g41"), ("S11", "S12", "S13"), ("resets",)),
    _d("D7", "no priorities", "priorities where guards overlap (info findings)",
       "beyond the chamfer apex both chamfer guards hold, an equality guard (ωsyn = ωgr, a wall) "
       "can coincide with a contact, and g47 overlaps g42/g43: the printed model has two next "
       "steps there. Exact alignment (g13, g22, g28) and engagement (g47) win over impacts; "
       "synchronization (g11) over walls (g12) over chamfer L over chamfer U; Σ13's knock-back "
       "g44-g46 over the tooth-space wraps.",
       ("g11", "g12", "g13", "g20", "g21", "g22", "g26", "g27", "g32", "g33", "g34", "g35",
        "g36", "g37", "g47"), ("S3", "S4", "S5", "S7", "S8", "S13"), ("determinism", "zeno")),
    _d("D8", "Sect. 3.4.1 calls g5-g7 and g23 'upper' chamfers; Sect. 3.4.2 calls g42 'upper'",
       "edges named by the wall their guard describes: L (the printed g5/g23/g42 formula) and U",
       "the guard formulas, I7/Σ7 (the lug boss at the lower wall meets the g5-type wall at x4) "
       "and Sect. 3.3 (g42 is the lower chamfer of eq. (4)) make the printed g5/g23/g42 walls "
       "the lower chamfers: the text's labels are swapped. Behaviour follows the formulas; "
       "only the descriptions change."),
    _d("D9", "Sect. 2.1: Δθslv–syn = −π/(2N) at the upper slot wall",
       "Table 1's convention: θsyn − θslv = −π/(2N) at the upper wall, +π/(2N) at the lower",
       "I7 and I9 (lower wall θsyn = θslv + π/(2N)) and the forward rotation of the ring in Σ3 "
       "(ωsyn > ωslv) fix the sign; Sect. 2.1 states it the other way round."),
    _d("D10", "Δθslv–gr is an input (Sects. 4.1-4.2) but no edge sets it",
       "arrival edges g13, g22, g28, g40, g41 set θ′gr := θslv − dtheta0 (both variants)",
       "sleeve and clutch gear turn many pitches relative to each other before they meet; the "
       "model takes the relative tooth position at the instant the sleeve leaves the ring for "
       "the clutch gear as the parameter dtheta0, as the paper's sweep does.",
       ("g13", "g22", "g28", "g40", "g41")),
    _d("D11", "no periodicity of the tooth position",
       "Σ13 edges w13lo, w13hi shift θgr by one pitch 2π/N when the sleeve tooth passes to the "
       "next tooth space before the chamfer tips (xslv < x6)",
       "the chamfer guards of Table 2 describe one tooth space; without the shift a drifting "
       "sleeve would 'hit' a chamfer that is a pitch away (DESIGN: keep guards polynomial, "
       "shift the angle by an edge).", ("w13lo", "w13hi"), ("S13",)),
    _d("D12", "Poisson impacts only: with ζ = 0.33 and constant Fs the chamfer impacts repeat "
       "without end (Zeno)",
       "an impact whose approach speed u is at most u_stick is plastic and the contact persists: "
       "clutch gear: modes slide_lower, slide_upper (edges g42s, g43s, g47l, g47u, lift_l, "
       "lift_u); ring and gear in Σ5: g23s, g24s into the paper's sliding modes Σ11, Σ12 "
       "(lift_S11, lift_S12 back)",
       "the bounces after such an impact would last at most 2ζu/((1−ζ)·a_n) (a_n: the normal "
       "acceleration pressing the contact, about 100 m/s² at Fs = 100 N): under 0.2 ms for "
       "u_stick = 0.02 m/s, and their limit is sustained contact with the same total impulse. "
       "The paper uses the same pattern for the ring (Σ7 → Σ9, v′slv := 0).",
       ("g42s", "g43s", "g47l", "g47u", "lift_l", "lift_u", "g23s", "g24s", "lift_S11",
        "lift_S12"), ("slide_lower", "slide_upper")),
    _d("D13", "x4, x5, x7 are independent parameters (Appendix A)",
       "derived: x4 = x3 + π·rgr/(2N·tan αgr), x5 = x3 + π·rgr/(N·tan αgr), "
       "x7 = x6 + (π·rgr/N − c_gr)/tan αgr, with a new clearance c_gr",
       "the chamfer guards of Tables 1-2 fix where the sleeve meets a chamfer with the ring at "
       "a wall (x4), where the two ring chamfers meet (x5) and where the clutch chamfers open "
       "to the tooth space (x7); independent values contradict the guards (a contact at x4 "
       "that the chamfer geometry places elsewhere)."),
    _d("D14", "impact guards are contact positions only",
       "every impact edge also requires the contact to close (normal velocity u > 0; restitution "
       "impacts that have a plastic alternative u > u_stick), and to lie on the chamfer segment "
       "(the wall ends at the tooth tip); the wraps require the direction of the drift",
       "without it an impact guard holds at states where the parts separate or beyond the tooth "
       "tip, a resting contact would 'impact' with zero impulse again and again, and the "
       "checker finds cycles that jump forever without time passing (livelocks)."),
    _d("D15", "ΔI3, 'the minimum impact impulse to synchronize the synchro ring and clutch gear', "
       "has no formula; the resets of g5-g10, g33, g34 are 'according to the impact model'",
       "the chamfer impulse's axial part presses the ring onto the cone, a friction impulse "
       "k_cone·ΔI with k_cone = μcone·rcone·sin αgr / sin αcone; ΔI3 = Jeq·|ωgr − ωsyn| / k_cone "
       "(Jeq = Jsyn·Jin/(Jsyn + Jin); Σ7/Σ8: Jin). Synchronizing impacts leave ring and gear at "
       "their common speed; the others are Poisson impacts of sleeve and ring alone",
       "Sect. 3.4.1: the impact 'slows down the rotation of the clutch gear' through the ring; "
       "the only mechanism that couples ring and gear is the cone friction. A smaller friction "
       "impulse is left to the torque Tsyn of the flow (adding it inside the impact re-closes "
       "the chamfer contact at once).",
       ("g5", "g6", "g7", "g8", "g9", "g10", "g14", "g15", "g16", "g17", "g18", "g19", "g33",
        "g34", "g36", "g37")),
    _d("D16", "flows not printed: ω̇syn where the invariant couples it to ωslv or ωgr, v̇syn, "
       "θ̇ = ω, ẋ = v, and all speeds in Σ6, Σ14, Σ15",
       "written to preserve each mode's invariants (both variants)",
       "Appendix B lists only the equations that differ between modes; the invariants fix the "
       "rest (test: every equality invariant has a zero Lie derivative on the invariant)."),
    _d("D17", "Appendix B: ω̇slv = −Tfv/(Jsyn + Jout) in Σ3 and Σ5 (10), and Jsyn + Jout for "
       "the sleeve in Σ11 (15)-(16), while the ring turns on its own (Σ3: ω̇syn = Tsyn/Jsyn) or "
       "with the clutch gear (Σ5, Σ11: Jin + Jsyn)",
       "the sleeve alone, Jout, in Σ3, Σ4, Σ5, Σ11, Σ12 (and in K, a2 of (16))",
       "the ring's inertia is counted on both sides: once with the part it turns with, once "
       "with the sleeve. The effect is small (Jsyn/Jout below 1e-4) but the equations are "
       "wrong.", (), ("S3", "S4", "S5", "S11", "S12")),
    _d("D18", "(18): v̇slv = Fs/mslv + μslvgr·Ft/mslv, Ft = (Tfg·(Jsyn + Jout) − Tfv·Jin)/(rgr·"
       "(Jin + Jsyn + Jout))",
       "Fs/mslv − μslvgr·|Ft|/mslv",
       "Ft is the force on the tooth flanks that makes sleeve and gear turn together; the "
       "friction it causes opposes the sleeve's axial motion. With the printed plus and Ft > 0 "
       "(Tfg·Jout > Tfv·Jin at the defaults) friction would push the sleeve on. The effect is "
       "small (0.03 against 111 m/s²), the sign wrong.", (), ("S14",)),
    _d("D19", "no guard ends the cone contact when the sleeve goes back: Σ3-Σ8 keep Fsyn and "
       "Tsyn (Σ7) whatever xslv",
       "edges back_S3 ... back_S8 to Σ1 when the sleeve is back at the ring's end face "
       "(xslv ≤ xsyn, vslv < 0; ω′syn := ωslv); g1 then meets the ring where it is "
       "(xslv ≥ xsyn, vslv > 0; at the start xsyn = x1, as printed)",
       "behind the ring's end face the detent takes the sliding block back with the sleeve, "
       "so nothing presses the ring onto the cone: Fsyn and the cone torque vanish. Without "
       "the edges a sleeve that rebounds from the ring chamfer (g23: vslv 0.86 → −1.72 m/s at "
       "Fs = 130 N, the lowest force where it happens at the shipped parameters) travels "
       "back behind neutral (12.6 mm behind x1 at 130 N, 6.9 mm at 200 N) while Σ7 still "
       "brakes the clutch gear (metric retreat_behind_x1).",
       ("g1", "back_S3", "back_S4", "back_S5", "back_S6", "back_S7", "back_S8"),
       ("S3", "S4", "S5", "S6", "S7", "S8")),
    _d("D20", "ΔI3 compares with the ring's pre-impact speed ωsyn, while the synchronizing "
       "resets average the post-impact ring speed with ωgr; g5 and g6 (g8, g9) have the same "
       "reset",
       "ΔI3 = Jeq·|ωgr − ω⁺syn|/k_cone with ω⁺syn the ring's speed after the Poisson impulse "
       "(auxiliaries dI3_S3L, dI3_S3U and mirrors); the shared reset is kept",
       "the friction impulse has to close the gap the reset closes: Jsyn·|ω⁺syn − ωcommon| = "
       "Jeq·|ω⁺syn − ωgr|. Whether friction locks ring and gear in the compression or the "
       "recovery phase then changes only which guard fires, not the state after the impact: "
       "the model applies the whole Poisson impulse to sleeve and ring and the friction after "
       "it, so the equal resets of g5 and g6 are consistent.",
       ("g5", "g6", "g8", "g9", "g14", "g15", "g17", "g18"), ("S3", "S4")),
    _d("D21", "Σ11/Σ12 end only at x5 (g40, g41); the model's lift edges lift_S11, lift_S12 "
       "(sleeve back past the ring's chamfer tips, xslv ≤ x3) need the ring to pass through "
       "its slot wall",
       "edges wall_S11 → Σ7, wall_S12 → Σ8 when the sleeve slides back until the lug boss "
       "meets the slot wall (θsyn = θslv ± π/(2N), vslv < 0; ω′syn := ωslv)",
       "on a ring chamfer the lug boss reaches its slot wall at x4 (that is how x4 is "
       "defined), and a chamfer contact of ring and gear (g23, g24, g23s, g24s) starts at "
       "xslv ≥ x4 for the same reason: sliding back, the sleeve meets the wall before x3, so "
       "lift_S11 and lift_S12 cannot fire (kept, unreachable). Σ11/Σ12 had no edge for the "
       "wall and let the ring pass through it.",
       ("wall_S11", "wall_S12", "lift_S11", "lift_S12"), ("S11", "S12")),
)


def explaining(check: str, mode: str | None, edges: list[str], message: str = "") -> list[str]:
    """Ids of the rows that explain a finding of ``check`` at ``mode``/``edges``.

    Findings the checker could not decide because of the printed tan(θgr) belong to D1.
    """
    if "tan(theta_gr)" in message:
        return ["D1"]
    out = []
    for d in DEVIATIONS:
        if check not in d.checks:
            continue
        if (set(edges) & d.edges) if edges else (mode in d.modes):
            out.append(d.id)
    return out
