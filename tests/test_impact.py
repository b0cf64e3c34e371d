"""The Poisson impact algebra against the paper's worked equations (4)-(6) and (16)."""
import sympy as sp

from hybrid.impact import (Body, apply_impulse, constrained_accelerations, contact_force,
                           poisson_impact, synchronizing_impulse)

v, ws, wg, vsyn = sp.symbols("v_slv omega_slv omega_gr v_syn", real=True)
m, Js, Jin, r, a, z, msl, msyn = sp.symbols("m_slv J_s J_in r_gr alpha zeta m_slid m_syn",
                                            positive=True)


def lower_chamfer():
    return [Body(v, m, sp.sin(a)), Body(ws, Js, -r * sp.cos(a)), Body(wg, Jin, r * sp.cos(a))]


def test_compression_reproduces_equation_4():
    hit = poisson_impact(lower_chamfer(), z)
    dI1 = hit.compression
    c = hit.compressed
    assert sp.simplify(c[v] - (v - sp.sin(a) * dI1 / m)) == 0
    assert sp.simplify(c[ws] - (ws + sp.cos(a) * r * dI1 / Js)) == 0
    assert sp.simplify(c[wg] - (wg - sp.cos(a) * r * dI1 / Jin)) == 0
    # the last line of (4): the normal velocities agree at the end of compression
    assert sp.simplify(sp.cos(a) * r * c[wg] - (sp.cos(a) * r * c[ws] - sp.sin(a) * c[v])) == 0


def test_recovery_reproduces_equation_5_and_reverses_the_normal_speed():
    hit = poisson_impact(lower_chamfer(), z)
    dI2 = z * hit.compression
    assert sp.simplify(hit.recovery - dI2) == 0
    post, c = hit.post, hit.compressed
    assert sp.simplify(post[v] - (c[v] - sp.sin(a) * dI2 / m)) == 0
    assert sp.simplify(post[ws] - (c[ws] + sp.cos(a) * r * dI2 / Js)) == 0
    assert sp.simplify(post[wg] - (c[wg] - sp.cos(a) * r * dI2 / Jin)) == 0
    u = hit.normal_velocity
    assert sp.simplify(u.xreplace(post) + z * u) == 0


def test_plastic_block_impact_is_equation_6():
    hit = poisson_impact([Body(v, m + msl, 1), Body(vsyn, msyn, -1)], 0)
    expected = (m + msl) * v / (m + msl + msyn)
    assert sp.simplify(hit.post[v].subs(vsyn, 0) - expected) == 0
    assert sp.simplify(hit.post[vsyn].subs(vsyn, 0) - expected) == 0


def test_contact_force_is_the_papers_N1_of_equation_16():
    Tfg, Tfv, Fs = sp.symbols("T_fg T_fv F_s", real=True)
    Jg = sp.Symbol("J_g", positive=True)
    wsyn = sp.Symbol("omega_syn", real=True)
    bodies = [Body(v, m, sp.sin(a)), Body(ws, Js, -r * sp.cos(a)), Body(wsyn, Jg, r * sp.cos(a))]
    free = {v: Fs / m, ws: -Tfv / Js, wsyn: -Tfg / Jg}
    N = contact_force(bodies, free)
    K = r ** 2 * (sp.cos(a) / Jg + sp.cos(a) / Js) + sp.tan(a) * sp.sin(a) / m
    printed = -r / (Jg * K) * Tfg + r / (Js * K) * Tfv + sp.tan(a) / (m * K) * Fs
    assert sp.simplify(N - printed) == 0
    acc = constrained_accelerations(bodies, free, N)
    # the constraint (omega_slv' - omega_syn')*r = v_slv'*tan(alpha) of Sect. B.11 holds
    assert sp.simplify((acc[ws] - acc[wsyn]) * r - acc[v] * sp.tan(a)) == 0


def test_synchronizing_impulse_brings_the_body_to_its_target():
    body = Body(wg, Jin, r * sp.cos(a))
    target = sp.Symbol("w_target", real=True)
    dI3 = synchronizing_impulse(body, target)
    assert sp.simplify(apply_impulse([body], dI3)[wg] - target) == 0
