"""The ground's normal force at a point below the ground (docs/MODEL.md 3), one formula for both
laws: N = max(0, k delta (1 + (3/2) alpha delta_dot) + c delta_dot), delta = -y the penetration
(m), delta_dot = -v_y (m/s). `ground.model = "linear"` has alpha = 0 (version 5's spring and
damper), `"hunt_crossley"` has c = 0 (the damping grows with the penetration, so the force is
continuous when a point lands: no jump inside a step that no event locates).

And the rate of a contact, which sets the length of the kernel's contact substeps
(`integration.contact_substeps`, kernel.func_substep_begin): RK4 resolves a mode of rate |lambda|
with a step h to an error ~ (|lambda| h)^5 per step, and a fast landing on the Hunt-Crossley ground
is stiff (its stiffness k (1 + (3/2) alpha delta_dot) is 61 k at 20 m/s)."""

import taichi as ti

from .layout import CGS, CT_GRATE, HC15, KGS


@ti.func
def func_normal(y, vy, k, c, a15):
    """N (N, >= 0) at height y < 0 m moving at v_y m/s, with the point's stiffness k N/m, damping
    c N s/m and a15 = (3/2) alpha s/m."""
    return ti.max(0.0, -k * y * (1.0 - a15 * vy) - c * vy)


@ti.func
def func_contact_rate(y, vy, k, c, a15, m_e):
    """An upper estimate of the fastest rate (1/s) of the contact of a point of effective mass m_e kg
    at height y < 0 m moving at v_y m/s: sqrt(k_n / m_e) + c_n / m_e, with the law's stiffness
    k_n = dN/d delta = k (1 + a15 max(delta_dot, 0)) and its damping c_n = dN/d delta_dot = c + a15 k delta.
    (The regularised friction's mu N / v_f is left out: at the default step it was resolved without
    substeps on every flight measured, docs/TMM.md.)"""
    kn = k * (1.0 + a15 * ti.max(-vy, 0.0))
    cn = c - a15 * k * y
    return ti.sqrt(kn / m_e) + cn / m_e


@ti.func
def func_note_contact_rate(b, y, vy, m_seg, info_f: ti.template(), ctl: ti.template()):
    """Contact substeps: the rate of simulation b's segment point at height y < 0 m moving at v_y m/s (its
    segment m_seg kg, m_e = m_seg / 4: a rod's free end) raises ctl CT_GRATE, the largest since the lane's
    last step length was chosen."""
    rate = func_contact_rate(y, vy, info_f[b, KGS], info_f[b, CGS], info_f[b, HC15], 0.25 * m_seg)
    ctl[b, CT_GRATE] = ti.max(ctl[b, CT_GRATE], rate)
