"""External loads of docs/MODEL.md sections 2-4 as vectorised numpy, on the redundant coordinates.

Every body is a planar rigid body with node coordinates (x, y, angle) of its centre of mass and
their rates. `node_loads` returns the generalized force (Fx N, Fy N, moment N m about the
centre of mass) on every node. Each node's load depends only on that node's own coordinates, so
the load Jacobian is block diagonal (3 x 3 per node), which `block_jacobian` exploits.
Node 0 is the rocket for kind "miclic"; for kind "pinned_chain" there is no rocket node.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

import miclic


def wrap_to_pi(a):
    """Angle wrapped to [-pi, pi), rad."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class LoadParams:
    """Constant load data from the scenario (SI units). Per-segment arrays have N_total entries."""

    kind: str
    g: float
    rho: float
    wind: float
    ls: float
    seg_mass: np.ndarray  # kg
    seg_lambda: np.ndarray  # kg/m
    seg_d: np.ndarray  # m
    cn: float
    ct: float
    ground: bool
    kg: float
    cg: float
    mu: float
    vf: float
    beta: float
    arrest: bool
    ka: float
    ca: float
    # rocket
    m0: float = 0.0
    m_prop: float = 0.0
    J0: float = 0.0
    Jb: float = 0.0
    x_cg: float = 0.0
    d_r: float = 0.0
    cd0: float = 0.0
    cd2: float = 0.0
    cla: float = 0.0
    cma: float = 0.0
    cmq: float = 0.0
    thrust: miclic.ThrustCurve | None = None
    c_eff: float = 1.0
    _table: tuple = field(default=(), repr=False)

    def __post_init__(self):
        if self.thrust is not None:
            times, forces = list(self.thrust.times_s), list(self.thrust.thrust_N)
            cum = [0.0]
            for k in range(len(times) - 1):
                cum.append(cum[-1] + 0.5 * (forces[k] + forces[k + 1]) * (times[k + 1] - times[k]))
            self._table = (times, forces, cum, self.thrust.total_impulse_Ns)

    def thrust_at(self, t: float) -> float:
        """F(t), N: same as ThrustCurve.thrust_at (right-continuous, zero outside), without numpy."""
        times, forces, _, _ = self._table
        if t < times[0] or t > times[-1]:
            return 0.0
        k = bisect.bisect_right(times, t) - 1
        if k >= len(times) - 1:
            return forces[-1]
        return forces[k] + (forces[k + 1] - forces[k]) * (t - times[k]) / (times[k + 1] - times[k])

    def impulse_at(self, t: float) -> float:
        """Impulse up to t, N s: same as ThrustCurve.impulse_at."""
        times, forces, cum, total = self._table
        if t <= times[0]:
            return 0.0
        if t >= times[-1]:
            return total
        k = bisect.bisect_right(times, t) - 1
        f_t = forces[k] + (forces[k + 1] - forces[k]) * (t - times[k]) / (times[k + 1] - times[k])
        return cum[k] + 0.5 * (forces[k] + f_t) * (t - times[k])

    @property
    def n_total(self) -> int:
        return len(self.seg_mass)

    @classmethod
    def from_scenario(cls, sc: miclic.Scenario) -> "LoadParams":
        lam, dia = sc.line.segment_properties()
        ls = sc.line.segment_length
        lam = np.asarray(lam, float)
        p = cls(kind=sc.kind, g=sc.environment.gravity, rho=sc.environment.density, wind=sc.environment.wind,
                ls=ls, seg_mass=lam * ls, seg_lambda=lam, seg_d=np.asarray(dia, float), cn=sc.line.cn, ct=sc.line.ct,
                ground=sc.ground.enabled, kg=sc.ground.stiffness, cg=sc.ground.damping, mu=sc.ground.friction,
                vf=sc.ground.friction_velocity, beta=sc.pullout.beta, arrest=sc.arrest.model == "rope",
                ka=sc.arrest.stiffness, ca=0.0)
        if sc.kind == "miclic":
            r, a = sc.rocket, sc.rocket_aero
            p.m0, p.m_prop, p.J0, p.Jb, p.x_cg, p.d_r = r.mass, r.propellant_mass, r.inertia, r.inertia_burnout, r.x_cg, r.diameter
            p.cd0, p.cd2, p.cla, p.cma, p.cmq = a.cd0, a.cd2, a.cla, a.cma, a.cmq
            p.thrust = sc.thrust
            p.c_eff = sc.effective_exhaust_velocity
            p.__post_init__()
        return p

    # -- rocket mass properties (docs/MODEL.md section 2) -------------------------------------------
    def burned_fraction(self, t: float) -> float:
        """s = m_burned / m_prop = impulse_at(t) / total impulse, 1."""
        return self.impulse_at(t) / self._table[3]

    def rocket_mass(self, t: float) -> float:
        """m(t) = m0 - impulse_at(t) / c_eff, kg."""
        return self.m0 - self.impulse_at(t) / self.c_eff

    def rocket_inertia(self, t: float) -> float:
        """J(t) = J0 + s (J_b - J0), kg m^2."""
        return self.J0 + self.burned_fraction(t) * (self.Jb - self.J0)


def rocket_aero(p: LoadParams, vel, theta: float, q: float):
    """Rocket aerodynamics: (force (2,) N, moment N m, angle of attack rad)."""
    va = np.array([vel[0] - p.wind, vel[1]])
    V = math.hypot(va[0], va[1])
    if V < 1e-6:
        return np.zeros(2), 0.0, 0.0
    gamma = math.atan2(va[1], va[0])
    alpha = wrap_to_pi(theta - gamma)
    Q = 0.5 * p.rho * V * V
    S = math.pi * p.d_r**2 / 4.0
    ev = va / V
    nv = np.array([-ev[1], ev[0]])
    force = -Q * S * (p.cd0 + p.cd2 * alpha**2) * ev + Q * S * p.cla * alpha * nv
    moment = Q * S * p.d_r * (p.cma * alpha + p.cmq * q * p.d_r / (2.0 * V))
    return force, moment, alpha


def base_point(p: LoadParams, X):
    """Rocket base position (2,) m from the rocket node coordinates (x, y, theta)."""
    return np.array([X[0] - p.x_cg * math.cos(X[2]), X[1] - p.x_cg * math.sin(X[2])])


def base_velocity(p: LoadParams, X, V):
    return np.array([V[0] + p.x_cg * math.sin(X[2]) * V[2], V[1] - p.x_cg * math.cos(X[2]) * V[2]])


def tail_load(p: LoadParams, n: int, r_tail, v_tail):
    """Force on the tail point, N (2,): pull-out while n < N_total, arrest link once n = N_total."""
    if n < p.n_total:
        lam = p.seg_lambda[n]
        return -p.beta * lam * math.hypot(v_tail[0], v_tail[1]) * np.asarray(v_tail)
    if p.arrest:
        return -p.ka * np.asarray(r_tail) - p.ca * np.asarray(v_tail)  # P is the origin
    return np.zeros(2)


def segment_loads(p: LoadParams, X, V, n: int, first: int = 0):
    """Generalized loads (k, 3) on k segment nodes X, V (k, 3), segments first..first+k-1 (0-based)."""
    k = X.shape[0]
    out = np.zeros((k, 3))
    if k == 0:
        return out
    sl = slice(first, first + k)
    m, d = p.seg_mass[sl], p.seg_d[sl]
    c, s = np.cos(X[:, 2]), np.sin(X[:, 2])
    out[:, 1] = -m * p.g
    if p.rho > 0.0:
        vcx, vcy = V[:, 0] - p.wind, V[:, 1]
        vt = vcx * c + vcy * s
        vtx, vty = vt * c, vt * s
        vnx, vny = vcx - vtx, vcy - vty
        vn = np.hypot(vnx, vny)
        kn = -0.5 * p.rho * p.cn * d * p.ls * vn
        kt = -0.5 * p.rho * p.ct * math.pi * d * p.ls * np.abs(vt)
        out[:, 0] += kn * vnx + kt * vtx
        out[:, 1] += kn * vny + kt * vty
    if p.ground:
        h = 0.5 * p.ls
        yo = X[:, 1] + h * s
        below = yo < 0.0
        if np.any(below):
            vox = V[:, 0] - h * s * V[:, 2]
            voy = V[:, 1] + h * c * V[:, 2]
            N = np.where(below, np.maximum(0.0, -p.kg * yo - p.cg * voy), 0.0)
            fx = -p.mu * N * np.tanh(vox / p.vf)
            out[:, 0] += fx
            out[:, 1] += N
            out[:, 2] += h * c * N - h * s * fx  # (l/2 e) x F
    return out


def node_loads(p: LoadParams, t: float, X, V, n: int, thrust_N: float):
    """Generalized loads on all nodes (rows of X, V: (x, y, angle) and rates).

    kind "miclic": row 0 is the rocket, rows 1..n the deployed segments; thrust_N is F(t).
    kind "pinned_chain": rows 0..n-1 are the segments, no tail load.
    """
    out = np.zeros_like(X)
    if p.kind == "pinned_chain":
        out[:] = segment_loads(p, X, V, n)
        return out
    out[1:] = segment_loads(p, X[1:], V[1:], n)
    xr, vr = X[0], V[0]
    th = xr[2]
    u = np.array([math.cos(th), math.sin(th)])
    fa, ma, _ = rocket_aero(p, vr, th, vr[2])
    m = p.rocket_mass(t)
    out[0, :2] = thrust_N * u + fa + np.array([0.0, -m * p.g])
    out[0, 2] = ma
    # tail load: on the rocket base (n = 0) or on the output point of segment n
    if n == 0:
        rb, vb = base_point(p, xr), base_velocity(p, xr, vr)
        f = tail_load(p, n, rb, vb)
        arm = rb - xr[:2]
        out[0, :2] += f
        out[0, 2] += arm[0] * f[1] - arm[1] * f[0]
    else:
        xs, vs = X[n], V[n]
        h = 0.5 * p.ls
        cs, ss = math.cos(xs[2]), math.sin(xs[2])
        ro = np.array([xs[0] + h * cs, xs[1] + h * ss])
        vo = np.array([vs[0] - h * ss * vs[2], vs[1] + h * cs * vs[2]])
        f = tail_load(p, n, ro, vo)
        out[n, :2] += f
        out[n, 2] += h * cs * f[1] - h * ss * f[0]
    return out


def block_jacobian(fun, X, V, eps: float = 1e-7):
    """Block-diagonal finite-difference Jacobians dF/dX and dF/dV, each (k, 3, 3), of fun(X, V) -> (k, 3).

    Valid because each node's load depends only on its own coordinates.
    """
    f0 = fun(X, V)
    k = X.shape[0]
    dX = np.zeros((k, 3, 3))
    dV = np.zeros((k, 3, 3))
    for j in range(3):
        hx = eps * np.maximum(1.0, np.abs(X[:, j]))
        Xp = X.copy()
        Xp[:, j] += hx
        dX[:, :, j] = (fun(Xp, V) - f0) / hx[:, None]
        hv = eps * np.maximum(1.0, np.abs(V[:, j]))
        Vp = V.copy()
        Vp[:, j] += hv
        dV[:, :, j] = (fun(X, Vp) - f0) / hv[:, None]
    return dX, dV
