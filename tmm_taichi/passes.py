"""The three passes over the chain of one RK4 stage, for a group of lanes at once (docs/MODEL.md 6).

  backward, tail -> rocket (func_pass_riccati): the Riccati coefficients K_i, b_i of
  f_i = K_i a_I + b_i;
  forward, rocket -> tail (func_pass_forward): angular accelerations, the RK4 update of each
  segment and the next stage's sine/cosine;
  loads, rocket -> tail (func_pass_loads): hinge positions, velocities and loads of a stage state.

Every value here is a vector over the group's lanes (lanes.py). Lane q takes part in segment i
while i < nv[q] (its deployed segments; 0 once it has finished); the passes run to the longest
chain of the group, and what a lane computes past its own tail never reaches its results: the
recurrences carry on through ti.select, and every column a row's next use reads is written again
first (a new segment gets PHI, OM, PHI0, OM0, CS, SN at deployment, then a loads pass). So a
simulation's numbers do not depend on its neighbours or on the lane count, bit for bit
(tests/test_tmm_batch.py, tests/test_tmm_lanes.py).

Point loads at an output point (ground, pull-out, arrest) enter the backward sweep as a shift of
b (the next body "pulls" with -G), which is the same as adding the load and its moment about
the centroid to that segment.

Row r = g * rows + i of scr and seg is segment i of every lane of group g; func_col(scr, r, CS)
is the lane vector of its cosines.

Never write `array[i] += v` on the arrays: Taichi compiles an augmented assignment to a global
array as an atomic add (a `lock cmpxchg` loop for float64 on x86); `a[i] = a[i] + v` is a plain
load and store (one thread owns each group's rows).
"""

import math

import taichi as ti

from . import lanes
from .lanes import func_col, func_lanes, func_max_lane, func_min_lane, func_set, func_vabs, func_vfill
from .layout import *  # noqa: F403 -- the column indices are the kernels' vocabulary
from .rk4 import func_rk4_coeffs
from .ground import func_normal, func_note_contact_rate
from .piece import func_no_piece, func_piece
from .rocket import func_base_point, func_pull_coef, func_rope_tension, func_wind_at

INV = {k: 1.0 / k for k in (6, 12, 20, 30, 42, 56, 72, 90, 110, 132)}  # reciprocals folded at compile time


@ti.func
def func_seg_energy(m, l, g, om, vxi, vyi, yi, vxo, vyo, yo):
    """Kinetic + potential energy of a segment (mass m kg, length l m, rate om rad/s) with input
    point velocity (vxi, vyi) m/s and height yi m, output point (vxo, vyo), yo, J (y = 0 datum).
    Scalars or lane vectors alike."""
    vcx = 0.5 * (vxi + vxo)
    vcy = 0.5 * (vyi + vyo)
    return 0.5 * m * (vcx * vcx + vcy * vcy) + m * l * l / 24.0 * om * om + m * g * 0.5 * (yi + yo)


@ti.func
def func_tail_load(g, q, rows, n, x, y, vx, vy, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), ctl: ti.template()):
    """The load on lane q's tail (output of segment n, the rocket base when n = 0: x, y m, vx,
    vy m/s) while the line pays out, else the arresting rope's (docs/MODEL.md 4). The paying-out
    piece (version 5) is the tail recursion's start (ctl CT_PIECE, piece.py); version 4's pull-out
    force and the rope are added to the tail segment's point load. Writes the loads' powers
    (pick-up, arrest), W, to ctl[b, CT_PL + 2], [b, CT_PL + 3], and the rope's tension, N, to
    ctl[b, CT_ROPE_T]; returns the power of the piece's aerodynamic load, W. With no segment out
    the rocket solve has version 4's pull-out."""
    b = g * lanes.LANES + q
    p_pick = 0.0
    p_arrest = 0.0
    p_aero = 0.0
    tension = 0.0
    func_no_piece(b, ctl)
    if info_i[b, PAYOUT] != 0 and n < info_i[b, NTOT]:
        r = g * rows + n  # the next segment's constants
        pw = func_piece(b, seg[r][SEG_MASS * lanes.LANES + q] / info_f[b, LSEG], seg[r][SEG_PULL * lanes.LANES + q],
                        seg[r][SEG_QN * lanes.LANES + q], seg[r][SEG_QT * lanes.LANES + q], x, y, 0.0, vx, vy, 0.0,
                        info_f, ctl)
        p_pick = pw[0]
        p_aero = pw[1]
    elif n > 0:
        gx = 0.0
        gy = 0.0
        if n < info_i[b, NTOT]:
            coef = func_pull_coef(info_f[b, T0], info_f[b, VF], seg[g * rows + n][SEG_PULL * lanes.LANES + q],
                                  ti.sqrt(vx * vx + vy * vy))
            gx = -coef * vx
            gy = -coef * vy
            p_pick = gx * vx + gy * vy
        elif info_i[b, ARREST_ON] != 0 and ctl[b, CT_BROKEN] == 0.0:
            d = ti.sqrt(x * x + y * y)
            tension = func_rope_tension(b, d - info_f[b, LSLACK], ctl[b, CT_SMAX], info_f)
            if tension > 0.0:
                gx = -tension * x / d
                gy = -tension * y / d
                p_arrest = gx * vx + gy * vy
        r = g * rows + n - 1
        scr[r][GX * lanes.LANES + q] = scr[r][GX * lanes.LANES + q] + gx
        scr[r][GY * lanes.LANES + q] = scr[r][GY * lanes.LANES + q] + gy
    ctl[b, CT_PL + 2] = p_pick
    ctl[b, CT_PL + 3] = p_arrest
    ctl[b, CT_ROPE_T] = tension
    return p_aero


@ti.func
def func_pass_loads(g, rows, nv, nmax, keep_points, want_energy, want_rate, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), roc: ti.template(), ctl: ti.template()):
    """Geometry and loads of every deployed segment for the current stage state (angles as the
    CS/SN columns hold them), from the rocket base down the line: the output points (stored if
    keep_points: step-start states, read by the diagnostics), the centroid load (gravity + aero)
    and the point load at the output (ground; then the tail's pull-out or arrest). Writes each
    lane's tail x, y m, (if want_energy) line energy J and tail vx, vy m/s to ctl[b, CT_FW + FW_POS ...],
    the powers of the line's aerodynamic and ground loads, W, to ctl[b, CT_PL], [b, CT_PL + 1]
    (the energy ledger, docs/MODEL.md 12), and with keep_points the largest squared hinge speed
    to ctl CT_VMAX2 (the divergence bound, miclic.bounds); with want_rate (the forward sweep's passes)
    the fastest ground contact's rate into ctl CT_GRATE (contact substeps, kernel.func_substep_begin)."""
    l = func_lanes(info_f, g, LSEG)
    wind = func_lanes(info_f, g, WIND)
    profiled = func_max_lane(func_lanes(info_f, g, WEXP)) > 0.0
    grav = func_lanes(info_f, g, G)
    gnd = func_lanes(info_i, g, GROUND_ON)
    ground_off = ti.select(gnd != 0, 0.0, math.inf)  # added to y: a lane without ground never touches
    px = func_vfill(0.0)
    py = func_vfill(0.0)
    vx = func_vfill(0.0)
    vy = func_vfill(0.0)
    for q in ti.static(range(lanes.LANES)):
        p = func_base_point(g * lanes.LANES + q, info_f, info_i, roc)
        px[q] = p[0]
        py[q] = p[1]
        vx[q] = p[2]
        vy[q] = p[3]
    energy = func_vfill(0.0)
    p_aero = func_vfill(0.0)
    p_ground = func_vfill(0.0)
    vmax2 = func_vfill(0.0)
    for i in range(nmax):
        act = nv > i
        r = g * rows + i
        c = func_col(scr, r, CS)
        sn = func_col(scr, r, SN)
        om = func_col(scr, r, OM)
        ox = px + l * c
        oy = py + l * sn
        ovx = vx - l * om * sn
        ovy = vy + l * om * c
        # cross-flow aerodynamics at the centroid, on the air-relative velocity
        ccx = 0.5 * (vx + ovx)
        cvx = ccx - wind
        if profiled:  # the wind at the centroid's height (rare: only scenarios with a profile)
            yc = 0.5 * (py + oy)
            fw = func_vfill(1.0)
            for q in ti.static(range(lanes.LANES)):
                fw[q] = func_wind_at(g * lanes.LANES + q, yc[q], info_f)
            cvx = ccx - wind * fw
        cvy = 0.5 * (vy + ovy)
        # tangential and normal components (along (c, s) and n = (-s, c)); |v_n| is |vn|, no sqrt
        vt = cvx * c + cvy * sn
        vn = cvy * c - cvx * sn
        fn = func_col(seg, r, SEG_QN) * -1.0 * func_vabs(vn) * vn
        ft = func_col(seg, r, SEG_QT) * -1.0 * func_vabs(vt) * vt
        fax = ft * c - fn * sn
        fay = ft * sn + fn * c
        func_set(scr, r, FX, fax)
        func_set(scr, r, FY, fay - func_col(seg, r, SEG_WEIGHT))
        p_aero = ti.select(act, p_aero + (fax * ccx + fay * cvy), p_aero)  # on the inertial centroid velocity
        gx = func_vfill(0.0)
        gy = func_vfill(0.0)
        # lowest output point of the lanes in contact range (ground off: +inf), one test per segment
        ylow = func_min_lane(ti.select(act, oy + ground_off, 1.0))
        if ylow < 0.0:  # rare (1.2 % of segment evaluations in paper case 1): one lane at a time
            for q in ti.static(range(lanes.LANES)):
                b = g * lanes.LANES + q
                if i < nv[q] and gnd[q] != 0 and oy[q] < 0.0:
                    if want_rate and info_i[b, NSUB_MAX] > 1:
                        func_note_contact_rate(b, oy[q], ovy[q], func_col(seg, r, SEG_MASS)[q], info_f, ctl)
                    nrm = func_normal(oy[q], ovy[q], info_f[b, KGS], info_f[b, CGS], info_f[b, HC15])
                    gy[q] = nrm
                    gx[q] = -info_f[b, MU] * nrm * ti.tanh(ovx[q] / info_f[b, VF])
                    p_ground[q] = p_ground[q] + (gx[q] * ovx[q] + nrm * ovy[q])
        if keep_points:
            func_set(scr, r, PX, ox)
            func_set(scr, r, PY, oy)
            func_set(scr, r, VX, ovx)
            func_set(scr, r, VY, ovy)
            vmax2 = ti.select(act, ti.max(vmax2, ovx * ovx + ovy * ovy), vmax2)
        func_set(scr, r, GX, gx)
        func_set(scr, r, GY, gy)
        if want_energy:
            e = func_seg_energy(func_col(seg, r, SEG_MASS), l, grav, om, vx, vy, py, ovx, ovy, oy)
            energy = ti.select(act, energy + e, energy)
        # the next segment's input point; a lane past its tail keeps its tail point
        px, py = ti.select(act, ox, px), ti.select(act, oy, py)
        vx, vy = ti.select(act, ovx, vx), ti.select(act, ovy, vy)
    for q in ti.static(range(lanes.LANES)):  # p is now each lane's tail point
        pa = func_tail_load(g, q, rows, nv[q], px[q], py[q], vx[q], vy[q], info_f, info_i, seg, scr, ctl)
        b = g * lanes.LANES + q
        ctl[b, CT_FW + FW_POS] = px[q]
        ctl[b, CT_FW + FW_POS + 1] = py[q]
        ctl[b, CT_FW + FW_ENERGY] = energy[q]
        ctl[b, CT_FW + FW_VEL] = vx[q]
        ctl[b, CT_FW + FW_VEL + 1] = vy[q]
        ctl[b, CT_PL + 0] = p_aero[q] + pa
        ctl[b, CT_PL + 1] = p_ground[q]
        if keep_points:
            ctl[b, CT_VMAX2] = vmax2[q]


@ti.func
def func_pass_riccati(g, rows, nv, nmax, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), ctl: ti.template()):
    """Backward sweep from each tail (K, b beyond it: the paying-out piece's): writes [Kxx, Kxy, Kyy, bx, by] of segment 1 (of the
    rocket base when no segment is out) to ctl[b, CT_KB ...]."""
    l = func_lanes(info_f, g, LSEG)
    # beyond the tail: the paying-out piece (its M_p, b_p; zero without one)
    kxx = func_lanes(ctl, g, CT_PIECE + 0)
    kxy = func_lanes(ctl, g, CT_PIECE + 1)
    kyy = func_lanes(ctl, g, CT_PIECE + 3)
    bx = func_lanes(ctl, g, CT_PIECE + 6)
    by = func_lanes(ctl, g, CT_PIECE + 7)
    ll = l * l
    for j in range(nmax):
        i = nmax - 1 - j
        act = nv > i
        r = g * rows + i
        m = func_col(seg, r, SEG_MASS)
        hm = func_col(seg, r, SEG_HALFM)
        c = func_col(scr, r, CS)
        s = func_col(scr, r, SN)
        om = func_col(scr, r, OM)
        om2 = om * om
        fx = func_col(scr, r, FX)
        fy = func_col(scr, r, FY)
        bxi = bx - func_col(scr, r, GX)
        byi = by - func_col(scr, r, GY)
        # n^T K n from the squares of (c, s), which do not wait for K: the shortest path from K to
        # the next K (the sweep's critical path, with the division on it)
        qk = (kxx * (ll * s * s) + kyy * (ll * c * c)) - kxy * (ll * 2.0 * s * c)
        nx = s * -1.0
        ny = c
        knx = kxx * nx + kxy * ny
        kny = kxy * nx + kyy * ny
        kex = kxx * c + kxy * s
        key = kxy * c + kyy * s
        wx = l * (hm * nx + knx)
        wy = l * (hm * ny + kny)
        idn = 1.0 / (func_col(seg, r, SEG_IA) + qk)
        hh = 0.5 * l * ((nx * fx + ny * fy) + 2.0 * om2 * l * (nx * kex + ny * key) - 2.0 * (nx * bxi + ny * byi)) * idn
        func_set(scr, r, WX, wx)
        func_set(scr, r, WY, wy)
        func_set(scr, r, IDN, idn)
        func_set(scr, r, HH, hh)
        kxx, kxy, kyy = (ti.select(act, (m + kxx) - wx * wx * idn, kxx), ti.select(act, kxy - wx * wy * idn, kxy),
                         ti.select(act, (m + kyy) - wy * wy * idn, kyy))
        bx, by = (ti.select(act, wx * hh - om2 * l * (hm * c + kex) + bxi - fx, bx),
                  ti.select(act, wy * hh - om2 * l * (hm * s + key) + byi - fy, by))
    for q in ti.static(range(lanes.LANES)):
        b = g * lanes.LANES + q
        ctl[b, CT_KB + 0] = kxx[q]
        ctl[b, CT_KB + 1] = kxy[q]
        ctl[b, CT_KB + 2] = kyy[q]
        ctl[b, CT_KB + 3] = bx[q]
        ctl[b, CT_KB + 4] = by[q]


@ti.func
def func_sin_long(d, d2):
    """sin d by Taylor series to d^11 (d2 = d^2), exact to rounding for |d| <= 0.2; lane vectors too."""
    return d * (1.0 - d2 * INV[6] * (1.0 - d2 * INV[20] * (1.0 - d2 * INV[42] * (1.0 - d2 * INV[72] * (1.0 - d2 * INV[110])))))


@ti.func
def func_cos_long(d2):
    """cos d by Taylor series to d^12 (d2 = d^2), exact to rounding for |d| <= 0.2."""
    return 1.0 - d2 * 0.5 * (1.0 - d2 * INV[12] * (1.0 - d2 * INV[30] * (1.0 - d2 * INV[56] * (1.0 - d2 * INV[90] * (1.0 - d2 * INV[132])))))


@ti.func
def func_pass_forward(g, rows, nv, nmax, s, want_energy, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), roc: ti.template(), ctl: ti.template()):
    """Forward sweep of stage s from a_B (ctl CT_AB): alpha_i and a_O down the chain, the RK4
    accumulation and the next stage's cos/sin; then the loads pass of the next stage. The
    rocket's next-stage state must already be in roc. Writes each lane's tail acceleration
    (a_B when it has no segment out) to ctl[b, CT_FW], [b, CT_FW + 1], m/s^2, and at the step's end
    the largest | cos^2 + sin^2 - 1 | before the rescaling to ctl CT_UNIT (a divergence bound)."""
    l = func_lanes(info_f, g, LSEG)
    h = func_lanes(ctl, g, CT_H)
    co = func_rk4_coeffs(s)
    w = co[0]
    ck = co[1] * h
    ca = co[2] * (h / 6.0)
    aix = func_lanes(ctl, g, CT_AB)
    aiy = func_lanes(ctl, g, CT_AB + 1)
    unit = func_vfill(0.0)
    for i in range(nmax):
        act = nv > i
        r = g * rows + i
        c = func_col(scr, r, CS)
        sn = func_col(scr, r, SN)
        om = func_col(scr, r, OM)
        alpha = func_col(scr, r, HH) - (func_col(scr, r, WX) * aix + func_col(scr, r, WY) * aiy) * func_col(scr, r, IDN)
        aix, aiy = (ti.select(act, aix - (alpha * l * sn + om * om * l * c), aix),
                    ti.select(act, aiy + (alpha * l * c - om * om * l * sn), aiy))
        if s == 0:
            func_set(scr, r, PHI0, func_col(scr, r, PHI))
            func_set(scr, r, OM0, om)
            func_set(scr, r, C0, c)
            func_set(scr, r, S0, sn)
            func_set(scr, r, AP, om)
            func_set(scr, r, AO, alpha)
        else:
            func_set(scr, r, AP, func_col(scr, r, AP) + w * om)
            func_set(scr, r, AO, func_col(scr, r, AO) + w * alpha)
        phi0 = func_col(scr, r, PHI0)
        phin = phi0 + ck * om + ca * func_col(scr, r, AP)
        func_set(scr, r, PHI, phin)
        func_set(scr, r, OM, func_col(scr, r, OM0) + ck * alpha + ca * func_col(scr, r, AO))
        # The angle moves little in a step from phi0, whose cos/sin are known: rotate instead of
        # calling cos/sin (libm's pair cost about a fifth of the whole flight). At the step's end the
        # rotated pair is scaled back onto the unit circle (one Newton step of 1/sqrt), so its
        # length never drifts; the angle it encodes drifts from phi by rounding only (1e-16 rad
        # per step). libm gives a pair only to a new segment (at its deployment); a restart
        # takes back the step-start pair C0, S0.
        d = phin - phi0
        c0 = func_col(scr, r, C0)
        s0 = func_col(scr, r, S0)
        # series to d^5 / d^6: within an ulp for |d| <= 0.01, the common case (multiplications by
        # reciprocals: without fast-math a division by a constant stays a division)
        d2 = d * d
        sd = d * (1.0 - d2 * INV[6] * (1.0 - d2 * INV[20]))
        cd = 1.0 - d2 * 0.5 * (1.0 - d2 * INV[12] * (1.0 - d2 * INV[30]))
        ad = func_vabs(d)
        turn = func_max_lane(ti.select(act, ad, 0.0))  # the largest turn of a deployed segment, rad
        if turn > 0.01:  # rare: the longer series for the lanes past 0.01 rad (4 % slower if always)
            sd = ti.select(ad > 0.01, func_sin_long(d, d2), sd)
            cd = ti.select(ad > 0.01, func_cos_long(d2), cd)
        cn = c0 * cd - s0 * sd
        snn = s0 * cd + c0 * sd
        if s == 3:
            c2 = cn * cn + snn * snn
            unit = ti.select(act, ti.max(unit, func_vabs(c2 - 1.0)), unit)
            f = 1.5 - 0.5 * c2
            cn = cn * f
            snn = snn * f
        if turn > 0.2:  # rarer still: past the series' range, libm (not rescaled), lane by lane
            for q in ti.static(range(lanes.LANES)):
                if i < nv[q] and ad[q] > 0.2:
                    cn[q] = ti.cos(phin[q])
                    snn[q] = ti.sin(phin[q])
        func_set(scr, r, CS, cn)
        func_set(scr, r, SN, snn)
    for q in ti.static(range(lanes.LANES)):
        b = g * lanes.LANES + q
        ctl[b, CT_FW + FW_ACC] = aix[q]
        ctl[b, CT_FW + FW_ACC + 1] = aiy[q]
        if s == 3:
            ctl[b, CT_UNIT] = unit[q]
    func_pass_loads(g, rows, nv, nmax, s == 3, want_energy, True, info_f, info_i, seg, scr, roc, ctl)
