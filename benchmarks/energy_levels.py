"""The relative energy of sleeve and clutch gear along simulated runs of Σ13 (not a test).

Usage::

    python benchmarks/energy_levels.py            # 11 forces x 201 tooth positions

In the coordinates x (sleeve travel) and psi = theta_slv - theta_gr, Σ13's flow conserves
E = m v^2/2 + mu w^2/2 - Fs x - mu beta psi (w = omega_slv - omega_gr, mu the reduced
inertia of sleeve side and gear, beta the relative deceleration of the drag torques);
impacts lose energy, sliding keeps it, a tooth change w13hi raises it by mu beta 2 pi/N.
Below the level E_tip = -(Fs - mu beta t/r) x6 - mu beta (pi/N + t x6/r) (t = tan alpha_gr,
r = r_gr) no state inside a tooth space can reach x <= x6 again. Prints mu beta, the
energy a tooth change adds, how many runs get below E_tip and after how many events, and
whether any run fires a knock-back, lift or tooth change after it did (it must not).
"""
from __future__ import annotations

import collections
import math

import numpy as np

from hybrid import load_model, simulate

COMPLEX = {"S13", "slide_lower", "slide_upper"}
ESCAPES = {"w13hi", "w13lo", "lift_u", "lift_l", "g44", "g45", "g46"}


def main() -> None:
    H = load_model("amt_synchronizer")
    p = H.parameter_values
    m, Jin, r, N, x6 = p["m_slv"], p["J_in"], p["r_gr"], p["N"], p["x6"]
    Js, t = p["J_syn"] + p["J_out"], math.tan(p["alpha_gr"])
    mu = Js * Jin / (Js + Jin)
    mub = (Js * p["T_fg"] - Jin * p["T_fv"]) / (Js + Jin)
    print(f"mu = {mu:.6g} kg*m^2, mu*beta = {mub:.6g} N*m, a tooth change adds "
          f"{mub * 2 * math.pi / N:.4g} J")

    def energy(s, Fs):
        w, psi = s["omega_slv"] - s["omega_gr"], s["theta_slv"] - s["theta_gr"]
        return 0.5 * m * s["v_slv"] ** 2 + 0.5 * mu * w ** 2 - Fs * s["x_slv"] - mub * psi

    def tip(Fs):
        return -(Fs - mub * t / r) * x6 - mub * (math.pi / N + t * x6 / r)

    below, escapes, runs = collections.Counter(), 0, 0
    for Fs in np.linspace(100, 300, 11):
        for d in np.linspace(-math.pi / N, math.pi / N, 201):
            events = simulate(H, parameters={"Fs": Fs, "dtheta0": d}).events
            start = next(i for i, e in enumerate(events)
                         if e.target == "S13" and e.source not in COMPLEX)
            runs += 1
            entered = None
            for k, e in enumerate(events[start + 1:], 1):
                if e.source not in COMPLEX:
                    break
                if entered is None and e.target in COMPLEX and energy(e.post, Fs) <= tip(Fs):
                    entered = k
                elif entered is not None and e.edge in ESCAPES:
                    escapes += 1
            below[entered] += 1
    never = below.pop(None, 0)
    print(f"{runs} runs: {runs - never} get below E_tip in Σ13 "
          f"(after {', '.join(f'{k} events: {n}' for k, n in sorted(below.items()))}), "
          f"{never} never do; escapes after getting below: {escapes}")


if __name__ == "__main__":
    main()
