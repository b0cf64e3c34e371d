"""Parameters of the AMT synchronizer model: value, unit, description and source.

The paper (Chen & Tian 2016, Appendix A) names the configuration parameters but gives no
values. Each value here is physically plausible for a passenger-car or light-truck
synchronizer; the ones marked ``calibrated`` are produced by
``hybrid calibrate amt_synchronizer --targets models/amt_synchronizer/targets.toml``
from the Sect. 4.1 narrative (docs/amt-synchronizer.md lists the residuals).
"""
from __future__ import annotations

__all__ = ["PARAMETERS", "GEOMETRY", "Spec", "published_positions"]

Spec = tuple[str, float, str, str, str]
"""(name, value, unit, description, source or reasoning)"""

PARAMETERS: tuple[Spec, ...] = (
    # -- masses and inertias (Appendix A) -------------------------------------------------
    ("m_slv", 0.899339, "kg", "mass of the sleeve", "calibrated (sleeves weigh 0.3-1.2 kg)"),
    ("m_syn", 0.08, "kg", "mass of the synchro ring", "brass/steel ring of ~90 mm diameter"),
    ("m_slid", 0.03, "kg", "mass of the sliding blocks", "three small struts/blocks"),
    ("J_out", 8.0, "kg*m^2", "equivalent moment of inertia at the transmission output shaft",
     "vehicle of 1,500 kg, 0.3 m wheels, final drive 4: 1500*0.3^2/4^2"),
    ("J_syn", 5.54935e-05, "kg*m^2", "moment of inertia of the synchro ring",
     "thin ring, 0.08 kg at ~40 mm radius"),
    ("J_in", 0.0148129, "kg*m^2", "equivalent moment of inertia at the clutch gear",
     "calibrated (clutch disc, input and counter shafts reflected: 0.005-0.03)"),
    # -- geometry (Appendix A, Figs. 2-3) -------------------------------------------------
    ("r_gr", 0.045, "m", "radius of the clutch gear (dog teeth pitch radius)",
     "passenger-car synchronizers: 35-55 mm"),
    ("r_cone", 0.040, "m", "mean radius of the cone of friction", "slightly below r_gr"),
    ("alpha_cone", 0.1134, "rad", "conical angle of synchro ring and clutch gear",
     "6.5 degrees, the usual single-cone angle"),
    ("alpha_slv", 0.7854, "rad", "inner angle of the sleeve (detent groove of the plunger)",
     "45 degrees"),
    ("alpha_gr", 0.959064, "rad", "tooth chamfer angle of sleeve, synchro ring and clutch gear, "
     "measured from the axial direction", "calibrated (the chamfer relation "
     "tan(alpha_gr) = circumferential/axial travel of Table 1)"),
    ("N", 48, "1", "tooth number of sleeve and clutch gear",
     "passenger-car sleeves: 30-50 teeth; the slot traverse of Sect. 4.1 (2.1 ms at ~35 rad/s) "
     "needs pi/N of about 0.07 rad"),
    ("zeta", 0.33, "1", "Poisson coefficient of restitution between tooth chamfers",
     "paper, Sect. 3.3"),
    ("mu_slvgr", 0.1, "1", "dynamic friction coefficient between splined teeth of sleeve "
     "and clutch gear", "lubricated steel on steel"),
    ("mu_cone", 0.1, "1", "dynamic friction coefficient between the cones of friction",
     "brass cone in transmission oil"),
    # -- axial positions of the sleeve (Appendix A), metres from neutral -----------------
    ("x1", 0.00188031, "m", "sliding block contacts the synchro ring's end face",
     "calibrated (ring starts moving at 0.0059 s)"),
    ("x2", 0.0019565, "m", "inner cone of the ring contacts the outer cone of the clutch gear",
     "calibrated (cone contact at 0.0061 s)"),
    ("x3", 0.00303928, "m", "sleeve teeth start to contact the ring's tooth chamfers",
     "calibrated; geometry sets x4 - x3 = x5 - x4 = pi*r_gr/(2*N*tan(alpha_gr))"),
    ("x6", 0.0077651, "m", "sleeve teeth start to contact the clutch gear's chamfers",
     "calibrated (first clutch impact at 0.1413 s)"),
    ("c_gr", 0.0001, "m", "circumferential clearance of the dog teeth in the clutch gear's "
     "tooth spaces (sets x7)", "0.1 mm, usual spline backlash"),
    ("x8", 0.011528, "m", "sleeve at the self-locking position of the clutch gear",
     "calibrated (done at 0.1693 s)"),
    # -- inputs, disturbances, thresholds ---------------------------------------------------
    ("Fs", 100.0, "N", "shifting force on the sleeve", "paper, Sect. 4.1"),
    ("T_fg", 1.09757, "N*m", "drag torque at the clutch gear (churning, bearings)",
     "calibrated (1-3 N*m typical)"),
    ("T_fv", 10.0, "N*m", "equivalent drag torque of the vehicle at the output shaft",
     "rolling resistance of 1,500 kg at low speed reflected through the final drive"),
    ("F_fs", 86.8666, "N", "spring force of the spring plunger (detent)",
     "calibrated (sleeve deceleration between cone contact and the ring chamfer)"),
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
