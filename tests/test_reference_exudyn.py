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


def test_shortened_paper_case_deploys_and_lands():
    """A 10 m + 5 m line: fully out at about 0.47 s, the arrest link pulls the rocket down before burnout."""
    sc = miclic.load_scenario("paper_2019", {"outputs.phi_segments": [1, 15], "line.sections[0].length": 10.0,
                                             "line.sections[1].length": 5.0})
    res = rx.simulate(sc)
    s = res.summary
    assert tuple(s) == SUMMARY_KEYS
    assert list(res.history.columns) == [*HISTORY_COLUMNS, "phi_1", "phi_15"]
    assert s["status"] == "ok"
    assert s["segments_deployed"] == 15
    assert math.isnan(s["segments_at_burnout"])  # it lands before burnout
    assert 0.3 < s["full_deployment_time_s"] < 0.6
    assert s["flight_time_s"] == pytest.approx(s["end_time_s"])
    assert s["peak_arrest_force_N"] > 0 and s["peak_tension_N"] > 1e3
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
