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
             laydown_far_m=142.0, laydown_straightness=0.97, laydown_max_height_m=2.3, impact_z_m=2.4,
             laydown_offset_min_m=0.9, laydown_offset_max_m=2.4, laydown_offset_max_abs_m=2.4,
             energy_mechanical_change_J=2e5, energy_residual_rel=1e-5)
    s.update({k: 1e5 for k in miclic.outputs.ENERGY_TERMS}, energy_thrust_J=8e5)
    s.update(over)
    return s


def _history():
    return pd.DataFrame({"t": [0.0, 0.01, 0.02, 0.03], "segments_deployed": [0, 0, 1, 1],
                         "tension_N": [40.0, 50.0, 60.0, 70.0], "x": [0.8, 0.9, 1.0, 1.1], "y": [0.5, 0.6, 0.7, 0.8],
                         "z": [0.0, 0.01, 0.02, 0.03], "tail_x": [0.0, 0.1, 0.2, 0.3], "tail_y": [0.0, 0.05, 0.1, 0.15],
                         "tail_z": [0.0, 0.0, 0.01, 0.02]})


def fake_runs(case_name="baseline_case1", ref_over=None, tmm_hist=None, **tmm_over):
    case = cc.case_by_name(case_name)
    return [cc.CaseRuns(case, {"tmm": cc.SolverRun("tmm", _summary(**tmm_over), _history() if tmm_hist is None else tmm_hist,
                                                   0.1, 1e-3),
                               "exudyn": cc.SolverRun("exudyn", _summary(**(ref_over or {})), _history(), 10.0, 5e-4)})]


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
    assert {"status", "energy_residual_rel", "history tension_N", "history x", "history y", "history z",
            "history tail_x deploying", "history tail_y deploying", "history tail_z deploying"} <= compared
    assert {"impact_z_m", "laydown_offset_min_m", "laydown_offset_max_m", "laydown_offset_max_abs_m"} <= compared
    assert not any("freed" in q for q in compared)  # no rope broke: no freed-tail rows


def test_a_broken_rope_adds_the_freed_tail_rows_after_the_break():
    broke = dict(arrest_broken=True, arrest_break_time_s=0.015)
    t = cc.compare(fake_runs(ref_over=broke, **broke))
    freed = t[t.quantity.str.contains("freed")]
    assert len(freed) == 2 and freed.passed.all()  # x and y (no case measures a freed tail_z)
    assert freed.quantity.str.contains("max over 2 samples").all()  # t = 0.02, 0.03 s are after the break
    wrong = _history()
    wrong.loc[1, "tail_z"] = 1.0  # before the break: not a freed-tail sample (the deploying row sees it)
    t = cc.compare(fake_runs(ref_over=broke, tmm_hist=wrong, **broke))
    assert t.loc[~t.passed, "quantity"].str.startswith("history tail_z deploying").tolist() == [True]
    wrong.loc[3, "tail_y"] = 1.0
    t = cc.compare(fake_runs(ref_over=broke, tmm_hist=wrong, **broke))
    assert t.quantity[~t.passed].str.contains("tail_y freed").any()


def test_every_case_is_held_to_its_tolerance_set():
    assert cc.case_by_name("baseline_case1_crosswind").tolerance_set == "full_line"
    assert cc.case_by_name("baseline_case1_short_tailwind").tolerance_set == "short_line"
    assert cc.case_by_name("baseline_case1_rope_break").tolerance_set == "rope_break"
    for name, over in cc.SET_OVERRIDES.items():
        flight, history = cc.tolerance_set(name)
        assert set(flight) == set(cc.FLIGHT_TOLERANCES) and set(history) == set(cc.HISTORY_TOLERANCES)
        assert cc.MEASURED_ON[name], f"{name}: say which cases and steps it was measured on"
        for q, tol in over.items():
            assert tol.note, f"{name} {q}: an override says why it differs from the full line"
            assert tol.margin <= cc.tolerances.MAX_MARGIN and tol.measured > 0
    # a short-line case is held to its set: a range 1e-4 off passes there, not on the full line
    assert cc.compare(fake_runs("baseline_case1_short", range_m=140.0 * (1 + 1e-4))).passed.all()
    assert not cc.compare(fake_runs("baseline_case1", range_m=140.0 * (1 + 1e-4))).passed.all()


@pytest.mark.parametrize("over, failing", [
    ({"range_m": 140.0 * (1 + 1e-3)}, "range_m"),
    ({"segments_at_burnout": 85}, "segments_at_burnout"),
    ({"laydown_far_m": 142.2}, "laydown_far_m"),
    ({"impact_z_m": 2.41}, "impact_z_m"),
    ({"laydown_offset_max_m": 2.41, "laydown_offset_max_abs_m": 2.41}, "laydown_offset_max_m"),
    ({"energy_ground_J": 1e5 + 0.01 * 8e5}, "energy_ground_J"),
    ({"status": "diverged"}, "status (diverged / ok)"),
    ({"peak_arrest_force_N": math.nan}, "peak_arrest_force_N"),  # NaN where the reference has a number
    ({"arrest_broken": True}, "arrest_broken"),
    ({"energy_residual_rel": 1e-3}, "energy_residual_rel (tmm)"),
])
def test_a_wrong_value_fails_its_row_and_only_its_row(over, failing):
    table = cc.compare(fake_runs(**over))
    expected = [failing] + (["laydown_offset_max_abs_m"] if failing == "laydown_offset_max_m" else [])
    assert table.loc[~table.passed, "quantity"].tolist() == expected
    assert "**FAIL**" in cc.to_markdown(table) and f"{len(expected)} row(s) FAIL" in cc.headline(table)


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


def test_cli_rejects_a_step_study_of_a_case_not_run(tmp_path, monkeypatch):
    monkeypatch.setattr(cc, "run_cases", lambda *a, **k: fake_runs())
    assert cmd.main(cli_args(tmp_path, "--step-study-cases", "paper_case4")) == 2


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
    wind = cc.case_by_name("baseline_case2_short_headwind")
    assert wind.scenario.environment.wind == -5.0 and wind.scenario.thrust.name.startswith("case 2") and wind.scenario.line.n_segments == 30
    az = cc.case_by_name("baseline_case1_azimuth").scenario
    assert (az.environment.crosswind, az.launch.azimuth_deg, az.line.n_segments) == (-5.0, 10.0, 150) and az.cross_range
    rest = cc.case_by_name("baseline_case1_short_rest")
    assert rest.is_ensemble and rest.scenario.integration.end == "rest"
    members = rest.ensemble.members(rest.scenario, reference=True)
    assert set(rest.ensemble.reference_values) <= set(rest.ensemble.values)  # paired by elevation
    assert [m.launch.elevation_deg for m in members] == list(rest.ensemble.reference_values)
    for bad in ("paper_case9x", "paper_case5", "baseline_case1_gale", "baseline_case1_short_"):
        with pytest.raises(miclic.ScenarioError, match="chain_<N>"):
            cc.case_by_name(bad)


def test_default_cases_are_the_documented_ones():
    names = [c.name for c in cc.default_cases()]
    assert names == ["chain_10", *cc.V3_CASES, *cc.V4_CASES, *cc.INPUT_CASES, *cc.LANDED_CASES]
    landed = cc.case_by_name("baseline_case1_landed")
    assert landed.tolerance_set == "landed" and landed.scenario.integration.end == "landed"
    full_v4 = [cc.case_by_name(n) for n in cc.V4_CASES]
    assert all(c.scenario.cross_range and c.scenario.line.n_segments == 150 for c in full_v4)
    p = cc.case_by_name("baseline_case1_crosswind_profile").scenario.environment
    assert (p.crosswind, p.wind_profile_exponent) == (5.0, 1 / 7)


def test_ensemble_statistics_pass_one_distribution_and_fail_a_shift():
    rng = np.random.default_rng(1)
    a, b = rng.normal(20.0, 2.0, 32), rng.normal(20.0, 2.0, 8)
    st = cc.ensemble_statistics(a, b)
    assert st["p_mean"] > cc.ENSEMBLE_ALPHA and st["p_spread"] > cc.ENSEMBLE_ALPHA
    assert cc.ensemble_statistics(a, b + 6.0)["p_mean"] < cc.ENSEMBLE_ALPHA  # 3 sd shift
    assert cc.ensemble_statistics(a, 20.0 + 8.0 * (b - 20.0))["p_spread"] < cc.ENSEMBLE_ALPHA  # 8x the spread
    with pytest.raises(ValueError):
        cc.ensemble_statistics(a, [1.0, math.nan, 2.0, 3.0])


def _ensemble_runs(tmm_rest_x, ref_rest_x, ref_status="ok"):
    case = cc.case_by_name("baseline_case1_short_rest")
    vals, ref_vals = case.ensemble.values, case.ensemble.reference_values

    def table(values, rest_x, status):
        return pd.DataFrame({"value": values, "status": status, "rocket_rest_x_m": rest_x,
                             "rest_time_s": 10.0 + 0.1 * np.sin(np.arange(len(values))),
                             "range_m": 25.0, "flight_time_s": 2.28})

    rng = np.random.default_rng(2)
    a = table(vals, tmm_rest_x + rng.normal(0, 1.5, len(vals)), "ok")
    b = table(ref_vals, ref_rest_x + rng.normal(0, 1.5, len(ref_vals)), ref_status)
    return [cc.CaseRuns(case, {"tmm": cc.SolverRun("tmm", {}, None, 1.0, 1e-3, a),
                               "exudyn": cc.SolverRun("exudyn", {}, None, 100.0, 5e-4, b)})]


def test_an_ensemble_is_compared_on_statistics_and_fails_a_shifted_mean():
    t = cc.compare(_ensemble_runs(20.0, 20.0))
    assert t.passed.all() and len(t) == 7, t[["quantity", "measure", "passed"]].to_string()
    assert t.quantity.str.contains("not converged pointwise").sum() == 4
    failed = cc.compare(_ensemble_runs(20.0, 26.0))
    assert failed.loc[~failed.passed, "quantity"].str.startswith("rocket_rest_x_m mean").tolist() == [True]
    status = ["ok"] * 7 + ["t_max"]
    assert not cc.compare(_ensemble_runs(20.0, 20.0, status)).passed.iloc[0]  # a member not at rest fails


def test_sweep_crosscheck_picks_runs_that_are_not_ok():
    table = pd.DataFrame({"status": ["ok"] * 20 + ["diverged", "t_max"] + ["ok"] * 8})
    picks = cc.pick_points(table, 4)
    assert len(picks) == 4 and set(picks.status) == {"ok", "diverged", "t_max"}
    assert set(cc.pick_points(table.iloc[:20], 3).status) == {"ok"}
    with pytest.raises(miclic.ScenarioError, match="between 1 and the 30 runs"):
        cc.pick_points(table, 31)


def _png_drawn(path, fig):
    """The PNG at `path` is `fig` as returned (the lines checked against the data), rendered
    again at the same 120 dpi, pixel for pixel, and not blank."""
    import io

    from matplotlib.image import imread

    img = imread(path)
    again = io.BytesIO()
    fig.savefig(again, format="png", dpi=120)
    np.testing.assert_array_equal(img, imread(io.BytesIO(again.getvalue()), format="png"), err_msg=str(path))
    ink = (img[..., :3] < 0.9).any(axis=2).mean()  # pixels darker than near-white
    assert ink > 0.01, (path, ink)


def test_timing_and_plots(tmp_path):
    """The timing table and the two figures drawn from it, checked by what they plot: one log-log
    line per solver through its (N, s per step), labelled with its fitted slope; one panel of
    phi_k(t) per k with one line per solver. Fails on (spot-checked): plot_timing's line drawn
    against the step count instead of N, plot_phi drawing phi_1 in every panel, and the PNG
    saved before the lines are drawn (empty axes)."""
    import tmm_taichi  # noqa: F401 -- a broken install must fail here, not skip

    df = cc.timing(ns=(3, 6), t_max=0.005, batch=4)
    assert set(df.solver) == {"tmm", "tmm_batch", "kane", "exudyn"}
    assert (df.s_per_step > 0).all() and (df.steps == 5).all()
    fig = cc.plot_timing(df, path=tmp_path / "t.png", n_min=1)
    (ax,) = fig.axes
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    slopes = cc.fitted_slopes(df, 1)
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert len(lines) == 4
    for solver, g in df.groupby("solver", sort=False):
        line = lines[f"{cc.LABELS[solver]}: slope {slopes[solver]:.2f}"]
        np.testing.assert_array_equal(line.get_xdata(), g.n_segments)
        np.testing.assert_array_equal(line.get_ydata(), g.s_per_step)
    _png_drawn(tmp_path / "t.png", fig)
    t = np.linspace(0, 1, 5)
    tmm_h = pd.DataFrame({"t": t, "phi_1": 0.1 * t, "phi_50": 0.2 + 0.3 * t})
    kane_h = pd.DataFrame({"t": t, "phi_1": -0.1 * t, "phi_50": 0.5 - t})
    fig = cc.plot_phi({"tmm": tmm_h, "kane": kane_h}, path=tmp_path / "p.png")
    assert len(fig.axes) == 2
    for ax, k in zip(fig.axes, (1, 50)):
        assert ax.get_ylabel() == f"phi_{k} (rad)"
        got = {line.get_label(): line for line in ax.get_lines()}
        assert set(got) == {"tmm", "kane"}
        for solver, h in (("tmm", tmm_h), ("kane", kane_h)):
            np.testing.assert_array_equal(got[solver].get_xdata(), t)
            np.testing.assert_array_equal(got[solver].get_ydata(), h[f"phi_{k}"])
    _png_drawn(tmp_path / "p.png", fig)


# -- the real solvers: the default run's cases -------------------------------------------------
@pytest.fixture(scope="module")
def quick_runs():
    """chain N = 10 (TMM, Kane, Exudyn) and the 20 m + 10 m line of baseline case 1 in a 5 m/s
    cross-wind with the launcher turned 5 deg into it: a flight in space through full deployment,
    the rope's catch under thrust and the rocket's flip, to the impact (TMM and about 30 s of
    Exudyn). The full-line cases are slow: tests/test_crosscheck_cases.py."""
    return cc.run_cases(cc.quick_cases())


def test_quick_cases_meet_the_strict_tolerances(quick_runs):
    t = cc.compare(quick_runs)
    assert set(t.case) == {"chain_10", "baseline_case1_short_crosswind_azimuth"}
    failed = t.loc[~t.passed, ["case", "quantity", "reference", "abs_diff", "kind", "measure", "tolerance"]]
    assert failed.empty, failed.to_string()
    flight = quick_runs[1].runs
    for run in flight.values():
        s = run.summary
        assert s["segments_deployed"] == 30 and not math.isnan(s["peak_arrest_force_N"])
        assert s["impact_z_m"] < -1.0 and run.history["z"].abs().max() > 1.0  # out of the plane: v4 rows that mean something


V4_ROWS = ("impact_z_m", "laydown_offset_min_m", "laydown_offset_max_m", "laydown_offset_max_abs_m", "history z",
           "history tail_z deploying")


@pytest.mark.parametrize("perturbation", [
    {"line.cn": 1.2 * 1.02},            # line drag +2 %
    {"rocket.x_cg": 0.81},              # centre of mass 1 cm aft
    {"rocket.inertia": 12.8 * 1.05, "rocket.inertia_burnout": 9.6 * 1.05},  # pitch inertia +5 %
    {"line.sections[1].linear_mass": 0.5 * 1.05},  # rope mass +5 %
    {"environment.air_density": 1.225 * 1.01},     # air density +1 %
    {"environment.crosswind": 5.0 * 1.02},         # cross-wind +2 %: must fail the version 4 rows
])
def test_a_perturbed_tmm_fails_against_the_unperturbed_reference(quick_runs, perturbation):
    """The comparison is only trusted because it fails on a deliberately wrong model."""
    flight = quick_runs[1]
    wrong = miclic.apply_overrides(flight.case.scenario, perturbation)
    runs = [cc.CaseRuns(flight.case, {"tmm": cc.run_tmm(wrong), "exudyn": flight.runs["exudyn"]})]
    t = cc.compare(runs)
    failed = t.quantity[~t.passed].map(lambda q: q.split(" (")[0])
    assert len(failed) >= 1, t[["quantity", "kind", "measure", "tolerance"]].to_string()
    if "environment.crosswind" in perturbation:
        assert set(failed) & set(V4_ROWS), failed.tolist()


def test_the_ensemble_criterion_on_tmm_alone_passes_a_step_change_and_fails_a_wrong_rope(tmm):
    """Runs to rest compared as distributions (real TMM flights, chaotic after the impact): the
    reference's eight members flown by TMM at half the step pass against TMM's 32; flown with the
    rope giving back 40 % of its energy instead of 50 % they fail the converged rows of the impact
    (the rope recoils before it). The mean rest x sees the wrong rope only weakly with model
    version 5 (Welch p = 0.020 against the criterion's 0.0025: means 23.1 against 20.6 m; version
    4 failed it): the rest phase is chaotic and not even monotonic in the energy return (e_a = 0.3:
    p = 1e-4; 0.2: p = 0.96), which is why the ensemble rows are the weak evidence of the two."""
    case = cc.case_by_name("baseline_case1_short_rest")
    a = cc.run_ensemble_tmm(case)
    vals = list(case.ensemble.reference_values)

    def members(over):
        sc = miclic.apply_overrides(case.scenario, over)
        return tmm.simulate_batch(case.ensemble.members(sc, reference=True)).summary.assign(value=vals)

    paired = {q: cc.tolerance_set("short_line")[0][q] for q in cc.PAIRED_QUANTITIES}
    half = cc.compare_ensemble_summaries(case.name, a.members, members({"integration.dt": 5e-4}), "tmm dt/2")
    assert all(r["passed"] for r in half), [(r["quantity"], r["measure"]) for r in half]
    wrong = cc.compare_ensemble_summaries(case.name, a.members, members(cc.WRONG_MODEL), "tmm wrong", paired=paired)
    failed = [r["quantity"].split(" (")[0] for r in wrong if not r["passed"]]
    assert "range_m" in failed and "flight_time_s" in failed, [(r["quantity"], r["measure"]) for r in wrong]
    rest_mean = next(r for r in wrong if r["quantity"].startswith("rocket_rest_x_m mean"))
    assert rest_mean["measure"] < 0.05  # weak evidence, not a failure at ENSEMBLE_ALPHA (see above)
