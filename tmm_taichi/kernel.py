"""The Riccati transfer-matrix solver as one Taichi kernel: one thread runs a group of LANES
simulations (lanes.py) from launch to impact, in lockstep.

The time loop, the events and the bookkeeping here are the same for both models; what depends on
the geometry (the passes over the chain, the rocket, a lane's start, restart, deployment, points
and outputs) comes from the model module passed as the compile-time argument `geo`: planar.py
(the vertical plane, model version 3's kernel) or spatial.py (docs/MODEL.md version 4), which
offer the same functions with the same arguments.

Per round every running lane attempts one (sub)step of its own length; per RK4 stage the group
makes the three passes over the chain together (passes.py), and in between each lane does its
own rocket solve and bookkeeping, one lane after the other, from its row of `ctl`.

Events (docs/MODEL.md section 5): thrust breakpoints are substep boundaries; a deployment found at
the end of a (sub)step is located by three secant re-integrations from the saved start of the
step, the segment is added there, and the rest of the grid step is integrated. Each lane does
this on its own clock: while one re-integrates, its neighbours go on with their steps.

Every simulation's parameters are one row of the packed arrays described in `layout.py`; the
per-segment arrays `scr` and `seg` are one item per segment row of a group (row g * rows + i),
holding every column of every lane (lanes.func_col). One index per row and constant offsets for
the columns: Taichi reloads an ndarray's data pointer after every store through it and computes
each index in 32 bits, so an index per column cost four instructions per access (docs/TMM.md).
"""

import math

import taichi as ti

from . import lanes
from . import planar as planar_model
from . import spatial as spatial_model
from .lanes import func_max_lane, func_set, func_vfill
from .layout import *  # noqa: F403 -- the column indices are the kernel's vocabulary
from .rk4 import func_rk4_coeffs
from .rocket import (func_break_stretch, func_is_bad, func_load_kink, func_next_breakpoint, func_rope_tension, func_slack_end,
                     func_thrust_piece)

PI = math.pi
NAN = float("nan")
LIMIT_POS = 1e7  # |position| m, |velocity| m/s, |rate| rad/s beyond which a run is 'diverged'
ROPE_TOL = 1e-9  # m: a stretch this close to a rope branch's end is at it (func_rope_regime)


@ti.func
def func_chain_lengths(g, ctl: ti.template()):
    """Deployed segments of each lane of group g; 0 for a lane that has finished (int vector)."""
    nv = ti.Vector([0 for _ in ti.static(range(lanes.LANES))])
    for q in ti.static(range(lanes.LANES)):
        if ctl[g * lanes.LANES + q, CT_FIN] == 0.0:
            nv[q] = int(ctl[g * lanes.LANES + q, CT_N])
    return nv


@ti.func
def func_final_outputs(g, q, rows, n, m_rocket, j_rocket, geo: ti.template(), info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), roc: ti.template(), ctl: ti.template(), out: ti.template(), snap: ti.template()):
    """Lane q's outputs from its final state (the stage state at s = 0 of its last round): the
    energy at the end and the ledger's terms, the rocket's final x, the explosive section's
    lay-down and the line's shape at the end (docs/MODEL.md 11, 12). For a run that ended at the
    impact every point is taken back to the impact time along its velocity, and the ledger along
    its powers, as range_m is interpolated inside the step."""
    b = g * lanes.LANES + q
    back = 0.0
    out[b, O_REST_X] = geo.func_rocket_track(b, roc)[1]
    if info_i[b, END_MODE] == END_IMPACT and out[b, O_STATUS] == STATUS_OK:
        back = ctl[b, CT_T] - out[b, O_TFLIGHT]
        out[b, O_REST_X] = out[b, O_RANGE]
    # the ledger at the run's end too: its terms and E taken back along this state's powers (the
    # stage-0 powers, CT_WACC at s = 0), dE/dt being their sum; the residual is unchanged by it
    e_end = geo.func_balance(g, q, rows, n, m_rocket, j_rocket, info_f, info_i, seg, scr, roc, ctl)[3]
    for j in ti.static(range(N_LEDGER)):
        out[b, O_LEDGER + j] = ctl[b, CT_W + j] - back * ctl[b, CT_WACC + j]
        e_end -= back * ctl[b, CT_WACC + j]
    out[b, O_E_END] = e_end
    geo.func_laydown(g, q, rows, n, back, info_f, info_i, roc, scr, out)
    slot = info_i[b, HSLOT]
    if slot >= 0:
        geo.func_snapshot(g, q, rows, n, SNAP_END, slot, back, info_f, info_i, roc, scr, snap)


@ti.func
def func_lane_start(g, q, rows, geo: ti.template(), info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), roc: ti.template(), ctl: ti.template(), out: ti.template()):
    """Initial state of lane q: the rocket on the launcher (or the pinned chain at its start)."""
    b = g * lanes.LANES + q
    kind = info_i[b, KIND]
    ntot = info_i[b, NTOT]
    for j in range(N_CTL):
        ctl[b, j] = 0.0
    for j in range(roc.shape[1]):
        roc[b, j] = 0.0
    n = geo.func_lane_start(g, q, rows, info_f, info_i, scr, roc)
    for j in range(N_OUT):
        out[b, j] = NAN
    out[b, O_STATUS] = STATUS_RUNNING
    out[b, O_WHY] = WHY_NONE
    out[b, O_PEAKT] = 0.0
    out[b, O_PEAKT_T] = 0.0
    out[b, O_AOA_MAX] = 0.0
    out[b, O_TAILACC_MAX] = 0.0
    out[b, O_NHIST] = 0.0
    out[b, O_SEGSTAGES] = 0.0
    if info_i[b, ARREST_ON] != 0:
        out[b, O_ARREST_MAX] = 0.0
    out[b, O_PEAKT_POW] = 0.0
    out[b, O_BROKEN] = 0.0
    if kind == KIND_MICLIC:  # the launch state's energy: the rocket alone, not turning
        out[b, O_E0] = 0.5 * info_f[b, M0] * info_f[b, V0] ** 2 + info_f[b, M0] * info_f[b, G] * (
            info_f[b, XCG] * ti.sin(info_f[b, ELEV]))
        ctl[b, CT_YMIN0] = geo.func_rocket_ymin(b, info_f, roc)
        # the paying-out piece starts at P along the launch axis u0 (docs/MODEL.md 4)
        ce = ti.cos(info_f[b, ELEV])
        ctl[b, CT_EHAT] = ce * ti.cos(info_f[b, AZIM])
        ctl[b, CT_EHAT + 1] = ti.sin(info_f[b, ELEV])
        ctl[b, CT_EHAT + 2] = ce * ti.sin(info_f[b, AZIM])
    wdenom = 1.0  # total weight x total length (energy normalisation)
    if kind == KIND_PINNED:
        out[b, O_EDRIFT] = 0.0
        mtot = 0.0
        for i in range(ntot):
            mtot += seg[g * rows + i][SEG_MASS * lanes.LANES + q]
        wdenom = mtot * info_f[b, G] * ntot * info_f[b, LSEG]
    ctl[b, CT_N] = n
    ctl[b, CT_AT_GRID] = 1.0
    ctl[b, CT_LAST_HIST] = -1.0
    ctl[b, CT_GSTART] = -info_f[b, LSEG]
    ctl[b, CT_EVK] = EV_DEPLOY if kind == KIND_MICLIC else EV_NONE
    ctl[b, CT_KP] = -1.0
    ctl[b, CT_HROW] = -1.0
    ctl[b, CT_WDENOM] = wdenom
    if kind == KIND_PAD:
        ctl[b, CT_FIN] = 1.0


@ti.func
def func_substep_begin(b, info_f: ti.template(), info_i: ti.template(), thr: ti.template(), ctl: ti.template()):
    """Lane b's next (sub)step: to the next grid time or thrust breakpoint, whichever is first
    (a secant re-integration keeps the length it was given); and its thrust piece."""
    ctl[b, CT_NITER] = ctl[b, CT_NITER] + 1.0
    t = ctl[b, CT_T]
    h = ctl[b, CT_H]
    npts = info_i[b, NPTS]
    if ctl[b, CT_MODE] == 0.0:
        dt = info_f[b, DT]
        tol = 1e-9 * dt
        k = int(ctl[b, CT_K])
        tg = (k + 1) * dt
        nsub_max = info_i[b, NSUB_MAX]
        if nsub_max > 1:
            # contact substeps: the grid step split into the fewest of 2, 4, ... nsub_max equal parts in which
            # the fastest ground contact of the last accepted (sub)step (and of its rejected secant attempts:
            # the forward sweeps' passes since the last length was chosen here) has |lambda| h <= SUB_RATE; the
            # substep ends at the next of their ends after t (t is off them after a located event)
            nsub = 1
            rate = ctl[b, CT_GRATE] * dt
            ctl[b, CT_GRATE] = 0.0
            while nsub < nsub_max and rate > info_f[b, SUB_RATE] * nsub:
                nsub *= 2
            if nsub > 1:
                hs = dt / nsub
                j = int(ti.floor((t - k * dt) / hs + 1e-6)) + 1
                if j < nsub:
                    tg = k * dt + j * hs
        h = tg - t
        tbk = func_next_breakpoint(thr, b, npts, t, tol)
        if tbk < tg - tol:
            h = tbk - t
        ctl[b, CT_H] = h
        ctl[b, CT_HFULL] = h
    ctl[b, CT_KP] = func_thrust_piece(thr, b, npts, t + 0.5 * h)


@ti.func
def func_left_limit(g, q, rows, n, t, tol, kb, pull1, geo: ti.template(), info_f: ti.template(), info_i: ti.template(), thr: ti.template(), scr: ti.template(), roc: ti.template(), ctl: ti.template(), out: ti.template()):
    """Version 5 (docs/MODEL.md 5): at a thrust breakpoint t, the peaks are also sampled with the
    thrust just before it (a tension peak before a thrust drop would otherwise be read one step
    early): lane q's rocket solved again on the previous thrust piece, against the same sweep."""
    b = g * lanes.LANES + q
    kpl = func_thrust_piece(thr, b, info_i[b, NPTS], t - tol)
    if kpl >= 0 and kpl != int(ctl[b, CT_KP]):
        rs = geo.func_rocket_solve(b, n, t, kpl, kb, pull1, info_f, info_i, thr, roc)
        tension = ti.sqrt(rs[RS_F1] * rs[RS_F1] + rs[RS_F1 + 1] * rs[RS_F1 + 1] + rs[RS_F1 + 2] * rs[RS_F1 + 2])
        if tension > out[b, O_PEAKT]:
            out[b, O_PEAKT] = tension
            out[b, O_PEAKT_T] = t
        if rs[RS_THRUST] > 0.0 and tension > out[b, O_PEAKT_POW]:
            out[b, O_PEAKT_POW] = tension
        if n < info_i[b, NTOT]:
            acc = geo.func_tail_acc(g, q, rows, n, ti.Vector([rs[RS_AB + j] for j in ti.static(range(3))]), info_f, scr)
            out[b, O_TAILACC_MAX] = ti.max(out[b, O_TAILACC_MAX], acc.norm())


@ti.func
def func_stage_rocket(g, q, rows, s, geo: ti.template(), info_f: ti.template(), info_i: ti.template(), seg: ti.template(), thr: ti.template(), phi_idx: ti.template(), scr: ti.template(), roc: ti.template(), ctl: ti.template(), out: ti.template(), hist: ti.template(), snap: ti.template()):
    """Lane q at stage s, after the backward sweep: the rocket solve (a_B into ctl for the forward
    sweep); at s = 0 the diagnostics of the state at the start of the substep (peaks, events,
    history row); then the rocket's RK4 update."""
    b = g * lanes.LANES + q
    kind = info_i[b, KIND]
    slot = info_i[b, HSLOT]
    tol = 1e-9 * info_f[b, DT]
    n = int(ctl[b, CT_N])
    t = ctl[b, CT_T]
    h = ctl[b, CT_H]
    k = int(ctl[b, CT_K])
    tau = t
    if s == 1 or s == 2:
        tau = t + 0.5 * h
    elif s == 3:
        tau = t + h
    out[b, O_SEGSTAGES] = out[b, O_SEGSTAGES] + n
    # the rocket solve against the backward sweep's K_1 and b_1 (the model's N_KB entries)
    kb = ti.Vector([ctl[b, CT_KB + j] for j in ti.static(range(geo.N_KB))])
    rs = geo.func_rocket_solve(b, n, tau, int(ctl[b, CT_KP]), kb, seg[g * rows][SEG_PULL * lanes.LANES + q],
                               info_f, info_i, thr, roc)
    for j in ti.static(range(3)):
        ctl[b, CT_AB + j] = rs[RS_AB + j]
    ctl[b, CT_HROW] = -1.0
    # the energy ledger: this stage's powers (the line's from the loads pass of this stage state)
    # into the step's RK4 sums; the step's end adds h/6 of them (func_substep_end)
    pw = ti.Vector([rs[RS_POW], rs[RS_POW + 1], ctl[b, CT_PL], ctl[b, CT_PL + 1] + rs[RS_POW + 2],
                    ctl[b, CT_PL + 2] + rs[RS_POW + 4], ctl[b, CT_PL + 3], rs[RS_POW + 3]])
    w = func_rk4_coeffs(s)[0]
    for j in ti.static(range(N_LEDGER)):
        if s == 0:
            ctl[b, CT_WACC + j] = pw[j]
        else:
            ctl[b, CT_WACC + j] = ctl[b, CT_WACC + j] + w * pw[j]
    if s == 3:  # the step end's mass properties, for the kinetic energy at rest
        ctl[b, CT_MR] = rs[RS_MASS]
        ctl[b, CT_JR] = rs[RS_JR]
    if s == 0:
        tension = ti.sqrt(rs[RS_F1] * rs[RS_F1] + rs[RS_F1 + 1] * rs[RS_F1 + 1] + rs[RS_F1 + 2] * rs[RS_F1 + 2])
        if not (tension <= info_f[b, BND_F]):  # a divergence bound (miclic.bounds); also NaN
            ctl[b, CT_BAD] = 1.0
        if tension > out[b, O_PEAKT]:
            out[b, O_PEAKT] = tension
            out[b, O_PEAKT_T] = t
        if rs[RS_THRUST] > 0.0:
            if rs[RS_AOA] > out[b, O_AOA_MAX]:
                out[b, O_AOA_MAX] = rs[RS_AOA]
            if tension > out[b, O_PEAKT_POW]:
                out[b, O_PEAKT_POW] = tension
        if info_i[b, PAYOUT] != 0 and kind == KIND_MICLIC:
            func_left_limit(g, q, rows, n, t, tol, kb, seg[g * rows][SEG_PULL * lanes.LANES + q], geo, info_f, info_i,
                            thr, scr, roc, ctl, out)
        if ctl[b, CT_ROPE_T] > out[b, O_ARREST_MAX]:  # this state's rope tension, from its loads pass
            out[b, O_ARREST_MAX] = ctl[b, CT_ROPE_T]
        if ctl[b, CT_DONE] != 0.0:
            func_final_outputs(g, q, rows, n, rs[RS_MASS], rs[RS_JR], geo, info_f, info_i, seg, scr, roc, ctl, out, snap)
        if kind == KIND_MICLIC and t >= info_f[b, TBURN] - tol and func_is_bad(out[b, O_SEG_BURN]):
            out[b, O_SEG_BURN] = n
            if slot >= 0:
                geo.func_snapshot(g, q, rows, n, SNAP_BURNOUT, slot, 0.0, info_f, info_i, roc, scr, snap)
        if ctl[b, CT_SNAP_PENDING] != 0.0:
            ctl[b, CT_SNAP_PENDING] = 0.0
            if slot >= 0:
                geo.func_snapshot(g, q, rows, n, SNAP_FULL, slot, 0.0, info_f, info_i, roc, scr, snap)
        at_history = ctl[b, CT_MODE] == 0.0 and ctl[b, CT_AT_GRID] != 0.0 and k % info_i[b, HEVERY] == 0 and k != int(ctl[b, CT_LAST_HIST])
        if slot >= 0 and (ctl[b, CT_DONE] != 0.0 or at_history):
            ctl[b, CT_LAST_HIST] = k
            row = int(out[b, O_NHIST])
            if row < hist.shape[1]:
                ctl[b, CT_HROW] = row
                out[b, O_NHIST] = row + 1
                hist[slot, row, H_T] = t
                hist[slot, row, H_THRUST] = rs[RS_THRUST]
                hist[slot, row, H_MASS] = rs[RS_MASS]
                hist[slot, row, H_TENSION] = tension
                hist[slot, row, H_NDEP] = n
                geo.func_history_row(g, q, rows, n, slot, row, rs, info_f, info_i, phi_idx, roc, scr, hist)
                bal = geo.func_balance(g, q, rows, n, rs[RS_MASS], rs[RS_JR], info_f, info_i, seg, scr, roc, ctl)
                hist[slot, row, H_PX] = bal[0]
                hist[slot, row, H_PY] = bal[1]
                hist[slot, row, H_PZ] = bal[2]
                hist[slot, row, H_ENERGY] = bal[3]
    if kind == KIND_MICLIC:
        geo.func_rocket_advance(b, s, h, rs, roc)


@ti.func
def func_stage_after(b, s, info_i: ti.template(), ctl: ti.template(), out: ti.template(), hist: ti.template()):
    """Lane b after the forward sweep of stage s: at s = 0 the tail acceleration's peak and
    history; a lane that was done has now recorded its final state and finishes."""
    if s == 0:
        n = int(ctl[b, CT_N])
        fx = ctl[b, CT_FW + FW_ACC]
        fy = ctl[b, CT_FW + FW_ACC + 1]
        fz = ctl[b, CT_FW + FW_ACC + 2]
        if n < info_i[b, NTOT]:
            acc = ti.sqrt(fx * fx + fy * fy + fz * fz)
            if acc > out[b, O_TAILACC_MAX]:
                out[b, O_TAILACC_MAX] = acc
        hrow = int(ctl[b, CT_HROW])
        if hrow >= 0:
            hist[info_i[b, HSLOT], hrow, H_TAILAX] = fx
            hist[info_i[b, HSLOT], hrow, H_TAILAY] = fy
            hist[info_i[b, HSLOT], hrow, H_TAILAZ] = fz
        if ctl[b, CT_DONE] != 0.0:
            ctl[b, CT_FIN] = 1.0
            out[b, O_TEND] = ctl[b, CT_T]
            out[b, O_NDEP] = n
            out[b, O_NSTEPS] = ctl[b, CT_K]


@ti.func
def func_divergence(b, gap, geo: ti.template(), info_f: ti.template(), roc: ti.template(), ctl: ti.template()):
    """Why lane b's accepted state is no solution, as a WHY_* code (0: it is fine): a non-finite
    or absurd state (|x| > LIMIT_POS), a hinge or the rocket faster than the speed bound, a
    tension past the force bound at the step's start, a ledger term past the energy bound, an
    axis off the unit sphere (miclic.bounds; docs/MODEL_NOTES.md). NaN compares false, so every
    bound is written as not (x <= bound)."""
    why = WHY_NONE
    st = geo.func_rocket_state(b, roc)
    absurd = ti.abs(gap) > LIMIT_POS
    nonfinite = func_is_bad(gap)
    for j in ti.static(range(st.n)):
        nonfinite = nonfinite or func_is_bad(st[j])
        absurd = absurd or ti.abs(st[j]) > LIMIT_POS
    for j in ti.static(range(N_LEDGER)):
        nonfinite = nonfinite or func_is_bad(ctl[b, CT_W + j])
    v2 = info_f[b, BND_V] * info_f[b, BND_V]
    energy_ok = True
    for j in ti.static(range(N_LEDGER)):
        energy_ok = energy_ok and ti.abs(ctl[b, CT_W + j]) <= info_f[b, BND_E]
    if nonfinite:
        why = WHY_NONFINITE
    elif absurd:
        why = WHY_ABSURD
    elif not (geo.func_rocket_speed2(b, roc) <= v2 and ctl[b, CT_VMAX2] <= v2):
        why = WHY_SPEED
    elif ctl[b, CT_BAD] != 0.0:
        why = WHY_FORCE
    elif not energy_ok:
        why = WHY_ENERGY
    elif not (ctl[b, CT_UNIT] <= info_f[b, BND_UNIT]):
        why = WHY_AXIS
    return why


@ti.func
def func_landed(g, q, rows, n, geo: ti.template(), info_f: ti.template(), info_i: ti.template(), roc: ti.template(), scr: ti.template()):
    """end = landed (docs/MODEL.md 15.3): is every hinge point of lane q's explosive section at
    most LAND_H m above the ground and slower than LAND_V m/s, in the last loads pass?"""
    b = g * lanes.LANES + q
    i0 = info_i[b, EXP_I0]
    i1 = info_i[b, EXP_I1]
    landed = info_i[b, KIND] == KIND_MICLIC and n > i1
    if landed:
        hmax = info_f[b, LAND_H]
        v2max = info_f[b, LAND_V] ** 2
        for i in range(i0, i1 + 2):
            p = geo.func_point(g, q, rows, i, 0.0, info_f, info_i, roc, scr)
            if p[1] > hmax or geo.func_speed2(p) > v2max:
                landed = False
    return landed


@ti.func
def func_rope_regime(s, smax, lo, vr):
    """Which branch of the arresting rope a stretch s m with the largest stretch smax m is on
    (docs/MODEL.md 4), moving at ds/dt = vr m/s: EV_LOAD (on the loading line, stretching),
    EV_UNLOAD (between the lines' ends, or at a turn), EV_SLACK (no tension). A stretch within
    ROPE_TOL of a branch's end is on the side it moves to, so a branch change located by the
    secant does not fire again at the next step's start. lo: the slack end (func_slack_end), m."""
    kind = EV_UNLOAD
    if s > smax + ROPE_TOL or (s >= smax - ROPE_TOL and vr > 0.0):
        kind = EV_LOAD
    elif s < lo - ROPE_TOL or (s <= lo + ROPE_TOL and vr <= 0.0):
        kind = EV_SLACK
    return kind


@ti.func
def func_event_value(kind, b, dist, vr, info_f: ti.template(), ctl: ti.template()):
    """The event function of a (sub)step whose start was on event kind `kind`, at a state whose
    tail is dist m from P moving away at vr m/s: negative until the event, >= 0 once it has
    happened (docs/MODEL.md 5). EV_DEPLOY: the deployment (or conversion) at dist = l_s; the
    rope's branch changes (version 5): EV_SLACK: taut again at s = s_max (1 - e_a); EV_UNLOAD:
    back on the loading line at s = s_max or slack at s = s_max (1 - e_a) (the brake: at what it has
    paid out); EV_LOAD: the largest stretch (ds/dt = 0), the break load, or the brake's next change
    of law (it starts or stops paying out), whichever comes first."""
    val = -1.0
    s = dist - info_f[b, LSLACK]
    smax = ctl[b, CT_SMAX]
    lo = func_slack_end(b, smax, info_f)
    if kind == EV_DEPLOY:
        val = dist - info_f[b, LSEG]
    elif kind == EV_SLACK:
        val = s - lo
    elif kind == EV_UNLOAD:
        val = ti.max(s - smax, lo - s)
    elif kind == EV_LOAD:
        val = ti.max(-vr, s - func_load_kink(b, smax, info_f))
        if info_f[b, BREAK] > 0.0:
            val = ti.max(val, s - func_break_stretch(b, info_f))
    return val


@ti.func
def func_next_event(b, n, dist, vr, info_f: ti.template(), info_i: ti.template(), ctl: ti.template()):
    """The event kind that the next (sub)step of lane b watches, from its accepted start state:
    a deployment while the line pays out; with version 5's pay-out the rope's next branch change
    (version 4 updates the rope at step ends only: docs/MODEL.md 5); else none."""
    kind = EV_NONE
    if info_i[b, KIND] == KIND_MICLIC:
        if n < info_i[b, NTOT]:
            kind = EV_DEPLOY
        elif info_i[b, PAYOUT] != 0 and info_i[b, ARREST_ON] != 0 and ctl[b, CT_BROKEN] == 0.0:
            smax = ctl[b, CT_SMAX]
            lo = func_slack_end(b, smax, info_f)
            kind = func_rope_regime(dist - info_f[b, LSLACK], smax, lo, vr)
    return kind


@ti.func
def func_substep_end(g, q, rows, geo: ti.template(), info_f: ti.template(), info_i: ti.template(), seg: ti.template(), scr: ti.template(), roc: ti.template(), ctl: ti.template(), out: ti.template()):
    """Lane q's (sub)step is integrated: its new state is the current stage state. Either go
    back for a secant re-integration towards a deployment, or accept (the ledger's step, the
    rope's state, deploy, check the end)."""
    b = g * lanes.LANES + q
    kind = info_i[b, KIND]
    ntot = info_i[b, NTOT]
    dt = info_f[b, DT]
    tol = 1e-9 * dt
    n = int(ctl[b, CT_N])
    h = ctl[b, CT_H]
    hfull = ctl[b, CT_HFULL]
    fwx = ctl[b, CT_FW + FW_POS]
    fwy = ctl[b, CT_FW + FW_POS + 1]
    fwz = ctl[b, CT_FW + FW_POS + 2]
    dist = ti.sqrt(fwx * fwx + fwy * fwy + fwz * fwz)  # |r_tail - P|, m
    vr = 0.0  # d|r_tail - P|/dt, m/s
    if dist > 0.0:
        vr = (fwx * ctl[b, CT_FW + FW_VEL] + fwy * ctl[b, CT_FW + FW_VEL + 1] + fwz * ctl[b, CT_FW + FW_VEL + 2]) / dist
    gap = dist - info_f[b, LSEG]
    kind_ev = int(ctl[b, CT_EVK])
    ev = func_event_value(kind_ev, b, dist, vr, info_f, ctl)
    accept = 1
    located = 0  # the (sub)step ends at a located event
    if ctl[b, CT_MODE] == 0.0:
        if kind_ev != EV_NONE and ev >= 0.0:
            ctl[b, CT_MODE] = 1.0
            ctl[b, CT_IT] = 0.0
            ctl[b, CT_TA] = 0.0
            ctl[b, CT_GA] = ctl[b, CT_GSTART]
            ctl[b, CT_TB] = h
            ctl[b, CT_GB] = ev
            accept = 0
    else:
        ctl[b, CT_IT] = ctl[b, CT_IT] + 1.0
        if ctl[b, CT_IT] < 3.0:
            ctl[b, CT_TA] = ctl[b, CT_TB]
            ctl[b, CT_GA] = ctl[b, CT_GB]
            ctl[b, CT_TB] = h
            ctl[b, CT_GB] = ev
            accept = 0
        else:
            located = 1
            ctl[b, CT_MODE] = 0.0
    deploy = 0
    if located != 0 and kind_ev == EV_DEPLOY:
        deploy = 1
    if accept == 0:
        ta = ctl[b, CT_TA]
        ga = ctl[b, CT_GA]
        tb = ctl[b, CT_TB]
        gb = ctl[b, CT_GB]
        hn = tb - gb * (tb - ta) / (gb - ga)
        if not (hn > 1e-6 * hfull and hn <= hfull):  # also catches NaN
            hn = 0.5 * (ta + tb)
            if not (hn > 1e-6 * hfull):
                hn = hfull
        ctl[b, CT_H] = hn
        geo.func_restart(g, q, rows, n, scr, roc)
        ctl[b, CT_VALID] = 0.0
        ctl[b, CT_BAD] = 0.0  # the step's start is revisited: its tension check stands (peaks come at s = 0 only)
    else:
        t_prev = ctl[b, CT_T]
        t = t_prev + h
        k = int(ctl[b, CT_K])
        ctl[b, CT_AT_GRID] = 0.0
        if ti.abs(t - (k + 1) * dt) <= tol:
            k += 1
            t = k * dt
            ctl[b, CT_AT_GRID] = 1.0
        ctl[b, CT_T] = t
        ctl[b, CT_K] = k
        for j in ti.static(range(N_LEDGER)):
            ctl[b, CT_W + j] = ctl[b, CT_W + j] + h / 6.0 * ctl[b, CT_WACC + j]
        if kind == KIND_MICLIC and n == ntot and info_i[b, ARREST_ON] != 0 and ctl[b, CT_BROKEN] == 0.0:
            # the rope's largest stretch and its break, from the accepted state (docs/MODEL.md 4)
            stretch = dist - info_f[b, LSLACK]
            smax = ti.max(ctl[b, CT_SMAX], stretch)
            ctl[b, CT_SMAX] = smax
            brk = info_f[b, BREAK]
            # the break load reached (a located break ends on it: version 5); no tension to
            # evaluate when the arrest has no break load (most runs, every accepted step)
            broke = False
            if brk > 0.0:
                broke = located != 0 and kind_ev == EV_LOAD and stretch - func_break_stretch(b, info_f) >= -vr
                if not broke:
                    broke = func_rope_tension(b, stretch, smax, info_f) > brk
            if broke:
                ctl[b, CT_BROKEN] = 1.0
                out[b, O_BROKEN] = 1.0
                # a broken rope carried its break load: the peak (the state found past it is the step's overshoot)
                out[b, O_ARREST_MAX] = ti.max(out[b, O_ARREST_MAX], brk)
                out[b, O_BREAK_T] = t
                ctl[b, CT_VALID] = 0.0  # the state's loads were computed with the rope intact
        if deploy != 0:
            # new segment at the tail, pointing from the tail to P: the piece converted (version 5)
            # or a segment moving with the tail whose energy the pick-up term counts (version 4)
            dep = geo.func_deploy(g, q, rows, n, info_f, info_i, seg, scr, ctl)
            ctl[b, CT_W + LG_PICKUP] = ctl[b, CT_W + LG_PICKUP] + dep[0]
            n += 1
            ctl[b, CT_N] = n
            ctl[b, CT_VALID] = 0.0
            dist = dep[1] + info_f[b, LSEG]  # the new tail, at P, leaves it at the pay-out speed
            vr = ti.abs(vr)
            if n == ntot:
                out[b, O_TFULL] = t
                out[b, O_VY_FULL] = geo.func_rocket_track(b, roc)[4]
                ctl[b, CT_SNAP_PENDING] = 1.0
        # the event the next (sub)step watches, and its value at the start
        kind_next = func_next_event(b, n, dist, vr, info_f, info_i, ctl)
        if located != 0 and deploy == 0:  # a rope branch change: the branch it leads to
            smax = ctl[b, CT_SMAX]
            lo = func_slack_end(b, smax, info_f)
            if kind_ev == EV_LOAD:
                kind_next = EV_UNLOAD
                if vr > ROPE_TOL:  # a change of the brake's law on its way out: still loading
                    kind_next = EV_LOAD
            elif kind_ev == EV_UNLOAD:
                kind_next = EV_SLACK
                if dist - info_f[b, LSLACK] >= 0.5 * (smax + lo):
                    kind_next = EV_LOAD
            elif kind_ev == EV_SLACK:
                kind_next = EV_UNLOAD
                if smax - lo <= ROPE_TOL:  # never loaded: the loading line starts at 0
                    kind_next = EV_LOAD
            if ctl[b, CT_BROKEN] != 0.0:
                kind_next = EV_NONE
        ctl[b, CT_EVK] = kind_next
        ctl[b, CT_GSTART] = func_event_value(kind_next, b, dist, vr, info_f, ctl)
        if kind == KIND_PINNED:
            de = ti.abs(ctl[b, CT_FW + FW_ENERGY] - out[b, O_E0]) / ctl[b, CT_WDENOM]
            if de > out[b, O_EDRIFT] or func_is_bad(de):
                out[b, O_EDRIFT] = de
        # ---- end of run? ----
        # Non-finite, or past a physical bound: only a numerical blow-up explains it (RK4 past its
        # stability limit grows by orders of magnitude per step but may pass the ground first)
        why = func_divergence(b, gap, geo, info_f, roc, ctl)
        bad = why != WHY_NONE
        tmax = info_f[b, TMAX]
        max_iter = (4 + info_i[b, NSUB_MAX]) * int(tmax / dt) + 10 * ntot + 1000  # (contact substeps included)
        ymin = 0.0
        if kind == KIND_MICLIC:
            ymin = geo.func_rocket_ymin(b, info_f, roc)
        y0 = ctl[b, CT_YMIN0]
        ctl[b, CT_YMIN0] = ymin
        if kind == KIND_MICLIC and ctl[b, CT_IMPACTED] == 0.0 and t > info_f[b, TIMPACT] and ymin <= 0.0 and not bad:
            # the impact: base or nose at the ground (docs/MODEL.md 5), located linearly in the step
            frac = 0.0
            if y0 > 0.0:
                frac = y0 / (y0 - ymin)
            tr = geo.func_rocket_track(b, roc)
            out[b, O_TFLIGHT] = t_prev + frac * h
            out[b, O_RANGE] = tr[0] + frac * (tr[1] - tr[0])
            out[b, O_IMPACT_Z] = tr[2] + frac * (tr[3] - tr[2])
            ctl[b, CT_IMPACTED] = 1.0
        at_rest = False  # end = rest: a grid point after the impact with the kinetic energy below rest_energy
        after = ctl[b, CT_IMPACTED] != 0.0 and ctl[b, CT_AT_GRID] != 0.0 and deploy == 0 and not bad
        if after and info_i[b, END_MODE] == END_REST:
            at_rest = geo.func_balance(g, q, rows, n, ctl[b, CT_MR], ctl[b, CT_JR], info_f, info_i, seg, scr, roc, ctl)[4] < info_f[b, REST_E]
        if after and info_i[b, END_MODE] == END_LANDED:
            # end = landed (docs/MODEL.md 15.3): the explosive section lies low and still at every grid
            # point for the hold (a turnaround, where every point stops for an instant, is not a landing);
            # landed_time_s is when that stillness began, the run ends the hold and the detonation delay later
            if ctl[b, CT_LANDED] == 0.0:
                if func_landed(g, q, rows, n, geo, info_f, info_i, roc, scr):
                    if ctl[b, CT_STILL] == 0.0:  # grid times after the impact are > 0
                        ctl[b, CT_STILL] = t
                    if t >= ctl[b, CT_STILL] + info_f[b, LAND_HOLD] - tol:
                        ctl[b, CT_LANDED] = 1.0
                        out[b, O_LANDED_T] = ctl[b, CT_STILL]
                else:
                    ctl[b, CT_STILL] = 0.0
            at_rest = ctl[b, CT_LANDED] != 0.0 and t >= out[b, O_LANDED_T] + info_f[b, LAND_HOLD] + info_f[b, DET_DELAY] - tol
        if bad:
            out[b, O_STATUS] = STATUS_DIVERGED
            out[b, O_WHY] = why
            ctl[b, CT_DONE] = 1.0
        elif ctl[b, CT_IMPACTED] != 0.0 and info_i[b, END_MODE] == END_IMPACT:
            out[b, O_STATUS] = STATUS_OK
            ctl[b, CT_DONE] = 1.0
        elif at_rest:
            out[b, O_STATUS] = STATUS_OK
            if info_i[b, END_MODE] == END_REST:
                out[b, O_REST_T] = t
            ctl[b, CT_DONE] = 1.0
        elif t >= tmax - tol:
            out[b, O_STATUS] = STATUS_TMAX
            ctl[b, CT_DONE] = 1.0
        elif ctl[b, CT_NITER] > max_iter:
            out[b, O_STATUS] = STATUS_DIVERGED
            out[b, O_WHY] = WHY_STEPS
            ctl[b, CT_DONE] = 1.0


@ti.func
def func_simulate_group(g, rows, geo: ti.template(), info_f: ti.template(), info_i: ti.template(), seg: ti.template(), thr: ti.template(), phi_idx: ti.template(), scr: ti.template(), roc: ti.template(), ctl: ti.template(), out: ti.template(), hist: ti.template(), snap: ti.template()):
    """Group g from launch to the end of its last lane: rounds of one (sub)step attempt per
    running lane, four RK4 stages each (the passes for the group, the rocket lane by lane)."""
    zero = func_vfill(0.0)
    for i in range(rows):
        for j in range(geo.N_SCR_COLS):
            func_set(scr, g * rows + i, j, zero)
    any_pinned = False  # then the forward sweep's loads pass also sums the line's energy
    for q in range(lanes.LANES):
        func_lane_start(g, q, rows, geo, info_f, info_i, seg, scr, roc, ctl, out)
        if info_i[g * lanes.LANES + q, KIND] == KIND_PINNED:
            any_pinned = True
    while True:
        running = 0
        for q in range(lanes.LANES):
            b = g * lanes.LANES + q
            if ctl[b, CT_FIN] == 0.0:
                running = 1
                func_substep_begin(b, info_f, info_i, thr, ctl)
        if running == 0:
            break
        for s in range(4):
            nv = func_chain_lengths(g, ctl)
            nmax = func_max_lane(nv)
            # the stage loads of a lane after its start, a restart or a deployment (only ever at
            # s = 0; the other lanes' loads are recomputed from the same state, unchanged)
            stale = False
            for q in range(lanes.LANES):
                b = g * lanes.LANES + q
                if ctl[b, CT_FIN] == 0.0 and ctl[b, CT_VALID] == 0.0:
                    stale = True
            if stale:
                # (not counted in the contact rate: whether it runs depends on the neighbours)
                geo.func_pass_loads(g, rows, nv, nmax, True, False, False, info_f, info_i, seg, scr, roc, ctl)
                for q in range(lanes.LANES):
                    b = g * lanes.LANES + q
                    if ctl[b, CT_FIN] == 0.0 and ctl[b, CT_VALID] == 0.0:
                        ctl[b, CT_VALID] = 1.0
                        if info_i[b, KIND] == KIND_PINNED and s == 0 and ctl[b, CT_T] == 0.0:
                            out[b, O_E0] = geo.func_balance(g, q, rows, int(ctl[b, CT_N]), 0.0, 0.0, info_f, info_i, seg, scr, roc, ctl)[3]
            geo.func_pass_riccati(g, rows, nv, nmax, info_f, info_i, seg, scr, ctl)
            for q in range(lanes.LANES):
                if ctl[g * lanes.LANES + q, CT_FIN] == 0.0:
                    func_stage_rocket(g, q, rows, s, geo, info_f, info_i, seg, thr, phi_idx, scr, roc, ctl, out, hist, snap)
            geo.func_pass_forward(g, rows, nv, nmax, s, any_pinned and s == 3, info_f, info_i, seg, scr, roc, ctl)
            for q in range(lanes.LANES):
                b = g * lanes.LANES + q
                if ctl[b, CT_FIN] == 0.0:
                    func_stage_after(b, s, info_i, ctl, out, hist)
        for q in range(lanes.LANES):
            b = g * lanes.LANES + q
            if ctl[b, CT_FIN] == 0.0 and ctl[b, CT_DONE] == 0.0:
                func_substep_end(g, q, rows, geo, info_f, info_i, seg, scr, roc, ctl, out)


def make_kernel(block_dim: int, pad: int, n_lanes: int, spatial: bool = False):
    """The batch kernel of the planar (spatial = False) or the spatial model: group g
    (simulations g * n_lanes ... + n_lanes - 1) runs in iteration g * pad of the outer parallel loop.

    Taichi 1.7's CPU backend hands its threads chunks of at least 512 iterations of a parallel
    loop, whatever `block_dim` says (measured: a 4-iteration loop runs on one thread), so on the
    CPU pad = 512 makes every chunk one group and a batch of two groups already uses 2 threads;
    the other iterations do nothing. On a GPU pad = 1: one thread per group (of one lane)."""
    lanes.LANES = n_lanes
    geo = spatial_model if spatial else planar_model
    # one item per segment row: all columns of all lanes ([column, lane]), so a row's columns
    # are constant offsets from one address (lanes.func_col)
    scr_row = ti.types.vector(geo.N_SCR_COLS * n_lanes, ti.f64)
    seg_row = ti.types.vector(N_SEG * n_lanes, ti.f64)

    @ti.kernel
    def kernel_run(info_f: ti.types.ndarray(dtype=ti.f64, ndim=2), info_i: ti.types.ndarray(dtype=ti.i32, ndim=2),
                   seg: ti.types.ndarray(dtype=seg_row, ndim=1), thr: ti.types.ndarray(dtype=ti.f64, ndim=3),
                   phi_idx: ti.types.ndarray(dtype=ti.i32, ndim=2), scr: ti.types.ndarray(dtype=scr_row, ndim=1),
                   roc: ti.types.ndarray(dtype=ti.f64, ndim=2), ctl: ti.types.ndarray(dtype=ti.f64, ndim=2),
                   out: ti.types.ndarray(dtype=ti.f64, ndim=2),
                   hist: ti.types.ndarray(dtype=ti.f64, ndim=3), snap: ti.types.ndarray(dtype=ti.f64, ndim=4)):
        ti.loop_config(block_dim=block_dim)
        for gg in range(info_f.shape[0] // n_lanes * pad):
            if gg % pad == 0:
                g = gg // pad
                func_simulate_group(g, info_i[g * n_lanes, NROWS], geo, info_f, info_i, seg, thr, phi_idx, scr, roc, ctl,
                                    out, hist, snap)

    return kernel_run
