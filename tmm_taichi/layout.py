"""Column indices of the packed arrays the kernel reads and writes.

Every simulation of a batch is one row of each per-simulation array. The simulations run in
groups of LANES (4 on the CPU: one AVX2 register of float64; 1 on a GPU), one group per thread, in
lockstep: per-segment data is [group, segment, column, lane], so the group's four values of one
column of one segment are one vector load, and one group's chains are one contiguous block
(per-simulation blocks were measured 6-7x faster on the CPU than [segment, simulation]).

The columns shared by both models (info, ctl, out, hist, snap, the rocket solve's result) are
here, with the planar model's per-segment (scr) and rocket (roc) columns; the spatial model's
scr and roc columns are in layout_spatial.py.
"""

# info_f[b, :] -- float64 parameters of simulation b (SI units)
# (the line's drag coefficients and the pick-up factor are folded into seg, per segment)
(G, RHO, WIND, M0, MPROP, CEFF, J0, JB, XCG, DROCK, CD0, CD2, CLA, CMA, CMQ,
 LSEG, KG, CG, MU, VF, KA, ELEV, V0, DT, TMAX, TIMPACT, TBURN, ITOTAL,
 LROCK,    # rocket length L_R (base to nose), m
 T0,       # static pull-out force, N
 EA,       # arrest rope: fraction of stored energy given back (e_a), 1
 LSLACK,   # arrest rope slack length, m
 BREAK,    # arrest rope break load, N (0: never)
 REST_E,   # end = rest: kinetic energy at rest, J
 WINDZ,    # cross-wind w_z at the reference height, m/s
 WREF,     # wind reference height h_ref, m
 WEXP,     # wind profile exponent p, 1 (0: uniform)
 AZIM,     # launch azimuth psi, rad
 CH_ANGLE,  # pinned chain: rod angle from the downward vertical, rad
 CH_TURN,   # pinned chain: initial rate of turn about +y, rad/s
 BND_V,    # divergence bounds (miclic.bounds): speed m/s,
 BND_F,    # |f_1| N,
 BND_E,    # ledger terms and energy J,
 BND_UNIT,  # | |e|^2 - 1 | of an axis, 1
 KGS, CGS,  # ground stiffness N/m and damping N s/m at a segment point: k_g l_s, c_g l_s (per metre of line)
 HC15,     # (3/2) alpha of the Hunt-Crossley ground, s/m (0: the linear law; ground.py)
 LAND_H, LAND_V,  # end = landed: every explosive point at most LAND_H m high and LAND_V m/s fast
 LAND_HOLD,  # end = landed: ... at every grid point for this long, s
 DET_DELAY,  # end = landed: the run goes on this long after the hold (the detonation delay), s
 BRAKE_F,  # arrest = brake: the force at which it pays out, N (0: the hysteretic rope)
 BRAKE_L,  # arrest = brake: the length it can pay out, m
 SUB_RATE,  # contact substeps: the largest |lambda| h of a ground contact a (sub)step takes, 1 (kernel.func_substep_begin)
 ) = range(54)
N_INFO_F = 54

# info_i[b, :] -- int32 parameters
(NTOT, KIND, GROUND_ON, ARREST_ON, NPTS, HSLOT, HEVERY, NPHI,
 NROWS,    # segment rows per group in seg and scr (N_max + 1)
 END_MODE,  # integration.end: END_IMPACT, END_REST or END_LANDED
 EXP_I0, EXP_I1,  # 0-based first and last segment of the explosive section
 FAULT,    # a deliberate error of a test build (faults.py); 0 in every real run
 PAYOUT,   # 1: line.payout = "continuous" (the paying-out piece, docs/MODEL.md 4), 0: "discrete"
 NSUB_MAX,  # contact substeps: at most this many (sub)steps per step dt, a power of 2 (1: off)
 ) = range(15)
N_INFO_I = 15
END_IMPACT, END_REST, END_LANDED = 0, 1, 2
KIND_MICLIC, KIND_PINNED, KIND_PAD = 0, 1, 2  # KIND_PAD: an empty lane filling the last group

# seg[g, i, :, lane] -- per-segment constants of simulation b = g * LANES + lane (in the kernel one
# item per row g * rows + i, [column, lane] flattened: lanes.func_col),
# the products the sweeps use folded at packing time (same association as the kernel formulas)
(SEG_MASS,      # m, kg
 SEG_HALFM,     # m / 2, kg
 SEG_IA,        # m l^2 / 3: pitch inertia about the input hinge, kg m^2
 SEG_WEIGHT,    # m g, N
 SEG_QN,        # rho C_n d l / 2: cross-flow drag |q_n| = SEG_QN |v_n|^2, N s^2/m^2
 SEG_QT,        # rho C_t pi d l / 2: skin friction |q_t| = SEG_QT v_t^2, N s^2/m^2
 SEG_PULL,      # beta m / l: pull-out resistance when this segment is the next out, kg/m
 ) = range(7)
N_SEG = 7

# thrust[b, k, :] -- thrust table points: time s, thrust N, impulse delivered up to t_k N s
TP_T, TP_F, TP_I = range(3)
N_TP = 3

# scr[g, i, :, lane] -- per-segment working state (one item per row in the kernel, like seg)
(PHI0, OM0,     # state at the start of the (sub)step: angle rad, rate rad/s
 PHI, OM,       # state of the current RK4 stage
 AP, AO,        # RK4 accumulators: sum of w_s * dphi/dt, w_s * domega/dt
 CS, SN,        # cos, sin of the stage angle
 PX, PY,        # output point position, m
 VX, VY,        # output point velocity, m/s
 FX, FY,        # centroid load: gravity + aerodynamics, N
 GX, GY,        # point load at the output: ground (+ pull-out or arrest at the tail), N
 WX, WY, IDN, HH,  # Riccati sweep: w vector, 1/D, h (see docs/MODEL.md section 6)
 C0, S0,        # cos, sin of PHI0
 ) = range(22)
N_SCR = 22

# roc[b, :] -- rocket state and per-simulation scalars carried through the time loop
(RX0, RY0, RVX0, RVY0, RTH0, RQ0,   # step start
 RX, RY, RVX, RVY, RTH, RQ,         # current stage
 RAX, RAY, RAVX, RAVY, RATH, RAQ,   # RK4 accumulators
 RCS, RSN,                          # cos, sin of RTH (func_rocket_pitch keeps them current)
 ) = range(20)
N_ROC = 20

# ctl[b, :] -- the time loop's per-simulation control state (the lanes of a group advance in
# lockstep, one substep attempt each per round, but each keeps its own time, step and events)
(CT_T, CT_K, CT_AT_GRID, CT_LAST_HIST, CT_VALID, CT_MODE, CT_IT, CT_H, CT_HFULL,
 CT_TA, CT_GA, CT_TB, CT_GB, CT_GSTART, CT_DONE, CT_FIN, CT_SNAP_PENDING, CT_KP, CT_NITER, CT_N,
 CT_WDENOM, CT_HROW,
 CT_SMAX,      # arrest rope: largest stretch so far, m
 CT_BROKEN,    # arrest rope broken (1) or not (0)
 CT_IMPACTED,  # the impact has happened (end = rest goes on)
 CT_YMIN0,     # lower of the rocket base's and nose's heights at the step start, m
 CT_MR, CT_JR,  # rocket mass kg and pitch inertia kg m^2 of the last stage-3 state (the step end)
 CT_ROPE_T,    # the arresting rope's tension in the last loads pass, N (0 when no rope pulls)
 CT_VMAX2,     # largest squared speed of a hinge point in the last step-start loads pass, m^2/s^2
 CT_UNIT,      # largest | |e|^2 - 1 | of an axis after the last step, 1
 CT_BAD,       # a bound was left inside the step (the tension at its start): the run has diverged
 CT_KB,  # 9 columns: K_1 (planar: xx, xy, yy; spatial: xx, xy, xz, yy, yz, zz) then b_1 (x, y[, z])
 ) = range(33)
CT_AB = CT_KB + 9  # 3 columns: a_B of the stage, m/s^2
# 10 columns: the forward sweep's tail acceleration (3), then its loads pass's tail position (3),
# the line's energy, the tail velocity (3); the planar model leaves the z entries at 0
CT_FW = CT_AB + 3
FW_ACC, FW_POS, FW_ENERGY, FW_VEL = 0, 3, 6, 7
CT_PL = CT_FW + 10  # 4 columns: powers W of the line's loads of the last loads pass [aero, ground, pick-up, arrest]
# The energy ledger (docs/MODEL.md section 12): N_LEDGER work terms, in miclic.outputs.ENERGY_TERMS order
(LG_THRUST, LG_AERO_ROCKET, LG_AERO_LINE, LG_GROUND, LG_PICKUP, LG_ARREST, LG_MASS_LOSS) = range(7)
N_LEDGER = 7
CT_W = CT_PL + 4            # N_LEDGER columns: the terms at the start of the step, J
CT_WACC = CT_W + N_LEDGER   # N_LEDGER columns: the step's RK4 sums of w_s * power_s, W
# The paying-out piece of the last loads pass (docs/MODEL.md 4; zero without one): f_T = M_p a_T + b_p,
# the tail recursion's start. 9 columns: M_p (xx, xy, xz, yy, yz, zz) kg, then b_p (x, y, z) N
CT_PIECE = CT_WACC + N_LEDGER
PC_E, PC_KE, PC_MOM = 0, 1, 2  # CT_PIECE_E + : its energy J, kinetic energy J, momentum (3) kg m/s
CT_PIECE_E = CT_PIECE + 9
CT_EHAT = CT_PIECE_E + 5    # 3 columns: the piece's direction from P, kept while it is shorter than 1e-9 m
CT_EVK = CT_EHAT + 3        # the event kind the (sub)step watches (EV_*; kernel.func_event_value)
CT_LANDED = CT_EVK + 1      # end = landed: the explosive section has landed (1) or not (0)
# contact substeps: the largest rate |lambda| (1/s) of a ground contact in the forward sweeps' loads passes
# since the lane last chose its (sub)step length (kernel.func_substep_begin, which reads and clears it)
CT_GRATE = CT_LANDED + 1
CT_STILL = CT_LANDED + 2    # end = landed: the grid time since which the explosive section has been still, s (0: moving)
N_CTL = CT_LANDED + 3
EV_NONE, EV_DEPLOY, EV_SLACK, EV_UNLOAD, EV_LOAD = range(5)

# out[b, :] -- summary outputs (see miclic.outputs.SUMMARY); status codes below
(O_STATUS, O_RANGE, O_TFLIGHT, O_PEAKT, O_PEAKT_T, O_SEG_BURN, O_TFULL, O_VY_FULL, O_AOA_MAX,
 O_TAILACC_MAX, O_ARREST_MAX, O_NDEP, O_EDRIFT, O_TEND, O_NHIST, O_NSTEPS, O_E0,
 O_SEGSTAGES,  # segment-stage evaluations done (the benchmark's unit of work)
 O_PEAKT_POW, O_BROKEN, O_BREAK_T, O_REST_T, O_REST_X,
 O_LAY_NEAR, O_LAY_FAR, O_LAY_STRAIGHT, O_LAY_HMAX,
 O_E_END,      # mechanical energy at the end, J (O_E0: at the start)
 O_IMPACT_Z,   # z of the rocket's centre of mass at the impact, m
 O_LAY_ZMIN, O_LAY_ZMAX,  # smallest and largest z of the explosive section at the end, m
 O_WHY,        # why a run diverged: one of the WHY_* codes below (0 if it did not)
 O_LANDED_T,   # end = landed: when the explosive section lay on the ground and still, s (NaN: never)
 O_LEDGER,     # N_LEDGER columns: the ledger's terms at the end, J
 ) = range(34)
N_OUT = O_LEDGER + N_LEDGER
STATUS_RUNNING, STATUS_OK, STATUS_TMAX, STATUS_DIVERGED = 0, 1, 2, 3
# why a run diverged (out O_WHY; the bounds are miclic.bounds')
WHY_NONE, WHY_NONFINITE, WHY_ABSURD, WHY_SPEED, WHY_FORCE, WHY_ENERGY, WHY_AXIS, WHY_STEPS = range(8)
STATUS_NAMES = {STATUS_OK: "ok", STATUS_TMAX: "t_max", STATUS_DIVERGED: "diverged", STATUS_RUNNING: "diverged"}

# hist[slot, sample, :] -- history columns in miclic.outputs.HISTORY then BALANCE order, then phi_k
(H_T, H_X, H_Y, H_Z, H_VX, H_VY, H_VZ, H_TH, H_YAW, H_AOA, H_SLIP, H_THRUST, H_MASS, H_TENSION, H_NDEP,
 H_TAILX, H_TAILY, H_TAILZ, H_TAILAX, H_TAILAY, H_TAILAZ,
 H_PX, H_PY, H_PZ, H_ENERGY) = range(25)  # balance-law extras: total momentum kg m/s, total energy J
N_HIST_FIXED = 25

# snap[slot, which, point, :] -- line shape: B then every deployed output point: x, y, z m, vx, vy, vz m/s
SNAP_BURNOUT, SNAP_FULL, SNAP_END = range(3)
N_SNAP = 3
N_SNAP_COLS = 6

# the rocket solve's result (one vector per lane and stage; rocket.func_rocket_solve and its spatial twin)
(RS_ACC,        # 6: a_R (3), qdot (3): the rocket's derivatives
 ) = (0,)
RS_F1 = 6       # 3: f_1, the force the rocket exerts on segment 1, N
RS_AB = 9       # 3: a_B, m/s^2
RS_AOA = 12     # total angle of attack, rad
RS_AOA_PITCH = 13  # signed angle of attack in the pitch plane, rad (the history's aoa_deg)
RS_SLIP = 14    # sideslip, rad
RS_THRUST = 15  # N
RS_MASS = 16    # kg
RS_JR = 17      # transverse inertia, kg m^2
RS_POW = 18     # 5: powers W of the rocket's ledger terms: thrust, aero, ground (base + nose), mass loss, pull-out on B
N_RS = 23
