"""reference_exudyn, model version 5 (docs/MODEL.md sections 3, 4, 5, 12, 13): the paying-out piece
(`line.payout = "continuous"`), the ground per metre of line, and the located rope events.

The piece's formulas (reference_exudyn/piece.py) are checked against the piece's own balance laws by
numerical differentiation (momentum, angular momentum about P and energy of its velocity field, the
field integrated by quadrature here, not by the formulas under test); the flights check that the tail
feels the steady exit tension at constant speed, that a coasting straight line keeps its kinetic energy
(the piece's mass enters as a mass), that a conversion is seamless, and that the ledger closes. Every
tolerance is the measured agreement with a stated margin; each test was shown by hand to fail on a
deliberate error in the code it checks (the errors are named in each docstring).
"""

import math

import numpy as np
import pytest

import miclic
import reference_exudyn as rx
from reference_exudyn import driver as rdriver
from reference_exudyn import model as rmodel
from reference_exudyn.ledger import mechanical_energy
from reference_exudyn.loads import (LoadParams, PieceState, RopeState, ep_axis, ep_omega, node_loads, piece_row_load,
                                    rocket_ground, segment_aero, segment_ground, RocketKinematics)
from reference_exudyn.model import body_state
from reference_exudyn.piece import exit_tension, piece_terms

SHORT = {"line.sections[0].length": 10.0, "line.sections[1].length": 5.0, "outputs.phi_segments": [1, 15]}


def baseline(**over):
    return miclic.load_scenario("baseline", {**SHORT, **over})


# -- the piece's formulas ------------------------------------------------------------------------------------
LAM, DIA = 7.0, 0.06
CONST = dict(g=9.81, rho=1.225, cn=1.2, ct=0.02, T0=40.0, vf=0.1, beta=0.5)


def wind(y):
    return np.array([3.0, 0.0, -2.0]) * (1.0 + 0.1 * y)


def trajectory(t):
    """A smooth tail path in space, away from P: position, velocity, acceleration (3,) each."""
    r = np.array([1.5 + 2.0 * t + 0.3 * t**2, 0.8 + 1.2 * t - 0.5 * t**2, 0.3 * math.sin(2.0 * t)])
    v = np.array([2.0 + 0.6 * t, 1.2 - t, 0.6 * math.cos(2.0 * t)])
    a = np.array([0.6, -1.0, -1.2 * math.sin(2.0 * t)])
    return r, v, a


def field_integrals(r, v, lam):
    """Momentum, angular momentum about P and kinetic energy of the piece's velocity field
    ddot e + (s/d) v_perp over s in [0, d], by 8-point Gauss quadrature (exact for these polynomials)."""
    d = float(np.linalg.norm(r))
    e = r / d
    ddot = float(e @ v)
    vp = v - ddot * e
    xg, wg = np.polynomial.legendre.leggauss(8)
    s = 0.5 * d * (xg + 1.0)
    w = 0.5 * d * wg
    vel = ddot * e[None, :] + (s / d)[:, None] * vp[None, :]
    mom = lam * np.sum(w[:, None] * vel, axis=0)
    ang = lam * np.sum(w[:, None] * np.cross(s[:, None] * e[None, :], vel), axis=0)
    ke = 0.5 * lam * float(np.sum(w * np.einsum("ij,ij->i", vel, vel)))
    pe = lam * CONST["g"] * float(np.sum(w * (s / d) * r[1]))
    return mom, ang, ke, pe


def test_piece_force_is_its_momentum_and_angular_momentum_balance():
    """f_T = M_p a_T + b_p against the balance laws of the piece's material, numerically differentiated:
    along e, d/dt(momentum) . e = f_T . e + G . e - T_P + lambda ddot^2 (the exit pulls with T_P, material
    enters at P with the speed ddot); across e, d/dt(angular momentum about P) = d e x f_T + (d/2) e x G
    (the exit's reaction has no arm), G = lambda d g_vec + F_aero the piece's external load at its centroid.
    Measured agreement 3e-9 relative (the central differences); bound 1e-6. Fails on: 1/3 -> 1/2 in M_p or
    in b_p's (lambda/3) ddot v_perp, |v_perp|^2/2 -> |v_perp|^2, the 1/2 of the external load across e."""
    h = 1e-4
    for t in (0.0, 0.37, 1.1):
        r, v, a = trajectory(t)
        pc = piece_terms(r, v, np.array([1.0, 0.0, 0.0]), LAM, DIA, wind=wind, **CONST)
        f_T = pc.M @ a + pc.b

        def mom(tt):
            return field_integrals(*trajectory(tt)[:2], LAM)

        (m1, L1, _, _), (m0, L0, _, _) = mom(t + h), mom(t - h)
        (m2, L2, _, _), (m3, L3, _, _) = mom(t + 2 * h), mom(t - 2 * h)
        pdot = (8 * (m1 - m0) - (m2 - m3)) / (12 * h)
        Ldot = (8 * (L1 - L0) - (L2 - L3)) / (12 * h)
        d, e = pc.d, pc.e
        G = LAM * d * np.array([0.0, -CONST["g"], 0.0]) + pc.F_aero
        T_P = CONST["T0"] * math.tanh(pc.ddot / CONST["vf"]) + CONST["beta"] * LAM * abs(pc.ddot) * pc.ddot
        axial = float(pdot @ e) - float(G @ e) + T_P - LAM * pc.ddot**2
        across = -np.cross(e, Ldot) / d - 0.5 * (G - (G @ e) * e)
        ref = axial * e + across
        assert np.linalg.norm(f_T - ref) < 1e-6 * np.linalg.norm(ref), t
        # and the angular momentum balance itself (the part along e is zero on both sides)
        assert np.linalg.norm(Ldot - d * np.cross(e, f_T) - 0.5 * d * np.cross(e, G)) < 1e-6 * np.linalg.norm(Ldot)
        # M_p: symmetric, lambda d along e, lambda d / 3 across
        assert np.allclose(pc.M, pc.M.T, rtol=0, atol=1e-14)
        assert e @ pc.M @ e == pytest.approx(LAM * d, rel=1e-14)
        n = np.cross(e, [0.0, 0.0, 1.0])
        n /= np.linalg.norm(n)
        assert n @ pc.M @ n == pytest.approx(LAM * d / 3.0, rel=1e-14)


def test_piece_energy_rate_is_the_tail_power_plus_aero_and_pickup():
    """d/dt (kinetic + potential energy of the piece) = f_T . v_T + F_aero . v_c + lambda ddot^3/2 - T_P ddot
    (MODEL.md 12), the energies of piece_terms against the quadrature of the field, the rate numerically.
    Measured 2e-10 relative; bound 1e-7. Fails on: the 1/3 of the kinetic energy -> 1/2, the potential
    energy with y_T instead of y_T / 2, the pick-up power without its lambda ddot^3 / 2."""
    h = 1e-4
    for t in (0.0, 0.37, 1.1):
        r, v, a = trajectory(t)
        pc = piece_terms(r, v, np.array([1.0, 0.0, 0.0]), LAM, DIA, wind=wind, **CONST)
        _, _, ke, pe = field_integrals(r, v, LAM)
        assert pc.kinetic == pytest.approx(ke, rel=1e-12)
        assert pc.potential == pytest.approx(pe, rel=1e-12)

        def energy(tt):
            rr, vv, _ = trajectory(tt)
            q = piece_terms(rr, vv, np.array([1.0, 0.0, 0.0]), LAM, DIA, wind=wind, **CONST)
            return q.kinetic + q.potential

        edot = (8 * (energy(t + h) - energy(t - h)) - (energy(t + 2 * h) - energy(t - 2 * h))) / (12 * h)
        power = float((pc.M @ a + pc.b) @ v) + pc.power_aero + pc.power_pickup
        assert edot == pytest.approx(power, rel=1e-7, abs=1e-7 * abs(float(pc.b @ v)))


def test_piece_aerodynamics_is_one_rod_at_its_centroid():
    """F_aero,p is section 3's cross-flow load on one rod of length d at the centroid (velocity
    ddot e + v_perp / 2, the wind at y_T / 2): the segment formula of loads.py with l_s = d, to rounding.
    Fails on: the centroid velocity v_T instead of ddot e + v_perp/2, the wind at y_T."""
    sc = baseline(**{"environment.crosswind": 4.0, "environment.wind_profile_exponent": 0.2})
    p = LoadParams.from_scenario(sc)
    r, v, _ = trajectory(0.37)
    pc = piece_terms(r, v, np.array([1.0, 0.0, 0.0]), LAM, DIA, g=p.g, rho=p.rho, cn=p.cn, ct=p.ct, T0=0.0,
                     vf=p.vf, beta=p.beta, wind=p.wind_at)
    p.ls = pc.d
    ref = segment_aero(p, 0.5 * r[None, :], (pc.ddot * pc.e + 0.5 * pc.v_perp)[None, :], -pc.e[None, :],
                       np.array([DIA]))[0]
    assert np.linalg.norm(pc.F_aero - ref) < 1e-12 * np.linalg.norm(ref)


def test_steady_payout_at_a_tail_point_load():
    """MODEL.md 13: a tail moving away from P at constant velocity v along e (omega = 0) feels exactly
    -(T_0 tanh(|v|/v_f) + beta lambda |v|^2) e from the piece, on the segment's node (the load function the
    solver calls, with its moment about the centroid) and on the rocket (n = 0); for d -> 0 the kept e.
    Fails on: b_p's T_P along -e, T_0 tanh without the sign of ddot."""
    sc = baseline(**{"pullout.static_force": 30.0, "environment.gravity": 0.0, "environment.air_density": 0.0})
    p = LoadParams.from_scenario(sc)
    e = np.array([math.cos(0.6), math.sin(0.6), 0.2])
    e /= np.linalg.norm(e)
    for speed in (3.0, -2.0, 17.0):
        T = 30.0 * math.tanh(speed / p.vf) + p.beta * 7.0 * abs(speed) * speed
        # segment 3 lying along -e (its output, the tail, 0.7 m from P along e), moving with the tail
        x, v = body_state((0.7 + 0.5) * e, -e, speed * e, np.zeros(3))
        g = piece_row_load(p, x, v, 3, PieceState(e))
        assert np.linalg.norm(g[:3] + T * e) < 1e-12 * abs(T)
        assert np.linalg.norm(g[3:]) < 1e-12 * abs(T)  # along the axis through the output point: no moment
        # the rocket with its base at P (n = 0): the kept direction
        x, v = body_state(0.8 * e, e, speed * e, np.zeros(3))
        g = piece_row_load(p, x, v, 0, PieceState(e))
        assert np.linalg.norm(g[:3] + T * e) < 1e-12 * abs(T)
    assert exit_tension(0.0, 7.0, 30.0, 0.1, 0.5) == 0.0


# -- flights ---------------------------------------------------------------------------------------------------
def steady_setup(payout, v0=5.0, T0=50.0, beta=0.5, **over):
    """No gravity, air or ground; a thrust equal to the exit tension at the launch speed: the rocket and the
    deployed line move at v0 along u0 for ever (every segment leaves with omega = 0), 10 m + 5 m of line, 1 s."""
    F = T0 * math.tanh(v0 / 0.1) + beta * 7.0 * v0**2
    return baseline(**{"line.payout": payout, "thrust.table": [[0.0, F], [5.0, F]], "environment.gravity": 0.0,
                       "environment.air_density": 0.0, "ground.enabled": False, "pullout.beta": beta,
                       "pullout.static_force": T0, "launch.speed": v0, "integration.t_max": 1.0,
                       "outputs.history_every": 1, "launch.azimuth_deg": 20.0, **over})


@pytest.mark.parametrize("payout", ["continuous", "discrete"])
def test_steady_payout_in_flight(payout):
    """The driven steady pay-out: the tension at the rocket base is the exit tension T_0 tanh(v/v_f) +
    beta lambda v^2 (137.5 N) before and after each of the 4 conversions (every one at a grid point: the
    located event at a step's start or end), the rocket keeps v0, the deployed
    segments lie on the launch line. Measured (dt 1e-3 s): tension within 1.7e-4 N (the joint multipliers'
    Newton noise), speed 9e-11 m/s, positions off the line 6e-13 m. Bounds 2e-3 N, 1e-9 m/s, 1e-9 m.
    Fails on (continuous): T_P with beta lambda ddot^2 / 2, the new segment's centroid velocity from an
    omega about the wrong axis."""
    sc = steady_setup(payout)
    res = rx.simulate(sc, dt=1e-3)
    s, h = res.summary, res.history
    assert s["status"] == "t_max" and s["segments_deployed"] in (4, 5)  # the fifth at t_max, to rounding
    T = 50.0 * math.tanh(50.0) + 0.5 * 7.0 * 25.0
    assert np.max(np.abs(h.tension_N - T)) < 2e-3
    speed = np.sqrt(h.vx**2 + h.vy**2 + h.vz**2)
    assert np.max(np.abs(speed - 5.0)) < 1e-9
    u0 = rmodel.launch_axis(sc)
    X = res.final_X
    off = X[:, :3] - (X[:, :3] @ u0)[:, None] * u0[None, :]
    assert np.max(np.abs(off)) < 1e-9
    assert np.max(np.abs(ep_omega(X[:, 3:7], res.final_V[:, 3:7]))) < 1e-9


def test_coasting_straight_line_keeps_its_kinetic_energy():
    """No thrust, gravity, air or ground, beta = 1/2, T_0 = 0: the rocket drags the straight line out along u0,
    and the piece's axial balance gives M du/dt = -lambda u^2 / 2 with M the rocket + deployed + piece mass,
    so M u^2 is constant (the exit's work cancels the entering material's energy): through 8 conversions,
    the 7 kg/m -> 0.5 kg/m junction included, and the tension is m_R lambda u^2 / (2 M). Measured (dt 1e-3 s):
    M u^2 within 7.8e-7 relative (second order: 2.0e-7 at dt 5e-4 s), tension 1e-6 relative. Bounds 3e-6 and
    1e-4. Fails on: the piece's mass
    left out of the mass matrix (its load lagged by one step instead) and M_p's axial part lambda d / 3."""
    sc = baseline(**{"thrust.table": [[0.0, 1e-3], [0.01, 1e-3]], "environment.gravity": 0.0,
                     "environment.air_density": 0.0, "ground.enabled": False, "launch.speed": 20.0,
                     "line.sections[0].length": 3.0, "line.sections[1].length": 8.0,
                     "outputs.phi_segments": [1], "integration.t_max": 0.5, "outputs.history_every": 1})
    res = rx.simulate(sc, dt=1e-3)
    h = res.history
    h = h[h.t >= 0.02]
    mb = sc.rocket.mass - sc.rocket.propellant_mass
    lam = np.where(h.segments_deployed < 3, 7.0, 0.5)
    u = np.sqrt(h.vx**2 + h.vy**2 + h.vz**2)
    d = np.sqrt(h.tail_x**2 + h.tail_y**2 + h.tail_z**2)
    deployed = np.array([7.0 * min(n, 3) + 0.5 * max(n - 3, 0) for n in h.segments_deployed])
    M = mb + deployed + lam * d
    assert res.summary["segments_deployed"] == 8
    mu2 = M * u**2
    assert np.ptp(mu2) < 3e-6 * mu2.iloc[0]
    assert np.max(np.abs(h.tension_N / (mb * lam * u**2 / (2 * M)) - 1.0)) < 1e-4


@pytest.fixture(scope="module")
def short_continuous():
    """baseline, 10 m + 5 m, continuous pay-out, dt 1e-3 s, to 0.3 s (6 segments out, a piece at the end) and to
    0.6 s (the rope loading), with every conversion's state before and after recorded."""
    out = {}
    for t_max in (0.3, 0.6):
        conv = []
        orig = rmodel.ExudynModel.add_segment

        def spy(self, X_new, V_new, _orig=orig, _conv=conv):
            X, V, _ = self.coords()
            _conv.append((X.copy(), V.copy(), np.asarray(X_new, float).copy(), np.asarray(V_new, float).copy(),
                          self.chunk_start, self.n))
            return _orig(self, X_new, V_new)

        rmodel.ExudynModel.add_segment = spy
        try:
            res = rx.simulate(baseline(**{"integration.t_max": t_max}), dt=1e-3)
        finally:
            rmodel.ExudynModel.add_segment = orig
        out[t_max] = (res, conv)
    return out


def test_conversion_is_seamless(short_continuous):
    """Across every conversion (MODEL.md 4, 13): the new segment's input is the old tail, its output at P, its
    velocity field the piece's (input v_T, output ddot e), and E (rocket + segments + piece) is continuous.
    Measured: output within 2e-12 m of P, velocities 1e-13 m/s, E 2e-9 J of 1e5 J. Bounds 1e-9 m, 1e-9 m/s,
    1e-6 J. Fails on: the new segment started with omega = 0 (version 4's rule: E jumps by up to 0.3 J), the
    piece's kinetic energy with |v_perp|^2/2 instead of /3."""
    res, conv = short_continuous[0.6]
    sc = baseline(**{"integration.t_max": 0.6})
    p = LoadParams.from_scenario(sc)
    assert len(conv) == 15
    jumps = []
    for X, V, Xn, Vn, t0, n in conv:
        piece = PieceState(np.array([1.0, 0.0, 0.0]))
        e_new = ep_axis(Xn[3:7])
        w_new = ep_omega(Xn[3:7], Vn[3:7])
        inp, out = Xn[:3] - 0.5 * p.ls * e_new, Xn[:3] + 0.5 * p.ls * e_new
        v_in, v_out = Vn[:3] + np.cross(w_new, -0.5 * p.ls * e_new), Vn[:3] + np.cross(w_new, 0.5 * p.ls * e_new)
        from reference_exudyn.ledger import tail_state
        r_t, v_t = tail_state(p, X, V, n)
        assert np.linalg.norm(inp - r_t) < 1e-9 and np.linalg.norm(out) < 1e-9
        e = r_t / np.linalg.norm(r_t)
        assert np.linalg.norm(v_in - v_t) < 1e-9 and np.linalg.norm(v_out - (e @ v_t) * e) < 1e-9
        # E before (n segments and the piece of length l_s) and after (n + 1 segments, a piece of length 0);
        # the rocket's mass at the time of the conversion does not matter for the difference
        E0 = mechanical_energy(p, t0, X, V, piece)
        E1 = mechanical_energy(p, t0, np.vstack([X, Xn]), np.vstack([V, Vn]), PieceState(e))
        jumps.append(abs(E1 - E0))
    assert max(jumps) < 1e-6


def test_ledger_closes_with_the_piece(short_continuous):
    """MODEL.md 12 with the piece: the residual at 0.3 s (a piece out at the end) and 0.6 s (the rope
    loading) at dt 1e-3 s. Measured 1.34e-6 and 1.8e-7 (generalized-alpha and the trapezoidal rule: second
    order, 3.3e-7 at 0.3 s and dt 5e-4 s); bounds 3e-6 and 1e-6. The pick-up term is 0 (beta = 1/2, T_0 = 0, the line paying out) to rounding.
    Fails on: the pick-up power lambda ddot^3 / 3 - T_P ddot, the piece's aero power left out, the piece's
    potential energy with y_T."""
    for t_max, bound in ((0.3, 3e-6), (0.6, 1e-6)):
        s = short_continuous[t_max][0].summary
        assert s["status"] == "t_max"
        assert s["energy_residual_rel"] < bound, t_max
        assert abs(s["energy_pickup_J"]) < 1e-6
        assert s["energy_aero_line_J"] < 0.0
    assert short_continuous[0.3][0].summary["segments_deployed"] == 6


# -- the ground per metre of line ---------------------------------------------------------------------------
@pytest.mark.parametrize("ls", [1.0, 0.5, 0.25])
def test_ground_is_per_metre_of_line(ls):
    """MODEL.md 3 (version 5): a segment lying flat at the depth lambda g / k_g is carried by its output point's
    normal force k_g l_s (lambda g / k_g) = its weight, at every l_s; the rocket's base keeps k_g per point.
    Fails on: k_g per point at the segment points (at l_s = 0.5, 0.25)."""
    sc = baseline(**{"line.segment_length": ls, "line.sections[0].length": 2.0, "line.sections[1].length": 1.0,
                     "outputs.phi_segments": [1]})
    p = LoadParams.from_scenario(sc)
    depth = 7.0 * p.g / p.kg
    e = np.array([[1.0, 0.0, 0.0]])
    F, _ = segment_ground(p, np.array([[0.5 * ls, -depth, 0.0]]), np.zeros((1, 3)), e, np.zeros((1, 3)))
    assert F[0, 1] == pytest.approx(7.0 * ls * p.g, rel=1e-12)
    x, v = body_state(np.array([0.0, -0.01 + 0.8 * 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), np.zeros(3), np.zeros(3))
    G, _ = rocket_ground(p, RocketKinematics.of(x, v))
    assert G[0, 1] == pytest.approx(p.kg * 0.01, rel=1e-12)


# -- located rope events --------------------------------------------------------------------------------------
NO_THRUST = [[0.0, 1e-3], [0.01, 1e-3]]


def rope_setup(**over):
    """The v3 tests' one mass on the rope (no gravity, air, ground or pull-out; 1 m + 1 m of line along the
    launch line), continuous pay-out: version 5's located rope events go with it (the discrete pay-out keeps
    version 4's rope, checked at step ends, as the TMM kernel does)."""
    return miclic.load_scenario("paper_2019", {"outputs.phi_segments": [1], "thrust.table": NO_THRUST,
                                               "line.payout": "continuous",
                                               "environment.gravity": 0.0, "environment.air_density": 0.0,
                                               "ground.enabled": False, "pullout.beta": 0.0,
                                               "line.sections[0].length": 1.0, "line.sections[1].length": 1.0,
                                               "outputs.history_every": 1, **over})


def test_rope_break_is_located():
    """The break load (1 kN) is an event located inside the step (MODEL.md 5, version 5): the rope breaks at the
    analytic time of T = k_a (v0/omega) sin(omega tau) = 1 kN, not at the end of the step past it (version 4:
    0.81 dt late), and the energy the rope took is T_b^2 / (2 k_a) with T_b the break load. Measured: 1.4e-7 s
    (generalized-alpha's phase error; dt 5e-4 s), energy 1e-6 relative. Bounds 2e-6 s (dt / 250), 2e-5.
    Fails on: the break found at the step's end (the break candidate removed from _rope_crossing)."""
    sc = rope_setup(**{"integration.t_max": 0.45, "arrest.break_load": 1000.0})
    res = rx.simulate(sc)
    s = res.summary
    M = sc.rocket.mass - sc.rocket.propellant_mass + sc.line.total_mass
    k = sc.arrest.stiffness
    v0 = s["vy_at_full_deployment_mps"] / math.sin(math.radians(35.0))
    w = math.sqrt(k / M)
    t_break = s["full_deployment_time_s"] + math.asin(1000.0 * w / (k * v0)) / w
    assert s["arrest_broken"] is True
    assert abs(s["arrest_break_time_s"] - t_break) < 2e-6
    assert res.stats["rope_events"] >= 1
    h = res.history
    speed = np.sqrt(h.vx**2 + h.vy**2 + h.vz**2).iloc[-1]
    assert 0.5 * M * (v0**2 - speed**2) == pytest.approx(1000.0**2 / (2 * k), rel=2e-5)


def test_rope_peak_and_slack_are_located():
    """One loading cycle (MODEL.md 4, 5): the largest stretch is located (ds/dt = 0) and s_max set there, the
    return to slack at s_max (1 - e_a) is located, so the mass leaves with e_a of its kinetic energy and the
    arrest work is (1 - e_a) of it, both second order in dt. Measured at dt 1e-3 s: e1/e0 - e_a 2e-6, work 4e-6,
    s_max 1e-7 relative to v0 sqrt(M/k_a). Bounds 2e-5, 4e-5, 1e-6. Fails on: the slack crossing not located
    (version 4's end-of-step rule: e1/e0 off by 5e-4 at dt 1e-3 s)."""
    sc = rope_setup(**{"integration.t_max": 0.75})
    res = rx.simulate(sc, dt=1e-3)
    s = res.summary
    M = sc.rocket.mass - sc.rocket.propellant_mass + sc.line.total_mass
    k, ea = sc.arrest.stiffness, sc.arrest.energy_return
    v0 = s["vy_at_full_deployment_mps"] / math.sin(math.radians(35.0))
    e0 = 0.5 * M * v0**2
    masses = np.array([sc.rocket.mass - sc.rocket.propellant_mass, 7.0, 0.5])
    e1 = 0.5 * float(np.sum(masses * np.sum(res.final_V[:, :3] ** 2, axis=1)))
    assert res.stats["rope_events"] >= 2
    assert e1 / e0 == pytest.approx(ea, abs=2e-5)
    assert -s["energy_arrest_J"] == pytest.approx((1.0 - ea) * e0, rel=4e-5)
    assert s["peak_arrest_force_N"] == pytest.approx(v0 * math.sqrt(M * k), rel=1e-6)


# -- the whole flight (slow) ------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("payout", ["continuous", "discrete"])
def test_baseline_case_1_to_impact(payout):
    """`baseline` case 1 to impact at dt 1e-3 s, both pay-outs: the ledger closes (see docs/MODEL_NOTES.md,
    "Exudyn: the paying-out piece", for the measured numbers)."""
    sc = miclic.load_scenario("baseline", {"thrust.case": 1, "line.payout": payout})
    res = rx.simulate(sc, dt=1e-3, history=False)
    s = res.summary
    assert s["status"] == "ok" and s["segments_deployed"] == 150
    assert s["energy_residual_rel"] < 1e-4
    if payout == "continuous":
        assert abs(s["energy_pickup_J"]) < 1.0


_REEVENT_PROBE = """
import sys
import reference_exudyn as rx
from reference_exudyn import driver as rdriver
from sweeps.crosscheck import cases as cc
seen = []
orig = rdriver.Driver._rope_event
def spy(self, t_end, name, fn):
    t_e = orig(self, t_end, name, fn)
    seen.append((name, t_e))
    if len(seen) > 500:
        sys.exit("rope events: " + repr(seen[-3:]))
    return t_e
rdriver.Driver._rope_event = spy
sc = cc.case_by_name("baseline_case1_crosswind").scenario
res = rx.simulate(sc, history=True)
print(res.summary["status"], len(seen), len(set(seen)))
"""


@pytest.mark.slow
def test_a_located_rope_event_is_not_found_again_at_its_own_state():
    """baseline_case1_crosswind with its history (as the cross-check flies it), through the arrest's first peak at
    4.2448 s: three secant iterations leave the peak's ds/dt at about 1e-7 m/s there, above the 1e-9 at which a
    function counts as zero, so the step that starts at the located state used to find the same peak again, at
    the same state, for ever (the cross-check's stall on its version 5 cross-wind cases). Now each located event
    is found once: the flight reaches its impact (87 s of Exudyn) with a few rope events, none repeated. (Cut at
    t_max = 4.4 s the same flight does not stall even without the mend: the chunks' ends move its rounding.)
    Fails on: the taken event not skipped (driver.Driver.taken unused: more than 500 events at 4.2448 s)."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", _REEVENT_PROBE], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    status, n, distinct = r.stdout.split()[-3:]
    assert status == "ok" and int(n) == int(distinct) and 0 < int(n) < 40
