"""The energy ledger of docs/MODEL.md section 12, from the Exudyn reference's own states and loads.

`powers` evaluates the power (W) of every ledger term at one state with the loads the solver
used there (the same load functions as `loads.node_loads`, split by term). `Ledger` integrates
them over every accepted (sub)step with the trapezoidal rule, the quadrature that matches
generalized-alpha's one-step, end-point form, and adds the energy each new segment brings in
at its deployment. Nothing here is shared with the TMM solver, so the two ledgers are independent.
"""

from __future__ import annotations

import math

import numpy as np

from miclic.outputs import ENERGY_TERMS, energy_residual

from .loads import (LoadParams, RopeState, arrest_force, base_point, base_velocity, pull_force, rocket_aero,
                    rocket_ground, rocket_points, segment_aero, segment_ground, segment_output)

THRUST, AERO_ROCKET, AERO_LINE, GROUND, PICKUP, ARREST, MASS_LOSS = range(len(ENERGY_TERMS))


def tail_state(p: LoadParams, X, V, n: int):
    """Tail point (output of segment n, or the base when n = 0): (position (2,) m, velocity (2,) m/s).
    Rows of X, V: the rocket, then the deployed segments."""
    if n == 0:
        return base_point(p, X[0]), base_velocity(p, X[0], V[0])
    return segment_output(p, X[n], V[n])


def powers(p: LoadParams, t: float, X, V, n: int, thrust_N: float, rope: RopeState) -> np.ndarray:
    """Power of each ledger term (ENERGY_TERMS order), W, at time t (s) with thrust F = thrust_N (N)."""
    P = np.zeros(len(ENERGY_TERMS))
    xr, vr = X[0], V[0]
    th, q = xr[2], vr[2]
    u = np.array([math.cos(th), math.sin(th)])
    P[THRUST] = thrust_N * float(u @ vr[:2])
    fa, ma, _ = rocket_aero(p, vr, th, q)
    P[AERO_ROCKET] = float(fa @ vr[:2]) + ma * q
    G, _ = rocket_ground(p, xr, vr)
    _, _, vel = rocket_points(p, xr, vr)
    P[GROUND] = float(np.sum(G * vel))
    Xs, Vs = X[1:n + 1], V[1:n + 1]
    if n > 0:
        if p.rho > 0.0:
            fx, fy = segment_aero(p, Xs, Vs, p.seg_d[:n])
            P[AERO_LINE] = float(np.sum(fx * Vs[:, 0] + fy * Vs[:, 1]))
        if p.ground:
            fg = segment_ground(p, Xs, Vs)
            if fg is not None:
                h = 0.5 * p.ls
                c, s = np.cos(Xs[:, 2]), np.sin(Xs[:, 2])
                P[GROUND] += float(np.sum(fg[0] * (Vs[:, 0] - h * s * Vs[:, 2]) + fg[1] * (Vs[:, 1] + h * c * Vs[:, 2])))
    r_t, v_t = tail_state(p, X, V, n)
    if n < p.n_total:
        P[PICKUP] = float(pull_force(p, n, v_t) @ v_t)
    else:
        P[ARREST] = float(arrest_force(p, rope, r_t) @ v_t)
    if thrust_N > 0.0:
        mdot, Jdot = p.mass_rates(thrust_N)
        P[MASS_LOSS] = mdot * (0.5 * float(vr[:2] @ vr[:2]) + p.g * xr[1]) + 0.5 * Jdot * q * q
    return P


def kinetic_energy(p: LoadParams, t: float, X, V) -> float:
    """Kinetic energy of the rocket and the deployed segments (rows of X, V after the rocket), J."""
    vr = V[0]
    e = 0.5 * p.rocket_mass(t) * (vr[0] ** 2 + vr[1] ** 2) + 0.5 * p.rocket_inertia(t) * vr[2] ** 2
    k = X.shape[0] - 1
    if k > 0:
        m = p.seg_mass[:k]
        Vs = V[1:]
        e += float(np.sum(0.5 * m * (Vs[:, 0] ** 2 + Vs[:, 1] ** 2) + 0.5 * m * p.ls**2 / 12.0 * Vs[:, 2] ** 2))
    return float(e)


def mechanical_energy(p: LoadParams, t: float, X, V) -> float:
    """E of MODEL.md section 12: kinetic energy + m g y of the rocket and every deployed segment, J."""
    k = X.shape[0] - 1
    pot = p.rocket_mass(t) * p.g * X[0, 1] + float(np.sum(p.seg_mass[:k] * p.g * X[1:, 1]))
    return kinetic_energy(p, t, X, V) + pot


class Ledger:
    """Running work of each term (J) by the trapezoidal rule over accepted (sub)steps.

    `restart(t, P)` sets the powers at the start of the next step (a new model after a deployment,
    the right-limit thrust at a breakpoint, a broken rope), `advance(t, P)` closes a step at t."""

    def __init__(self):
        self.work = np.zeros(len(ENERGY_TERMS))
        self.t = math.nan
        self.P = None
        self.e0 = math.nan

    def restart(self, t: float, P: np.ndarray):
        self.t, self.P = t, P

    def advance(self, t: float, P: np.ndarray):
        self.work += 0.5 * (self.P + P) * (t - self.t)
        self.t, self.P = t, P

    def add_segment(self, p: LoadParams, k: int, X_new, V_new):
        """A new segment (0-based index k) enters with its kinetic and potential energy (pick-up term)."""
        m = float(p.seg_mass[k])
        self.work[PICKUP] += 0.5 * m * (V_new[0] ** 2 + V_new[1] ** 2) + 0.5 * m * p.ls**2 / 12.0 * V_new[2] ** 2 \
            + m * p.g * X_new[1]

    def snapshot(self):
        return self.work.copy(), self.t, None if self.P is None else self.P.copy(), self.e0

    def restore(self, snap):
        work, self.t, self.P, self.e0 = snap
        self.work = work.copy()

    def summary(self, e_end: float, work: np.ndarray | None = None) -> dict:
        """The ledger outputs of MODEL.md section 12 (J, and the relative residual) with the
        mechanical energy e_end (J) and the terms `work` (J; default: the running ones)."""
        work = self.work if work is None else work
        out = {k: float(w) for k, w in zip(ENERGY_TERMS, work)}
        change = e_end - self.e0
        out["energy_mechanical_change_J"] = change
        out["energy_residual_rel"] = float(energy_residual(change, work))
        return out
