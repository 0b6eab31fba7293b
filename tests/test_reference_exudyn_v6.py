"""reference_exudyn, the project's additions of docs/MODEL.md section 15: the Hunt-Crossley ground
(`ground.model = "hunt_crossley"`), the brake (`arrest.model = "brake"`) and the landed end
(`integration.end = "landed"`).

Every check is against something outside the code it checks: the one-degree-of-freedom law per metre
solved by scipy, the energy of a single mass on the brake in closed form, the landed condition and the
lay-down recomputed here from the solver's own states, and the TMM kernel (an independent
implementation of the same formulas). Every tolerance is the measured agreement with a stated margin;
each test was shown by hand to fail on a deliberate error in the code it checks (named in its docstring).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import miclic
import reference_exudyn as rx
from reference_exudyn import driver as rdriver
from reference_exudyn import recorder as rrec
from reference_exudyn.loads import ep_axis, ep_omega
from reference_exudyn.settings import ExudynSettings

G = 9.81  # m/s^2
LAM, K_G, ALPHA = 7.0, 1e4, 2.0  # kg/m, N/m per m of line, s/m


# -- 15.1 the Hunt-Crossley ground ------------------------------------------------------------------------------
def _middle_point_heights(model: str, ls: float, t_max: float, dt: float):
    """A 10 m chain of 7 kg/m pinned at P, put down straight along +x on the ground at rest (kind pinned_chain):
    the height of its hinge point 5 m from the pin (where the first rod's tilt no longer reaches) at every
    accepted state, (times, heights)."""
    sc = miclic.load_scenario("validation_chain", {
        "line.sections[0].length": 10.0, "line.sections[0].linear_mass": LAM, "line.segment_length": ls,
        "ground.enabled": True, "ground.model": model, "ground.hunt_crossley_alpha": ALPHA, "ground.damping": 50.0,
        "integration.t_max": t_max, "outputs.phi_segments": [1]})
    k = int(round(5.0 / ls)) - 1  # the output of segment 5 m / l_s (rows: the segments, no rocket)
    seen = []
    orig = rrec.Recorder.record

    def spy(self, t, X, V, A, replace=False, arrest_T=math.nan):
        seen.append((t, X[k, 1] + 0.5 * ls * ep_axis(X[k, 3:7])[1]))
        return orig(self, t, X, V, A, replace, arrest_T)

    rrec.Recorder.record = spy
    try:
        res = rx.simulate(sc, dt=dt, history=False)
    finally:
        rrec.Recorder.record = orig
    assert res.summary["status"] == "t_max"
    t, y = np.array(seen).T
    return t, y


def _one_metre(times, normal):
    """One metre of line alone: lambda y'' = -lambda g + N(y, y') from rest at y = 0, by scipy."""
    def rhs(t, s):
        y, v = s
        return [v, -G + (normal(-y, -v) if y < 0.0 else 0.0) / LAM]

    sol = solve_ivp(rhs, (0.0, float(times[-1])), [0.0, 0.0], t_eval=times, rtol=1e-11, atol=1e-14, max_step=1e-4)
    return sol.y[0]


def test_hunt_crossley_ground_settles_a_line_as_its_law_per_metre():
    """MODEL.md 15.1, 15.4: N = k delta (1 + (3/2) alpha delta_dot) per metre of line (k = k_g l_s at l_s =
    0.5 m), no linear damper: the chain's middle sinks as one metre of line on that law does (the damped
    overshoot to 8.8 mm and back towards lambda g / k_g = 6.87 mm), at every accepted state to 0.3 s.
    Measured at dt 1e-4 s (generalized-alpha's step error): 1.6e-8 m (6.5e-9 m at 5e-5 s); bound 5e-8 m.
    Fails on: 3/2 alpha -> alpha (9.1e-4 m off), the linear damper c_g l_s kept beside the Hunt-Crossley term
    (7.5e-4 m), the stiffness per point at the segment points (k_g instead of k_g l_s: 5.6e-3 m)."""
    t, y = _middle_point_heights("hunt_crossley", 0.5, 0.3, 1e-4)
    want = _one_metre(t, lambda d, dd: max(0.0, K_G * d * (1.0 + 1.5 * ALPHA * dd)))
    assert np.max(np.abs(y - want)) < 5e-8
    assert y.min() < -8.7e-3  # the overshoot happened (the law's own, not a bound on the solver)


# -- 15.2 the brake ---------------------------------------------------------------------------------------------
NO_THRUST = [[0.0, 1e-3], [0.01, 1e-3]]


def brake_setup(**over):
    """tests/test_reference_exudyn_v5.py's rope_setup (one mass of 52.5 kg at 5 m/s on the arrest: no gravity,
    air, ground or pull-out, 1 m + 1 m of line, continuous pay-out) with arrest.model = "brake", k_a = 5e3 N/m."""
    return miclic.load_scenario("paper_2019", {"outputs.phi_segments": [1], "thrust.table": NO_THRUST,
                                               "line.payout": "continuous",
                                               "environment.gravity": 0.0, "environment.air_density": 0.0,
                                               "ground.enabled": False, "pullout.beta": 0.0,
                                               "line.sections[0].length": 1.0, "line.sections[1].length": 1.0,
                                               "outputs.history_every": 1, "arrest.model": "brake",
                                               "integration.t_max": 1.3, **over})


def _fly_brake(sc, dt=1e-3):
    """(summary, history, driver, kinetic energy at full deployment J, at the end J, the masses' M kg)."""
    summary, hist, _, _, drv = rdriver.simulate_scenario(sc, ExudynSettings(dt=dt), True)
    masses = np.array([sc.rocket.mass - sc.rocket.propellant_mass, 7.0, 0.5])
    M = float(masses.sum())
    v0 = summary["vy_at_full_deployment_mps"] / math.sin(math.radians(35.0))
    e1 = 0.5 * float(np.sum(masses * np.sum(drv.final[2][:, :3] ** 2, axis=1)))
    return summary, hist, drv, 0.5 * M * v0**2, e1, M


def test_brake_takes_its_force_times_the_length_paid_out():
    """MODEL.md 15.2, 15.4: one mass on the brake (k_a = 5e3 N/m, e0 = 656.25 J).
    (1) F_b = 500 N, L_b = 5 m: it pays out s_p = (e0 - F_b^2 / (2 k_a)) / F_b = 1.2625 m, the mass loses F_b s_p
    and leaves with the spring's F_b^2 / (2 k_a) = 25 J only; the arrest force is F_b while it pays out (the
    rocket base then carries m_R / M of it); the paid-out length s_p(s_max) is that of the energy balance.
    (2) L_b = 0.5 m: it runs out, the mass loses exactly F_b L_b and leaves with the rest (the spring gives it
    back); the peak is k_a (s_max - L_b) from the energy, above F_b.
    (3) as (2) with the break load 1.5 kN beyond L_b (k_a (s - L_b) = 1.5 kN): the mass keeps e0 - F_b L_b -
    T_b^2 / (2 k_a), the break located inside the step.
    Measured at dt 1e-3 s: the energies within 4.3e-7 of e0 ((1): e1 - 25 J = -1.3e-5 J), the peak F_b to 1e-15,
    s_p 3.5e-7 m, the peak in (2) and its s_max 3.1e-7 relative, the base's force m_R F_b / M = 428.571 N within
    3.5e-5 (the joint multipliers' ringing after the brake's start, decaying to 1e-8). Bounds 1.5e-6 e0, 1e-9,
    1e-6 m, 1e-6, 1e-4.
    Fails on: s_p(s_max) instead of s_p(max(s, s_max)) (the pay-out lags inside each step: s_p 1.223 m
    instead of 1.2625 m), the unloading with k_a / e_a (e1 = 50 J), the brake's end not located (the loss in (2)
    off by 6.4e-6 e0), the break at the end of the step past it (the loss in (3) off by 4.8e-3 e0)."""
    fb, ka = 500.0, 5e3
    # (1) stopped while it pays out
    s, h, drv, e0, e1, M = _fly_brake(brake_setup(**{"arrest.brake_force": fb, "arrest.brake_length": 5.0}))
    assert s["status"] == "t_max" and s["segments_deployed"] == 2 and not s["arrest_broken"]
    spring = fb**2 / (2.0 * ka)
    paid = min(5.0, max(0.0, drv.model.rope.s_max - fb / ka))
    assert paid == pytest.approx((e0 - spring) / fb, abs=1e-6)
    assert abs(e1 - spring) < 1.5e-6 * e0
    assert abs(-s["energy_arrest_J"] - fb * paid) < 1.5e-6 * e0  # the arrest's work: F_b s_p, less the spring's
    assert s["peak_arrest_force_N"] == pytest.approx(fb, rel=1e-9)
    assert s["energy_residual_rel"] < 1e-6
    # while it pays out (s between F_b / k_a and s_max, stretching): the base tows the line (7.5 kg) at F_b / M
    r = np.sqrt(h.tail_x**2 + h.tail_y**2 + h.tail_z**2)
    paying = (h.segments_deployed == 2) & (r > fb / ka + 1e-3) & (r < drv.model.rope.s_max - 1e-3) \
        & (np.gradient(r, h.t) > 0.05)
    assert paying.sum() > 400
    m_r = M - 7.5
    assert np.max(np.abs(h.tension_N[paying] / (m_r * fb / M) - 1.0)) < 1e-4

    # (2) it runs out: F_b L_b taken, the spring holds the rest
    lb = 0.5
    s, _, drv, e0, e1, _ = _fly_brake(brake_setup(**{"arrest.brake_force": fb, "arrest.brake_length": lb,
                                                      "integration.t_max": 1.0}))
    assert abs((e0 - e1) - fb * lb) < 1.5e-6 * e0
    assert abs(-s["energy_arrest_J"] - fb * lb) < 1.5e-6 * e0
    peak = math.sqrt(2.0 * ka * (e0 - fb * lb))  # k_a (s_max - L_b), its energy T^2 / (2 k_a) = e0 - F_b L_b
    assert s["peak_arrest_force_N"] == pytest.approx(peak, rel=1e-6)
    assert drv.model.rope.s_max - lb == pytest.approx(peak / ka, rel=1e-6)

    # (3) the break load beyond L_b
    tb = 1500.0
    s, _, drv, e0, e1, _ = _fly_brake(brake_setup(**{"arrest.brake_force": fb, "arrest.brake_length": lb,
                                                      "arrest.break_load": tb, "integration.t_max": 1.0}))
    assert s["arrest_broken"] is True
    assert abs((e0 - e1) - (fb * lb + tb**2 / (2.0 * ka))) < 1.5e-6 * e0
    assert s["peak_arrest_force_N"] == pytest.approx(tb, rel=1e-9)


# -- 15.3 the landed end, and the three together against the TMM kernel ----------------------------------------
SHORT = {"line.sections[0].length": 10.0, "line.sections[1].length": 5.0, "outputs.phi_segments": [1, 15]}
#: baseline on a 10 m + 5 m line, the Hunt-Crossley ground, a 10 kN brake over 20 m (it runs out: the spring
#: peaks at 45.6 kN), to the landed end: the impact at 2.24 s, landed at 3.03 s. (Over 10 m, as before the landing
#: hold, the spring throws the line back behind the box: its 'landing' at 2.72 s was a turnaround.)
LANDED = {**SHORT, "ground.model": "hunt_crossley", "arrest.model": "brake", "arrest.brake_force": 1e4,
          "arrest.brake_length": 20.0, "integration.end": "landed", "integration.t_max": 6.0}


def landed_scenario(**over):
    return miclic.load_scenario("baseline", {**LANDED, **over})


def _explosive(sc, X, V):
    """The hinge points of the explosive section (the base of its first segment and every output) and their
    velocities, from node rows (rocket first), recomputed here."""
    first, last = sc.line.explosive_segments
    seg_x, seg_v = X[first:last + 1], V[first:last + 1]
    he = 0.5 * sc.line.segment_length * ep_axis(seg_x[:, 3:7])
    wxh = np.cross(ep_omega(seg_x[:, 3:7], seg_v[:, 3:7]), he)
    pts = np.vstack([seg_x[:1, :3] - he[:1], seg_x[:, :3] + he])
    vel = np.vstack([seg_v[:1, :3] - wxh[:1], seg_v[:, :3] + wxh])
    return pts, vel


@pytest.fixture(scope="module")
def landed_flight():
    """The LANDED flight in Exudyn at its default step (5e-4 s), with the states at the grid points the landed
    test looked at (the driver's _landed_end spied: (t, X, V) of each)."""
    sc = landed_scenario()
    seen = []
    orig = rdriver.Driver._landed_end

    def spy(self, t, X, V):
        seen.append((t, X.copy(), V.copy()))
        return orig(self, t, X, V)

    rdriver.Driver._landed_end = spy
    try:
        res = rx.simulate(sc, history=False)
    finally:
        rdriver.Driver._landed_end = orig
    return sc, res, seen


def test_landed_end_starts_where_the_charge_lies_still_for_the_hold(landed_flight):
    """MODEL.md 15.3: after the impact, landed_time_s is the first grid point from which every hinge point of the
    explosive section is at most landed_height above the ground and slower than 5 cm/s at every grid point for the
    hold (0.5 s); the grid point before it is not; the run ends the hold later (delay 0), status ok, and the
    lay-down outputs are those of that end state (all recomputed here from the states). rest_time_s stays NaN.
    Fails on: the speed test left out of the landed condition (landed at the impact's grid point), the hold
    ignored (the run ends at landed_time_s), the lay-down taken at the impact (interpolated as for end = impact),
    the rest test (kinetic energy < 1 J) ending an end = landed run. (The first explosive point left out of the
    condition passes here: on this flight the last point to settle is another one.)"""
    sc, res, seen = landed_flight
    s = res.summary
    it = sc.integration
    assert s["status"] == "ok" and s["segments_deployed"] == 15
    assert s["flight_time_s"] < s["landed_time_s"]
    assert s["end_time_s"] == pytest.approx(s["landed_time_s"] + it.landed_hold, abs=1e-9)
    assert math.isnan(s["rest_time_s"])

    def landed(X, V):
        pts, vel = _explosive(sc, X, V)
        return bool(pts[:, 1].max() <= it.landed_height and np.linalg.norm(vel, axis=1).max() < it.landed_speed)

    grid = {round(t / res.dt): (X, V) for t, X, V in seen}  # the last look at each grid point
    k0, k1 = round(s["landed_time_s"] / res.dt), round(s["end_time_s"] / res.dt)
    assert k0 - 1 in grid and not landed(*grid[k0 - 1])  # moving one step before
    assert all(landed(*grid[k]) for k in range(k0, k1 + 1))  # still at every grid point of the hold
    assert max(grid) == k1
    np.testing.assert_array_equal(res.final_X, grid[k1][0])
    pts, _ = _explosive(sc, res.final_X, res.final_V)
    assert s["laydown_near_m"] == pytest.approx(pts[:, 0].min(), abs=1e-12)
    assert s["laydown_far_m"] == pytest.approx(pts[:, 0].max(), abs=1e-12)
    assert s["laydown_max_height_m"] == pytest.approx(pts[:, 1].max(), abs=1e-12)
    assert s["laydown_straightness"] == pytest.approx(np.linalg.norm(pts[-1] - pts[0]) / 10.0, abs=1e-12)
    assert s["rocket_rest_x_m"] == pytest.approx(res.final_X[0, 0], abs=1e-12)


#: TMM (RK4, dt 1e-3 s) against Exudyn (5e-4 s) on LANDED: the measured differences and the bounds (3 x measured,
#: rounded up). landed_time_s is a grid point of each solver, and TMM's grid is every second of Exudyn's.
TMM_AGREEMENT = {
    "landed_time_s": 1.5e-3,  # s; measured 5.0e-4 (3.028 against 3.0275 s)
    "flight_time_s": 7e-5,  # rel; measured 2.2e-5
    "range_m": 7.5e-5,  # rel; measured 2.4e-5
    "laydown_near_m": 1.4e-3,  # m; measured 4.6e-4
    "laydown_far_m": 1.4e-3,  # m; measured 4.6e-4
    "laydown_straightness": 1e-10,  # 1; measured 2.7e-11
    "laydown_max_height_m": 1e-11,  # m; measured 4.9e-13 (its highest point 3.7 mm below the ground; 3x is rounding)
    "rocket_rest_x_m": 1.4e-3,  # m; measured 4.6e-4
    "peak_arrest_force_N": 4e-7,  # rel; measured 1.2e-7 (45.64 kN)
    "energy_arrest_J": 1.5e-7,  # rel; measured 4.4e-8 (200.0 kJ: F_b L_b = 200 kJ, the spring's energy returned)
    "energy_ground_J": 1.7e-3,  # rel; measured 5.5e-4 (16.35 kJ)
}
RELATIVE = ("flight_time_s", "range_m", "peak_arrest_force_N", "energy_arrest_J", "energy_ground_J")


def test_landed_flight_agrees_with_the_tmm_kernel(landed_flight):
    """The three additions together (Hunt-Crossley ground, brake, landed end) on the short line, against the TMM
    kernel (dt 1e-3 s, as the cross-check runs it) on landed_time_s, the lay-down at that state, the impact and the
    brake's peak and work, within TMM_AGREEMENT (3 x the measured differences; docs/REFERENCES.md). Both solvers
    see the brake go past its length (peak 45.6 kN) and the charge land straight (straightness 0.99998).
    Fails on: the Hunt-Crossley law with 3/2 alpha -> alpha in the kernel (measured: landed 0.134 s earlier, range
    4.1e-4 relative, the lay-down 7.6 mm short); the brake's plateau 1 % high changes its work F_b L_b by 1 %,
    against the 1.5e-7 bound. (The landed test on the whole line instead of the explosive section passes: on this
    flight the rope settles no later.)"""
    import tmm_taichi

    sc, res, _ = landed_flight
    ex = res.summary
    tm = tmm_taichi.simulate_batch([sc], history=False).summary.iloc[0]
    assert tm["status"] == "ok" and ex["status"] == "ok"
    for key, bound in TMM_AGREEMENT.items():
        a, b = float(tm[key]), float(ex[key])
        d = abs(a - b) / abs(b) if key in RELATIVE else abs(a - b)
        assert d <= bound, (key, a, b, d)


@pytest.mark.slow
def test_detonation_delay_ends_the_run_that_much_later(landed_flight):
    """MODEL.md 15.3: with integration.detonation_delay = 0.25 s the section lands at the same grid point and the
    run ends 0.25 s after the hold (a whole number of steps), the lay-down taken there (the charge still on the
    ground). Fails on: the delay ignored (the run ends at the hold's end, 0.25 s early)."""
    _, res0, _ = landed_flight
    res = rx.simulate(landed_scenario(**{"integration.detonation_delay": 0.25}), history=False)
    s, s_hold = res.summary, landed_scenario().integration.landed_hold
    assert s["status"] == "ok"
    assert s["landed_time_s"] == res0.summary["landed_time_s"]
    assert s["end_time_s"] == pytest.approx(s["landed_time_s"] + s_hold + 0.25, abs=1e-9)
    assert s["laydown_max_height_m"] <= 0.05
