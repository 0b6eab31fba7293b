"""The Riccati transfer-matrix solver as one Taichi kernel: one thread runs one whole simulation.

Per RK4 stage the chain is visited three times (MODEL.md section 6):
  backward, tail -> rocket: the Riccati coefficients K_i, b_i of f_i = K_i a_I + b_i;
  forward, rocket -> tail: angular accelerations, the RK4 update of each segment and the next
  stage's sine/cosine (func_pass_forward);
  loads, rocket -> tail: hinge positions, velocities and loads of the next stage (func_pass_loads).
The last two were one loop until the trig calls and atomics were gone; split, each loop keeps its
values in registers instead of spilling them, and the pair is 8-13 % faster (measured A/B).
Point loads at an output point (ground, pull-out, arrest) enter the backward sweep as a shift of
b (the next body "pulls" with -G), which is the same as adding the load and its moment about
the centroid to that segment.

Events (MODEL.md section 5): thrust breakpoints are substep boundaries; a deployment found at
the end of a (sub)step is located by three secant re-integrations from the saved start of the
step, the segment is added there, and the rest of the grid step is integrated.

Every simulation's data is one row of the packed arrays described in `layout.py`. The
per-segment arrays `scr` and `seg` are flat (index (b * rows + i) * N_SCR + column): Taichi reloads
an ndarray's data pointer and shape after every store through it, so a 3-D index costs several
loads and multiplies per access while a flat one costs an add (measured: about 20 % fewer
instructions per segment-stage, and faster).

Never write `array[i] += v` here: Taichi compiles an augmented assignment to a global array as
an atomic add, which for float64 on x86 is a `lock cmpxchg` loop; `array[i] = array[i] + v` is a
plain load and store (one thread owns each simulation's rows, so nothing else writes them).
"""



import math

import taichi as ti

from .layout import *  # noqa: F403 -- the column indices are the kernel's vocabulary

PI = math.pi
TWO_PI = 2.0 * math.pi
NAN = float("nan")
INV = {k: 1.0 / k for k in (6, 12, 20, 30, 42, 56, 72, 90, 110, 132)}  # reciprocals folded at compile time
LIMIT_POS = 1e7  # |position| m, |velocity| m/s, |rate| rad/s beyond which a run is 'diverged'


@ti.func
def func_wrap_pi(a):
    return a - TWO_PI * ti.floor((a + PI) / TWO_PI)


@ti.func
def func_is_bad(x):
    """True for NaN and +-inf (x - x is NaN for both; needs fast_math off)."""
    return not (x - x == 0.0)


@ti.func
def func_thrust_piece(thr: ti.template(), b, npts, t_mid):
    """Index k of the thrust piece [t_k, t_k+1) holding t_mid; -1 before the table, npts-1 after."""
    k = -1
    for j in range(npts):
        if thr[b, j, TP_T] <= t_mid:
            k = j
    return k


@ti.func
def func_thrust_eval(thr: ti.template(), b, npts, kp, itotal, tau):
    """(thrust N, impulse delivered N s) at time tau on piece kp (exact for linear pieces)."""
    f = 0.0
    imp = 0.0
    if kp >= npts - 1:
        imp = itotal
    elif kp >= 0:
        t0 = thr[b, kp, TP_T]
        f0 = thr[b, kp, TP_F]
        slope = (thr[b, kp + 1, TP_F] - f0) / (thr[b, kp + 1, TP_T] - t0)
        dtau = tau - t0
        f = f0 + slope * dtau
        imp = thr[b, kp, TP_I] + f0 * dtau + 0.5 * slope * dtau * dtau
    return ti.Vector([f, imp])


@ti.func
def func_next_breakpoint(thr: ti.template(), b, npts, t, tol):
    tb = 1e300
    for j in range(npts):
        tj = thr[b, j, TP_T]
        if tj > t + tol and tj < tb:
            tb = tj
    return tb


@ti.func
def func_pass_params(b, info_f: ti.template(), info_i: ti.template()):
    """The parameters the loads pass reads for every segment, read once per pass: [segment
    length m, wind m/s, ground on (1/0), k_g N/m, c_g N s/m, mu, v_f m/s]. (Reading them per
    segment instead made no measurable difference; this keeps the per-segment functions free of
    the parameter arrays.)"""
    return ti.Vector([info_f[b, LSEG], info_f[b, WIND], ti.cast(info_i[b, GROUND_ON], ti.f64),
                      info_f[b, KG], info_f[b, CG], info_f[b, MU], info_f[b, VF]])


@ti.func
def func_seg_state(b, rows, i, c, s, px, py, vx, vy, keep_points, pp, seg: ti.template(), scr: ti.template()):
    """From segment i's stage angle (as c = cos, s = sin) and rate and its input point (position m,
    velocity m/s): store the output point, the centroid load (gravity + aero) and the
    ground load at the output (the tail's pull-out or arrest load is added by func_tail_load).
    Returns the output point [x, y, vx, vy]. The output point is stored only if keep_points
    (step-start states, read by the diagnostics). pp: func_pass_params."""
    l = pp[0]
    om = scr[(b * rows + i) * N_SCR + OM]
    ox = px + l * c
    oy = py + l * s
    ovx = vx - l * om * s
    ovy = vy + l * om * c
    o = (b * rows + i) * N_SEG
    # cross-flow aerodynamics at the centroid, on the air-relative velocity
    cvx = 0.5 * (vx + ovx) - pp[1]
    cvy = 0.5 * (vy + ovy)
    # tangential and normal components (along (c, s) and n = (-s, c)); |v_n| is |vn|, no sqrt
    vt = cvx * c + cvy * s
    vn = cvy * c - cvx * s
    fn = -seg[o + SEG_QN] * ti.abs(vn) * vn
    ft = -seg[o + SEG_QT] * ti.abs(vt) * vt
    scr[(b * rows + i) * N_SCR + FX] = ft * c - fn * s
    scr[(b * rows + i) * N_SCR + FY] = ft * s + fn * c - seg[o + SEG_WEIGHT]
    gx = 0.0
    gy = 0.0
    if pp[2] != 0.0 and oy < 0.0:
        nrm = ti.max(0.0, -pp[3] * oy - pp[4] * ovy)
        gy = nrm
        gx = -pp[5] * nrm * ti.tanh(ovx / pp[6])
    if keep_points:
        scr[(b * rows + i) * N_SCR + PX] = ox
        scr[(b * rows + i) * N_SCR + PY] = oy
        scr[(b * rows + i) * N_SCR + VX] = ovx
        scr[(b * rows + i) * N_SCR + VY] = ovy
    scr[(b * rows + i) * N_SCR + GX] = gx
    scr[(b * rows + i) * N_SCR + GY] = gy
    return ti.Vector([ox, oy, ovx, ovy])


@ti.func
def func_tail_load(b, rows, n, q, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template()):
    """Add the point load on the tail q = [x, y, vx, vy] (output of segment n) to that segment's
    ground load: the pull-out resistance of the next segment while one is left, else the arrest."""
    if n > 0:
        gx = 0.0
        gy = 0.0
        if n < info_i[b, NTOT]:
            coef = -seg[(b * rows + n) * N_SEG + SEG_PULL] * ti.sqrt(q[2] * q[2] + q[3] * q[3])
            gx = coef * q[2]
            gy = coef * q[3]
        elif info_i[b, ARREST_ON] != 0:
            gx = -info_f[b, KA] * q[0] - info_f[b, CA] * q[2]
            gy = -info_f[b, KA] * q[1] - info_f[b, CA] * q[3]
        o = (b * rows + n - 1) * N_SCR
        scr[o + GX] = scr[o + GX] + gx
        scr[o + GY] = scr[o + GY] + gy


@ti.func
def func_base_point(b, info_f: ti.template(), info_i: ti.template(), roc: ti.template()):
    """Rocket base B (input of segment 1) for the current stage: [x, y, vx, vy]; P for the pinned chain."""
    out = ti.Vector([0.0, 0.0, 0.0, 0.0])
    if info_i[b, KIND] == KIND_MICLIC:
        xcg = info_f[b, XCG]
        q = roc[b, RQ]
        c = roc[b, RCS]
        s = roc[b, RSN]
        out = ti.Vector([roc[b, RX] - xcg * c, roc[b, RY] - xcg * s,
                         roc[b, RVX] + xcg * q * s, roc[b, RVY] - xcg * q * c])
    return out


@ti.func
def func_pass_loads(b, rows, n, trig, keep_points, want_energy, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), roc: ti.template()):
    """Geometry and loads of every deployed segment for the current stage state, from the rocket
    base down the line. trig: take cos/sin of PHI (after a restart or a deployment), else the
    CS/SN the forward sweep stored. Returns [tail x m, tail y m, line energy J (if want_energy)]."""
    pp = func_pass_params(b, info_f, info_i)
    g = info_f[b, G]
    p = func_base_point(b, info_f, info_i, roc)
    energy = 0.0
    for i in range(n):
        o = (b * rows + i) * N_SCR
        c = 0.0
        sn = 0.0
        if trig:
            phi = scr[o + PHI]
            c = ti.cos(phi)
            sn = ti.sin(phi)
            scr[o + CS] = c
            scr[o + SN] = sn
        else:
            c = scr[o + CS]
            sn = scr[o + SN]
        q = func_seg_state(b, rows, i, c, sn, p[0], p[1], p[2], p[3], keep_points, pp, seg, scr)
        if want_energy:
            energy += func_seg_energy(seg[(b * rows + i) * N_SEG + SEG_MASS], pp[0], g, scr[o + OM], p, q)
        p = q
    func_tail_load(b, rows, n, p, info_f, info_i, seg, scr)
    return ti.Vector([p[0], p[1], energy])


@ti.func
def func_pass_riccati(b, rows, n, info_f: ti.template(), seg: ti.template(), scr: ti.template()):
    """Backward sweep from the free tail: returns [Kxx, Kxy, Kyy, bx, by] of segment 1."""
    l = info_f[b, LSEG]
    kxx = 0.0
    kxy = 0.0
    kyy = 0.0
    bx = 0.0
    by = 0.0
    ll = l * l
    for j in range(n):
        i = n - 1 - j
        o = (b * rows + i) * N_SEG
        m = seg[o + SEG_MASS]
        hm = seg[o + SEG_HALFM]
        c = scr[(b * rows + i) * N_SCR + CS]
        s = scr[(b * rows + i) * N_SCR + SN]
        om2 = scr[(b * rows + i) * N_SCR + OM] * scr[(b * rows + i) * N_SCR + OM]
        fx = scr[(b * rows + i) * N_SCR + FX]
        fy = scr[(b * rows + i) * N_SCR + FY]
        bx -= scr[(b * rows + i) * N_SCR + GX]
        by -= scr[(b * rows + i) * N_SCR + GY]
        # n^T K n from the squares of (c, s), which do not wait for K: the shortest path from K to
        # the next K (the sweep's critical path, with the division on it)
        qk = (kxx * (ll * s * s) + kyy * (ll * c * c)) - kxy * (ll * 2.0 * s * c)
        nx = -s
        ny = c
        knx = kxx * nx + kxy * ny
        kny = kxy * nx + kyy * ny
        kex = kxx * c + kxy * s
        key = kxy * c + kyy * s
        wx = l * (hm * nx + knx)
        wy = l * (hm * ny + kny)
        idn = 1.0 / (seg[o + SEG_IA] + qk)
        hh = 0.5 * l * ((nx * fx + ny * fy) + 2.0 * om2 * l * (nx * kex + ny * key) - 2.0 * (nx * bx + ny * by)) * idn
        scr[(b * rows + i) * N_SCR + WX] = wx
        scr[(b * rows + i) * N_SCR + WY] = wy
        scr[(b * rows + i) * N_SCR + IDN] = idn
        scr[(b * rows + i) * N_SCR + HH] = hh
        kxx, kxy, kyy = (m + kxx) - wx * wx * idn, kxy - wx * wy * idn, (m + kyy) - wy * wy * idn
        bx, by = wx * hh - om2 * l * (hm * c + kex) + bx - fx, wy * hh - om2 * l * (hm * s + key) + by - fy
    return ti.Vector([kxx, kxy, kyy, bx, by])


@ti.func
def func_rocket_solve(b, rows, n, tau, kp, kb, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), thr: ti.template(), roc: ti.template()):
    """Rocket loads and the 3x3 solve for (a_R, qdot) given f_1 = K_1 a_B + b_1 (MODEL.md 2, 6).

    Returns [ax, ay, qdot, f1x, f1y, aoa rad, thrust N, mass kg, a_Bx, a_By, pitch inertia kg m^2]."""
    res = ti.Vector([0.0, 0.0, 0.0, kb[3], kb[4], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    if info_i[b, KIND] == KIND_MICLIC:
        tf = func_thrust_eval(thr, b, info_i[b, NPTS], kp, info_f[b, ITOTAL], tau)
        thrust = tf[0]
        burned = tf[1] / info_f[b, CEFF]
        m = info_f[b, M0] - burned
        jr = info_f[b, J0] + burned / info_f[b, MPROP] * (info_f[b, JB] - info_f[b, J0])
        xcg = info_f[b, XCG]
        th = roc[b, RTH]
        q = roc[b, RQ]
        ux = roc[b, RCS]
        uy = roc[b, RSN]
        nx = -uy
        ny = ux
        vax = roc[b, RVX] - info_f[b, WIND]
        vay = roc[b, RVY]
        speed = ti.sqrt(vax * vax + vay * vay)
        fx = thrust * ux
        fy = thrust * uy - m * info_f[b, G]
        mom = 0.0
        aoa = 0.0
        if speed > 1e-6:
            aoa = func_wrap_pi(th - ti.atan2(vay, vax))
            dr = info_f[b, DROCK]
            qs = 0.5 * info_f[b, RHO] * speed * speed * 0.25 * PI * dr * dr
            drag = qs * (info_f[b, CD0] + info_f[b, CD2] * aoa * aoa) / speed
            lift = qs * info_f[b, CLA] * aoa / speed
            fx += -drag * vax - lift * vay
            fy += -drag * vay + lift * vax
            mom = qs * dr * (info_f[b, CMA] * aoa + info_f[b, CMQ] * q * dr / (2.0 * speed))
        kxx = kb[0]
        kxy = kb[1]
        kyy = kb[2]
        b1x = kb[3]
        b1y = kb[4]
        if n == 0:  # no line yet: the pull-out force acts on the base itself (f_1 = -F_pull)
            bvx = roc[b, RVX] + xcg * q * uy
            bvy = roc[b, RVY] - xcg * q * ux
            coef = seg[(b * rows + 0) * N_SEG + SEG_PULL] * ti.sqrt(bvx * bvx + bvy * bvy)
            b1x = coef * bvx
            b1y = coef * bvy
        # centripetal part of a_B: x_cg q^2 u; unknown part: a_R - x_cg qdot n_R
        cx = xcg * q * q * ux
        cy = xcg * q * q * uy
        knx = kxx * nx + kxy * ny
        kny = kxy * nx + kyy * ny
        a11 = m + kxx
        a12 = kxy
        a22 = m + kyy
        a13 = -xcg * knx
        a23 = -xcg * kny
        a33 = jr + xcg * xcg * (nx * knx + ny * kny)
        r1 = fx - (kxx * cx + kxy * cy) - b1x
        r2 = fy - (kxy * cx + kyy * cy) - b1y
        r3 = mom + xcg * (nx * (kxx * cx + kxy * cy + b1x) + ny * (kxy * cx + kyy * cy + b1y))
        # symmetric 3x3 solve by cofactors
        c11 = a22 * a33 - a23 * a23
        c12 = a13 * a23 - a12 * a33
        c13 = a12 * a23 - a13 * a22
        c22 = a11 * a33 - a13 * a13
        c23 = a12 * a13 - a11 * a23
        c33 = a11 * a22 - a12 * a12
        inv_det = 1.0 / (a11 * c11 + a12 * c12 + a13 * c13)
        ax = (c11 * r1 + c12 * r2 + c13 * r3) * inv_det
        ay = (c12 * r1 + c22 * r2 + c23 * r3) * inv_det
        qd = (c13 * r1 + c23 * r2 + c33 * r3) * inv_det
        abx = ax - xcg * qd * nx + cx
        aby = ay - xcg * qd * ny + cy
        res = ti.Vector([ax, ay, qd, kxx * abx + kxy * aby + b1x, kxy * abx + kyy * aby + b1y,
                         aoa, thrust, m, abx, aby, jr])
    return res


@ti.func
def func_sincos_small(d):
    """(sin d, cos d) by Taylor series, exact to rounding for |d| <= 0.2 (the caller checks)."""
    d2 = d * d
    sn = d * (1.0 - d2 * INV[6] * (1.0 - d2 * INV[20] * (1.0 - d2 * INV[42] * (1.0 - d2 * INV[72] * (1.0 - d2 * INV[110])))))
    cs = 1.0 - d2 * 0.5 * (1.0 - d2 * INV[12] * (1.0 - d2 * INV[30] * (1.0 - d2 * INV[56] * (1.0 - d2 * INV[90] * (1.0 - d2 * INV[132])))))
    return ti.Vector([sn, cs])


@ti.func
def func_rk4_coeffs(s, h):
    """[w, ck, ca] of RK4 stage s: the stage's weight in the sum of derivatives, and the next
    state as y0 + ck k_s + ca sum(w k): the next stage's (ca = 0), or the step's end (ck = 0)."""
    w = 1.0
    if s == 1 or s == 2:
        w = 2.0
    ck = 0.5 * h
    ca = 0.0
    if s == 2:
        ck = h
    elif s == 3:
        ck = 0.0
        ca = h / 6.0
    return ti.Vector([w, ck, ca])


@ti.func
def func_seg_energy(m, l, g, om, pin, pout):
    """Kinetic + potential energy of a segment (mass m kg, length l m, rate om rad/s) between its
    input and output points pin, pout = [x, y, vx, vy], J (y = 0 datum)."""
    vcx = 0.5 * (pin[2] + pout[2])
    vcy = 0.5 * (pin[3] + pout[3])
    return 0.5 * m * (vcx * vcx + vcy * vcy) + m * l * l / 24.0 * om * om + m * g * 0.5 * (pin[1] + pout[1])


@ti.func
def func_pass_forward(b, rows, n, s, h, want_energy, ab, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), roc: ti.template()):
    """Forward sweep of stage s: alpha_i and a_O down the chain from a_B, RK4 accumulation and the
    next stage's cos/sin; then the loads pass of the next stage. The rocket's next-stage state
    must already be in roc.

    Returns [tail_ax, tail_ay, tail_x, tail_y, energy]: the tail acceleration at this stage
    (a_B when n = 0), and the tail position and (pinned chain only) total energy at the new state."""
    l = info_f[b, LSEG]
    co = func_rk4_coeffs(s, h)
    w = co[0]
    ck = co[1]
    ca = co[2]
    aix = ab[0]
    aiy = ab[1]
    for i in range(n):
        c = scr[(b * rows + i) * N_SCR + CS]
        sn = scr[(b * rows + i) * N_SCR + SN]
        om = scr[(b * rows + i) * N_SCR + OM]
        alpha = -(scr[(b * rows + i) * N_SCR + WX] * aix + scr[(b * rows + i) * N_SCR + WY] * aiy) * scr[(b * rows + i) * N_SCR + IDN] + scr[(b * rows + i) * N_SCR + HH]
        aix += -alpha * l * sn - om * om * l * c
        aiy += alpha * l * c - om * om * l * sn
        if s == 0:
            scr[(b * rows + i) * N_SCR + PHI0] = scr[(b * rows + i) * N_SCR + PHI]
            scr[(b * rows + i) * N_SCR + OM0] = om
            scr[(b * rows + i) * N_SCR + C0] = c
            scr[(b * rows + i) * N_SCR + S0] = sn
            scr[(b * rows + i) * N_SCR + AP] = om
            scr[(b * rows + i) * N_SCR + AO] = alpha
        else:
            scr[(b * rows + i) * N_SCR + AP] = scr[(b * rows + i) * N_SCR + AP] + w * om
            scr[(b * rows + i) * N_SCR + AO] = scr[(b * rows + i) * N_SCR + AO] + w * alpha
        phi0 = scr[(b * rows + i) * N_SCR + PHI0]
        phin = phi0 + ck * om + ca * scr[(b * rows + i) * N_SCR + AP]
        scr[(b * rows + i) * N_SCR + PHI] = phin
        scr[(b * rows + i) * N_SCR + OM] = scr[(b * rows + i) * N_SCR + OM0] + ck * alpha + ca * scr[(b * rows + i) * N_SCR + AO]
        # The angle moves little in a step from phi0, whose cos/sin are known: rotate instead of
        # calling cos/sin (libm's pair cost about a fifth of the whole flight). At the step's end the
        # rotated pair is scaled back onto the unit circle (one Newton step of 1/sqrt), so its
        # length never drifts; the angle it encodes drifts from phi by rounding only (1e-16 rad
        # per step), and every deployment resets all pairs to cos/sin of phi.
        d = phin - phi0
        cn = 0.0
        snn = 0.0
        ad = ti.abs(d)
        if ad <= 0.2:
            sd = 0.0
            cd = 0.0
            if ad <= 0.01:
                # series to d^5 / d^6: within an ulp for |d| <= 0.01, the common case; the longer
                # func_sincos_small for every |d| <= 0.2 was 4 % slower (measured A/B)
                d2 = d * d
                # multiplications by reciprocals: without fast-math a division by a constant stays a division
                sd = d * (1.0 - d2 * INV[6] * (1.0 - d2 * INV[20]))
                cd = 1.0 - d2 * 0.5 * (1.0 - d2 * INV[12] * (1.0 - d2 * INV[30]))
            else:
                r = func_sincos_small(d)
                sd = r[0]
                cd = r[1]
            c0 = scr[(b * rows + i) * N_SCR + C0]
            s0 = scr[(b * rows + i) * N_SCR + S0]
            cn = c0 * cd - s0 * sd
            snn = s0 * cd + c0 * sd
            if s == 3:
                f = 1.5 - 0.5 * (cn * cn + snn * snn)
                cn *= f
                snn *= f
        else:
            cn = ti.cos(phin)
            snn = ti.sin(phin)
        scr[(b * rows + i) * N_SCR + CS] = cn
        scr[(b * rows + i) * N_SCR + SN] = snn
    q = func_pass_loads(b, rows, n, False, s == 3, want_energy, info_f, info_i, seg, scr, roc)
    return ti.Vector([aix, aiy, q[0], q[1], q[2]])


@ti.func
def func_rocket_advance(b, s, h, acc, roc: ti.template()):
    """RK4 bookkeeping of the rocket for stage s, given its derivative acc = [ax, ay, qdot]."""
    ks = ti.Vector([roc[b, RVX], roc[b, RVY], acc[0], acc[1], roc[b, RQ], acc[2]])
    co = func_rk4_coeffs(s, h)
    for j in ti.static(range(6)):
        if s == 0:
            roc[b, RX0 + j] = roc[b, RX + j]
            roc[b, RAX + j] = ks[j]
        else:
            roc[b, RAX + j] = roc[b, RAX + j] + co[0] * ks[j]
        roc[b, RX + j] = roc[b, RX0 + j] + co[1] * ks[j] + co[2] * roc[b, RAX + j]
    func_rocket_pitch(b, roc)


@ti.func
def func_rocket_pitch(b, roc: ti.template()):
    """cos/sin of the rocket's pitch, once per stage state: the rocket solve and both passes
    that start from the rocket base read them (three libm pairs per stage otherwise)."""
    roc[b, RCS] = ti.cos(roc[b, RTH])
    roc[b, RSN] = ti.sin(roc[b, RTH])


@ti.func
def func_restart(b, rows, n, scr: ti.template(), roc: ti.template()):
    """Back to the saved start of the step (for a secant re-integration)."""
    for i in range(n):
        scr[(b * rows + i) * N_SCR + PHI] = scr[(b * rows + i) * N_SCR + PHI0]
        scr[(b * rows + i) * N_SCR + OM] = scr[(b * rows + i) * N_SCR + OM0]
    for j in ti.static(range(6)):
        roc[b, RX + j] = roc[b, RX0 + j]
    func_rocket_pitch(b, roc)


@ti.func
def func_snapshot(b, rows, n, which, slot, info_f: ti.template(), info_i: ti.template(), roc: ti.template(), scr: ti.template(), snap: ti.template()):
    """Line shape (B, then every output point) of the current stage state, m."""
    p = func_base_point(b, info_f, info_i, roc)
    for j in ti.static(range(4)):
        snap[slot, which, 0, j] = p[j]
    for i in range(n):
        snap[slot, which, i + 1, 0] = scr[(b * rows + i) * N_SCR + PX]
        snap[slot, which, i + 1, 1] = scr[(b * rows + i) * N_SCR + PY]
        snap[slot, which, i + 1, 2] = scr[(b * rows + i) * N_SCR + VX]
        snap[slot, which, i + 1, 3] = scr[(b * rows + i) * N_SCR + VY]


@ti.func
def func_balance(b, rows, n, m_rocket, j_rocket, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), roc: ti.template()):
    """Total momentum [px, py] kg m/s and energy J (kinetic + potential, y = 0 datum) of the
    rocket and the deployed line, from the current stage state and its loads pass."""
    g = info_f[b, G]
    l = info_f[b, LSEG]
    px = 0.0
    py = 0.0
    e = 0.0
    if info_i[b, KIND] == KIND_MICLIC:
        vx = roc[b, RVX]
        vy = roc[b, RVY]
        px = m_rocket * vx
        py = m_rocket * vy
        e = 0.5 * m_rocket * (vx * vx + vy * vy) + 0.5 * j_rocket * roc[b, RQ] ** 2 + m_rocket * g * roc[b, RY]
    p = func_base_point(b, info_f, info_i, roc)
    for i in range(n):
        o = (b * rows + i) * N_SCR
        m = seg[(b * rows + i) * N_SEG + SEG_MASS]
        q = ti.Vector([scr[o + PX], scr[o + PY], scr[o + VX], scr[o + VY]])
        px += m * 0.5 * (p[2] + q[2])
        py += m * 0.5 * (p[3] + q[3])
        e += func_seg_energy(m, l, g, scr[o + OM], p, q)
        p = q
    return ti.Vector([px, py, e])


@ti.func
def func_simulate(b, rows, info_f: ti.template(), info_i: ti.template(), seg: ti.template(), thr: ti.template(), phi_idx: ti.template(), scr: ti.template(), roc: ti.template(), out: ti.template(), hist: ti.template(), snap: ti.template()):
    kind = info_i[b, KIND]
    ntot = info_i[b, NTOT]
    npts = info_i[b, NPTS]
    slot = info_i[b, HSLOT]
    every = info_i[b, HEVERY]
    dt = info_f[b, DT]
    tmax = info_f[b, TMAX]
    l = info_f[b, LSEG]
    tol = 1e-9 * dt
    want_energy = kind == KIND_PINNED

    # ---- initial state ----
    n = 0
    for i in range(ntot):
        for j in ti.static(range(N_SCR)):
            scr[(b * rows + i) * N_SCR + j] = 0.0
    for j in ti.static(range(N_ROC)):
        roc[b, j] = 0.0
    if kind == KIND_PINNED:
        n = ntot  # every rod along +x at rest (PHI = OM = 0)
    else:
        th = info_f[b, ELEV]
        xcg = info_f[b, XCG]
        roc[b, RX] = xcg * ti.cos(th)
        roc[b, RY] = xcg * ti.sin(th)
        roc[b, RVX] = info_f[b, V0] * ti.cos(th)
        roc[b, RVY] = info_f[b, V0] * ti.sin(th)
        roc[b, RTH] = th
    func_rocket_pitch(b, roc)
    for j in ti.static(range(N_OUT)):
        out[b, j] = NAN
    out[b, O_STATUS] = STATUS_RUNNING
    out[b, O_PEAKT] = 0.0
    out[b, O_PEAKT_T] = 0.0
    out[b, O_AOA_MAX] = 0.0
    out[b, O_TAILACC_MAX] = 0.0
    out[b, O_NHIST] = 0.0
    out[b, O_SEGSTAGES] = 0.0
    if info_i[b, ARREST_ON] != 0:
        out[b, O_ARREST_MAX] = 0.0
    if want_energy:
        out[b, O_EDRIFT] = 0.0

    t = 0.0
    k = 0  # completed grid steps
    at_grid = 1
    last_hist = -1
    valid = 0  # are the stage loads (CS, SN, PX.., FX.., GX..) those of the current stage state?
    mode = 0  # 0: normal substep; 1: secant re-integration towards a deployment
    it = 0
    h = 0.0
    hfull = 0.0
    ta = 0.0
    ga = 0.0
    tb = 0.0
    gb = 0.0
    gstart = -l
    done = 0
    snap_full_pending = 0
    kp = -1
    n_iter = 0
    max_iter = 5 * int(tmax / dt) + 10 * ntot + 1000
    wdenom = 1.0  # total weight x total length (energy normalisation)
    if want_energy:
        mtot = 0.0
        for i in range(ntot):
            mtot += seg[(b * rows + i) * N_SEG + SEG_MASS]
        wdenom = mtot * info_f[b, G] * ntot * l

    while True:
        n_iter += 1
        if mode == 0:
            tg = (k + 1) * dt
            h = tg - t
            tbk = func_next_breakpoint(thr, b, npts, t, tol)
            if tbk < tg - tol:
                h = tbk - t
            hfull = h
        kp = func_thrust_piece(thr, b, npts, t + 0.5 * h)

        fw = ti.Vector([0.0, 0.0, 0.0, 0.0, 0.0])
        for s in range(4):
            tau = t
            if s == 1 or s == 2:
                tau = t + 0.5 * h
            elif s == 3:
                tau = t + h
            if valid == 0:
                func_pass_loads(b, rows, n, True, True, False, info_f, info_i, seg, scr, roc)
                if want_energy and s == 0 and t == 0.0:
                    out[b, O_E0] = func_balance(b, rows, n, 0.0, 0.0, info_f, info_i, seg, scr, roc)[2]
                valid = 1
            kb = func_pass_riccati(b, rows, n, info_f, seg, scr)
            out[b, O_SEGSTAGES] = out[b, O_SEGSTAGES] + n
            rs = func_rocket_solve(b, rows, n, tau, kp, kb, info_f, info_i, seg, thr, roc)
            ab = ti.Vector([rs[8], rs[9]])
            hrow = -1
            if s == 0:
                # ---- diagnostics of the state at the start of the substep ----
                tension = ti.sqrt(rs[3] * rs[3] + rs[4] * rs[4])
                if tension > out[b, O_PEAKT]:
                    out[b, O_PEAKT] = tension
                    out[b, O_PEAKT_T] = t
                if rs[6] > 0.0 and ti.abs(rs[5]) > out[b, O_AOA_MAX]:
                    out[b, O_AOA_MAX] = ti.abs(rs[5])
                if n == ntot and n > 0 and info_i[b, ARREST_ON] != 0:
                    ax_ = -info_f[b, KA] * scr[(b * rows + n - 1) * N_SCR + PX] - info_f[b, CA] * scr[(b * rows + n - 1) * N_SCR + VX]
                    ay_ = -info_f[b, KA] * scr[(b * rows + n - 1) * N_SCR + PY] - info_f[b, CA] * scr[(b * rows + n - 1) * N_SCR + VY]
                    fa = ti.sqrt(ax_ * ax_ + ay_ * ay_)
                    if fa > out[b, O_ARREST_MAX]:
                        out[b, O_ARREST_MAX] = fa
                if kind == KIND_MICLIC and t >= info_f[b, TBURN] - tol and func_is_bad(out[b, O_SEG_BURN]):
                    out[b, O_SEG_BURN] = n
                    if slot >= 0:
                        func_snapshot(b, rows, n, SNAP_BURNOUT, slot, info_f, info_i, roc, scr, snap)
                if snap_full_pending != 0:
                    snap_full_pending = 0
                    if slot >= 0:
                        func_snapshot(b, rows, n, SNAP_FULL, slot, info_f, info_i, roc, scr, snap)
                if slot >= 0 and (done != 0 or (mode == 0 and at_grid != 0 and k % every == 0 and k != last_hist)):
                    last_hist = k
                    row = int(out[b, O_NHIST])
                    if row < hist.shape[1]:
                        hrow = row
                        out[b, O_NHIST] = row + 1
                        bp = func_base_point(b, info_f, info_i, roc)
                        tx = bp[0]
                        ty = bp[1]
                        if n > 0:
                            tx = scr[(b * rows + n - 1) * N_SCR + PX]
                            ty = scr[(b * rows + n - 1) * N_SCR + PY]
                        hist[slot, row, H_T] = t
                        hist[slot, row, H_X] = roc[b, RX]
                        hist[slot, row, H_Y] = roc[b, RY]
                        hist[slot, row, H_VX] = roc[b, RVX]
                        hist[slot, row, H_VY] = roc[b, RVY]
                        hist[slot, row, H_TH] = roc[b, RTH] * 180.0 / PI
                        hist[slot, row, H_AOA] = rs[5] * 180.0 / PI
                        hist[slot, row, H_THRUST] = rs[6]
                        hist[slot, row, H_MASS] = rs[7]
                        hist[slot, row, H_TENSION] = tension
                        hist[slot, row, H_NDEP] = n
                        hist[slot, row, H_TAILX] = tx
                        hist[slot, row, H_TAILY] = ty
                        bal = func_balance(b, rows, n, rs[7], rs[10], info_f, info_i, seg, scr, roc)
                        hist[slot, row, H_PX] = bal[0]
                        hist[slot, row, H_PY] = bal[1]
                        hist[slot, row, H_ENERGY] = bal[2]
                        for j in range(info_i[b, NPHI]):
                            hist[slot, row, N_HIST_FIXED + j] = scr[(b * rows + phi_idx[b, j]) * N_SCR + PHI]
            if kind == KIND_MICLIC:
                func_rocket_advance(b, s, h, ti.Vector([rs[0], rs[1], rs[2]]), roc)
            fw = func_pass_forward(b, rows, n, s, h, want_energy and s == 3, ab, info_f, info_i, seg, scr, roc)
            if s == 0:
                if n < ntot:
                    acc = ti.sqrt(fw[0] * fw[0] + fw[1] * fw[1])
                    if acc > out[b, O_TAILACC_MAX]:
                        out[b, O_TAILACC_MAX] = acc
                if hrow >= 0:
                    hist[slot, hrow, H_TAILAX] = fw[0]
                    hist[slot, hrow, H_TAILAY] = fw[1]
                if done != 0:
                    break
        if done != 0:
            break

        # ---- the substep is integrated: the new state is the current stage state ----
        g = ti.sqrt(fw[2] * fw[2] + fw[3] * fw[3]) - l
        accept = 1
        deploy = 0
        if mode == 0:
            if kind == KIND_MICLIC and n < ntot and g >= 0.0:
                mode = 1
                it = 0
                ta = 0.0
                ga = gstart
                tb = h
                gb = g
                accept = 0
        else:
            it += 1
            if it < 3:
                ta = tb
                ga = gb
                tb = h
                gb = g
                accept = 0
            else:
                deploy = 1
                mode = 0
        if accept == 0:
            hn = tb - gb * (tb - ta) / (gb - ga)
            if not (hn > 1e-6 * hfull and hn <= hfull):  # also catches NaN
                hn = 0.5 * (ta + tb)
                if not (hn > 1e-6 * hfull):
                    hn = hfull
            h = hn
            func_restart(b, rows, n, scr, roc)
            valid = 0
            continue

        # ---- accept ----
        t_prev = t
        t += h
        at_grid = 0
        if ti.abs(t - (k + 1) * dt) <= tol:
            k += 1
            t = k * dt
            at_grid = 1
        gstart = g
        if deploy != 0:
            # new segment at the tail, pointing from the tail to P, moving with the tail
            scr[(b * rows + n) * N_SCR + PHI] = ti.atan2(-fw[3], -fw[2])
            scr[(b * rows + n) * N_SCR + OM] = 0.0
            scr[(b * rows + n) * N_SCR + PHI0] = scr[(b * rows + n) * N_SCR + PHI]
            scr[(b * rows + n) * N_SCR + OM0] = 0.0
            gstart = ti.sqrt((fw[2] + l * ti.cos(scr[(b * rows + n) * N_SCR + PHI])) ** 2 + (fw[3] + l * ti.sin(scr[(b * rows + n) * N_SCR + PHI])) ** 2) - l
            n += 1
            valid = 0
            if n == ntot:
                out[b, O_TFULL] = t
                out[b, O_VY_FULL] = roc[b, RVY]
                snap_full_pending = 1
        if want_energy:
            de = ti.abs(fw[4] - out[b, O_E0]) / wdenom
            if de > out[b, O_EDRIFT] or func_is_bad(de):
                out[b, O_EDRIFT] = de
        # ---- end of run? ----
        # Non-finite, or so large that only a numerical blow-up explains it (RK4 past its
        # stability limit grows by orders of magnitude per step but may pass the ground first).
        bad = func_is_bad(g) or ti.abs(g) > LIMIT_POS
        for j in ti.static(range(6)):
            if func_is_bad(roc[b, RX + j]) or ti.abs(roc[b, RX + j]) > LIMIT_POS:
                bad = True
        if bad:
            out[b, O_STATUS] = STATUS_DIVERGED
            done = 1
        elif kind == KIND_MICLIC and t > info_f[b, TIMPACT] and roc[b, RY] <= 0.0:
            y0 = roc[b, RY0]
            frac = y0 / (y0 - roc[b, RY])
            out[b, O_STATUS] = STATUS_OK
            out[b, O_TFLIGHT] = t_prev + frac * h
            out[b, O_RANGE] = roc[b, RX0] + frac * (roc[b, RX] - roc[b, RX0])
            done = 1
        elif t >= tmax - tol:
            out[b, O_STATUS] = STATUS_TMAX
            done = 1
        elif n_iter > max_iter:
            out[b, O_STATUS] = STATUS_DIVERGED
            done = 1
    out[b, O_TEND] = t
    out[b, O_NDEP] = n
    out[b, O_NSTEPS] = k


def make_kernel(block_dim: int, pad: int):
    """The batch kernel: simulation b runs in iteration b * pad of the outer parallel loop.

    Taichi 1.7's CPU backend hands its threads chunks of at least 512 iterations of a parallel
    loop, whatever `block_dim` says (measured: a 4-iteration loop runs on one thread), so on the
    CPU pad = 512 makes every chunk one simulation and a batch of 2 already uses 2 threads; the
    other iterations do nothing. On a GPU pad = 1: one thread per simulation."""

    @ti.kernel
    def kernel_run(info_f: ti.types.ndarray(dtype=ti.f64, ndim=2), info_i: ti.types.ndarray(dtype=ti.i32, ndim=2),
                   seg: ti.types.ndarray(dtype=ti.f64, ndim=1), thr: ti.types.ndarray(dtype=ti.f64, ndim=3),
                   phi_idx: ti.types.ndarray(dtype=ti.i32, ndim=2), scr: ti.types.ndarray(dtype=ti.f64, ndim=1),
                   roc: ti.types.ndarray(dtype=ti.f64, ndim=2), out: ti.types.ndarray(dtype=ti.f64, ndim=2),
                   hist: ti.types.ndarray(dtype=ti.f64, ndim=3), snap: ti.types.ndarray(dtype=ti.f64, ndim=4)):
        ti.loop_config(block_dim=block_dim)
        for g in range(info_f.shape[0] * pad):
            if g % pad == 0:
                b = g // pad
                func_simulate(b, info_i[b, NROWS], info_f, info_i, seg, thr, phi_idx, scr, roc, out, hist, snap)

    return kernel_run
