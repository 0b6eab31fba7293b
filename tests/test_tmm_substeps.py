"""The TMM kernel's contact substeps (`integration.contact_substeps`, docs/TMM.md "Contact
substeps"): a step dt split into up to 16 equal substeps while a ground contact is fast, so that
the Hunt-Crossley ground's fast landings (its stiffness k (1 + 3/2 alpha delta_dot) is 61 k at
20 m/s) are resolved at the default step. Not a change of the model: the same flight, closer to
its small-step limit."""

import pytest

import miclic
import tmm_taichi
from miclic.errors import ScenarioError

HC = {"ground.model": "hunt_crossley"}


def _scenario(dt=1e-3, substeps=1, rate=None, **over):
    """baseline on the Hunt-Crossley ground; rate None: the default integration.contact_rate (0.2)."""
    rate = {} if rate is None else {"integration.contact_rate": rate}
    return miclic.load_scenario("baseline", {**HC, "integration.dt": dt, "integration.contact_substeps": substeps,
                                             **rate, **over})


#: baseline case 1 on the Hunt-Crossley ground: substeps on, off, off at dt / 8 (the reference), a steep
#: launch with substeps; the linear ground with substeps at a rate its contacts never reach, and off
FLIGHTS = {
    "on": _scenario(substeps=16),
    "off": _scenario(),
    "fine": _scenario(dt=1.25e-4),
    "steep_on": _scenario(substeps=16, **{"launch.elevation_deg": 55.0}),
    "linear_on": _scenario(substeps=16, rate=1.0, **{"ground.model": "linear"}),
    "linear_off": _scenario(**{"ground.model": "linear"}),
}


@pytest.fixture(scope="module")
def flights():
    res = tmm_taichi.simulate_batch(list(FLIGHTS.values()), history=False)
    return {name: res.summary.iloc[k] for k, name in enumerate(FLIGHTS)}


#: |on - fine| (m) measured 5e-6 (range), 6e-6 (far end), 4.3e-4 (near end: the whip, labelled as not converged
#: pointwise); bounds 3x measured. Off: 2e-6, 1.7e-4 and 6.6e-3 m (its range is as close: the impact comes before
#: most of the landing)
CLOSE_TO_FINE = {"range_m": 1.5e-5, "laydown_far_m": 1.8e-5}


def test_substeps_close_the_ledger_of_the_hunt_crossley_ground_at_the_default_step(flights):
    """On the Hunt-Crossley ground at dt = 1e-3 s the ledger's residual is 8.2e-4 without substeps and 1.4e-8 with
    them at the default rate 0.2 (the mark is 2e-5; bounds 3x measured), 5.4e-7 on a steep 55 deg launch whose
    line falls from 90 m, and the far end of the lay-down is within 6e-6 m of the run at dt / 8 (1.7e-4 m off
    without).
    Fails on: no substeps (the contact rate not read where the step is chosen: the 'off' numbers)."""
    on, off, fine = flights["on"], flights["off"], flights["fine"]
    assert on["status"] == off["status"] == fine["status"] == "ok"
    assert off["energy_residual_rel"] > 5e-4  # what there is to mend
    assert on["energy_residual_rel"] <= 4.5e-8
    assert flights["steep_on"]["status"] == "ok" and flights["steep_on"]["energy_residual_rel"] <= 1.7e-6
    for key, bound in CLOSE_TO_FINE.items():
        assert abs(on[key] - fine[key]) <= bound, (key, on[key], fine[key])
    assert abs(off["laydown_far_m"] - fine["laydown_far_m"]) > 5 * CLOSE_TO_FINE["laydown_far_m"]


def test_contacts_below_the_rate_take_no_substep(flights):
    """The linear ground's contacts on baseline stay below a rate of 1.0 (its fastest, a light rope point
    landing: (sqrt(k / m_e) + c / m_e) dt = 0.68): with substeps on, the flight is bit for bit the one without."""
    on, off = flights["linear_on"], flights["linear_off"]
    for key in ("range_m", "laydown_far_m", "energy_ground_J", "energy_residual_rel", "end_time_s"):
        assert on[key] == off[key], key


def test_substeps_keep_a_flight_bit_identical_whatever_its_neighbours(flights):
    """The substeps are each lane's own (a neighbour's extra loads pass, after its deployment or restart, is not
    counted in the rate): a flight alone gives the same bits as in a batch beside other steps and grounds."""
    for name in ("on", "steep_on"):
        alone = tmm_taichi.simulate_batch([FLIGHTS[name]], history=False).summary.iloc[0]
        for key in ("range_m", "flight_time_s", "laydown_near_m", "laydown_far_m", "energy_ground_J",
                    "energy_residual_rel"):
            assert alone[key] == flights[name][key], (name, key)


@pytest.mark.parametrize("key, value, allowed", [
    ("integration.contact_substeps", 3, "a power of 2 from 1 to 64"),
    ("integration.contact_substeps", 128, "<= 64"),
    ("integration.contact_rate", 0.0, "> 0"),
])
def test_bad_substep_settings_name_the_field(key, value, allowed):
    with pytest.raises(ScenarioError) as err:
        miclic.load_scenario("baseline", {key: value})
    assert key in str(err.value) and repr(value) in str(err.value) and allowed in str(err.value)
