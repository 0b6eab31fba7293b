"""Batches: a simulation's result does not depend on its batch; a blow-up is a status."""

import numpy as np
import pandas as pd
import pytest

from conftest import chain, paper


def _mixed_batch():
    """64 different scenarios: four thrust cases, elevations, pick-up factors, line lengths and
    masses, end times, and two validation chains."""
    scs = []
    rng = np.random.default_rng(7)
    for k in range(62):
        scs.append(paper((k % 4) + 1, **{
            "launch.elevation_deg": float(20 + rng.integers(0, 41)),
            "pullout.beta": float(rng.choice([0.0, 0.25, 1.0])),
            "line.sections[0].length": float(rng.choice([40, 100])),
            "line.sections[1].linear_mass": float(rng.uniform(0.3, 1.0)),
            "integration.t_max": float(rng.choice([1.5, 3.0])),
            "outputs.history_every": 5,
            "outputs.phi_segments": [1, 40],
        }))
    scs.insert(10, chain(10, **{"integration.t_max": 0.5}))
    scs.insert(40, chain(5, **{"integration.t_max": 0.5}))
    # version 3 features to their end, at the positions compared alone: a rest run with a static
    # pull-out force and a rope that breaks; a run to impact with a slack rope
    scs[17] = paper(2, **{"line.sections[0].length": 30.0, "line.sections[1].length": 10.0, "pullout.static_force": 150.0,
                          "arrest.break_load": 2e4, "integration.end": "rest", "integration.t_max": 30.0,
                          "outputs.history_every": 5, "outputs.phi_segments": [1, 40]})
    scs[63] = paper(3, **{"line.sections[0].length": 40.0, "arrest.slack_length": 5.0, "arrest.energy_return": 0.3,
                          "outputs.history_every": 5, "outputs.phi_segments": [1, 40]})
    return scs


def test_batch_invariance_bit_identical(tmm):
    scs = _mixed_batch()
    assert len(scs) == 64
    batch = tmm.simulate_batch(scs, history=[10, 17, 40, 63])
    for k in (10, 17, 40, 63):
        alone = tmm.simulate_batch([scs[k]], history=True)
        pd.testing.assert_frame_equal(alone.summary.reset_index(drop=True),
                                      batch.summary.iloc[[k]].reset_index(drop=True), check_exact=True)
        pd.testing.assert_frame_equal(alone.histories[0], batch.histories[k], check_exact=True)
    assert set(batch.summary["status"]) <= {"ok", "t_max"}
    v3 = batch.summary.iloc[[17, 63]]
    assert v3["arrest_broken"].tolist() == [True, False] and not np.isnan(v3["rest_time_s"].iloc[0])
    assert v3["laydown_far_m"].notna().all() and v3["energy_residual_rel"].lt(1e-4).all()


def test_divergence_is_a_status_and_spares_the_batch(tmm):
    stiff = paper(1, **{"arrest.stiffness": 1e9})  # RK4 far past its stability limit once arrested
    res = tmm.simulate_batch([paper(1), stiff, paper(4)])
    status = list(res.summary["status"])
    assert status == ["ok", "diverged", "ok"]
    row = res.summary.iloc[1]
    # a blow-up's peaks are not results: only when and how far it got are kept
    assert np.isnan(row["range_m"]) and np.isnan(row["peak_tension_N"]) and np.isnan(row["peak_arrest_force_N"])
    assert row["segments_deployed"] == 150 and row["end_time_s"] > res.summary.iloc[0]["full_deployment_time_s"]
    alone = tmm.simulate_batch([paper(4)]).summary
    assert alone.iloc[0]["range_m"] == res.summary.iloc[2]["range_m"]


def test_t_max_status_and_summary_keys(tmm):
    from miclic.outputs import SUMMARY_KEYS

    res = tmm.simulate(paper(2, **{"integration.t_max": 1.0}), history=True)
    s = res.summary
    assert list(s) == list(SUMMARY_KEYS)
    assert s["status"] == "t_max" and np.isnan(s["range_m"]) and pd.isna(s["segments_at_burnout"])
    assert 0 < s["segments_deployed"] < 150
    assert res.history["t"].iloc[-1] == pytest.approx(1.0)


def test_bad_batches_are_rejected_clearly(tmm):
    with pytest.raises(ValueError, match="at least one scenario"):
        tmm.simulate_batch([])
    with pytest.raises(TypeError, match="not a miclic.Scenario"):
        tmm.simulate_batch([{"rocket": 1}])
    with pytest.raises(ValueError, match="outside the batch"):
        tmm.simulate_batch([paper(1)], history=[3])


@pytest.mark.parametrize("n, n_lanes, threads, groups", [
    (64, 4, 2, [0, 2, 4, 6, 8, 10, 12, 14, 1, 3, 5, 7, 9, 11, 13, 15]),
    (19, 4, 2, [0, 2, 1, 3]),  # and the partial group 16-18 last
    (50, 8, 3, [0, 3, 1, 4, 2, 5]),
    (7, 4, 2, [0]),
    (9, 1, 4, [0, 4, 8, 1, 5, 2, 6, 3, 7]),
    (16, 4, 1, [0, 1, 2, 3]),
])
def test_thread_order_deals_whole_groups_over_the_threads(n, n_lanes, threads, groups):
    """Group g (simulations g n_lanes ... g n_lanes + n_lanes - 1) is packed at the place its
    dealing gives: the first contiguous share of the packed groups holds groups 0, T, 2T, ..."""
    from tmm_taichi.driver import thread_order
    expected = [g * n_lanes + q for g in groups for q in range(n_lanes)]
    assert thread_order(n, n_lanes, threads).tolist() == expected + list(range(len(expected), n))


def test_a_dealt_batch_comes_back_in_the_scenarios_order(tmm, monkeypatch):
    """The batch packed dealt over three threads gives what it gives packed as is, scenario by
    scenario: summaries, histories, snapshots and why a run diverged."""
    import tmm_taichi.driver as driver
    w = tmm.runtime.lanes()
    short = {"line.sections[0].length": 20.0, "line.sections[1].length": 10.0, "outputs.history_every": 10,
             "outputs.phi_segments": [1, 20]}
    scs = [paper((k % 4) + 1, **{**short, "launch.elevation_deg": 20.0 + k}) for k in range(6 * w + 2)]
    stiff = 3 * w + 1  # in group 3, which three threads' dealing packs second
    scs[stiff] = paper(1, **{**short, "arrest.stiffness": 1e9})
    history = [1, stiff, 6 * w + 1]
    assert list(driver.thread_order(len(scs), w, 3)[w:2 * w]) == list(range(3 * w, 4 * w))
    runs = {}
    for threads in (1, 3):
        monkeypatch.setattr(driver, "cpu_threads", lambda t=threads: t)
        runs[threads] = tmm.simulate_batch(scs, history=history)
    plain, dealt = runs[1], runs[3]
    pd.testing.assert_frame_equal(plain.summary, dealt.summary, check_exact=True)
    assert dealt.summary["status"].iloc[stiff] == "diverged" and (dealt.summary["status"] == "diverged").sum() == 1
    assert dealt.divergence == plain.divergence and dealt.divergence[stiff]
    assert list(dealt.histories) == list(plain.histories) == history
    for k in history:
        pd.testing.assert_frame_equal(plain.histories[k], dealt.histories[k], check_exact=True)
        assert plain.snapshots[k].keys() == dealt.snapshots[k].keys()
        for name in plain.snapshots[k]:
            np.testing.assert_array_equal(plain.snapshots[k][name], dealt.snapshots[k][name])
