"""sweeps.crosscheck and `miclic crosscheck`: the rows, their tolerances, the exit status, and the
proof that the comparison fails when the physics is wrong."""

import argparse
import math

import numpy as np
import pandas as pd
import pytest

import miclic
from miclic.commands import crosscheck as cmd
from sweeps import crosscheck as cc


# -- the table logic, on synthetic runs (no solver) ----------------------------------------------
def _summary(**over):
    s = {k: math.nan for k in miclic.SUMMARY_KEYS}
    s.update(status="ok", range_m=140.0, flight_time_s=5.2, rocket_rest_x_m=140.0, peak_tension_N=1e4,
             peak_tension_time_s=2.0, peak_tension_powered_N=1e4, segments_at_burnout=84, full_deployment_time_s=3.6,
             vy_at_full_deployment_mps=-6.7, max_abs_aoa_powered_deg=9.3, peak_tail_acceleration_mps2=160.0,
             peak_arrest_force_N=7e4, arrest_broken=False, segments_deployed=150, laydown_near_m=45.0,
             laydown_far_m=142.0, laydown_straightness=0.97, laydown_max_height_m=2.3,
             energy_mechanical_change_J=2e5, energy_residual_rel=1e-5)
    s.update({k: 1e5 for k in miclic.outputs.ENERGY_TERMS}, energy_thrust_J=8e5)
    s.update(over)
    return s


def fake_runs(**tmm_over):
    case = cc.baseline_case(1, short=True)
    hist = pd.DataFrame({"t": [0.0, 0.01, 0.02], "segments_deployed": [0, 0, 1], "tension_N": [40.0, 50.0, 60.0],
                         "x": [0.8, 0.9, 1.0], "y": [0.5, 0.6, 0.7], "tail_x": [0.0, 0.1, 0.2], "tail_y": [0.0, 0.05, 0.1]})
    return [cc.CaseRuns(case, {"tmm": cc.SolverRun("tmm", _summary(**tmm_over), hist, 0.1, 1e-3),
                               "exudyn": cc.SolverRun("exudyn", _summary(), hist.copy(), 10.0, 5e-4)})]


def test_tolerance_rules():
    rel = cc.Tolerance("rel", measured=1e-4, margin=2.0)
    assert rel.passes(100.02, 100.0) and not rel.passes(100.03, 100.0)
    assert rel.passes(math.nan, math.nan) and not rel.passes(1.0, math.nan) and not rel.passes(math.nan, 1.0)
    assert cc.Tolerance("exact").passes(150, 150) and not cc.Tolerance("exact").passes(149, 150)
    share = cc.Tolerance("of_thrust", measured=1e-3, margin=1.0)
    assert share.passes(1000.0, 0.0, scale=1e6) and not share.passes(1001.0, 0.0, scale=1e6)
    with pytest.raises(AssertionError, match="margin"):
        cc.Tolerance("rel", measured=1e-4, margin=6.0)  # the project allows at most 5


def test_every_summary_output_and_ledger_term_is_compared():
    table = cc.compare(fake_runs())
    assert list(table.columns) == cc.TABLE_COLUMNS and table.passed.all()
    compared = {q.split(" (")[0] for q in table.quantity}
    not_compared = {"status", "burnout_time_s", "energy_drift_rel", "end_time_s", "rest_time_s", "energy_residual_rel"}
    assert set(miclic.SUMMARY_KEYS) - not_compared <= compared
    assert {"status", "energy_residual_rel", "history tension_N", "history x", "history y", "history tail_x deploying",
            "history tail_y deploying"} <= compared


@pytest.mark.parametrize("over, failing", [
    ({"range_m": 140.0 * (1 + 1e-3)}, "range_m"),
    ({"segments_at_burnout": 85}, "segments_at_burnout"),
    ({"laydown_far_m": 142.2}, "laydown_far_m"),
    ({"energy_ground_J": 1e5 + 0.01 * 8e5}, "energy_ground_J"),
    ({"status": "diverged"}, "status (diverged / ok)"),
    ({"peak_arrest_force_N": math.nan}, "peak_arrest_force_N"),  # NaN where the reference has a number
    ({"arrest_broken": True}, "arrest_broken"),
    ({"energy_residual_rel": 1e-3}, "energy_residual_rel (tmm)"),
])
def test_a_wrong_value_fails_its_row_and_only_its_row(over, failing):
    table = cc.compare(fake_runs(**over))
    assert table.loc[~table.passed, "quantity"].tolist() == [failing]
    assert "**FAIL**" in cc.to_markdown(table) and "1 row(s) FAIL" in cc.headline(table)


def test_history_difference_drops_events_and_fails_on_one_sided_nan():
    a = pd.DataFrame({"t": [0.0, 0.01, 0.02, 0.03], "segments_deployed": [0, 1, 1, 2], "v": [0.0, 1.0, 2.0, 3.0]})
    b = pd.DataFrame({"t": [0.0, 0.01, 0.0200000001, 0.03], "segments_deployed": [0, 0, 1, 2], "v": [0.0, 9.0, 2.5, 3.0]})
    d, n, dropped = cc.max_history_difference(a, b, "v")
    assert (d, n, dropped) == (pytest.approx(0.5), 3, 1)  # the sample at 0.01 s: n differs, dropped
    d, n, dropped = cc.max_history_difference(a, b, "v", drop_near=[0.02], window=1e-3)
    assert (d, n, dropped) == (0.0, 2, 2)
    b.loc[3, "v"] = math.nan
    assert cc.max_history_difference(a, b, "v")[0] == math.inf


def test_chain_rows_fail_when_a_side_diverged():
    case = cc.chain_case(10)
    h = pd.DataFrame({"t": [0.0, 0.01], "phi_1": [0.0, -0.1], "phi_10": [0.0, -0.2]})
    ok = {"status": "t_max", "energy_drift_rel": 1e-10}
    for status, passes in (("t_max", True), ("diverged", False)):
        runs = [cc.CaseRuns(case, {"tmm": cc.SolverRun("tmm", dict(ok, status=status), h, 0.1, 1e-3),
                                   "kane": cc.SolverRun("kane", ok, h, 1.0, 1e-3)})]
        phi = cc.compare(runs).query("quantity.str.startswith('phi')", engine="python")
        assert phi.passed.all() == passes


def cli_args(tmp_path, *extra):
    p = argparse.ArgumentParser()
    cmd.add_arguments(p)
    return p.parse_args(["--quick", "-o", str(tmp_path), *extra])


def test_cli_exits_non_zero_on_a_failed_row(tmp_path, monkeypatch):
    monkeypatch.setattr(cc, "run_cases", lambda *a, **k: fake_runs(range_m=150.0))
    assert cmd.main(cli_args(tmp_path)) == 1
    table = pd.read_csv(tmp_path / "crosscheck.csv")
    assert (~table.passed).sum() == 1 and (tmp_path / "crosscheck.md").is_file()
    monkeypatch.setattr(cc, "run_cases", lambda *a, **k: fake_runs())
    assert cmd.main(cli_args(tmp_path)) == 0


def test_case_names():
    assert cc.case_by_name("chain_25").scenario.outputs.phi_segments == (1, 25)
    assert cc.case_by_name("baseline_case3").scenario.pullout.beta == 0.5
    short = cc.case_by_name("paper_case3_short")
    assert short.scenario.line.n_segments == 30 and short.scenario.pullout.beta == 0.25
    with pytest.raises(miclic.ScenarioError, match="chain_<N>"):
        cc.case_by_name("paper_case9x")


def test_sweep_crosscheck_picks_runs_that_are_not_ok():
    table = pd.DataFrame({"status": ["ok"] * 20 + ["diverged", "t_max"] + ["ok"] * 8})
    picks = cc.pick_points(table, 4)
    assert len(picks) == 4 and set(picks.status) == {"ok", "diverged", "t_max"}
    assert set(cc.pick_points(table.iloc[:20], 3).status) == {"ok"}
    with pytest.raises(miclic.ScenarioError, match="between 1 and the 30 runs"):
        cc.pick_points(table, 31)


def test_timing_and_plots(tmp_path):
    import tmm_taichi  # noqa: F401 -- a broken install must fail here, not skip

    df = cc.timing(ns=(3, 6), t_max=0.005, batch=4)
    assert set(df.solver) == {"tmm", "tmm_batch", "kane", "exudyn"}
    assert (df.s_per_step > 0).all() and (df.steps == 5).all()
    cc.plot_timing(df, path=tmp_path / "t.png", n_min=1)
    h = pd.DataFrame({"t": np.linspace(0, 1, 5), "phi_1": np.zeros(5), "phi_50": np.ones(5)})
    cc.plot_phi({"tmm": h, "kane": h}, path=tmp_path / "p.png")
    assert (tmp_path / "t.png").stat().st_size > 1000 and (tmp_path / "p.png").stat().st_size > 1000


# -- the real solvers: one full flight in the default run ----------------------------------------
@pytest.fixture(scope="module")
def quick_runs():
    """chain N = 10 (TMM, Kane, Exudyn) and baseline case 1, a full 150-segment flight through
    full deployment and the arrest to the impact (TMM and Exudyn at its default step)."""
    return cc.run_cases(cc.quick_cases())


def test_quick_cases_meet_the_strict_tolerances(quick_runs):
    t = cc.compare(quick_runs)
    assert set(t.case) == {"chain_10", "baseline_case1"}
    failed = t.loc[~t.passed, ["case", "quantity", "reference", "abs_diff", "kind", "measure", "tolerance"]]
    assert failed.empty, failed.to_string()
    flight = quick_runs[1].runs
    assert flight["tmm"].summary["segments_deployed"] == flight["exudyn"].summary["segments_deployed"] == 150
    assert not math.isnan(flight["exudyn"].summary["peak_arrest_force_N"])


@pytest.mark.parametrize("perturbation", [
    {"line.cn": 1.2 * 1.02},            # line drag +2 %
    {"rocket.x_cg": 0.81},              # centre of mass 1 cm aft
    {"rocket.inertia": 12.8 * 1.05, "rocket.inertia_burnout": 9.6 * 1.05},  # pitch inertia +5 %
    {"line.sections[1].linear_mass": 0.5 * 1.05},  # rope mass +5 %
    {"environment.air_density": 1.225 * 1.01},     # air density +1 %
])
def test_a_perturbed_tmm_fails_against_the_unperturbed_reference(quick_runs, perturbation):
    """The comparison is only trusted because it fails on a deliberately wrong model."""
    flight = quick_runs[1]
    wrong = miclic.apply_overrides(flight.case.scenario, perturbation)
    runs = [cc.CaseRuns(flight.case, {"tmm": cc.run_tmm(wrong), "exudyn": flight.runs["exudyn"]})]
    t = cc.compare(runs)
    assert (~t.passed).sum() >= 1, t[["quantity", "kind", "measure", "tolerance"]].to_string()


@pytest.mark.slow
def test_all_cases_meet_the_strict_tolerances():
    t = cc.compare(cc.run_cases(cc.default_cases()))
    failed = t.loc[~t.passed, ["case", "quantity", "reference", "abs_diff", "kind", "measure", "tolerance"]]
    assert failed.empty, failed.to_string()
