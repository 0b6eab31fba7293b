"""reference_exudyn: analytic checks, the chain against Kane, variable mass, a shortened paper case."""

import math

import numpy as np
import pytest

import miclic
import reference_exudyn as rx
import reference_kane as rk
from miclic.outputs import HISTORY_COLUMNS, SUMMARY_KEYS


def chain(n, **over):
    sc = miclic.load_scenario("validation_chain", {"outputs.phi_segments": [1], "line.sections[0].length": float(n)})
    return miclic.apply_overrides(sc, {"outputs.phi_segments": [1, n], **over})


def test_single_pinned_rod_at_release():
    """alpha = -3g/(2l): the free end accelerates at l alpha = -3g/2; pin force m g / 4."""
    sc = miclic.load_scenario("validation_chain", {
        "outputs.phi_segments": [1], "line.segment_length": 2.0, "line.sections[0].length": 2.0,
        "line.sections[0].linear_mass": 1.5, "integration.t_max": 0.002, "outputs.history_every": 1})
    h = rx.simulate(sc).history
    g, l, m = 9.81, 2.0, 3.0
    row = h.iloc[0]
    assert row.t == 0.0
    assert row.tail_ay / l == pytest.approx(-3.0 * g / (2.0 * l), rel=1e-9)
    assert row.tail_ax == pytest.approx(0.0, abs=1e-9)
    assert row.tension_N == pytest.approx(m * g / 4.0, rel=1e-9)


def test_chain_matches_kane_and_conserves_energy():
    """N = 10 for 1 s: Exudyn at its default 1e-4 s against Kane's RK4 at 1e-3 s, 1e-5 rad."""
    sc = chain(10, **{"integration.t_max": 1.0})
    ex = rx.simulate(sc)
    ka = rk.simulate(sc)
    assert ex.dt == 1e-4
    assert tuple(ex.summary) == SUMMARY_KEYS
    assert ex.summary["status"] == "t_max" and ex.summary["segments_deployed"] == 10
    assert list(ex.history.columns) == [*HISTORY_COLUMNS, "phi_1", "phi_10"]
    assert np.allclose(ex.history.t, ka.history.t, atol=1e-9)
    for col in ("phi_1", "phi_10"):
        assert np.max(np.abs(ex.history[col] - ka.history[col])) < 1e-5
    assert ex.summary["energy_drift_rel"] < 1e-6


def test_chain_step_error_is_second_order():
    """Generalized-alpha is second order: halving the step quarters the difference to Kane."""
    sc = chain(3, **{"integration.t_max": 0.5})
    ka = rk.simulate(sc).history.phi_3.to_numpy()
    e = [np.max(np.abs(rx.simulate(sc, dt=dt).history.phi_3.to_numpy() - ka)) for dt in (1e-3, 5e-4)]
    assert 3.0 < e[0] / e[1] < 5.0


def test_variable_mass_rocket_follows_tsiolkovsky():
    """No air, gravity or pull-out, before the first segment deploys: v = v0 + c_eff ln(m0 / m)."""
    sc = miclic.load_scenario("paper_2019", {"environment.air_density": 0.0, "environment.gravity": 0.0,
                                             "pullout.beta": 0.0, "integration.t_max": 0.08,
                                             "outputs.history_every": 1})
    h = rx.simulate(sc).history
    c = sc.effective_exhaust_velocity
    m = 60.0 - np.array([sc.thrust.impulse_at(t) for t in h.t]) / c
    assert np.allclose(h.mass_kg, m, rtol=1e-12)
    speed = np.hypot(h.vx, h.vy)
    assert np.max(np.abs(speed - (5.0 + c * np.log(60.0 / m)))) < 1e-6
    assert np.allclose(h.theta_deg, 35.0, atol=1e-9)
    assert h.segments_deployed.iloc[-1] == 0


def test_shortened_paper_case_deploys_and_the_rope_takes_over():
    """A 10 m + 5 m line for 0.6 s: fully out at about 0.47 s, then the arresting rope pulls."""
    sc = miclic.load_scenario("paper_2019", {"outputs.phi_segments": [1, 15], "line.sections[0].length": 10.0,
                                             "line.sections[1].length": 5.0, "integration.t_max": 0.6})
    res = rx.simulate(sc)
    s = res.summary
    assert tuple(s) == SUMMARY_KEYS
    assert list(res.history.columns) == [*HISTORY_COLUMNS, "phi_1", "phi_15"]
    assert s["status"] == "t_max" and s["end_time_s"] == pytest.approx(0.6)
    assert s["segments_deployed"] == 15
    assert math.isnan(s["segments_at_burnout"]) and math.isnan(s["flight_time_s"])
    assert 0.3 < s["full_deployment_time_s"] < 0.6
    assert s["peak_arrest_force_N"] > 0 and s["peak_tension_N"] > 1e3
    assert s["peak_tension_powered_N"] == s["peak_tension_N"]  # all of it under thrust
    h = res.history
    # deployment: n never decreases, and each new segment starts at the box
    assert np.all(np.diff(h.segments_deployed) >= 0)
    assert h.t.iloc[0] == 0.0 and h.tension_N.iloc[0] == pytest.approx(0.25 * 7.0 * 25.0)  # beta lambda v0^2
    assert h.x.iloc[0] == pytest.approx(0.8 * math.cos(math.radians(35.0)))


@pytest.mark.slow
def test_full_paper_case_1():
    res = rx.simulate(miclic.load_scenario("paper_2019"))
    s = res.summary
    assert s["status"] == "ok" and s["segments_deployed"] == 150
    assert 95 <= s["segments_at_burnout"] <= 105
    assert 2.5 < s["full_deployment_time_s"] < 3.6
    assert s["flight_time_s"] == pytest.approx(s["end_time_s"]) and s["rocket_rest_x_m"] == s["range_m"]
    assert 0.0 < s["laydown_near_m"] < s["laydown_far_m"] < s["range_m"]
    assert s["energy_residual_rel"] < 1e-5


# -- the load functions (reference_exudyn/loads.py) -----------------------------------------------
def paper_params():
    from reference_exudyn.loads import LoadParams
    return LoadParams.from_scenario(miclic.load_scenario("paper_2019"))


def test_segment_cross_flow_and_skin_friction():
    from reference_exudyn.loads import segment_loads
    p = paper_params()
    X = np.array([[0.0, 5.0, 0.0], [0.0, 5.0, 0.0]])
    V = np.array([[0.0, 10.0, 0.0], [10.0, 0.0, 0.0]])  # normal / tangential flow on a rod along +x
    f = segment_loads(p, X, V, 2)
    w = p.seg_mass[0] * p.g
    assert f[0, 1] == pytest.approx(-w - 0.5 * p.rho * p.cn * 0.06 * 1.0 * 100.0)
    assert f[0, 0] == pytest.approx(0.0) and f[0, 2] == pytest.approx(0.0)
    assert f[1, 0] == pytest.approx(-0.5 * p.rho * p.ct * math.pi * 0.06 * 1.0 * 100.0)
    assert f[1, 1] == pytest.approx(-w)


def test_ground_force_acts_at_the_output_point():
    from reference_exudyn.loads import segment_loads
    p = paper_params()
    X = np.array([[0.0, 0.0, -0.2]])  # output point at y = 0.5 sin(-0.2) < 0
    V = np.zeros((1, 3))
    f = segment_loads(p, X, V, 1)
    yo = 0.5 * math.sin(-0.2)
    N = -p.kg * yo
    assert f[0, 1] == pytest.approx(N - p.seg_mass[0] * p.g)
    assert f[0, 0] == pytest.approx(0.0)  # no sliding velocity, no friction
    assert f[0, 2] == pytest.approx(0.5 * math.cos(-0.2) * N)


def test_load_jacobian_is_block_diagonal():
    """Each node's load depends only on its own coordinates (what the block Jacobian assumes)."""
    from reference_exudyn.loads import block_jacobian, node_loads
    p = paper_params()
    rng = np.random.default_rng(1)
    k = 6  # rocket + 5 segments, some of them below the ground
    X = np.column_stack([rng.uniform(0, 5, k), rng.uniform(-0.3, 2, k), rng.uniform(-3, 3, k)])
    V = rng.normal(0, 20, (k, 3))
    fun = lambda X_, V_: node_loads(p, 0.5, X_, V_, 5, 1e4)  # noqa: E731
    dX, dV = block_jacobian(fun, X, V)
    f0 = fun(X, V).ravel()
    for which, blocks in ((0, dX), (1, dV)):
        full = np.zeros((3 * k, 3 * k))
        for j in range(3 * k):
            Xp, Vp = X.copy(), V.copy()
            h = 1e-6 * max(1.0, abs((X if which == 0 else V).flat[j]))
            (Xp if which == 0 else Vp).flat[j] += h
            full[:, j] = (fun(Xp, Vp).ravel() - f0) / h
        for a in range(k):
            for b in range(k):
                blk = full[3 * a:3 * a + 3, 3 * b:3 * b + 3]
                if a == b:
                    assert np.allclose(blk, blocks[a], rtol=1e-3, atol=1e-2 * (1 + np.abs(blocks[a]).max()))
                else:
                    assert np.all(blk == 0.0)


def test_a_failing_solver_ends_the_run_as_diverged():
    """Newton cannot converge (one iteration, zero tolerance): status 'diverged', not an exception."""
    sc = chain(3, **{"integration.t_max": 0.05})
    bad = rx.ExudynSettings(max_newton_iterations=1, newton_rel_tol=1e-30, newton_abs_tol=1e-30, retry_radii=(0.8,))
    res = rx.simulate(sc, settings=bad)
    assert res.summary["status"] == "diverged"
    assert res.summary["end_time_s"] == 0.0
    assert res.stats["retries"] == 2  # rho 0.9, then 0.8
