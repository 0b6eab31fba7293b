"""Scenarios -> the packed numpy arrays the kernel reads (see layout.py).

The batch is padded to whole groups of lanes with empty simulations (KIND_PAD) that finish
before their first step; their rows come after the real ones and are dropped by the driver."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from miclic.bounds import divergence_bounds
from miclic.scenario import Scenario

from . import layout as L
from . import layout_spatial as LS


def aligned_zeros(shape: tuple[int, ...], align: int = 64) -> np.ndarray:
    """float64 zeros whose data starts on an `align`-byte boundary, for the per-segment arrays:
    a segment row then starts a cache line. (The row layout's loads tolerate any alignment,
    checked with 8-byte-aligned arrays; the earlier layout of one lane vector per item crashed
    on them: Taichi emitted aligned vector loads.)"""
    n = int(np.prod(shape))
    raw = np.zeros(n * 8 + align, dtype=np.uint8)
    skip = (-raw.ctypes.data) % align
    return raw[skip: skip + n * 8].view(np.float64).reshape(shape)


@dataclass
class Packed:
    """The kernel's arrays for one batch (all host numpy; passed to the kernel by reference on CPU).

    Per-simulation arrays have one row per lane of every group (real simulations first); seg and
    scr are [group, segment row, column, lane]."""

    n_sims: int  # real simulations (the rows after them are padding)
    lanes: int
    info_f: np.ndarray
    info_i: np.ndarray
    seg: np.ndarray
    thr: np.ndarray
    phi_idx: np.ndarray
    scr: np.ndarray
    roc: np.ndarray
    ctl: np.ndarray
    out: np.ndarray
    hist: np.ndarray
    snap: np.ndarray
    history_of: list[int]  # simulation index of each history slot

    def kernel_args(self):
        # the per-segment arrays go in as one item per segment row: [column, lane] flattened
        # (views: the kernel writes into self.scr)
        seg = self.seg.reshape(-1, L.N_SEG * self.lanes)
        scr = self.scr.reshape(-1, self.scr.shape[2] * self.lanes)
        return (self.info_f, self.info_i, seg, self.thr, self.phi_idx, scr, self.roc, self.ctl, self.out,
                self.hist, self.snap)

    def segment_state(self, sim: int) -> np.ndarray:
        """scr of simulation `sim`: [segment row, column] (layout.PHI ..., or layout_spatial.S_E ...), a view."""
        return self.scr[sim // self.lanes, :, :, sim % self.lanes]


def history_samples(sc: Scenario) -> int:
    """Rows reserved for one history: every `history_every` grid steps up to t_max, plus the end."""
    steps = int(math.ceil(sc.integration.t_max / sc.integration.dt - 1e-9))
    return steps // sc.outputs.history_every + 3


def _segment_constants(lam: np.ndarray, dia: np.ndarray, sc: Scenario, rows: int) -> np.ndarray:
    """The seg rows of one simulation from linear masses kg/m and diameters m (layout.SEG_*).

    Rows past the line are padding (mass 1 kg, no aero), kept finite: row n is read as the "next
    segment" of a full line."""
    l, env, ln = sc.line.segment_length, sc.environment, sc.line
    m = np.ones(rows)
    d = np.zeros(rows)
    m[: len(lam)] = lam * l
    d[: len(dia)] = dia
    out = np.zeros((rows, L.N_SEG))
    out[:, L.SEG_MASS] = m
    out[:, L.SEG_HALFM] = 0.5 * m
    out[:, L.SEG_IA] = m * l * l * (1.0 / 3.0)
    out[:, L.SEG_WEIGHT] = m * env.gravity
    out[:, L.SEG_QN] = 0.5 * env.density * ln.cn * d * l
    out[:, L.SEG_QT] = 0.5 * env.density * ln.ct * math.pi * d * l
    out[:, L.SEG_PULL] = sc.pullout.beta * m / l
    return out


def pack(scenarios: list[Scenario], history_of: list[int], n_lanes: int, spatial: bool = False) -> Packed:
    """The arrays of one launch of the planar (spatial = False) or the spatial kernel."""
    n_scr = LS.N_SCR_SPATIAL if spatial else L.N_SCR
    n_roc = LS.N_ROC_SPATIAL if spatial else L.N_ROC
    n_sims = len(scenarios)
    groups = -(-n_sims // n_lanes)
    nb = groups * n_lanes
    nmax = max(max(sc.line.n_segments for sc in scenarios), 1)
    pmax = max(max(len(sc.thrust.times_s) for sc in scenarios), 2)
    phimax = max(max(len(sc.outputs.phi_segments) for sc in scenarios), 1)
    info_f = np.zeros((nb, L.N_INFO_F))
    info_i = np.zeros((nb, L.N_INFO_I), dtype=np.int32)
    rows = nmax + 1  # +1: the "next segment" of a full line reads row n
    seg = aligned_zeros((groups, rows, L.N_SEG, n_lanes))
    thr = np.zeros((nb, pmax, L.N_TP))
    phi_idx = np.zeros((nb, phimax), dtype=np.int32)
    slot_of = {sim: k for k, sim in enumerate(history_of)}
    info_i[:, L.KIND] = L.KIND_PAD
    info_i[:, L.NROWS] = rows
    info_i[:, L.HSLOT] = -1
    for b, sc in enumerate(scenarios):
        env, r, a, ln, gr = sc.environment, sc.rocket, sc.rocket_aero, sc.line, sc.ground
        pinned = sc.kind == "pinned_chain"
        f = info_f[b]
        f[L.G], f[L.RHO], f[L.WIND] = env.gravity, env.density, env.wind
        f[L.M0], f[L.MPROP], f[L.CEFF] = r.mass, r.propellant_mass, sc.effective_exhaust_velocity
        f[L.J0], f[L.JB], f[L.XCG], f[L.DROCK] = r.inertia, r.inertia_burnout, r.x_cg, r.diameter
        f[L.CD0], f[L.CD2], f[L.CLA], f[L.CMA], f[L.CMQ] = a.cd0, a.cd2, a.cla, a.cma, a.cmq
        f[L.LSEG] = ln.segment_length
        c_g = 0.0 if gr.hunt_crossley else gr.damping  # the Hunt-Crossley law has no linear damper
        f[L.KG], f[L.CG], f[L.MU], f[L.VF] = gr.stiffness, c_g, gr.friction, gr.friction_velocity
        f[L.KGS], f[L.CGS] = gr.stiffness * ln.segment_length, c_g * ln.segment_length  # per metre of line
        f[L.HC15] = 1.5 * gr.hunt_crossley_alpha if gr.hunt_crossley else 0.0
        f[L.KA], f[L.EA], f[L.LSLACK], f[L.BREAK] = (sc.arrest.stiffness, sc.arrest.energy_return,
                                                     sc.arrest.slack_length, sc.arrest.break_load)
        brake = sc.arrest.model == "brake"
        f[L.BRAKE_F], f[L.BRAKE_L] = (sc.arrest.brake_force, sc.arrest.brake_length) if brake else (0.0, 0.0)
        f[L.LROCK], f[L.T0], f[L.REST_E] = r.length, sc.pullout.static_force, sc.integration.rest_energy
        f[L.ELEV], f[L.V0] = math.radians(sc.launch.elevation_deg), sc.launch.speed
        f[L.DT], f[L.TMAX], f[L.TIMPACT] = sc.integration.dt, sc.integration.t_max, sc.integration.impact_after
        f[L.TBURN], f[L.ITOTAL] = sc.thrust.burnout_time_s, sc.thrust.total_impulse_Ns
        f[L.WINDZ], f[L.WREF], f[L.WEXP] = env.crosswind, env.wind_reference_height, env.wind_profile_exponent
        f[L.AZIM] = math.radians(sc.launch.azimuth_deg)
        f[L.CH_ANGLE], f[L.CH_TURN] = math.radians(sc.chain.initial_angle_deg), sc.chain.turn_rate
        bounds = divergence_bounds(sc)
        f[L.BND_V], f[L.BND_F], f[L.BND_E], f[L.BND_UNIT] = bounds.speed_mps, bounds.force_N, bounds.energy_J, bounds.unit
        i = info_i[b]
        i[L.NTOT] = ln.n_segments
        i[L.KIND] = L.KIND_PINNED if pinned else L.KIND_MICLIC
        i[L.GROUND_ON] = int(gr.enabled)
        i[L.ARREST_ON] = int(sc.arrest.model in ("rope", "brake") and not pinned)
        i[L.NPTS] = 0 if pinned else len(sc.thrust.times_s)  # the chain has no thrust, hence no breakpoints
        i[L.HSLOT] = slot_of.get(b, -1)
        i[L.HEVERY] = sc.outputs.history_every
        i[L.NPHI] = len(sc.outputs.phi_segments)
        i[L.END_MODE] = {"impact": L.END_IMPACT, "rest": L.END_REST, "landed": L.END_LANDED}[sc.integration.end]
        f[L.LAND_H], f[L.LAND_V] = sc.integration.landed_height, sc.integration.landed_speed
        f[L.LAND_HOLD], f[L.DET_DELAY] = sc.integration.landed_hold, sc.integration.detonation_delay
        i[L.NSUB_MAX], f[L.SUB_RATE] = (1 if pinned else sc.integration.contact_substeps), sc.integration.contact_rate
        i[L.PAYOUT] = int(ln.payout == "continuous" and not pinned)
        i[L.EXP_I0], i[L.EXP_I1] = (k - 1 for k in ln.explosive_segments)
        lam, dia = ln.segment_properties()
        seg[b // n_lanes, :, :, b % n_lanes] = _segment_constants(np.asarray(lam), np.asarray(dia), sc, rows)
        times, forces = np.asarray(sc.thrust.times_s), np.asarray(sc.thrust.thrust_N)
        np_ = len(times)
        thr[b, :np_, L.TP_T] = times
        thr[b, :np_, L.TP_F] = forces
        thr[b, 1:np_, L.TP_I] = np.cumsum(0.5 * (forces[1:] + forces[:-1]) * np.diff(times))
        thr[b, np_:, L.TP_T] = times[-1]
        phi_idx[b, : len(sc.outputs.phi_segments)] = np.asarray(sc.outputs.phi_segments, dtype=np.int32) - 1
    for b in range(n_sims, nb):  # padding lanes: finite constants (a copy of the group's first)
        seg[b // n_lanes, :, :, b % n_lanes] = seg[b // n_lanes, :, :, 0]
    nh = max(len(history_of), 1)
    hrows = max([history_samples(scenarios[s]) for s in history_of] or [1])
    hist = np.full((nh, hrows, L.N_HIST_FIXED + phimax), np.nan)
    snap = np.full((nh, L.N_SNAP, nmax + 1, L.N_SNAP_COLS), np.nan)
    return Packed(n_sims, n_lanes, info_f, info_i, seg, thr, phi_idx,
                  scr=aligned_zeros((groups, rows, n_scr, n_lanes)), roc=np.zeros((nb, n_roc)),
                  ctl=np.zeros((nb, L.N_CTL)), out=np.zeros((nb, L.N_OUT)), hist=hist, snap=snap,
                  history_of=list(history_of))
