"""reference_kane: analytic single rod, the double-rod mass matrix, energy, RK4 order, outputs."""

import math

import numpy as np
import pytest

import miclic
import reference_kane as rk
from miclic.outputs import SUMMARY_KEYS


def chain(n, **over):
    ks = [1, n] if n > 1 else [1]
    sc = miclic.load_scenario("validation_chain", {"outputs.phi_segments": [1], "line.sections[0].length": float(n)})
    return miclic.apply_overrides(sc, {"outputs.phi_segments": ks, **over})


@pytest.mark.parametrize("length,lam,g", [(1.0, 1.0, 9.81), (2.0, 3.5, 9.81), (0.5, 1.0, 1.62)])
def test_single_pinned_rod_at_release(length, lam, g):
    sc = miclic.load_scenario("validation_chain", {
        "outputs.phi_segments": [1], "line.segment_length": length, "line.sections[0].length": length,
        "line.sections[0].linear_mass": lam, "environment.gravity": g})
    eq = rk.KaneChain(rk.chain_model(sc))
    z = np.zeros(1)
    m = lam * length
    assert eq.accelerations(z, z)[0] == pytest.approx(-3.0 * g / (2.0 * length), rel=1e-12)
    f = eq.pin_force(z, z)
    assert f[0] == pytest.approx(0.0, abs=1e-12)
    assert f[1] == pytest.approx(m * g / 4.0, rel=1e-12)


def test_two_rod_mass_matrix_matches_hand_derivation():
    eq = rk.KaneChain(rk.chain_model(chain(2)))
    phi = np.array([0.3, -1.1])
    M = eq.mass_matrix_phi(phi)
    # rod 1 about the pin m l^2/3 plus rod 2's mass at l; rod 2 about its end m l^2/3; coupling m l^2/2 cos
    assert M[0, 0] == pytest.approx(4.0 / 3.0)
    assert M[1, 1] == pytest.approx(1.0 / 3.0)
    assert M[0, 1] == pytest.approx(0.5 * math.cos(phi[0] - phi[1]))
    om = np.array([0.7, -2.0])
    rhs = eq.rhs_phi(phi, om)
    g = 9.81
    expect0 = -1.5 * g * math.cos(phi[0]) + 0.5 * math.sin(phi[1] - phi[0]) * om[1] ** 2
    expect1 = -0.5 * g * math.cos(phi[1]) + 0.5 * math.sin(phi[0] - phi[1]) * om[0] ** 2
    assert rhs == pytest.approx([expect0, expect1])


def test_energy_is_conserved_and_outputs_follow_the_schema():
    sc = chain(10)
    res = rk.simulate(sc)
    assert tuple(res.summary) == SUMMARY_KEYS
    assert res.summary["status"] == "t_max"
    assert res.summary["segments_deployed"] == 10
    assert 0.0 < res.summary["energy_drift_rel"] < 1e-8
    assert math.isnan(res.summary["range_m"])
    h = res.history
    assert list(h.columns) == ["t", "phi_1", "phi_10"]
    assert len(h) == 2000 // 10 + 1
    assert h.t.iloc[0] == 0.0 and h.t.iloc[-1] == pytest.approx(2.0)
    assert h.phi_1.iloc[0] == 0.0
    assert h.phi_1.min() < -1.0  # it really falls


def test_rk4_is_fourth_order():
    def phi_end(dt):
        sc = chain(4, **{"integration.dt": dt, "integration.t_max": 0.4, "outputs.history_every": 1})
        return rk.simulate(sc).history.phi_4.iloc[-1]

    ref = phi_end(5e-4)
    e1, e2 = abs(phi_end(4e-3) - ref), abs(phi_end(2e-3) - ref)
    assert 12.0 < e1 / e2 < 20.0


def test_rejects_a_rocket_scenario():
    with pytest.raises(miclic.ScenarioError, match="pinned_chain"):
        rk.simulate(miclic.load_scenario("paper_2019"))
