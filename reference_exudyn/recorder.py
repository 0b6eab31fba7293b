"""Outputs of docs/MODEL.md section 11 (version 4, in space) from the accepted states of the Exudyn reference."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pandas as pd

import miclic
from miclic.outputs import HISTORY_COLUMNS, SUMMARY_KEYS, phi_column

from .loads import RocketKinematics, cross_rows, ep_axis, ep_omega, piece_of, rocket_aero, rocket_offsets, tail_load
from .model import launch_axis


class Impact(NamedTuple):
    """The impact (MODEL.md 5), interpolated inside its step: time s, the rocket's x and z m, the weight w
    of the step's end state (1 - w of its start state), and the node coordinates at both ends."""

    t: float
    x: float
    z: float
    w: float
    X_before: np.ndarray
    X_after: np.ndarray


def _unit(a):
    return a / math.sqrt(float(a @ a))


def rocket_angles(p, k: RocketKinematics, azimuth_dir):
    """The rocket's history angles of MODEL.md 11, rad: (theta, yaw, signed aoa in the pitch plane,
    sideslip) from the unit axis u, the body's "up" n_b (the part of +y perpendicular to u) and
    s_b = u x n_b, with vhat the air-relative velocity's direction (aoa = sideslip = 0 below 1e-6 m/s).
    azimuth_dir: the launch azimuth's horizontal direction (h, and -n_b's horizontal sense, while u is vertical)."""
    u = _unit(k.u)
    uh = math.hypot(u[0], u[2])
    theta = math.atan2(u[1], uh) if uh > 1e-12 else math.copysign(0.5 * math.pi, u[1])
    yaw = math.atan2(u[2], u[0])
    nb = np.array([0.0, 1.0, 0.0]) - u[1] * u
    nn = math.sqrt(float(nb @ nb))
    nb = nb / nn if nn > 1e-12 else -math.copysign(1.0, u[1]) * azimuth_dir
    sb = cross_rows(u, nb)
    va = k.v - p.wind_at(k.r[1])
    V = math.sqrt(float(va @ va))
    if V < 1e-6:
        return theta, yaw, 0.0, 0.0
    vh = va / V
    cu, cn = float(vh @ u), float(vh @ nb)
    # sideslip as asin(vhat . s_b): 0 in the plane also when the air comes from behind the axis
    # (docs/MODEL_NOTES.md, "Rocket angles": MODEL.md's atan2(vhat . s_b, vhat . u) reads 180 deg there)
    return theta, yaw, math.atan2(-cn, cu), math.atan2(float(vh @ sb), math.hypot(cu, cn))


class Recorder:
    """Peaks, events and history samples, updated at every accepted (or located event) state."""

    def __init__(self, scenario: miclic.Scenario, model, history: bool):
        self.sc = scenario
        self.model = model
        self.p = model.p
        self.history = history
        self.rows: list[list[float]] = []
        self.sample_period = scenario.outputs.history_every * scenario.integration.dt  # s
        self.t_burnout = scenario.thrust.burnout_time_s if scenario.kind == "miclic" else math.nan
        u0 = launch_axis(scenario)
        self.azimuth_dir = np.array([u0[0], 0.0, u0[2]]) / math.hypot(u0[0], u0[2])
        self.peak_tension = (0.0, math.nan)
        self.peak_tension_powered = 0.0
        self.max_aoa = 0.0
        self.peak_tail_acc = 0.0
        self.peak_arrest = math.nan
        self.seg_at_burnout = math.nan
        self.full_deploy_t = math.nan
        self.vy_full = math.nan
        self.impact: Impact | None = None  # once the base or the nose reached the ground
        self.landed_time = math.nan  # s, end = "landed": when the explosive section began to lie still for the hold
        self.still_since = math.nan  # s, end = "landed": the grid time since which it has been still (NaN: moving)
        self.last = None  # (t, r_R, lowest of y_B, y_N, X) of the previous accepted state
        self.e0 = None
        self.drift = 0.0

    # -- kinematics of the tail ----------------------------------------------------------------
    def _tail_row(self):
        """(row of X, signed distance from that body's centre along its axis) of the tail point."""
        m, p = self.model, self.p
        if m.has_rocket and m.n == 0:
            return 0, -p.x_cg
        return (m.n if m.has_rocket else m.n - 1), 0.5 * p.ls

    def tail_point(self, X, V):
        """Tail position (m) and velocity (m/s), (3,) each: output of segment n, or B when n = 0."""
        row, h = self._tail_row()
        x, v = X[row], V[row]
        he = h * ep_axis(x[3:7])
        return x[:3] + he, v[:3] + cross_rows(ep_omega(x[3:7], v[3:7]), he)

    def tail_distance(self, X) -> float:
        """|r_tail - P|, m (P is the origin)."""
        row, h = self._tail_row()
        r = X[row, :3] + h * ep_axis(X[row, 3:7])
        return float(math.sqrt(float(r @ r)))

    def tail_acceleration(self, X, V, A):
        """Tail acceleration, m/s^2 (3,): a_c + alpha x (h e) + w x (w x h e), alpha = G(p) p_tt
        (G(p_t) p_t = 0)."""
        row, h = self._tail_row()
        x, v, a = X[row], V[row], A[row]
        he = h * ep_axis(x[3:7])
        w = ep_omega(x[3:7], v[3:7])
        alpha = ep_omega(x[3:7], a[3:7])
        return a[:3] + cross_rows(alpha, he) + cross_rows(w, cross_rows(w, he))

    def tension(self, X, V, A=None) -> float:
        """|f_1|, N: joint force at the rocket base (or the pin); while n = 0 the force the base exerts on
        what it tows: the pull-out force (discrete pay-out) or the piece's f_T = M_p a_B + b_p (continuous;
        a_B from the accelerations A)."""
        m = self.model
        if m.n == 0:
            r, v = self.tail_point(X, V)
            if self.p.continuous and A is not None:
                pc = piece_of(self.p, 0, r, v, m.piece)
                return float(np.linalg.norm(pc.M @ self.tail_acceleration(X, V, A) + pc.b))
            return float(np.linalg.norm(tail_load(self.p, 0, r, v, self.model.rope)))
        return float(np.linalg.norm(m.joint_force(0)))

    def lowest_point(self, X) -> float:
        """The lower of the rocket's base and nose heights, m (the impact's crossing function)."""
        u = ep_axis(X[0, 3:7])
        y = X[0, 1] + rocket_offsets(self.p) * u[1]
        return float(min(y[0], y[1]))

    def explosive_points(self, X, V=None):
        """Hinge points of the explosive section (input of its first segment, outputs of all its
        segments), (k + 1, 3) m; None unless the whole section is deployed. Rows of X: rocket first.
        With V: (points, their velocities (k + 1, 3) m/s)."""
        first, last = self.sc.line.explosive_segments
        if X.shape[0] - 1 < last:
            return None
        seg = X[first:last + 1]
        he = 0.5 * self.p.ls * ep_axis(seg[:, 3:7])
        pts = np.vstack([seg[:1, :3] - he[:1], seg[:, :3] + he])
        if V is None:
            return pts
        vs = V[first:last + 1]
        wxh = cross_rows(ep_omega(seg[:, 3:7], vs[:, 3:7]), he)
        return pts, np.vstack([vs[:1, :3] - wxh[:1], vs[:, :3] + wxh])

    def bound_quantities(self, X, V):
        """(largest speed m/s of the rocket's centre of mass, its base and every segment output point (the
        hinge points and the tail), max | |e| - 1 | over every body axis (the segments' e and the rocket's u,
        A(p) e_x as Exudyn has it)): what the divergence bounds on speed and unit axes look at."""
        m = self.model
        e = ep_axis(X[:, 3:7])
        w = ep_omega(X[:, 3:7], V[:, 3:7])
        unit = float(np.max(np.abs(np.sqrt(np.einsum("ij,ij->i", e, e)) - 1.0)))
        h = np.full(len(X), 0.5 * self.p.ls)
        if m.has_rocket:  # the rocket's centre of mass and its base
            vr = V[0, :3]
            speed = math.sqrt(float(vr @ vr))
            h[0] = -self.p.x_cg
        else:
            speed = 0.0
        vo = V[:, :3] + cross_rows(w, h[:, None] * e)
        return max(speed, float(np.sqrt(np.einsum("ij,ij->i", vo, vo)).max())), unit

    def energy(self, X, V) -> float:
        """Kinetic + potential energy of the segments (the pinned chain), J."""
        from .ledger import segment_kinetic_energy

        p = self.p
        ms = p.seg_mass[: X.shape[0]]
        return segment_kinetic_energy(p, V, ep_omega(X[:, 3:7], V[:, 3:7])) + float(np.sum(ms * p.g * X[:, 1]))

    # -- per accepted state --------------------------------------------------------------------
    def record(self, t: float, X, V, A, replace: bool = False, arrest_T: float = math.nan):
        """Update peaks, events and history with the state at t; replace: the same t again (right limit);
        arrest_T: the rope tension at this state, N (NaN before full deployment or without a rope)."""
        m, p = self.model, self.p
        n = m.n
        tension = self.tension(X, V, A) if n > 0 or m.has_rocket else math.nan
        self.last_tension = tension
        if m.has_rocket:
            if tension > self.peak_tension[0]:
                self.peak_tension = (tension, t)
            k = RocketKinematics.of(X[0], V[0])
            _, _, alpha = rocket_aero(p, k)
            # powered: the thrust is positive, including the burnout instant's left limit (the state that ends
            # the last powered chunk, sampled with the thrust just before it: MODEL.md 5, version 5)
            if t < self.t_burnout - 1e-12 or (not replace and abs(t - self.t_burnout) <= 1e-9):
                self.max_aoa = max(self.max_aoa, abs(math.degrees(alpha)))
                self.peak_tension_powered = max(self.peak_tension_powered, tension)
            if abs(t - self.t_burnout) < 1e-9:
                self.seg_at_burnout = n
            if n < p.n_total:
                self.peak_tail_acc = max(self.peak_tail_acc, float(np.linalg.norm(self.tail_acceleration(X, V, A))))
            elif not math.isnan(arrest_T):
                self.peak_arrest = arrest_T if math.isnan(self.peak_arrest) else max(self.peak_arrest, arrest_T)
            if replace:
                return self._history(t, X, V, A, tension, replace)
            low = self.lowest_point(X)
            if self.impact is None and t > self.sc.integration.impact_after and low <= 0.0 and self.last is not None:
                t0, r0, low0, X0 = self.last
                w = (0.0 - low0) / (low - low0) if low != low0 else 1.0
                self.impact = Impact(t0 + w * (t - t0), r0[0] + w * (X[0, 0] - r0[0]), r0[2] + w * (X[0, 2] - r0[2]),
                                     w, X0, X.copy())
            self.last = (t, X[0, :3].copy(), low, X.copy())
        else:
            e = self.energy(X, V)
            if self.e0 is None:
                self.e0 = e
            scale = p.g * float(p.seg_mass.sum()) * p.ls * p.n_total
            if scale > 0:
                self.drift = max(self.drift, abs(e - self.e0) / scale)
        self._history(t, X, V, A, tension, replace)

    def _history(self, t, X, V, A, tension, replace):
        if self.history:
            k = t / self.sample_period
            if abs(k - round(k)) < 1e-6:
                if self.rows and abs(t - self.rows[-1][0]) <= 1e-9:
                    if replace:
                        self.rows[-1] = self._row(t, X, V, A, tension)
                else:
                    self.rows.append(self._row(t, X, V, A, tension))

    def _row(self, t, X, V, A, tension):
        m, p = self.model, self.p
        nan = math.nan
        if m.n > 0 or m.has_rocket:
            r, _ = self.tail_point(X, V)
            acc = self.tail_acceleration(X, V, A)
        else:
            r = acc = np.full(3, nan)
        if m.has_rocket:
            k = RocketKinematics.of(X[0], V[0])
            ang = [math.degrees(a) for a in rocket_angles(p, k, self.azimuth_dir)]
            rocket = dict(x=k.r[0], y=k.r[1], z=k.r[2], vx=k.v[0], vy=k.v[1], vz=k.v[2], theta_deg=ang[0],
                          yaw_deg=ang[1], aoa_deg=ang[2], sideslip_deg=ang[3], thrust_N=p.thrust.thrust_at(t),
                          mass_kg=p.rocket_mass(t))
            first = 1
        else:
            rocket = {}
            first = 0
        vals = dict(t=t, tension_N=tension, segments_deployed=m.n, tail_x=r[0], tail_y=r[1], tail_z=r[2],
                    tail_ax=acc[0], tail_ay=acc[1], tail_az=acc[2], **rocket)
        row = [float(vals.get(c, nan)) for c in HISTORY_COLUMNS]
        for k in self.sc.outputs.phi_segments:
            if k <= m.n:
                e = ep_axis(X[first + k - 1, 3:7])
                row.append(math.atan2(e[1], e[0]))
            else:
                row.append(nan)
        return row

    def on_deploy(self, t_e: float, vy: float):
        if self.model.n == self.p.n_total:
            self.full_deploy_t = t_e
            self.vy_full = vy

    # -- results -------------------------------------------------------------------------------
    def laydown(self, pts) -> dict:
        """Lay-down outputs of the explosive section from its hinge points (k + 1, 3) m (NaN if None)."""
        if pts is None:
            return {}
        length = (len(pts) - 1) * self.p.ls
        zmin, zmax = float(pts[:, 2].min()), float(pts[:, 2].max())
        return dict(laydown_near_m=float(pts[:, 0].min()), laydown_far_m=float(pts[:, 0].max()),
                    laydown_straightness=float(np.linalg.norm(pts[-1] - pts[0]) / length),
                    laydown_offset_min_m=zmin, laydown_offset_max_m=zmax,
                    laydown_offset_max_abs_m=max(abs(zmin), abs(zmax)),
                    laydown_max_height_m=float(pts[:, 1].max()))

    def summary(self, status: str, t_end: float, X_end=None, ledger: dict | None = None, rest: bool = False) -> dict:
        """The summary record. X_end: node coordinates of the final accepted state; ledger: the energy
        outputs; rest: the run ended at rest (end = 'rest'). With end = 'impact' the end-of-run
        outputs (lay-down, rocket_rest_x_m) are interpolated to the impact time, like range_m.
        A diverged run keeps only status, end_time_s and segments_deployed (docs/REFERENCES.md)."""
        out = {k: math.nan for k in SUMMARY_KEYS}
        out["status"] = status
        out["segments_deployed"] = self.model.n
        out["end_time_s"] = t_end
        if status == "diverged":  # its peaks may hold the blow-up itself
            return out
        if self.model.has_rocket:
            rope = self.model.rope
            if self.impact is not None:
                out["flight_time_s"], out["range_m"], out["impact_z_m"] = self.impact.t, self.impact.x, self.impact.z
            out.update(peak_tension_N=self.peak_tension[0], peak_tension_time_s=self.peak_tension[1],
                       peak_tension_powered_N=self.peak_tension_powered,
                       burnout_time_s=self.t_burnout, segments_at_burnout=self.seg_at_burnout,
                       full_deployment_time_s=self.full_deploy_t, vy_at_full_deployment_mps=self.vy_full,
                       max_abs_aoa_powered_deg=self.max_aoa, peak_tail_acceleration_mps2=self.peak_tail_acc,
                       peak_arrest_force_N=self.peak_arrest, arrest_broken=rope.broken,
                       arrest_break_time_s=rope.break_time)
            if self.sc.integration.end == "impact" and self.impact is not None:
                t_i, x_i, _, w, X0, X1 = self.impact
                out["end_time_s"], out["rocket_rest_x_m"] = t_i, x_i
                p0, p1 = self.explosive_points(X0), self.explosive_points(X1)
                out.update(self.laydown(None if p0 is None or p1 is None else p0 + w * (p1 - p0)))
            elif X_end is not None:
                out["rocket_rest_x_m"] = float(X_end[0, 0])
                out.update(self.laydown(self.explosive_points(X_end)))
            if rest:
                out["rest_time_s"] = t_end
            out["landed_time_s"] = self.landed_time  # NaN unless end = "landed" (MODEL.md 15.3)
            out.update(ledger or {})
        else:
            out["energy_drift_rel"] = self.drift
        return {k: float(v) if isinstance(v, np.floating) else v for k, v in out.items()}

    def history_frame(self) -> pd.DataFrame:
        phis = [phi_column(k) for k in self.sc.outputs.phi_segments]
        return pd.DataFrame(self.rows, columns=[*HISTORY_COLUMNS, *phis])
