"""The synchronizer's hybrid automaton: fifteen modes Σ1..Σ15, guards g1..g48.

Chen & Tian (2016), Sect. 3 and Appendix B, with the modes and guards the paper gives only
"with reference to" a mirror (Σ4, Σ8, Σ10, Σ12; g14-g22, g35-g37, g39, g41) written out.
Two variants share this code: ``as_published`` transcribes Tables 1-2, the text and
Appendix B as printed; ``corrected`` resolves the contradictions (docs/amt-synchronizer.md,
"Deviations", one row each; the row ids ``D1``... are cited in the comments below).

Conventions. ``phi = theta_syn - theta_slv`` is the ring's position in the hub slot: the
lug boss is at the upper slot wall at ``phi = -pi/(2N)`` (initially, Fig. 2a) and at the
lower slot wall at ``phi = +pi/(2N)`` (I7, I9). ``psi = theta_slv - theta_gr`` is the
sleeve's tooth position relative to the clutch gear. A chamfer contact is "L" (the wall
``(theta_slv - theta_X + pi/N)*r_gr <= tan(alpha_gr)*(x_slv - x_X)``, approached when the
other part turns faster than the sleeve) or "U" (the mirror wall); the paper's printed
labels upper/lower are attached to these walls in docs/amt-synchronizer.md (D8).
"""
from __future__ import annotations

from types import SimpleNamespace

import sympy as sp

from hybrid import ModelBuilder
from hybrid.impact import Body, apply_impulse, constrained_accelerations, contact_force, \
    poisson_impact

from . import metrics
from .parameters import GEOMETRY, PARAMETERS, published_positions

__all__ = ["declare", "RING_IMPACTS", "CLUTCH_IMPACTS"]

pi = sp.pi

RING_IMPACTS = frozenset({"g5", "g6", "g7", "g8", "g9", "g10", "g14", "g15", "g16", "g17", "g18",
                          "g19", "g23", "g24", "g30", "g31", "g33", "g34", "g36", "g37"})
"""Edges that are impacts of the sleeve on the synchro ring's tooth chamfers."""
CLUTCH_IMPACTS = frozenset({"g42", "g43"})
"""Restitution impacts of the sleeve on the clutch gear's tooth chamfers."""
CLUTCH_PLASTIC = frozenset({"g42s", "g43s"})
"""Plastic last impacts that start persistent (sliding) contact on a clutch chamfer."""


class _S(SimpleNamespace):
    """The model's symbols, as attributes named like the variables and parameters."""


def declare(variant: str, *, release: bool = True) -> ModelBuilder:
    """Declare the automaton of ``variant`` (``corrected`` or ``as_published``).

    ``release=False`` leaves out of ``corrected`` the edges that end the cone contact when
    the sleeve goes back behind the ring (D19), to show what Table 1 lets happen there:

    >>> from hybrid.simulation import simulate
    >>> H = declare("corrected", release=False).build()
    >>> run = simulate(H, parameters={"Fs": 200.0}, t_end=1.0)
    >>> round(run.metrics["retreat_behind_x1"] * 1000, 1)      # mm behind x1, cone loaded
    6.9
    """
    published = variant == "as_published"
    b = ModelBuilder("amt_synchronizer", variant=variant,
                     description="AMT synchronizer engaging process (Chen & Tian 2016)")
    s = _S()
    for name, unit, desc in (
            ("v_slv", "m/s", "axial speed of the sleeve"),
            ("omega_slv", "rad/s", "rotational speed of the sleeve (output shaft)"),
            ("v_syn", "m/s", "axial speed of the synchro ring"),
            ("omega_syn", "rad/s", "rotational speed of the synchro ring"),
            ("omega_gr", "rad/s", "rotational speed of the clutch gear"),
            ("x_slv", "m", "axial position of the sleeve"),
            ("theta_slv", "rad", "angle of the sleeve"),
            ("x_syn", "m", "axial position of the synchro ring"),
            ("theta_syn", "rad", "angle of the synchro ring"),
            ("theta_gr", "rad", "angle of the clutch gear")):
        setattr(s, name, b.variable(name, unit, description=desc))
    values = {name: value for name, value, *_ in PARAMETERS}
    for name, value, unit, desc, source in PARAMETERS:
        if published and name == "c_gr":
            continue
        setattr(s, name, b.parameter(name, value, unit, desc, source=source))
    positions = published_positions(values)
    for name, formula, desc in GEOMETRY:
        if published:  # Appendix A: independent parameters (D13)
            setattr(s, name, b.parameter(name, positions[name], "m", desc.split(":")[0],
                                         source=f"geometry at the defaults: {formula}"))
    if not published:
        g = {"x3": s.x3, "x6": s.x6, "r_gr": s.r_gr, "N": s.N, "alpha_gr": s.alpha_gr,
             "c_gr": s.c_gr}
        t = sp.tan(s.alpha_gr)
        s.x4 = b.auxiliary("x4", g["x3"] + pi * g["r_gr"] / (2 * g["N"] * t), "m", GEOMETRY[0][2])
        s.x5 = b.auxiliary("x5", g["x3"] + pi * g["r_gr"] / (g["N"] * t), "m", GEOMETRY[1][2])
        s.x7 = b.auxiliary("x7", g["x6"] + (pi * g["r_gr"] / g["N"] - g["c_gr"]) / t, "m",
                           GEOMETRY[2][2])

    ctx = _Context(b, s, published, release)
    ctx.declare_modes()
    ctx.declare_edges()
    b.initial("S1", {
        s.v_slv: 0, s.omega_slv: s.omega_slv0, s.v_syn: 0, s.omega_syn: s.omega_slv0,
        s.omega_gr: s.omega_gr0, s.x_slv: 0, s.theta_slv: 0, s.x_syn: s.x1,
        s.theta_syn: -pi / (2 * s.N), s.theta_gr: -s.dtheta0})
    metrics.declare(b)
    b.analysis("dtheta_sweep", title="Relative tooth position of sleeve and clutch gear "
               "(Sect. 4.2, Fig. 14)", grid={"dtheta0": "-pi/N:pi/N:100"},
               metrics=("t_sum", "I_max", "clutch_case"), x="dtheta0",
               description="100 positions over [-pi/N, pi/N] at Fs = 100 N")
    b.analysis("force_sweep", title="Shifting force (Sect. 4.3, Fig. 15)",
               grid={"Fs": "100:300:21", "dtheta0": "-pi/N:pi/N:100"},
               metrics=("t_sum", "I_max", "I_max_source"), x="Fs", group="dtheta0",
               description="21 forces from 100 to 300 N, each over the 100 tooth positions; "
               "max/min/mean over the positions")
    return b


class _Context:
    """Builds flows, invariants and edges; ``published`` selects the printed text."""

    def __init__(self, b: ModelBuilder, s: _S, published: bool, release: bool = True):
        self.b, self.s, self.published, self.release = b, s, published, release
        self.contact_forces: dict[str, sp.Symbol] = {}
        s_ = s
        self.Js = s_.J_syn + s_.J_out          # sleeve and ring turning together
        # the sleeve while the ring turns with the gear or on its own: Appendix B prints
        # J_syn + J_out there as well, counting the ring on both sides (D17)
        self.Jslv = self.Js if published else s_.J_out
        self.Jg = s_.J_in + s_.J_syn           # clutch gear and ring turning together
        self.Jall = s_.J_in + s_.J_syn + s_.J_out
        self.c = s_.r_gr * sp.cos(s_.alpha_gr)
        self.sa = sp.sin(s_.alpha_gr)
        self.ta = sp.tan(s_.alpha_gr)
        # the printed chamfer guards use tan(theta_gr), a misprint of tan(alpha_gr) (D1)
        self.t_guard = sp.tan(s_.theta_gr) if published else self.ta
        # slot walls: printed guards use pi/N, invariants pi/(2N) (D2)
        self.w_inv = pi / (2 * s_.N)
        self.w_guard = pi / s_.N if published else self.w_inv
        self.Fsyn = sp.tan(s_.alpha_slv) * s_.F_fs
        self.Tsyn = b.auxiliary("T_syn", s_.r_cone * s_.mu_cone * self.Fsyn / sp.sin(s_.alpha_cone),
                                "N*m", "dynamic frictional torque on the cones, eq. (9)")
        self.Tc = b.auxiliary("T_cone", s_.r_cone * s_.mu_cone * s_.Fs / sp.sin(s_.alpha_cone),
                              "N*m", "cone torque with the sleeve pressing the ring (Sigma9, (14))")
        self.kc = b.auxiliary("k_cone", s_.mu_cone * s_.r_cone * self.sa / sp.sin(s_.alpha_cone),
                              "m", "cone-friction angular impulse per unit chamfer impulse")

    # -- helpers --------------------------------------------------------------------------
    def flows(self, **acc) -> dict:
        s = self.s
        out = {s.x_slv: s.v_slv, s.theta_slv: s.omega_slv, s.x_syn: s.v_syn,
               s.theta_syn: s.omega_syn, s.theta_gr: s.omega_gr}
        for name in ("v_slv", "omega_slv", "v_syn", "omega_syn", "omega_gr"):
            out[getattr(s, name)] = acc.get(name, 0)
        return out

    def aux(self, name, expr, unit="", desc=""):
        return self.b.auxiliary(name, expr, unit, desc)

    # -- modes -------------------------------------------------------------------------------
    def declare_modes(self) -> None:  # noqa: C901 - one block per mode of Appendix B
        s, b, P = self.s, self.b, self.published
        Js, Jg, Jall = self.Js, self.Jg, self.Jall
        A1 = s.Fs / (s.m_slv + s.m_slid)
        A2 = s.Fs / (s.m_slv + s.m_slid + s.m_syn)
        A3 = (s.Fs - self.Fsyn) / s.m_slv
        Wv, Wg = -s.T_fv / Js, -s.T_fg / s.J_in
        Wfree = -s.T_fv / self.Jslv           # sleeve without the ring (Σ3-Σ5, D17)
        Eq = sp.Eq
        th_low = Eq(s.theta_syn, s.theta_slv + self.w_inv)
        th_up = Eq(s.theta_syn, s.theta_slv - self.w_inv)
        I13 = Eq(s.omega_slv, s.omega_syn) & Eq(s.v_syn, 0) & Eq(s.theta_slv, s.theta_syn)
        mode = b.mode
        mode("S1", label="Σ1", flow=self.flows(v_slv=A1, omega_slv=Wv, omega_syn=Wv, omega_gr=Wg),
             invariant=Eq(s.omega_syn, s.omega_slv) & Eq(s.v_syn, 0),
             description="sleeve leaves neutral under the shifting force, eq. (7)")
        mode("S2", label="Σ2", flow=self.flows(v_slv=A2, v_syn=A2, omega_slv=Wv, omega_syn=Wv,
                                              omega_gr=Wg),
             invariant=Eq(s.omega_slv, s.omega_syn) & Eq(s.v_slv, s.v_syn),
             description="sleeve, sliding block and synchro ring move together, eq. (8)")
        for mid, sign, desc in (("S3", 1, "ring turns forward relative to the sleeve, eq. (10)"),
                                ("S4", -1, "ring turns backward relative to the sleeve (mirror "
                                 "of Σ3)")):
            mode(mid, label="Σ" + mid[1:],
                 flow=self.flows(v_slv=A3, omega_slv=Wfree, omega_syn=sign * self.Tsyn / s.J_syn,
                                 omega_gr=Wg - sign * self.Tsyn / s.J_in),
                 invariant=Eq(s.v_syn, 0), description=desc)
        mode("S5", label="Σ5", flow=self.flows(v_slv=A3, omega_slv=Wfree, omega_syn=-s.T_fg / Jg,
                                              omega_gr=-s.T_fg / Jg),
             invariant=Eq(s.omega_syn, s.omega_gr) & Eq(s.v_syn, 0),
             description="ring and clutch gear synchronous, static friction on the cones, (11)")
        w6 = -(s.T_fg + s.T_fv) / Jall
        mode("S6", label="Σ6", flow=self.flows(v_slv=A3, omega_slv=w6, omega_syn=w6, omega_gr=w6),
             invariant=Eq(s.omega_slv, s.omega_syn) & Eq(s.omega_syn, s.omega_gr)
             & Eq(s.v_syn, 0) & (th_up | th_low),
             description="lug boss at a slot wall, sleeve, ring and gear turn together, (12)")
        for mid, sign, wall, desc in (
                ("S7", 1, th_low, "lug boss at the lower slot wall, ring slides on the cone, (13)"),
                ("S8", -1, th_up, "lug boss at the upper slot wall (mirror of Σ7)")):
            w = (sign * self.Tsyn - s.T_fv) / Js
            mode(mid, label="Σ" + mid[1:],
                 flow=self.flows(v_slv=A3, omega_slv=w, omega_syn=w,
                                 omega_gr=Wg - sign * self.Tsyn / s.J_in),
                 invariant=Eq(s.omega_syn, s.omega_slv) & Eq(s.v_syn, 0) & wall, description=desc)
        for mid, sign, wall, desc in (
                ("S9", 1, th_low, "sleeve stopped on the ring's chamfer, lock-out, (14)"),
                ("S10", -1, th_up, "sleeve stopped on the ring's other chamfer (mirror of Σ9)")):
            w = (sign * self.Tc - s.T_fv) / Js
            mode(mid, label="Σ" + mid[1:],
                 flow=self.flows(omega_slv=w, omega_syn=w,
                                 omega_gr=(-sign * self.Tc - s.T_fg) / s.J_in),
                 invariant=Eq(s.omega_syn, s.omega_slv) & Eq(s.v_slv, 0) & Eq(s.v_syn, 0) & wall,
                 description=desc)
        self._declare_ring_sliding()
        mode("S13", label="Σ13", flow=self.flows(v_slv=s.Fs / s.m_slv, omega_slv=Wv, omega_syn=Wv,
                                                omega_gr=Wg),
             invariant=I13, description="sleeve through the ring, moving to the clutch gear, (17)")
        w14 = -(s.T_fg + s.T_fv) / Jall
        F_t = (s.T_fg * Js - s.T_fv * s.J_in) / (s.r_gr * Jall)   # force on the tooth flanks
        # (18) adds +mu*F_t/m_slv: with F_t > 0 friction would push the sleeve on (D18)
        a14 = s.Fs / s.m_slv + (s.mu_slvgr * F_t if P else -s.mu_slvgr * sp.Abs(F_t)) / s.m_slv
        all_eq = Eq(s.omega_slv, s.omega_syn) & Eq(s.omega_syn, s.omega_gr)
        mode("S14", label="Σ14", flow=self.flows(v_slv=a14, omega_slv=w14, omega_syn=w14,
                                                omega_gr=w14),
             invariant=all_eq & Eq(s.v_syn, 0) & Eq(s.theta_slv, s.theta_syn),
             description="sleeve engaged with the clutch gear, moving to the end stop, (18)")
        mode("S15", label="Σ15", flow=self.flows(omega_slv=w14, omega_syn=w14, omega_gr=w14),
             invariant=all_eq & Eq(s.v_slv, 0) & Eq(s.v_syn, 0) & Eq(s.theta_slv, s.theta_syn),
             terminal=True, description="engaged at the self-locking position")
        if not P:
            self._declare_clutch_sliding(I13)

    def _declare_ring_sliding(self) -> None:
        """Σ11/Σ12: the sleeve slides down a ring chamfer, turning ring and gear (15)-(16)."""
        s, b = self.s, self.b
        Js = self.Jslv                         # the ring turns with the gear (D17)
        K = s.r_gr ** 2 * (sp.cos(s.alpha_gr) / self.Jg + sp.cos(s.alpha_gr) / Js) \
            + self.ta * self.sa / s.m_slv
        a1 = -s.r_gr / (self.Jg * K)
        a2 = s.r_gr / (Js * K)
        a3 = self.ta / (s.m_slv * K)
        N1 = self.aux("N1", a1 * s.T_fg + a2 * s.T_fv + a3 * s.Fs, "N",
                      "contact force on the lower ring chamfer in Σ11, eq. (16)")
        N1m = self.aux("N1_mirror", -a1 * s.T_fg - a2 * s.T_fv + a3 * s.Fs, "N",
                       "contact force on the upper ring chamfer in Σ12 (mirror of (16))")
        self.ring_forces = {"L": N1, "U": N1m}
        # (15) prints +cos(alpha)*r*N1 in the ring's equation; Newton's third law and (16)
        # need the opposite sign of the sleeve's (D4)
        ring_sign = 1 if self.published else -1
        for mid, sign, N, desc in (("S11", 1, N1, "sleeve slides down the lower ring chamfer, (15)"),
                                   ("S12", -1, N1m, "sleeve slides down the upper ring chamfer "
                                    "(mirror of Σ11)")):
            w_ring = (-s.T_fg + sign * ring_sign * self.c * N) / self.Jg
            b.mode(mid, label="Σ" + mid[1:],
                   flow=self.flows(v_slv=(s.Fs - self.sa * N) / s.m_slv,
                                   omega_slv=(sign * self.c * N - s.T_fv) / Js,
                                   omega_syn=w_ring, omega_gr=w_ring),
                   invariant=sp.Eq(s.omega_syn, s.omega_gr)
                   & sp.Eq(sign * (s.omega_slv - s.omega_syn) * s.r_gr, s.v_slv * self.ta)
                   & sp.Eq(s.v_syn, 0), description=desc)

    def clutch_bodies(self, wall: str) -> list[Body]:
        s = self.s
        k = -1 if wall == "L" else 1
        return [Body(s.v_slv, s.m_slv, self.sa), Body(s.omega_slv, self.Js, k * self.c),
                Body(s.omega_gr, s.J_in, -k * self.c)]

    def _declare_clutch_sliding(self, I13) -> None:
        """Persistent contact on a clutch-gear chamfer (D12): the limit of the bounces."""
        s, b = self.s, self.b
        free = {s.v_slv: s.Fs / s.m_slv, s.omega_slv: -s.T_fv / self.Js,
                s.omega_gr: -s.T_fg / s.J_in}
        for wall, mid, label in (("L", "slide_lower", "Σ13ᴸ"), ("U", "slide_upper", "Σ13ᵁ")):
            bodies = self.clutch_bodies(wall)
            N = self.aux(f"N2_{wall}", contact_force(bodies, free), "N",
                         f"contact force while sliding on clutch-gear chamfer {wall}")
            self.contact_forces[wall] = N
            acc = constrained_accelerations(bodies, free, N)
            k = 1 if wall == "L" else -1
            no_normal_speed = sp.Eq(s.r_gr * (s.omega_slv - s.omega_gr), k * self.ta * s.v_slv)
            b.mode(mid, label=label,
                   flow=self.flows(v_slv=acc[s.v_slv], omega_slv=acc[s.omega_slv],
                                   omega_syn=acc[s.omega_slv], omega_gr=acc[s.omega_gr]),
                   # velocity level, like the paper's I11: with no normal speed the flow
                   # keeps the sleeve on the wall it entered on
                   invariant=I13 & no_normal_speed & (s.x_slv >= s.x6),
                   description=f"sleeve slides on clutch-gear chamfer {wall} (persistent contact)")

    # -- edges -------------------------------------------------------------------------------
    def edge(self, eid, src, dst, guard, reset=None, priority=None, impulse=None, desc=""):
        self.b.edge(eid, src, dst, guard=guard, reset=reset or {},
                    priority=None if self.published else priority, impulse=impulse,
                    description=desc)

    def approaching(self, bodies) -> sp.Basic:
        """The contact closes: an impact needs a positive normal velocity (D14)."""
        if self.published:
            return sp.true
        return poisson_impact(bodies, 0).normal_velocity > 0

    def within_tooth_space(self, wall: str, other=None) -> sp.Basic:
        """A chamfer is a segment: it ends at the tooth tip ``theta_slv - other = ±pi/N``."""
        if self.published:
            return sp.true
        s = self.s
        rel = s.theta_slv - (s.theta_gr if other is None else other)
        return rel + pi / s.N >= 0 if wall == "L" else rel - pi / s.N <= 0

    def ring_contact(self, wall: str) -> sp.Basic:
        """Contact of the sleeve with ring chamfer ``wall`` (a segment, D14)."""
        return self.ring_wall(wall) & self.within_tooth_space(wall, self.s.theta_syn)

    def bouncing(self, bodies, force) -> sp.Basic:
        """Restitution impact of a closing contact: faster than ``u_stick``, or a contact that
        could not persist (force ≤ 0). Complement of :meth:`sticking` (D12, D14)."""
        if self.published:
            return sp.true
        u = poisson_impact(bodies, 0).normal_velocity
        return (u > 0) & ((u > self.s.u_stick) | (force <= 0))

    def sticking(self, bodies, force) -> sp.Basic:
        """Slow impact that starts persistent contact (D12)."""
        u = poisson_impact(bodies, 0).normal_velocity
        return (u > 0) & (u <= self.s.u_stick) & (force > 0)

    def ring_wall(self, wall: str, other=None, x0=None):
        """Guard of chamfer contact ``wall`` (L or U) between the sleeve and ring or gear."""
        s = self.s
        other = s.theta_syn if other is None else other
        x0 = s.x3 if x0 is None else x0
        if wall == "L":
            return (s.theta_slv - other + pi / s.N) * s.r_gr <= self.t_guard * (s.x_slv - x0)
        return (s.theta_slv - other - pi / s.N) * s.r_gr >= -self.t_guard * (s.x_slv - x0)

    def declare_edges(self) -> None:
        s = self.s
        dw = s.omega_slv - s.omega_gr
        # g1: sliding block meets the ring: plastic impact, eq. (6)
        block = poisson_impact([Body(s.v_slv, s.m_slv + s.m_slid, 1), Body(s.v_syn, s.m_syn, -1)], 0)
        # corrected: the block meets the ring where the ring is (x1 at first; x_syn after a
        # retreat left the ring at the cone, D19), approaching
        reach = s.x_slv >= s.x1 if self.published or not self.release \
            else (s.x_slv >= s.x_syn) & (s.v_slv > 0)
        self.edge("g1", "S1", "S2", reach, dict(block.post), impulse=block.impulse,
                  desc="sliding block contacts the ring's end face (N*s)")
        # g2-g4: the ring's cone meets the clutch gear's cone: the ring stops axially
        stop_ring = {s.v_syn: 0}
        cone = s.x_syn >= s.x2
        self.edge("g2", "S2", "S3", cone & (dw < -s.eps_omega), stop_ring, impulse=s.m_syn * s.v_syn,
                  desc="cone contact, sleeve slower than the gear (N*s)")
        self.edge("g3", "S2", "S4", cone & (dw > s.eps_omega), stop_ring, impulse=s.m_syn * s.v_syn,
                  desc="cone contact, sleeve faster than the gear (N*s)")
        reset4 = dict(stop_ring) if self.published else {s.v_syn: 0, s.omega_syn: s.omega_gr}  # D5
        self.edge("g4", "S2", "S5", cone & (sp.Abs(dw) <= s.eps_omega), reset4,
                  impulse=s.m_syn * s.v_syn, desc="cone contact, sleeve and gear synchronous (N*s)")
        self._ring_free_edges("S3", 1, ("g5", "g6", "g7", "g8", "g9", "g10", "g11", "g12", "g13"))
        self._ring_free_edges("S4", -1, ("g14", "g15", "g16", "g17", "g18", "g19", "g20", "g21",
                                         "g22"))
        self._synchronous_edges()
        self._wall_edges()
        self._clutch_edges()
        if not self.published and self.release:
            self._retreat_edges()

    # Σ3/Σ4 -------------------------------------------------------------------------------------
    def ring_free_impact(self, wall: str):
        s = self.s
        k = -1 if wall == "L" else 1
        return [Body(s.v_slv, s.m_slv, self.sa), Body(s.omega_slv, s.J_out, k * self.c),
                Body(s.omega_syn, s.J_syn, -k * self.c)]

    def _ring_free_edges(self, mode: str, sign: int, ids: tuple[str, ...]) -> None:
        """Σ3 (sign +1) or its mirror Σ4: chamfer impacts with the free ring, sync, walls."""
        s, P = self.s, self.published
        n = mode[1:]
        Jeq = s.J_syn * s.J_in / (s.J_syn + s.J_in)
        what = f"minimum chamfer impulse whose cone friction synchronizes ring and gear in Σ{n}"
        if P:
            dI3 = self.aux(f"dI3_{mode}", Jeq * sp.Abs(s.omega_gr - s.omega_syn) / self.kc,
                           "N*s", what)
        walls = ("L", "U") if sign > 0 else ("U", "L")  # the mirror swaps the chamfers
        for w, (g_sync1, g_sync2, g_none) in zip(walls, (ids[0:3], ids[3:6])):
            bodies = self.ring_free_impact(w)
            hit = poisson_impact(bodies, s.zeta)
            dI1 = self.aux(f"dI1_{mode}{w}", hit.compression, "N*s",
                           f"compression impulse, sleeve on ring chamfer {w} in Σ{n}")
            dI2 = self.aux(f"dI2_{mode}{w}", s.zeta * dI1, "N*s", "recovery impulse ζ·ΔI1")
            total = dI1 + dI2
            post = apply_impulse(bodies, total)
            ring_after = post[s.omega_syn]
            if not P:  # the speed gap the friction closes is the one the reset closes (D20)
                dI3 = self.aux(f"dI3_{mode}{w}", Jeq * sp.Abs(s.omega_gr - ring_after)
                               / self.kc, "N*s", f"{what}, chamfer {w}")
            common = (s.J_syn * ring_after + s.J_in * s.omega_gr) / (s.J_syn + s.J_in)
            sync = {s.v_slv: post[s.v_slv], s.omega_slv: post[s.omega_slv],
                    s.omega_syn: common, s.omega_gr: common}
            # too small to synchronize: the Poisson impact of Sect. 3.3 alone; the cone
            # friction keeps acting through the torque T_syn of the flow (D15)
            nosync = {s.v_slv: post[s.v_slv], s.omega_slv: post[s.omega_slv],
                      s.omega_syn: ring_after}
            contact = self.ring_contact(w) & self.approaching(bodies)
            prio = 3 if w == walls[0] else 4
            low = dI1 <= dI3 if P else dI1 < dI3                                            # D3
            self.edge(g_sync1, mode, "S5", contact & (dI3 <= dI1), sync, prio, total,
                      f"chamfer {w} impact, ring synchronized with the gear in compression (N*s)")
            self.edge(g_sync2, mode, "S5", contact & low & (dI3 <= total), sync, prio, total,
                      f"chamfer {w} impact, ring synchronized with the gear in recovery (N*s)")
            self.edge(g_none, mode, mode, contact & (dI3 > total), nosync, prio, total,
                      f"chamfer {w} impact, ring not synchronized (N*s)")
        g_gear, g_wall, g_through = ids[6:9]
        self.edge(g_gear, mode, "S5", sp.Eq(s.omega_syn, s.omega_gr), {}, 1,
                  desc="ring synchronous with the clutch gear before any chamfer contact")
        wall_mode, wall_pos = ("S7", self.w_guard) if sign > 0 else ("S8", -self.w_guard)
        self.edge(g_wall, mode, wall_mode, sp.Eq(s.theta_syn, s.theta_slv + wall_pos),
                  {s.omega_syn: s.omega_slv}, 2, s.J_syn * sp.Abs(s.omega_syn - s.omega_slv),
                  "lug boss hits the slot wall (angular impulse, N*m*s)")
        self.edge(g_through, mode, "S13", sp.Eq(s.theta_syn, s.theta_slv) & (s.x_slv >= s.x5),
                  self.arrival_reset(), 0, s.J_syn * sp.Abs(s.omega_syn - s.omega_slv),
                  "sleeve passes the ring exactly aligned (angular impulse, N*m*s)")

    def arrival_reset(self) -> dict:
        """Reset when the sleeve leaves the ring for the clutch gear (D6, D10)."""
        s = self.s
        reset = {s.omega_syn: s.omega_slv, s.theta_gr: s.theta_slv - s.dtheta0}
        if not self.published:
            reset[s.theta_syn] = s.theta_slv
        return reset

    # Σ5, Σ6 ---------------------------------------------------------------------------------------
    def coupled_impact(self, wall: str):
        """Sleeve against ring and gear turning together (Σ5, Σ6)."""
        s = self.s
        k = -1 if wall == "L" else 1
        return [Body(s.v_slv, s.m_slv, self.sa), Body(s.omega_slv, s.J_out, k * self.c),
                Body(s.omega_syn, self.Jg, -k * self.c)]

    def coupled_reset(self, wall: str, mode: str):
        s = self.s
        bodies = self.coupled_impact(wall)
        hit = poisson_impact(bodies, s.zeta)
        dI1 = self.aux(f"dI1_{mode}{wall}", hit.compression, "N*s",
                       f"compression impulse, sleeve on chamfer {wall} of ring and gear in "
                       f"Σ{mode[1:]}")
        total = (1 + s.zeta) * dI1
        post = apply_impulse(bodies, total)
        return {s.v_slv: post[s.v_slv], s.omega_slv: post[s.omega_slv],
                s.omega_syn: post[s.omega_syn], s.omega_gr: post[s.omega_syn]}, total

    def _synchronous_edges(self) -> None:
        s, w = self.s, self.w_guard
        for eid, wall, prio in (("g23", "L", 5), ("g24", "U", 6)):
            reset, total = self.coupled_reset(wall, "S5")
            closing = self.bouncing(self.coupled_impact(wall), self.ring_forces[wall])
            self.edge(eid, "S5", "S5", self.ring_contact(wall) & closing, reset, prio, total,
                      f"chamfer {wall} impact, ring and gear stay synchronous (N*s)")
            if not self.published:
                self._ring_plastic_edge(eid, wall)
        self.edge("g25", "S5", "S7", sp.Eq(s.theta_syn, s.theta_slv + w) & (s.omega_syn > s.omega_slv),
                  {s.omega_syn: s.omega_slv}, 2, s.J_syn * sp.Abs(s.omega_syn - s.omega_slv),
                  "lug boss hits the lower slot wall (angular impulse, N*m*s)")
        self.edge("g26", "S5", "S8", sp.Eq(s.theta_syn, s.theta_slv - w) & (s.omega_syn < s.omega_slv),
                  {s.omega_syn: s.omega_slv}, 2, s.J_syn * sp.Abs(s.omega_syn - s.omega_slv),
                  "lug boss hits the upper slot wall (angular impulse, N*m*s)")
        same = sp.Eq(s.omega_syn, s.omega_slv)
        self.edge("g27", "S5", "S6",
                  (sp.Eq(s.theta_syn, s.theta_slv - w) & same & (s.T_fg >= 0))
                  | (sp.Eq(s.theta_syn, s.theta_slv + w) & same & (s.T_fg <= 0)), {}, 1,
                  desc="synchronous with the sleeve exactly at a slot wall")
        self.edge("g28", "S5", "S13", sp.Eq(s.theta_syn, s.theta_slv) & (s.x_slv >= s.x5),
                  self.arrival_reset(), 0, s.J_syn * sp.Abs(s.omega_syn - s.omega_slv),
                  "sleeve passes the ring exactly aligned (angular impulse, N*m*s)")
        self.edge("g29", "S6", "S5", (sp.Eq(s.theta_syn, s.theta_slv - w) & (s.T_fg < 0))
                  | (sp.Eq(s.theta_syn, s.theta_slv + w) & (s.T_fg > 0)), {}, 1,
                  desc="pressure between lug boss and slot wall vanishes")
        for eid, wall, pos in (("g30", "U", -w), ("g31", "L", w)):
            reset, total = self.coupled_reset(wall, "S6")
            self.edge(eid, "S6", "S5", sp.Eq(s.theta_syn, s.theta_slv + pos) & (s.x_slv >= s.x4)
                      & self.approaching(self.coupled_impact(wall)),
                      reset, 0, total, f"chamfer {wall} impact lifts the lug boss off the wall (N*s)")

    def _ring_plastic_edge(self, eid: str, wall: str) -> None:
        """Slow impact on a chamfer of ring and gear in Σ5: plastic, then Σ11/Σ12 (D12)."""
        s = self.s
        bodies = self.coupled_impact(wall)
        hit = poisson_impact(bodies, s.zeta)
        slide = "S11" if wall == "L" else "S12"
        c = hit.compressed
        self.edge(f"{eid}s", "S5", slide,
                  self.ring_contact(wall) & self.sticking(bodies, self.ring_forces[wall]),
                  {s.v_slv: c[s.v_slv], s.omega_slv: c[s.omega_slv],
                   s.omega_syn: c[s.omega_syn], s.omega_gr: c[s.omega_syn]},
                  3 if wall == "L" else 4, hit.compression,
                  f"slow impact on chamfer {wall} of ring and gear: plastic, the sleeve "
                  f"slides on (N*s)")
        self.edge(f"lift_{slide}", slide, "S5", s.x_slv <= s.x3, {}, None,
                  desc="sleeve slides back up past the ring's tooth tip and lifts off")

    # Σ7-Σ12 -----------------------------------------------------------------------------------------
    def _wall_edges(self) -> None:
        s = self.s
        for mode, sign, (g_gear, g_sync, g_stop), stop_mode in (
                ("S7", 1, ("g32", "g33", "g34"), "S9"), ("S8", -1, ("g35", "g36", "g37"), "S10")):
            n = mode[1:]
            # the ring is held at the slot wall: the chamfer impulse stops the sleeve axially
            dI1 = self.aux(f"dI1_{mode}", s.m_slv * s.v_slv / self.sa, "N*s",
                           f"compression impulse, sleeve on the ring held at the wall (Σ{n})")
            dI2 = self.aux(f"dI2_{mode}", s.zeta * dI1, "N*s", "recovery impulse ζ·ΔI1")
            dI3 = self.aux(f"dI3_{mode}", s.J_in * sp.Abs(s.omega_gr - s.omega_syn) / self.kc,
                           "N*s", f"chamfer impulse whose cone friction synchronizes the gear "
                           f"(Σ{n})")
            on_chamfer = (s.x_slv >= s.x4) & (sp.true if self.published else s.v_slv > 0)
            self.edge(g_gear, mode, "S5", sp.Eq(s.omega_syn, s.omega_gr), {}, 0,
                      desc="ring (with the sleeve) synchronous with the clutch gear")
            self.edge(g_sync, mode, "S5", on_chamfer & (dI1 + dI2 >= dI3),
                      {s.v_slv: -s.zeta * s.v_slv, s.omega_gr: s.omega_syn}, 1, dI1 + dI2,
                      "chamfer impact synchronizes ring and gear (N*s)")
            self.edge(g_stop, mode, stop_mode, on_chamfer & (dI1 + dI2 < dI3), {s.v_slv: 0}, 1,
                      dI1, "chamfer impact stops the sleeve: lock-out (N*s)")
        self.edge("g38", "S9", "S11", sp.Eq(s.omega_slv, s.omega_gr), {},
                  desc="sleeve and clutch gear synchronous: lock-out removed")
        self.edge("g39", "S10", "S12", sp.Eq(s.omega_slv, s.omega_gr), {},
                  desc="sleeve and clutch gear synchronous: lock-out removed")
        for eid, mode in (("g40", "S11"), ("g41", "S12")):
            self.edge(eid, mode, "S13", s.x_slv >= s.x5, self.arrival_reset(), None,
                      s.J_syn * sp.Abs(s.omega_syn - s.omega_slv),
                      "sleeve engages with the ring (angular impulse, N*m*s)")

    def _retreat_edges(self) -> None:
        """The sleeve going back: the sliding block leaves the ring, or the ring's lug boss
        meets the slot wall while the sleeve slides back up a ring chamfer (D19, D21)."""
        s = self.s
        for mode in ("S3", "S4", "S5", "S6", "S7", "S8"):
            self.edge(f"back_{mode}", mode, "S1", (s.x_slv <= s.x_syn) & (s.v_slv < 0),
                      {s.omega_syn: s.omega_slv}, 8, s.J_syn * sp.Abs(s.omega_syn - s.omega_slv),
                      "sleeve back behind the ring's end face: the sliding block takes the "
                      "ring's axial force off, the cone torque stops (angular impulse, N*m*s)")
        for mode, wall_mode, pos in (("S11", "S7", self.w_inv), ("S12", "S8", -self.w_inv)):
            self.edge(f"wall_{mode}", mode, wall_mode,
                      sp.Eq(s.theta_syn, s.theta_slv + pos) & (s.v_slv < 0),
                      {s.omega_syn: s.omega_slv}, 0, s.J_syn * sp.Abs(s.omega_syn - s.omega_slv),
                      "sleeve slides back up the ring chamfer until the lug boss meets the slot "
                      "wall (angular impulse, N*m*s)")

    # Σ13-Σ15 ---------------------------------------------------------------------------------------
    def _clutch_edges(self) -> None:
        s, P = self.s, self.published
        dw = s.omega_slv - s.omega_gr
        for eid, wall, prio in (("g42", "L", 3), ("g43", "U", 4)):
            bodies = self.clutch_bodies(wall)
            hit = poisson_impact(bodies, s.zeta)
            dI1 = self.aux(f"dI1_S13{wall}", hit.compression, "N*s",
                           f"compression impulse on clutch-gear chamfer {wall}, eq. (4)")
            total = (1 + s.zeta) * dI1
            post = apply_impulse(bodies, total)
            reset = {s.v_slv: post[s.v_slv], s.omega_slv: post[s.omega_slv],
                     s.omega_syn: post[s.omega_slv], s.omega_gr: post[s.omega_gr]}
            contact = self.ring_wall(wall, s.theta_gr, s.x6) & self.within_tooth_space(wall)
            force = self.contact_forces.get(wall, sp.Integer(1))
            self.edge(eid, "S13", "S13", contact & self.bouncing(bodies, force), reset, prio, total,
                      f"impact on clutch-gear chamfer {wall}, eqs. (4)-(5) (N*s)")
            if not P:
                self._plastic_edge(eid, wall, bodies, hit, contact, dI1)
        back = s.x_slv <= s.x5
        self.edge("g44", "S13", "S3", back & (dw < -s.eps_omega), {}, 5,
                  desc="sleeve knocked back into the ring, slower than the gear")
        self.edge("g45", "S13", "S4", back & (dw > s.eps_omega), {}, 5,
                  desc="sleeve knocked back into the ring, faster than the gear")
        self.edge("g46", "S13", "S5", back & (sp.Abs(dw) <= s.eps_omega),
                  {} if P else {s.omega_syn: s.omega_gr}, 5,                               # D5
                  desc="sleeve knocked back into the ring, synchronous")
        engage = {s.omega_gr: s.omega_slv}
        turn = s.J_in * sp.Abs(s.omega_gr - s.omega_slv)
        self.edge("g47", "S13", "S14", s.x_slv >= s.x7, engage, 0, turn,
                  "sleeve engages with the clutch gear (angular impulse, N*m*s)")
        self.edge("g48", "S14", "S15", s.x_slv >= s.x8, {s.v_slv: 0}, None, s.m_slv * s.v_slv,
                  "sleeve reaches the self-locking position (N*s)")
        if not P:
            pitch = 2 * pi / s.N
            psi = s.theta_slv - s.theta_gr
            self.edge("w13lo", "S13", "S13", (psi + pi / s.N <= 0) & (psi + 3 * pi / s.N > 0)
                      & (s.omega_slv < s.omega_gr),
                      {s.theta_gr: s.theta_gr - pitch}, 6,
                      desc="sleeve tooth passes to the next tooth space of the gear (D11)")
            self.edge("w13hi", "S13", "S13", (psi - pi / s.N >= 0) & (psi - 3 * pi / s.N < 0)
                      & (s.omega_slv > s.omega_gr),
                      {s.theta_gr: s.theta_gr + pitch}, 6,
                      desc="sleeve tooth passes to the previous tooth space of the gear (D11)")

    def _plastic_edge(self, eid, wall, bodies, hit, contact, dI1) -> None:
        """Slow last impact on a clutch chamfer: plastic, then sliding contact (D12)."""
        s = self.s
        slide = "slide_lower" if wall == "L" else "slide_upper"
        N = self.contact_forces[wall]
        compressed = hit.compressed
        reset = {s.v_slv: compressed[s.v_slv], s.omega_slv: compressed[s.omega_slv],
                 s.omega_syn: compressed[s.omega_slv], s.omega_gr: compressed[s.omega_gr]}
        self.edge(f"{eid}s", "S13", slide,
                  contact & self.sticking(bodies, N), reset,
                  1 if wall == "L" else 2, dI1,
                  f"slow impact on clutch-gear chamfer {wall}: plastic, contact persists (N*s)")
        suffix = "l" if wall == "L" else "u"
        self.edge(f"g47{suffix}", slide, "S14", s.x_slv >= s.x7, {s.omega_gr: s.omega_slv}, None,
                  s.J_in * sp.Abs(s.omega_gr - s.omega_slv),
                  "sleeve slides off the chamfer into the tooth space: engaged (N*m*s)")
        self.edge(f"lift_{suffix}", slide, "S13", s.x_slv <= s.x6, {}, None,
                  desc="sleeve slides back past the chamfer tip and lifts off")
