"""The three passes over the chain of one RK4 stage in space, for a group of lanes at once
(docs/MODEL.md section 6, spatial rods and ball-and-socket hinges).

The same algorithm as passes.py, pass for pass and step for step:

  backward, tail -> rocket (func_pass_riccati): K_i (symmetric, stored as six entries, so
  symmetric by construction: MODEL.md section 14) and b_i of f_i = K_i a_I + b_i; stores
  Z = D^-1 G^T and y = D^-1 h0, so that alpha = Z a_I + y;
  forward, rocket -> tail (func_pass_forward): angular accelerations, the RK4 update of each
  segment (its axis as a rotation of the step-start axis, layout_spatial.py) and the next
  stage's axis;
  loads, rocket -> tail (func_pass_loads): hinge positions, velocities and loads of a stage state.

In the vertical plane (every axis in it, every angular velocity normal to it, no cross-wind)
each formula reduces to its planar twin exactly (only the rounding differs), which
tests/test_tmm_spatial.py checks to 1e-9 on whole flights.

Conventions as in passes.py: lane vectors, `ti.select` for lanes past their tail, no `+=` on
the arrays, no unary minus.
"""

import math

import taichi as ti

from . import faults, lanes
from .lanes import func_col, func_lanes, func_max_lane, func_min_lane, func_set, func_vabs, func_vfill
from .layout import *  # noqa: F403 -- the column indices are the kernels' vocabulary
from .layout_spatial import *  # noqa: F403
from .rk4 import func_rk4_coeffs
from .ground import func_note_contact_rate
from .piece import func_no_piece, func_piece
from .rocket import func_pull_coef, func_rope_tension, func_wind_at
from .rocket_spatial import func_base_point, func_ground_force
from .vec3 import (func_cross, func_dot, func_rot_exact, func_rot_long, func_rot_short, func_rotate,
                   func_sym3_inv, func_sym3_mul)


@ti.func
def func_col3(arr: ti.template(), row, col):
    return func_col(arr, row, col), func_col(arr, row, col + 1), func_col(arr, row, col + 2)


@ti.func
def func_set3(arr: ti.template(), row, col, x, y, z):
    func_set(arr, row, col, x)
    func_set(arr, row, col + 1, y)
    func_set(arr, row, col + 2, z)


@ti.func
def func_seg_energy(m, l, g, wx, wy, wz, vix, viy, viz, yi, vox, voy, voz, yo):
    """Kinetic + potential energy of a segment (mass m kg, length l m, angular velocity w rad/s,
    perpendicular to its axis) from its input and output point velocities (m/s) and heights (m), J."""
    vcx = 0.5 * (vix + vox)
    vcy = 0.5 * (viy + voy)
    vcz = 0.5 * (viz + voz)
    return 0.5 * m * (vcx * vcx + vcy * vcy + vcz * vcz) + m * l * l / 24.0 * (wx * wx + wy * wy + wz * wz) \
        + m * g * 0.5 * (yi + yo)


@ti.func
def func_tail_load(g, q, rows, n, x, y, z, vx, vy, vz, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), ctl: ti.template()):
    """passes.func_tail_load in space: the paying-out piece (the tail recursion's start), or
    version 4's pull-out resistance of the next segment while one is left, else the arresting
    rope, added to lane q's tail segment's point load; returns the piece's aerodynamic power, W."""
    b = g * lanes.LANES + q
    p_pick = 0.0
    p_arrest = 0.0
    p_aero = 0.0
    tension = 0.0
    func_no_piece(b, ctl)
    if info_i[b, PAYOUT] != 0 and n < info_i[b, NTOT]:
        r = g * rows + n  # the next segment's constants
        pw = func_piece(b, seg[r][SEG_MASS * lanes.LANES + q] / info_f[b, LSEG], seg[r][SEG_PULL * lanes.LANES + q],
                        seg[r][SEG_QN * lanes.LANES + q], seg[r][SEG_QT * lanes.LANES + q], x, y, z, vx, vy, vz,
                        info_f, ctl)
        p_pick = pw[0]
        p_aero = pw[1]
    elif n > 0:
        gx = 0.0
        gy = 0.0
        gz = 0.0
        if n < info_i[b, NTOT]:
            coef = func_pull_coef(info_f[b, T0], info_f[b, VF], seg[g * rows + n][SEG_PULL * lanes.LANES + q],
                                  ti.sqrt(vx * vx + vy * vy + vz * vz))
            gx = -coef * vx
            gy = -coef * vy
            gz = -coef * vz
            p_pick = gx * vx + gy * vy + gz * vz
        elif info_i[b, ARREST_ON] != 0 and ctl[b, CT_BROKEN] == 0.0:
            d = ti.sqrt(x * x + y * y + z * z)
            tension = func_rope_tension(b, d - info_f[b, LSLACK], ctl[b, CT_SMAX], info_f)
            if tension > 0.0:
                gx = -tension * x / d
                gy = -tension * y / d
                gz = -tension * z / d
                p_arrest = gx * vx + gy * vy + gz * vz
        r = g * rows + n - 1
        scr[r][(S_G + 0) * lanes.LANES + q] = scr[r][(S_G + 0) * lanes.LANES + q] + gx
        scr[r][(S_G + 1) * lanes.LANES + q] = scr[r][(S_G + 1) * lanes.LANES + q] + gy
        scr[r][(S_G + 2) * lanes.LANES + q] = scr[r][(S_G + 2) * lanes.LANES + q] + gz
    ctl[b, CT_PL + 2] = p_pick
    ctl[b, CT_PL + 3] = p_arrest
    ctl[b, CT_ROPE_T] = tension
    return p_aero


@ti.func
def func_pass_loads(g, rows, nv, nmax, keep_points, want_energy, want_rate, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), roc: ti.template(), ctl: ti.template()):
    """passes.func_pass_loads in space: the output points, the centroid load (gravity + the
    cross-flow aerodynamics on the air-relative velocity, with the wind at the centroid's
    height) and the point load at the output (ground, friction along the horizontal velocity;
    then the tail's pull-out or arrest). Writes each lane's tail and line energy to ctl CT_FW,
    the powers of the line's aerodynamic and ground loads to CT_PL, and with keep_points the
    largest squared hinge speed to CT_VMAX2; with want_rate the fastest ground contact's rate to
    CT_GRATE."""
    l = func_lanes(info_f, g, LSEG)
    wx = func_lanes(info_f, g, WIND)
    wz = func_lanes(info_f, g, WINDZ)
    if ti.static(faults.ENABLED):
        for q in ti.static(range(lanes.LANES)):
            if info_i[g * lanes.LANES + q, FAULT] == faults.CROSSWIND_SIGN_LOST:
                wz[q] = ti.abs(wz[q])
    profiled = func_max_lane(func_lanes(info_f, g, WEXP)) > 0.0
    grav = func_lanes(info_f, g, G)
    gnd = func_lanes(info_i, g, GROUND_ON)
    ground_off = ti.select(gnd != 0, 0.0, math.inf)  # added to y: a lane without ground never touches
    px = func_vfill(0.0)
    py = func_vfill(0.0)
    pz = func_vfill(0.0)
    vx = func_vfill(0.0)
    vy = func_vfill(0.0)
    vz = func_vfill(0.0)
    for q in ti.static(range(lanes.LANES)):
        p = func_base_point(g * lanes.LANES + q, info_f, info_i, roc)
        px[q] = p[0]
        py[q] = p[1]
        pz[q] = p[2]
        vx[q] = p[3]
        vy[q] = p[4]
        vz[q] = p[5]
    energy = func_vfill(0.0)
    p_aero = func_vfill(0.0)
    p_ground = func_vfill(0.0)
    vmax2 = func_vfill(0.0)
    for i in range(nmax):
        act = nv > i
        r = g * rows + i
        ex, ey, ez = func_col3(scr, r, S_E)
        omx, omy, omz = func_col3(scr, r, S_W)
        ox = px + l * ex
        oy = py + l * ey
        oz = pz + l * ez
        rx, ry, rz = func_cross(omx, omy, omz, ex, ey, ez)  # d e / dt
        ovx = vx + l * rx
        ovy = vy + l * ry
        ovz = vz + l * rz
        # cross-flow aerodynamics at the centroid, on the air-relative velocity
        ccx = 0.5 * (vx + ovx)
        ccy = 0.5 * (vy + ovy)
        ccz = 0.5 * (vz + ovz)
        fw = func_vfill(1.0)
        if profiled:  # the wind at the centroid's height (rare: only scenarios with a profile)
            yc = 0.5 * (py + oy)
            for q in ti.static(range(lanes.LANES)):
                fw[q] = func_wind_at(g * lanes.LANES + q, yc[q], info_f)
        avx = ccx - wx * fw
        avz = ccz - wz * fw
        vt = avx * ex + ccy * ey + avz * ez
        vnx = avx - vt * ex
        vny = ccy - vt * ey
        vnz = avz - vt * ez
        vn2 = vnx * vnx + vny * vny + vnz * vnz
        vnm = func_vfill(0.0)
        for q in ti.static(range(lanes.LANES)):  # no vector sqrt in Taichi's vector code (lanes.py)
            vnm[q] = ti.sqrt(vn2[q])
        kn = func_col(seg, r, SEG_QN) * -1.0 * vnm
        kt = func_col(seg, r, SEG_QT) * -1.0 * func_vabs(vt) * vt
        fax = kn * vnx + kt * ex
        fay = kn * vny + kt * ey
        faz = kn * vnz + kt * ez
        func_set3(scr, r, S_F, fax, fay - func_col(seg, r, SEG_WEIGHT), faz)
        p_aero = ti.select(act, p_aero + (fax * ccx + fay * ccy + faz * ccz), p_aero)  # on the inertial centroid velocity
        gx = func_vfill(0.0)
        gy = func_vfill(0.0)
        gz = func_vfill(0.0)
        ylow = func_min_lane(ti.select(act, oy + ground_off, 1.0))
        if ylow < 0.0:  # rare: one lane at a time
            for q in ti.static(range(lanes.LANES)):
                b = g * lanes.LANES + q
                if i < nv[q] and gnd[q] != 0 and oy[q] < 0.0:
                    if want_rate and info_i[b, NSUB_MAX] > 1:
                        func_note_contact_rate(b, oy[q], ovy[q], func_col(seg, r, SEG_MASS)[q], info_f, ctl)
                    f = func_ground_force(b, oy[q], ovx[q], ovy[q], ovz[q], info_f[b, KGS], info_f[b, CGS], info_f, info_i)
                    gx[q] = f[0]
                    gy[q] = f[1]
                    gz[q] = f[2]
                    p_ground[q] = p_ground[q] + (f[0] * ovx[q] + f[1] * ovy[q] + f[2] * ovz[q])
        if keep_points:
            func_set3(scr, r, S_P, ox, oy, oz)
            func_set3(scr, r, S_V, ovx, ovy, ovz)
            vmax2 = ti.select(act, ti.max(vmax2, ovx * ovx + ovy * ovy + ovz * ovz), vmax2)
        func_set3(scr, r, S_G, gx, gy, gz)
        if want_energy:
            e = func_seg_energy(func_col(seg, r, SEG_MASS), l, grav, omx, omy, omz, vx, vy, vz, py, ovx, ovy, ovz, oy)
            energy = ti.select(act, energy + e, energy)
        px, py, pz = ti.select(act, ox, px), ti.select(act, oy, py), ti.select(act, oz, pz)
        vx, vy, vz = ti.select(act, ovx, vx), ti.select(act, ovy, vy), ti.select(act, ovz, vz)
    for q in ti.static(range(lanes.LANES)):  # p is now each lane's tail point
        pa = func_tail_load(g, q, rows, nv[q], px[q], py[q], pz[q], vx[q], vy[q], vz[q], info_f, info_i, seg, scr, ctl)
        b = g * lanes.LANES + q
        ctl[b, CT_FW + FW_POS] = px[q]
        ctl[b, CT_FW + FW_POS + 1] = py[q]
        ctl[b, CT_FW + FW_POS + 2] = pz[q]
        ctl[b, CT_FW + FW_ENERGY] = energy[q]
        ctl[b, CT_FW + FW_VEL] = vx[q]
        ctl[b, CT_FW + FW_VEL + 1] = vy[q]
        ctl[b, CT_FW + FW_VEL + 2] = vz[q]
        ctl[b, CT_PL + 0] = p_aero[q] + pa
        ctl[b, CT_PL + 1] = p_ground[q]
        if keep_points:
            ctl[b, CT_VMAX2] = vmax2[q]


@ti.func
def func_pass_riccati(g, rows, nv, nmax, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), ctl: ti.template()):
    """Backward sweep from each free tail (MODEL.md section 6): writes K_1 (six entries) and b_1
    of segment 1 (of the rocket base when no segment is out) to ctl[b, CT_KB ...]."""
    l = func_lanes(info_f, g, LSEG)
    ll = l * l
    # beyond the tail: the paying-out piece (its M_p, b_p; zero without one)
    kxx = func_lanes(ctl, g, CT_PIECE + 0)
    kxy = func_lanes(ctl, g, CT_PIECE + 1)
    kxz = func_lanes(ctl, g, CT_PIECE + 2)
    kyy = func_lanes(ctl, g, CT_PIECE + 3)
    kyz = func_lanes(ctl, g, CT_PIECE + 4)
    kzz = func_lanes(ctl, g, CT_PIECE + 5)
    bx = func_lanes(ctl, g, CT_PIECE + 6)
    by = func_lanes(ctl, g, CT_PIECE + 7)
    bz = func_lanes(ctl, g, CT_PIECE + 8)
    for j in range(nmax):
        i = nmax - 1 - j
        act = nv > i
        r = g * rows + i
        m = func_col(seg, r, SEG_MASS)
        hm = func_col(seg, r, SEG_HALFM)
        ia = func_col(seg, r, SEG_IA)
        ex, ey, ez = func_col3(scr, r, S_E)
        omx, omy, omz = func_col3(scr, r, S_W)
        om2 = omx * omx + omy * omy + omz * omz
        fx, fy, fz = func_col3(scr, r, S_F)
        gpx, gpy, gpz = func_col3(scr, r, S_G)
        bpx = bx - gpx  # a point load at the output: the next body pulls with -(f - G)
        bpy = by - gpy
        bpz = bz - gpz
        # A = K [e], by columns: K (e x x^) = K (0, ez, -ey), K (e x y^) = K (-ez, 0, ex), K (e x z^) =
        # K (ey, -ex, 0), written out (a product with 0.0 is not folded without fast-math)
        a0x, a0y, a0z = kxy * ez - kxz * ey, kyy * ez - kyz * ey, kyz * ez - kzz * ey
        a1x, a1y, a1z = kxz * ex - kxx * ez, kyz * ex - kxy * ez, kzz * ex - kxz * ez
        a2x, a2y, a2z = kxx * ey - kxy * ex, kxy * ey - kyy * ex, kxz * ey - kyz * ex
        # D = (m l^2/3) I + l^2 [e]^T K [e], whose (i, j) entry past m l^2/3 is l^2 (e x i^) . A_j: upper half only
        d00 = ia + ll * (ez * a0y - ey * a0z)
        d01 = ll * (ez * a1y - ey * a1z)
        d02 = ll * (ez * a2y - ey * a2z)
        d11 = ia + ll * (ex * a1z - ez * a1x)
        d12 = ll * (ex * a2z - ez * a2x)
        d22 = ia + ll * (ey * a2x - ex * a2y)
        i00, i01, i02, i11, i12, i22 = func_sym3_inv(d00, d01, d02, d11, d12, d22)
        # G = W [e] = l (m/2 [e] + A), [e] = [[0, -ez, ey], [ez, 0, -ex], [-ey, ex, 0]]
        g00 = l * a0x
        g01 = l * (a1x - hm * ez)
        g02 = l * (a2x + hm * ey)
        g10 = l * (a0y + hm * ez)
        g11 = l * a1y
        g12 = l * (a2y - hm * ex)
        g20 = l * (a0z - hm * ey)
        g21 = l * (a1z + hm * ex)
        g22 = l * a2z
        # Z = D^-1 G^T (column j of Z is D^-1 times row j of G)
        z00, z10, z20 = func_sym3_mul(i00, i01, i02, i11, i12, i22, g00, g01, g02)
        z01, z11, z21 = func_sym3_mul(i00, i01, i02, i11, i12, i22, g10, g11, g12)
        z02, z12, z22 = func_sym3_mul(i00, i01, i02, i11, i12, i22, g20, g21, g22)
        # h0 = e x (l^2 |omega|^2 K e - l b' + (l/2) F); y = D^-1 h0
        kex, key, kez = func_sym3_mul(kxx, kxy, kxz, kyy, kyz, kzz, ex, ey, ez)
        c2 = ll * om2
        hx, hy, hz = func_cross(ex, ey, ez, c2 * kex - l * bpx + 0.5 * l * fx, c2 * key - l * bpy + 0.5 * l * fy,
                                c2 * kez - l * bpz + 0.5 * l * fz)
        if ti.static(faults.ENABLED):
            for q in ti.static(range(lanes.LANES)):
                if info_i[g * lanes.LANES + q, FAULT] == faults.H0_X_SIGN:
                    hx[q] = -hx[q]
        yx, yy, yz = func_sym3_mul(i00, i01, i02, i11, i12, i22, hx, hy, hz)
        func_set3(scr, r, S_Z, z00, z01, z02)
        func_set3(scr, r, S_Z + 3, z10, z11, z12)
        func_set3(scr, r, S_Z + 6, z20, z21, z22)
        func_set3(scr, r, S_Y, yx, yy, yz)
        # K_i = m I + K - G Z (upper half), b_i = -G y - |omega|^2 l (m/2 e + K e) + b' - F
        nxx = (m + kxx) - (g00 * z00 + g01 * z10 + g02 * z20)
        nxy = kxy - (g00 * z01 + g01 * z11 + g02 * z21)
        nxz = kxz - (g00 * z02 + g01 * z12 + g02 * z22)
        if ti.static(faults.ENABLED):
            for q in ti.static(range(lanes.LANES)):
                if info_i[g * lanes.LANES + q, FAULT] == faults.KXZ_FROZEN:
                    nxz[q] = kxz[q]
        nyy = (m + kyy) - (g10 * z01 + g11 * z11 + g12 * z21)
        nyz = kyz - (g10 * z02 + g11 * z12 + g12 * z22)
        nzz = (m + kzz) - (g20 * z02 + g21 * z12 + g22 * z22)
        cl = om2 * l
        nbx = bpx - fx - (g00 * yx + g01 * yy + g02 * yz) - cl * (hm * ex + kex)
        nby = bpy - fy - (g10 * yx + g11 * yy + g12 * yz) - cl * (hm * ey + key)
        nbz = bpz - fz - (g20 * yx + g21 * yy + g22 * yz) - cl * (hm * ez + kez)
        kxx, kxy, kxz = ti.select(act, nxx, kxx), ti.select(act, nxy, kxy), ti.select(act, nxz, kxz)
        kyy, kyz, kzz = ti.select(act, nyy, kyy), ti.select(act, nyz, kyz), ti.select(act, nzz, kzz)
        bx, by, bz = ti.select(act, nbx, bx), ti.select(act, nby, by), ti.select(act, nbz, bz)
    for q in ti.static(range(lanes.LANES)):
        b = g * lanes.LANES + q
        ctl[b, CT_KB + 0] = kxx[q]
        ctl[b, CT_KB + 1] = kxy[q]
        ctl[b, CT_KB + 2] = kxz[q]
        ctl[b, CT_KB + 3] = kyy[q]
        ctl[b, CT_KB + 4] = kyz[q]
        ctl[b, CT_KB + 5] = kzz[q]
        ctl[b, CT_KB + 6] = bx[q]
        ctl[b, CT_KB + 7] = by[q]
        ctl[b, CT_KB + 8] = bz[q]


@ti.func
def func_pass_forward(g, rows, nv, nmax, s, want_energy, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), roc: ti.template(), ctl: ti.template()):
    """Forward sweep of stage s from a_B (ctl CT_AB): alpha_i = Z a_I + y and a_O down the chain,
    the RK4 accumulation of (theta, omega) and the next stage's axis e = exp(theta) e0; at the
    step's end (s = 3) the axis is put back on the unit sphere and omega made perpendicular to it
    (MODEL.md 6), and the largest | |e|^2 - 1 | before that goes to ctl CT_UNIT. Then the loads
    pass of the next stage. Writes each lane's tail acceleration to ctl CT_FW, m/s^2."""
    l = func_lanes(info_f, g, LSEG)
    h = func_lanes(ctl, g, CT_H)
    co = func_rk4_coeffs(s)
    w = co[0]
    ck = co[1] * h
    ca = co[2] * (h / 6.0)
    aix = func_lanes(ctl, g, CT_AB)
    aiy = func_lanes(ctl, g, CT_AB + 1)
    aiz = func_lanes(ctl, g, CT_AB + 2)
    unit = func_vfill(0.0)
    for i in range(nmax):
        act = nv > i
        r = g * rows + i
        ex, ey, ez = func_col3(scr, r, S_E)
        omx, omy, omz = func_col3(scr, r, S_W)
        z00, z01, z02 = func_col3(scr, r, S_Z)
        z10, z11, z12 = func_col3(scr, r, S_Z + 3)
        z20, z21, z22 = func_col3(scr, r, S_Z + 6)
        yx, yy, yz = func_col3(scr, r, S_Y)
        alx = z00 * aix + z01 * aiy + z02 * aiz + yx
        aly = z10 * aix + z11 * aiy + z12 * aiz + yy
        alz = z20 * aix + z21 * aiy + z22 * aiz + yz
        # a_O = a_I + l alpha x e - l |omega|^2 e
        cx, cy, cz = func_cross(alx, aly, alz, ex, ey, ez)
        cw = (omx * omx + omy * omy + omz * omz) * l
        aix, aiy, aiz = (ti.select(act, aix + (l * cx - cw * ex), aix), ti.select(act, aiy + (l * cy - cw * ey), aiy),
                         ti.select(act, aiz + (l * cz - cw * ez), aiz))
        # the stage's derivatives: d theta/dt = omega, d omega/dt = alpha. (The rotation vector's
        # exact rate dexp^-1(theta, omega) = omega - theta x omega / 2 + ... differs from omega by
        # terms along e at leading order, since omega and alpha are both perpendicular to e: the
        # scheme stays fourth order, measured in tests/test_tmm_spatial.py, and is exact in the plane.)
        kx, ky, kz = omx, omy, omz
        if s == 0:
            func_set3(scr, r, S_E0, ex, ey, ez)
            func_set3(scr, r, S_W0, omx, omy, omz)
            func_set3(scr, r, S_AT, kx, ky, kz)
            func_set3(scr, r, S_AW, alx, aly, alz)
        else:
            atx, aty, atz = func_col3(scr, r, S_AT)
            func_set3(scr, r, S_AT, atx + w * kx, aty + w * ky, atz + w * kz)
            awx, awy, awz = func_col3(scr, r, S_AW)
            func_set3(scr, r, S_AW, awx + w * alx, awy + w * aly, awz + w * alz)
        atx, aty, atz = func_col3(scr, r, S_AT)
        awx, awy, awz = func_col3(scr, r, S_AW)
        w0x, w0y, w0z = func_col3(scr, r, S_W0)
        tnx = ck * kx + ca * atx
        tny = ck * ky + ca * aty
        tnz = ck * kz + ca * atz
        wnx = w0x + ck * alx + ca * awx
        wny = w0y + ck * aly + ca * awy
        wnz = w0z + ck * alz + ca * awz
        e0x, e0y, e0z = func_col3(scr, r, S_E0)
        # the axis of the next stage: e0 rotated by theta (Rodrigues); series as in passes.py
        t2 = tnx * tnx + tny * tny + tnz * tnz
        sr, cc = func_rot_short(t2)
        turn = func_max_lane(ti.select(act, t2, 0.0))  # the largest squared turn of a deployed segment, rad^2
        if turn > 1e-4:  # rare: the longer series for the lanes past 0.01 rad
            sl, cl = func_rot_long(t2)
            sr = ti.select(t2 > 1e-4, sl, sr)
            cc = ti.select(t2 > 1e-4, cl, cc)
        if turn > 0.04:  # rarer still: past the series' range (0.2 rad), libm lane by lane
            for q in ti.static(range(lanes.LANES)):
                if i < nv[q] and t2[q] > 0.04:
                    se = func_rot_exact(t2[q])
                    sr[q] = se[0]
                    cc[q] = se[1]
        enx, eny, enz = func_rotate(e0x, e0y, e0z, tnx, tny, tnz, sr, cc, t2)
        if s == 3:
            # back on the unit sphere (one Newton step of 1/sqrt) and omega perpendicular to the axis
            e2 = enx * enx + eny * eny + enz * enz
            unit = ti.select(act, ti.max(unit, func_vabs(e2 - 1.0)), unit)
            f = 1.5 - 0.5 * e2
            enx, eny, enz = enx * f, eny * f, enz * f
            we = func_dot(wnx, wny, wnz, enx, eny, enz)
            wnx, wny, wnz = wnx - we * enx, wny - we * eny, wnz - we * enz
            tnx, tny, tnz = func_vfill(0.0), func_vfill(0.0), func_vfill(0.0)
        func_set3(scr, r, S_E, enx, eny, enz)
        func_set3(scr, r, S_W, wnx, wny, wnz)
        func_set3(scr, r, S_TH, tnx, tny, tnz)
    for q in ti.static(range(lanes.LANES)):
        b = g * lanes.LANES + q
        ctl[b, CT_FW + FW_ACC] = aix[q]
        ctl[b, CT_FW + FW_ACC + 1] = aiy[q]
        ctl[b, CT_FW + FW_ACC + 2] = aiz[q]
        if s == 3:
            ctl[b, CT_UNIT] = unit[q]
    func_pass_loads(g, rows, nv, nmax, s == 3, want_energy, True, info_f, info_i, seg, scr, roc, ctl)
