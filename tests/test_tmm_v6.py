"""The project's own model additions (docs/MODEL.md section 15) in the TMM kernel: the
Hunt-Crossley ground, the brake, the landed end, and their bad input."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import miclic
import tmm_taichi
from miclic.errors import ScenarioError

G = 9.81  # m/s^2
LAM, K_G = 7.0, 1e4  # kg/m, N/m per m of line


def _settling(model, times, **ground):
    """A 10 m chain of 7 kg/m pinned at P, put down straight on the ground at rest: the height of
    its middle point (5 m from the pin, where the first rod's tilt no longer reaches) at each time."""
    scs = [miclic.load_scenario("validation_chain", {
        "line.sections[0].length": 10.0, "line.sections[0].linear_mass": LAM, "line.segment_length": 0.5,
        "ground.enabled": True, "ground.model": model, **{f"ground.{k}": v for k, v in ground.items()},
        "integration.t_max": t, "integration.dt": 1e-4, "outputs.phi_segments": [1]}) for t in times]
    res = tmm_taichi.simulate_batch(scs, history=True)
    return np.array([res.snapshots[k]["end"][10, 1] for k in range(len(times))])


def _one_metre(times, normal):
    """The same metre of line alone: lambda y'' = -lambda g + N(y, y') from rest at y = 0."""
    def rhs(t, s):
        y, v = s
        return [v, -G + (normal(-y, -v) if y < 0.0 else 0.0) / LAM]
    sol = solve_ivp(rhs, (0.0, max(times)), [0.0, 0.0], t_eval=times, rtol=1e-11, atol=1e-14, max_step=1e-4)
    return sol.y[0]


TIMES = [0.01, 0.02, 0.04, 0.06, 0.1, 0.2, 0.6]


def test_hunt_crossley_ground_settles_a_line_as_its_law_per_metre():
    """N = k delta (1 + 3/2 alpha delta_dot): the chain's middle sinks as one metre of line on
    that law does, to the static lambda g / k_g = 6.87 mm through a damped overshoot (measured
    within 2.1e-9 m at every time up to 0.6 s; the law with a factor 1 for 3/2 misses by 6.6e-4
    m)."""
    alpha = 2.0
    got = _settling("hunt_crossley", TIMES, hunt_crossley_alpha=alpha)
    want = _one_metre(TIMES, lambda d, dd: max(0.0, K_G * d * (1.0 + 1.5 * alpha * dd)))
    assert got[-1] == pytest.approx(-LAM * G / K_G, rel=0.01)  # settled near the static sink
    np.testing.assert_allclose(got, want, rtol=0, atol=2e-8)


def test_linear_ground_settles_a_line_as_its_law_per_metre():
    """Version 5's law, for comparison: N = k_g delta + c_g delta_dot per metre (measured within
    3.7e-6 m up to 0.6 s, growing with time as a slight phase difference: the lightly damped
    chain's first rod, tilting down from the pin, is not quite the rest of the line)."""
    got = _settling("linear", TIMES, damping=50.0)
    want = _one_metre(TIMES, lambda d, dd: max(0.0, K_G * d + 50.0 * dd))
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-5)


def _single_mass(**arrest):
    """A 10 kg rocket with a 2 m line (2 kg) paid out continuously flies straight out at 10 m/s in
    vacuum and is caught by the arrest (k_a = 1e4 N/m)."""
    return miclic.load_scenario("paper_2019", {
        "environment.gravity": 0.0, "environment.air_density": 0.0, "ground.enabled": False,
        "thrust.table": [[0.0, 1e-3], [0.01, 1e-3]], "rocket.mass": 10.0, "rocket.propellant_mass": 0.5,
        "rocket.inertia": 1.0, "rocket.inertia_burnout": 1.0, "launch.speed": 10.0, "launch.elevation_deg": 30.0,
        "line.sections[0].length": 1.0, "line.sections[0].linear_mass": 1.0, "line.sections[1].length": 1.0,
        "line.sections[1].linear_mass": 1.0, "line.payout": "continuous", "pullout.beta": 0.0,
        "arrest.stiffness": 1e4, "integration.t_max": 1.5, "outputs.history_every": 1, "outputs.phi_segments": [1],
        **{f"arrest.{k}": v for k, v in arrest.items()}})


def test_brake_absorbs_its_force_times_the_length_paid_out_and_gives_back_only_its_spring():
    """F_b = 200 N over at most 10 m: the 11.5 kg mass (about 550 J) is stopped while the brake
    pays out, and leaves with the spring's F_b^2 / (2 k_a) = 2 J only; the peak force is F_b. The
    rope of the same stiffness with e_a = 0.5 gives back half of a far larger stored energy
    (measured: the brake's kinetic energy at the end 2.000 J, its work -(E_0 - 2 J) to 1e-9)."""
    fb, ka = 200.0, 1e4
    res = tmm_taichi.simulate_batch([_single_mass(model="brake", brake_force=fb, brake_length=10.0),
                                     _single_mass(model="rope", energy_return=0.5)], history=True)
    brake, rope = res.summary.iloc[0], res.summary.iloc[1]
    h = res.histories[0]
    assert brake["status"] == "t_max" and brake["segments_deployed"] == 2
    e0 = h.loc[h["t"] >= brake["full_deployment_time_s"], "energy_J"].iloc[0]  # kinetic only: no gravity
    e_end = h["energy_J"].iloc[-1]
    assert brake["peak_arrest_force_N"] == pytest.approx(fb, rel=1e-9)
    assert e_end == pytest.approx(fb ** 2 / (2.0 * ka), rel=1e-3)
    assert -brake["energy_arrest_J"] == pytest.approx(e0 - fb ** 2 / (2.0 * ka), rel=1e-6)
    assert brake["energy_residual_rel"] < 1e-7
    paid = (e0 - fb ** 2 / (2.0 * ka)) / fb
    assert 2.0 < paid < 10.0  # it stopped the mass before its length ran out
    assert rope["peak_arrest_force_N"] > 10.0 * fb and -rope["energy_arrest_J"] < 0.6 * e0


def test_brake_that_runs_out_holds_on_its_spring():
    """With 0.5 m to pay out (100 J) the brake is exhausted and the spring takes the rest: the
    peak is above F_b and the brake has absorbed F_b L_b (+ the spring's hysteresis-free part)."""
    fb, lb, ka = 200.0, 0.5, 1e4
    res = tmm_taichi.simulate_batch([_single_mass(model="brake", brake_force=fb, brake_length=lb)], history=True)
    s, h = res.summary.iloc[0], res.histories[0]
    e0 = h.loc[h["t"] >= s["full_deployment_time_s"], "energy_J"].iloc[0]
    assert s["peak_arrest_force_N"] > 3.0 * fb
    assert -s["energy_arrest_J"] == pytest.approx(fb * lb, rel=1e-5)  # less what its spring holds at the end (4e-4 J)
    assert h["energy_J"].iloc[-1] == pytest.approx(e0 - fb * lb, rel=1e-5)  # measured 1.7e-6


def _landed(dt, **over):
    return miclic.load_scenario("baseline", {
        "integration.end": "landed", "integration.t_max": 15.0, "integration.dt": dt, "outputs.phi_segments": [1],
        "ground.model": "hunt_crossley", "arrest.model": "brake", "arrest.brake_force": 2e4,
        "arrest.brake_length": 25.0, **over})


def test_landed_end_stops_where_the_explosive_section_lies_still():
    """baseline case 1 on the Hunt-Crossley ground with a 20 kN brake over 25 m: landed_time_s is
    where the charge began to lie still, the run ends the hold (0.5 s) and the detonation delay
    later, every point of the charge within 5 cm of the ground (this flight lays it flat), and the
    lay-down is that state's."""
    scs = [_landed(1e-3), _landed(1e-3, **{"integration.detonation_delay": 0.5}),
           _landed(1e-3, **{"integration.end": "impact"})]
    res = tmm_taichi.simulate_batch(scs, history=True)
    landed, delayed, impact = res.summary.iloc
    hold = scs[0].integration.landed_hold
    assert landed["status"] == "ok" and delayed["status"] == "ok"
    assert impact["flight_time_s"] < landed["landed_time_s"]
    assert landed["end_time_s"] == pytest.approx(landed["landed_time_s"] + hold, abs=1e-9)
    assert delayed["landed_time_s"] == landed["landed_time_s"]
    assert delayed["end_time_s"] == pytest.approx(landed["landed_time_s"] + hold + 0.5, abs=1e-9)
    assert np.isnan(impact["landed_time_s"]) and np.isnan(landed["rest_time_s"])
    end = res.snapshots[0]["end"]
    charge = end[:101]  # the base and the 100 segment outputs of the charge
    assert charge[:, 1].max() <= 0.05 and landed["laydown_max_height_m"] <= 0.05
    assert landed["laydown_far_m"] == pytest.approx(charge[:, 0].max(), abs=1e-9)


def test_a_turnaround_is_not_a_landing():
    """A low launch (dual thrust, 22 deg, 8 kg/m) lands before the line is out and the rocket slides on,
    dragging the whole line and paying out the brake; rocket and line stop together for an instant at
    174.7 m and the brake's spring pulls them 12 m back. Every point is slower than 5 cm/s at that
    turnaround for a few grid points, so a landed test without the hold (here a 2 ms hold) ends the run
    there; with the default 0.5 s the charge lands where it stays (measured: far end 173.93 m at 5.08 s
    against 162.26 m at 7.79 s; at l_s = 0.5 m, 162.23 m).
    Fails on: the hold ignored (the landed state taken at the first still grid point)."""
    over = {"thrust.case": 2, "launch.elevation_deg": 22.0, "line.sections[0].linear_mass": 8.0,
            "integration.contact_substeps": 16, "outputs.phi_segments": [], "integration.t_max": 12.0}
    scs = [_landed(1e-3, **over), _landed(1e-3, **over, **{"integration.landed_hold": 2e-3})]
    held, instant = tmm_taichi.simulate_batch(scs).summary.iloc
    assert held["status"] == "ok" and instant["status"] == "ok"
    assert instant["laydown_far_m"] > 173.5 and instant["landed_time_s"] < 5.2
    assert held["laydown_far_m"] == pytest.approx(162.26, abs=0.1) and held["landed_time_s"] > 7.0


@pytest.mark.parametrize("over, message", [
    ({"ground.model": "soft"}, "ground.model = 'soft' is invalid: must be 'linear' or 'hunt_crossley'"),
    ({"ground.hunt_crossley_alpha": 0.0}, "ground.hunt_crossley_alpha = 0.0 is invalid: must be a finite number > 0"),
    ({"arrest.energy_return": 0.0}, "arrest.energy_return = 0.0 is invalid: must be a finite number > 0 and <= 1"),
    ({"arrest.energy_return": 1.5}, "arrest.energy_return = 1.5 is invalid: must be a finite number > 0 and <= 1"),
    ({"arrest.model": "brake", "arrest.brake_force": -1.0}, "arrest.brake_force = -1.0 is invalid: must be a finite number >= 0"),
    ({"arrest.model": "brake", "arrest.brake_force": 0.0}, "arrest.brake_force = 0.0 is invalid: must be a finite number > 0 N with model 'brake'"),
    ({"arrest.brake_length": -2.0}, "arrest.brake_length = -2.0 is invalid: must be a finite number >= 0"),
    ({"integration.landed_height": 0.0}, "integration.landed_height = 0.0 is invalid: must be a finite number > 0"),
    ({"integration.landed_speed": -1.0}, "integration.landed_speed = -1.0 is invalid: must be a finite number > 0"),
    ({"integration.landed_hold": 0.0}, "integration.landed_hold = 0.0 is invalid: must be a finite number > 0"),
    ({"integration.end": "fired"}, "integration.end = 'fired' is invalid: must be 'impact' or 'rest' or 'landed'"),
])
def test_bad_input_names_the_field_the_value_and_what_is_allowed(over, message):
    with pytest.raises(ScenarioError) as err:
        miclic.load_scenario("baseline", over)
    assert message in str(err.value)
