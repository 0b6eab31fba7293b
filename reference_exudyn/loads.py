"""External loads of docs/MODEL.md sections 2-4 (version 3) as vectorised numpy, on the redundant coordinates.

Every body is a planar rigid body with node coordinates (x, y, angle) of its centre of mass and
their rates. `node_loads` returns the generalized force (Fx N, Fy N, moment N m about the
centre of mass) on every node. Each node's load depends only on that node's own coordinates, so
the load Jacobian is block diagonal (3 x 3 per node), which `block_jacobian` exploits.
Node 0 is the rocket for kind "miclic"; for kind "pinned_chain" there is no rocket node.
The arresting rope's history (s_max, broken) is a `RopeState` that the driver updates between
steps; inside a step the loads read it and never change it.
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
    t0_pull: float  # N, static pull-out force T_0
    arrest: bool
    ka: float  # N/m, loading stiffness
    ea: float  # 1, energy return e_a
    slack: float  # m, L_slack
    break_load: float  # N, 0: never breaks
    # rocket
    m0: float = 0.0
    m_prop: float = 0.0
    J0: float = 0.0
    Jb: float = 0.0
    x_cg: float = 0.0
    L_R: float = 0.0  # m, base-to-nose length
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

    def thrust_right(self, t: float) -> float:
        """Right limit of F at t, N: thrust_at(t) (right-continuous at jumps) except at the table's
        last time, where the curve ends (F(burnout) is the table value, its right limit zero)."""
        return 0.0 if t >= self._table[0][-1] else self.thrust_at(t)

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
                vf=sc.ground.friction_velocity, beta=sc.pullout.beta, t0_pull=sc.pullout.static_force,
                arrest=sc.arrest.model == "rope", ka=sc.arrest.stiffness, ea=sc.arrest.energy_return,
                slack=sc.arrest.slack_length, break_load=sc.arrest.break_load)
        if sc.kind == "miclic":
            r, a = sc.rocket, sc.rocket_aero
            p.m0, p.m_prop, p.J0, p.Jb, p.x_cg, p.d_r = r.mass, r.propellant_mass, r.inertia, r.inertia_burnout, r.x_cg, r.diameter
            p.L_R = r.length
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

    def mass_rates(self, thrust_N: float):
        """(mdot kg/s, Jdot kg m^2/s) at thrust F: mdot = -F / c_eff, Jdot = (F / I_total) (J_b - J0)."""
        return -thrust_N / self.c_eff, thrust_N / self._table[3] * (self.Jb - self.J0)


@dataclass
class RopeState:
    """History of the arresting rope (MODEL.md section 4): largest stretch s_max (m) and whether it broke.

    Changed only between accepted (sub)steps by `update`; the loads inside a step read it."""

    s_max: float = 0.0
    broken: bool = False
    break_time: float = math.nan  # s

    def update(self, p: "LoadParams", d: float, t: float) -> float:
        """After an accepted (sub)step ending at time t with tail distance d (m): returns the
        tension T (N) there, then s_max = max(s_max, s) and the break check T > break_load."""
        if self.broken:
            return 0.0
        s = d - p.slack
        T = rope_tension(p, s, self.s_max)
        self.s_max = max(self.s_max, s)
        if p.break_load > 0.0 and T > p.break_load:
            self.broken, self.break_time = True, t
        return T


def rope_tension(p: LoadParams, s: float, s_max: float) -> float:
    """Tension-only hysteretic rope, N, at stretch s (m) with the largest stretch so far s_max (m):
    0 on the slack part, the unloading line of stiffness k_a / e_a below s_max, k_a s beyond."""
    if s <= s_max * (1.0 - p.ea):
        return 0.0
    if s < s_max:
        return p.ka * s_max - p.ka / p.ea * (s_max - s)
    return p.ka * s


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


def rocket_points(p: LoadParams, X, V):
    """Ground-contact points of the rocket, base B and nose N = B + L_R u: (offsets along u from the
    centre of mass (2,) m, positions (2, 2) m, velocities (2, 2) m/s), base first."""
    c, s = math.cos(X[2]), math.sin(X[2])
    a = np.array([-p.x_cg, p.L_R - p.x_cg])
    pos = np.column_stack([X[0] + a * c, X[1] + a * s])
    vel = np.column_stack([V[0] - a * s * V[2], V[1] + a * c * V[2]])
    return a, pos, vel


def ground_law(p: LoadParams, y, vx, vy):
    """Section-3 penalty ground law at points (arrays): (friction force x N, normal force y N),
    zero where y >= 0."""
    N = np.where(y < 0.0, np.maximum(0.0, -p.kg * y - p.cg * vy), 0.0)
    return -p.mu * N * np.tanh(vx / p.vf), N


def rocket_ground(p: LoadParams, X, V):
    """Ground forces at the rocket's base and nose, (2, 2) N (rows B, N), and their moment about
    the centre of mass, N m; zeros when neither is below the ground or the ground is off."""
    if not p.ground:
        return np.zeros((2, 2)), 0.0
    a, pos, vel = rocket_points(p, X, V)
    if pos[0, 1] >= 0.0 and pos[1, 1] >= 0.0:
        return np.zeros((2, 2)), 0.0
    fx, fy = ground_law(p, pos[:, 1], vel[:, 0], vel[:, 1])
    c, s = math.cos(X[2]), math.sin(X[2])
    moment = float(np.sum(a * (c * fy - s * fx)))  # (a u) x G
    return np.column_stack([fx, fy]), moment


def pull_force(p: LoadParams, n: int, v_tail):
    """Pull-out force on the tail, N (2,): -(T_0 tanh(|v|/v_f)/|v| + beta lambda_next |v|) v (n < N_total).
    T_0 tanh(|v|/v_f)/|v| -> T_0/v_f as |v| -> 0, so the force is finite and zero at v = 0."""
    v = np.asarray(v_tail)
    speed = math.hypot(v[0], v[1])
    f = -p.beta * p.seg_lambda[n] * speed * v
    if p.t0_pull > 0.0:
        x = speed / p.vf
        f = f - p.t0_pull / p.vf * (math.tanh(x) / x if x > 1e-8 else 1.0) * v
    return f


def arrest_force(p: LoadParams, rope: RopeState, r_tail):
    """Arresting-rope force on the tail, N (2,): -T (r_tail - P) / d (P is the origin); never pushes."""
    if not p.arrest or rope.broken:
        return np.zeros(2)
    r = np.asarray(r_tail)
    d = math.hypot(r[0], r[1])
    T = rope_tension(p, d - p.slack, rope.s_max)
    if T == 0.0:
        return np.zeros(2)
    return -T / d * r


def tail_load(p: LoadParams, n: int, r_tail, v_tail, rope: RopeState):
    """Force on the tail point, N (2,): pull-out while n < N_total, the arresting rope once n = N_total."""
    if n < p.n_total:
        return pull_force(p, n, v_tail)
    return arrest_force(p, rope, r_tail)


def segment_aero(p: LoadParams, X, V, d):
    """Cross-flow aerodynamic force at the centroids, N: (fx, fy) arrays; d: segment diameters, m."""
    c, s = np.cos(X[:, 2]), np.sin(X[:, 2])
    vcx, vcy = V[:, 0] - p.wind, V[:, 1]
    vt = vcx * c + vcy * s
    vtx, vty = vt * c, vt * s
    vnx, vny = vcx - vtx, vcy - vty
    vn = np.hypot(vnx, vny)
    kn = -0.5 * p.rho * p.cn * d * p.ls * vn
    kt = -0.5 * p.rho * p.ct * math.pi * d * p.ls * np.abs(vt)
    return kn * vnx + kt * vtx, kn * vny + kt * vty


def segment_ground(p: LoadParams, X, V):
    """Ground force at the segments' output points, N: (fx, fy) arrays, or None when no point is below."""
    h = 0.5 * p.ls
    s = np.sin(X[:, 2])
    yo = X[:, 1] + h * s
    if not np.any(yo < 0.0):
        return None
    c = np.cos(X[:, 2])
    return ground_law(p, yo, V[:, 0] - h * s * V[:, 2], V[:, 1] + h * c * V[:, 2])


def segment_loads(p: LoadParams, X, V, n: int, first: int = 0):
    """Generalized loads (k, 3) on k segment nodes X, V (k, 3), segments first..first+k-1 (0-based)."""
    k = X.shape[0]
    out = np.zeros((k, 3))
    if k == 0:
        return out
    sl = slice(first, first + k)
    m, d = p.seg_mass[sl], p.seg_d[sl]
    out[:, 1] = -m * p.g
    if p.rho > 0.0:
        fx, fy = segment_aero(p, X, V, d)
        out[:, 0] += fx
        out[:, 1] += fy
    if p.ground:
        fg = segment_ground(p, X, V)
        if fg is not None:
            fx, N = fg
            h = 0.5 * p.ls
            out[:, 0] += fx
            out[:, 1] += N
            out[:, 2] += h * np.cos(X[:, 2]) * N - h * np.sin(X[:, 2]) * fx  # (l/2 e) x F
    return out


def segment_output(p: LoadParams, x, v):
    """Output point of a segment from its node coordinates x and rates v: (position (2,) m, velocity (2,) m/s)."""
    h = 0.5 * p.ls
    c, s = math.cos(x[2]), math.sin(x[2])
    return np.array([x[0] + h * c, x[1] + h * s]), np.array([v[0] - h * s * v[2], v[1] + h * c * v[2]])


def node_loads(p: LoadParams, t: float, X, V, n: int, thrust_N: float, rope: RopeState | None = None):
    """Generalized loads on all nodes (rows of X, V: (x, y, angle) and rates).

    kind "miclic": row 0 is the rocket, rows 1..n the deployed segments; thrust_N is F(t); rope:
    the arresting rope's history (read only).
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
    G, mg = rocket_ground(p, xr, vr)
    if mg != 0.0 or G.any():
        out[0, :2] += G.sum(axis=0)
        out[0, 2] += mg
    # tail load: on the rocket base (n = 0) or on the output point of segment n
    rope = rope if rope is not None else RopeState()
    if n == 0:
        rb, vb = base_point(p, xr), base_velocity(p, xr, vr)
        f = tail_load(p, n, rb, vb, rope)
        arm = rb - xr[:2]
        out[0, :2] += f
        out[0, 2] += arm[0] * f[1] - arm[1] * f[0]
    else:
        xs, vs = X[n], V[n]
        h = 0.5 * p.ls
        cs, ss = math.cos(xs[2]), math.sin(xs[2])
        ro, vo = segment_output(p, xs, vs)
        f = tail_load(p, n, ro, vo, rope)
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
