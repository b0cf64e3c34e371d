"""Parameters of the AMT synchronizer model: value, unit, description and source.

The paper (Chen & Tian 2016, Appendix A) names the configuration parameters but gives no
values. Each value here lies in the plausible range :data:`RANGES` gives with its reason
(the model is a light-commercial-vehicle AMT); the ones marked ``calibrated`` are produced by
``hybrid calibrate amt_synchronizer --targets models/amt_synchronizer/targets.toml``
from the Sect. 4.1 narrative and the Sect. 4.2 case map (docs/amt-synchronizer.md lists the
residuals).
"""
from __future__ import annotations

__all__ = ["PARAMETERS", "RANGES", "GEOMETRY", "Spec", "published_positions", "outside_ranges"]

Spec = tuple[str, float, str, str, str]
"""(name, value, unit, description, source or reasoning)"""

PARAMETERS: tuple[Spec, ...] = (
    # -- masses and inertias (Appendix A) -------------------------------------------------
    ("m_slv", 1.00901, "kg", "mass of the sleeve",
     "calibrated (a light-truck or van sleeve: RANGES)"),
    ("m_syn", 0.0516106, "kg", "mass of the synchro ring",
     "calibrated (a small brass ring: RANGES, at its lower end)"),
    ("m_slid", 0.03, "kg", "mass of the sliding blocks", "three small struts/blocks"),
    ("J_out", 8.0, "kg*m^2", "equivalent moment of inertia at the transmission output shaft",
     "vehicle of 1,500 kg, 0.3 m wheels, final drive 4: 1500*0.3^2/4^2"),
    ("J_syn", 4.94832e-05, "kg*m^2", "moment of inertia of the synchro ring",
     "calibrated (m_syn*r_cone^2 <= J_syn <= m_syn*(r_gr + 0.01)^2: constraints of "
     "the fit)"),
    ("J_in", 0.0119767, "kg*m^2", "equivalent moment of inertia at the clutch gear",
     "calibrated (clutch disc, input and counter shafts reflected: 0.005-0.03)"),
    # -- geometry (Appendix A, Figs. 2-3) -------------------------------------------------
    ("r_gr", 0.0539822, "m", "radius of the clutch gear (dog teeth pitch radius)",
     "calibrated (35-55 mm synchronizers: RANGES)"),
    ("r_cone", 0.0309642, "m", "mean radius of the cone of friction",
     "calibrated (a few millimetres inside r_gr)"),
    ("alpha_cone", 0.110898, "rad", "conical angle of synchro ring and clutch gear",
     "calibrated (6.4 degrees; single cones of 6-8 degrees)"),
    ("alpha_slv", 0.7854, "rad", "inner angle of the sleeve (detent groove of the plunger)",
     "45 degrees"),
    ("alpha_gr", 0.962653, "rad", "tooth chamfer angle of sleeve, synchro ring and clutch gear, "
     "measured from the axial direction", "calibrated (the chamfer relation "
     "tan(alpha_gr) = circumferential/axial travel of Table 1)"),
    ("N", 52, "1", "tooth number of sleeve and clutch gear",
     "Fig. 14 (Sect. 4.2): the tooth positions run over [-0.06, 0.06] rad, [-pi/N, pi/N] "
     "with pi/N = 0.0604"),
    ("zeta", 0.33, "1", "Poisson coefficient of restitution between tooth chamfers",
     "paper, Sect. 3.3"),
    ("mu_slvgr", 0.1, "1", "dynamic friction coefficient between splined teeth of sleeve "
     "and clutch gear", "lubricated steel on steel"),
    ("mu_cone", 0.127206, "1", "dynamic friction coefficient between the cones of friction",
     "calibrated (brass or sintered cone in oil: 0.06-0.13)"),
    # -- axial positions of the sleeve (Appendix A), metres from neutral -----------------
    ("x1", 0.00152668, "m", "sliding block contacts the synchro ring's end face",
     "calibrated (ring starts moving at 0.0059 s)"),
    ("x2", 0.00157715, "m", "inner cone of the ring contacts the outer cone of the clutch gear",
     "calibrated (cone contact at 0.0061 s)"),
    ("x3", 0.00233038, "m", "sleeve teeth start to contact the ring's tooth chamfers",
     "calibrated; geometry sets x4 - x3 = x5 - x4 = pi*r_gr/(2*N*tan(alpha_gr))"),
    ("x6", 0.00719587, "m", "sleeve teeth start to contact the clutch gear's chamfers",
     "calibrated (first clutch impact at 0.1413 s)"),
    ("c_gr", 0.000186792, "m", "circumferential clearance on each side of a sleeve tooth in the "
     "clutch gear's tooth space (sets x7; the chamfer walls end 2*c_gr apart)",
     "calibrated (the aligned window of Sect. 4.2)"),
    ("x8", 0.0107896, "m", "sleeve at the self-locking position of the clutch gear",
     "calibrated (done at 0.1693 s)"),
    # -- inputs, disturbances, thresholds ---------------------------------------------------
    ("Fs", 100.0, "N", "shifting force on the sleeve", "paper, Sect. 4.1"),
    ("T_fg", 0.201377, "N*m", "drag torque at the clutch gear (churning, bearings)",
     "calibrated (0.2-4 N*m: RANGES, at its lower end)"),
    ("T_fv", 10.0, "N*m", "equivalent drag torque of the vehicle at the output shaft",
     "rolling resistance of 1,500 kg at low speed reflected through the final drive"),
    ("F_fs", 27.1305, "N", "spring force of the spring plunger (detent)",
     "calibrated (a pre-synchronizing force of 27 % of Fs, near the top of RANGES: the "
     "ring timing of Sect. 4.1 pushes it there)"),
    ("eps_omega", 0.01, "rad/s", "speed difference below which sleeve and clutch gear count "
     "as synchronous (the paper's epsilon_omega -> 0+)", "small against 35 rad/s"),
    ("u_stick", 0.02, "m/s", "approach speed below which a clutch-chamfer impact is plastic "
     "and the contact persists (model's persistent-contact rule)",
     "remaining bounce series then lasts under 0.2 ms; docs/amt-synchronizer.md"),
    # -- initial conditions --------------------------------------------------------------------
    ("omega_slv0", 46.4, "rad/s", "initial rotational speed of the sleeve", "paper, Sect. 4"),
    ("omega_gr0", 81.6, "rad/s", "initial rotational speed of the clutch gear", "paper, Sect. 4"),
    ("dtheta0", 0.017, "rad", "relative tooth position theta_slv - theta_gr when the sleeve "
     "leaves the synchro ring for the clutch gear", "paper, Sect. 4.1"),
)


GEOMETRY: tuple[tuple[str, str, str], ...] = (
    ("x4", "x3 + pi*r_gr/(2*N*tan(alpha_gr))",
     "sleeve teeth on the ring's chamfers with the lug boss at a slot wall: the chamfer "
     "guards of Table 1 meet the wall position pi/(2N) there"),
    ("x5", "x3 + pi*r_gr/(N*tan(alpha_gr))",
     "sleeve engages with the synchro ring: the two chamfer walls of Table 1 meet"),
    ("x7", "x6 + (pi*r_gr/N - c_gr)/tan(alpha_gr)",
     "sleeve engages with the clutch gear: the chamfer walls of Table 2 are c_gr apart"),
)
"""Axial positions that the chamfer geometry of Tables 1-2 fixes (corrected variant: derived,
D13; the as-published variant keeps them as independent parameters)."""


def published_positions(values: dict[str, float]) -> dict[str, float]:
    """x4, x5, x7 from the geometry at the given parameter values (as_published defaults)."""
    import math
    r, n, t = values["r_gr"], values["N"], math.tan(values["alpha_gr"])
    return {"x4": values["x3"] + math.pi * r / (2 * n * t),
            "x5": values["x3"] + math.pi * r / (n * t),
            "x7": values["x6"] + (math.pi * r / n - values["c_gr"]) / t}


RANGES: dict[str, tuple[float, float, str]] = {
    # The model is a light-commercial-vehicle AMT: the printed first clutch impact
    # (0.75 -> -0.54 m/s with 1.41 N*s) needs m_slv / sin(alpha_gr) = 1.09 kg, a truck or van
    # sleeve (passenger-car sleeves weigh 0.2-0.5 kg); forces and speeds are the paper's.
    "m_slv": (0.5, 1.2, "sleeve of a light-truck or van AMT (car sleeves: 0.2-0.5 kg)"),
    "m_syn": (0.05, 0.15, "brass or steel ring of 80-110 mm outer diameter"),
    "m_slid": (0.01, 0.06, "three struts or sliding blocks with their springs"),
    "J_out": (2.0, 30.0, "vehicle of 1.5-3.5 t on 0.3-0.35 m wheels reflected through an "
              "overall ratio of 4-6"),
    "J_syn": (4.5e-5, 6.3e-4, "geometry: the ring's mass lies between r_cone and about "
              "r_gr + 10 mm, so m_syn*r_cone^2 <= J_syn <= m_syn*(r_gr + 0.01)^2; the bounds "
              "span the ranges of m_syn, r_cone and r_gr, and the two relations are "
              "constraints of the calibration"),
    "J_in": (0.005, 0.03, "clutch disc, input shaft and counter-shaft gears reflected to "
             "the clutch gear"),
    "r_gr": (0.035, 0.055, "dog-tooth pitch radius of a 35-55 mm synchronizer"),
    "r_cone": (0.030, 0.050, "mean cone radius, a few millimetres inside r_gr"),
    "alpha_cone": (0.1047, 0.1396, "single cones of 6-8 degrees (below 6 the ring "
                   "self-locks on the cone)"),
    "alpha_slv": (0.5236, 1.0472, "detent groove flanks of 30-60 degrees"),
    "alpha_gr": (0.7854, 1.1345, "dog-tooth chamfers of 45-65 degrees from the axis "
                 "(roof angles of 90-130 degrees)"),
    "N": (30, 60, "sleeve teeth of 35-55 mm synchronizers"),
    "zeta": (0.33, 0.33, "the paper's value (Sect. 3.3), not fitted"),
    "mu_slvgr": (0.05, 0.15, "lubricated steel on steel"),
    "mu_cone": (0.06, 0.13, "brass or sintered cone in transmission oil"),
    "x1": (0.0005, 0.004, "free travel of the sleeve from neutral to the ring's end face"),
    "x2": (0.0005, 0.005, "x1 plus the ring's axial play against the cone (up to 1 mm)"),
    "x3": (0.001, 0.006, "sleeve teeth to the ring's chamfer tips"),
    "x6": (0.004, 0.012, "sleeve teeth to the clutch gear's chamfer tips"),
    "c_gr": (0.00005, 0.0005, "dog-tooth clearance of 0.05-0.5 mm a side"),
    "x8": (0.008, 0.020, "full engagement depth of the sleeve"),
    "Fs": (100.0, 300.0, "the shifting forces of Sects. 4.1-4.3"),
    "T_fg": (0.2, 4.0, "oil churning and bearing drag at the clutch gear (1-3 N*m typical)"),
    "T_fv": (2.0, 30.0, "rolling and air resistance at low speed reflected to the output "
             "shaft"),
    "F_fs": (5.0, 30.0, "detent spring force: with alpha_slv = 45 degrees the "
             "pre-synchronizing force tan(alpha_slv)*F_fs is 5-30 % of the 100 N of "
             "Sect. 4.1 (typical designs: 10-20 %)"),
    "eps_omega": (0.001, 0.1, "well below the 35 rad/s of the speed difference"),
    "u_stick": (0.005, 0.05, "bounce series it absorbs last under 1 ms"),
    "omega_slv0": (46.4, 46.4, "the paper's initial state (Sect. 4)"),
    "omega_gr0": (81.6, 81.6, "the paper's initial state (Sect. 4)"),
    "dtheta0": (-0.0605, 0.0605, "one tooth pitch: [-pi/N, pi/N] at N = 52"),
}
"""Plausible range of every parameter: ``name -> (low, high, reason)``, in the units of
:data:`PARAMETERS`. The targets file fits within these bounds (a test checks that its
bounds agree and that every shipped value lies inside: :func:`outside_ranges`)."""


def outside_ranges(values: dict[str, float] | None = None) -> list[str]:
    """Names of the parameters whose value (default: the shipped one) is outside RANGES.

    >>> outside_ranges()
    []
    >>> outside_ranges({"F_fs": 86.9})   # the 4.1-only fit of 2026-12-16
    ['F_fs']
    """
    values = values or {name: value for name, value, *_ in PARAMETERS}
    return [name for name, value in values.items()
            if not RANGES[name][0] <= value <= RANGES[name][1]]

