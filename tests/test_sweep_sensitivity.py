"""Sensitivity designs (sobol, morris) and their analysis: the estimators on a function with known
indices (Ishigami), real TMM sweeps whose answer is known (an axis that does nothing, an output
that depends on one axis, a dominant input for Morris), failed runs reported and never dropped,
the interval warning, the shared sampling module, and bad design parameters as one-line errors."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import sweeps
from conftest import short_line
from miclic import ScenarioError
from miclic.outputs import SUMMARY_KEYS
from sweeps import storage
from sweeps.design import points, to_values
from sweeps.sensitivity import MAX_WIDTH, analyze, write_sensitivity
from figure_checks import assert_plotted


def write(tmp_path, text: str, name: str = "sweep.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


# -- the estimators on a known function -----------------------------------------------------------
# Ishigami, f = sin x1 + a sin^2 x2 + b x3^4 sin x1 on [-pi, pi]^3 with a = 7, b = 0.1, and a
# fourth input that does not enter: S1 = (0.3139, 0.4424, 0, 0), ST = (0.5576, 0.4424, 0.2437, 0)
# (Saltelli et al. 2008, Global Sensitivity Analysis: The Primer, section 2.9). The axes are
# scenario fields mapped onto [-pi, pi], so the design, the table and the analysis are the real ones.
ISHIGAMI_AXES = (("pullout.beta", 0.5, 1.0), ("line.cn", 0.6, 2.0), ("line.ct", 0.0, 0.15),
                 ("rocket_aero.cd0", 0.2, 1.0))
ISHIGAMI_S1 = (0.3139, 0.4424, 0.0, 0.0)
ISHIGAMI_ST = (0.5576, 0.4424, 0.2437, 0.0)
ISHIGAMI_S2 = ((("pullout.beta", "line.ct"), 0.2437), (("pullout.beta", "line.cn"), 0.0))
# What N = 1024 gives: the rms error of each estimate over design seeds 1 to 40 (the tests use
# seed 3), measured by test_the_stated_estimator_errors_are_measured (marked slow). The dummy's
# indices are exactly 0. On 2 x1 + x2 the estimates err by 8.7e-4 (S1 of x1) and 3.9e-5 (ST of x2).
RMS_S1 = (0.0099, 0.0047, 0.0078, 0.0)
RMS_ST = (0.0105, 0.0037, 0.0029, 0.0)
RMS_S2 = (0.0122, 0.0125)
RMS_LINEAR = (8.7e-4, 3.9e-5)
#: An estimate within this many rms errors of the known value (a normal error's 99.7 %).
WITHIN = 3.0


def ishigami_sweep(tmp_path, kind="sobol", samples=1024, extra="", seed=3):
    axes = "".join(f'[[axes]]\nkey = "{k}"\nbounds = [{lo}, {hi}]\n' for k, lo, hi in ISHIGAMI_AXES)
    text = f'name = "ishigami"\nbase = "baseline"\n[design]\nkind = "{kind}"\nsamples = {samples}\nseed = {seed}\n' \
           f'outputs = ["range_m", "peak_tension_N"]\n{extra}\n{axes}'
    return sweeps.load_sweep(write(tmp_path, text, f"ishigami_{kind}_{samples}.toml"))


def synthetic_table(defn) -> pd.DataFrame:
    """The sweep's results table with the Ishigami function as range_m and 2 x1 + x2 as peak_tension_N."""
    table = points(defn).reset_index()
    x = [(-math.pi + 2 * math.pi * (table[k] - lo) / (hi - lo)).to_numpy() for k, lo, hi in ISHIGAMI_AXES]
    for key in SUMMARY_KEYS:
        table[key] = np.nan
    table["status"] = "ok"
    table["range_m"] = np.sin(x[0]) + 7 * np.sin(x[1]) ** 2 + 0.1 * x[2] ** 4 * np.sin(x[0])
    table["peak_tension_N"] = 2 * x[0] + x[1]
    table["error"] = ""
    return table[storage.result_columns(defn)]


def _ishigami_errors(defn):
    """The analysis of the synthetic table, and its errors against the known indices: S1 and ST
    per input, S2 per ISHIGAMI_S2 pair, and S1 of x1 and ST of x2 on the additive output."""
    res = analyze(synthetic_table(defn), defn)
    got = res.table("range_m").set_index("input").loc[[k for k, _, _ in ISHIGAMI_AXES]]
    s2 = res.second_order[res.second_order.output == "range_m"].set_index(["input", "input_2"])["S2"]
    lin = res.table("peak_tension_N").set_index("input")
    return (res, got.S1.to_numpy() - ISHIGAMI_S1, got.ST.to_numpy() - ISHIGAMI_ST,
            np.array([s2[pair] - known for pair, known in ISHIGAMI_S2]),
            np.array([lin.loc["pullout.beta", "S1"] - 0.8, lin.loc["line.cn", "ST"] - 0.2]))


def test_sobol_indices_of_the_ishigami_function_and_a_dummy_input(tmp_path):
    defn = ishigami_sweep(tmp_path, extra="second_order = true")
    assert defn.n_runs == 1024 * (2 * 4 + 2)
    res, e1, et, e2, elin = _ishigami_errors(defn)
    got = res.table("range_m").set_index("input").loc[[k for k, _, _ in ISHIGAMI_AXES]]
    # within 3 rms errors of N = 1024 (seed 3 errs by 0.7 to 2.4 rms), and within the 95 %
    # interval, whose bootstrap half-widths (0.03 to 0.09) are 5 to 6 times the rms: the
    # bootstrap takes the points as independent, and scrambled Sobol' points do better
    np.testing.assert_array_less(np.abs(e1), WITHIN * np.array(RMS_S1) + 1e-15)
    np.testing.assert_array_less(np.abs(et), WITHIN * np.array(RMS_ST) + 1e-15)
    np.testing.assert_array_less(np.abs(e2), WITHIN * np.array(RMS_S2))  # x1 x3 interact, x1 x2 do not
    assert np.all(np.abs(e1) <= got.S1_conf.to_numpy()) and np.all(np.abs(et) <= got.ST_conf.to_numpy())
    dummy = got.loc["rocket_aero.cd0"]
    # an input that does not enter: its runs are bit-identical to their base rows, so ST = S1 = 0
    # exactly (a check against its interval would compare 0 with 0)
    assert dummy.ST == 0.0 and dummy.S1 == 0.0
    # an additive output: 2 x1 + x2 apportions 4/5 and 1/5 of its variance (seed 3 errs by 4.6e-7
    # and 1.1e-7, the rms by 8.7e-4 and 3.9e-5)
    np.testing.assert_array_less(np.abs(elin), WITHIN * np.array(RMS_LINEAR))
    # the S1 interval of x1 is wider than 0.1 at N = 1024: a warning with the samples it needs
    (warn,) = [w for w in res.warnings if w.startswith("range_m:")]
    width, n = _widest(res, "range_m")
    need = 2 ** math.ceil(math.log2(1024 * (width / MAX_WIDTH) ** 2))
    assert f"samples = {need} (N; {need * 10} runs) instead of 1024" in warn and f"width {width:.3f}" in warn


@pytest.mark.slow
def test_the_stated_estimator_errors_are_measured(tmp_path):
    """RMS_S1, RMS_ST, RMS_S2 and RMS_LINEAR are the rms errors over design seeds 1 to 40 (2 s a seed)."""
    errs = [_ishigami_errors(ishigami_sweep(tmp_path, extra="second_order = true", seed=s))[1:] for s in range(1, 41)]
    for k, stated in enumerate((RMS_S1, RMS_ST, RMS_S2, RMS_LINEAR)):
        rms = np.sqrt(np.mean([e[k] ** 2 for e in errs], axis=0))
        # two significant digits stated, so 6 % (of 0.0047, 0.0029 rounded)
        assert rms == pytest.approx(stated, rel=0.06, abs=1e-12), (k, rms)


def _widest(res, out):
    t = res.table(out)
    w = [2 * c for c in (*t.S1_conf, *t.ST_conf)]
    s2 = res.second_order
    if s2 is not None:
        w += list(2 * s2[s2.output == out].S2_conf)
    return max(w), len(w)


def test_morris_ranks_the_ishigami_inputs(tmp_path):
    defn = ishigami_sweep(tmp_path, kind="morris", samples=64, extra="levels = 4")
    assert defn.n_runs == 64 * 5
    res = analyze(synthetic_table(defn), defn)
    t = res.table("range_m")
    # mu* ranks x1 and x2 (strong) above x3 (interaction only) above the dummy, which is exactly 0
    assert set(t.input[:2]) == {"pullout.beta", "line.cn"} and list(t.input[2:]) == ["line.ct", "rocket_aero.cd0"]
    assert t.iloc[-1].mu_star == 0.0 and t.iloc[-1].sigma == 0.0
    assert t.iloc[2].sigma > t.iloc[2].mu_star  # x3 acts through x1 (its effect changes sign): sigma > mu*


def test_failed_runs_are_reported_never_dropped(tmp_path):
    defn = ishigami_sweep(tmp_path, samples=64)
    table = synthetic_table(defn)
    table.loc[[5, 17], "status"] = "diverged"  # finite numbers of a diverged run are not a flight's result
    table.loc[40, "range_m"] = np.nan  # an output that stayed NaN in an ok run
    res = analyze(table, defn)
    assert res.statuses == {"ok": 64 * 6 - 2, "diverged": 2}
    assert res.refused["range_m"].startswith("3 of 384 runs have no finite range_m (2 diverged, 1 ok; sim_id 5, 17, 40)")
    assert res.refused["peak_tension_N"].startswith("2 of 384 runs have no finite peak_tension_N (2 diverged; sim_id 5, 17)")
    assert res.analysed == () and res.indices.empty
    table.loc[[5, 17], "status"] = "ok"
    res = analyze(table, defn)
    assert res.analysed == ("peak_tension_N",) and list(res.refused) == ["range_m"]
    # design.nan_as: the NaN of the ok run stands for a number (counted); diverged runs still refuse
    filled = sweeps.sweep_from_dict({**_toml(defn), "design": {**_toml(defn)["design"], "nan_as": {"range_m": 0.0}}})
    assert filled.fingerprint == defn.fingerprint  # an analysis setting: resume re-analyses, flies nothing
    res = analyze(table, filled)
    assert res.substituted == {"range_m": (1, 0.0)} and res.analysed == ("range_m", "peak_tension_N")
    by_hand = table.copy()
    by_hand.loc[40, "range_m"] = 0.0
    pd.testing.assert_frame_equal(res.indices, analyze(by_hand, defn).indices)
    table.loc[5, "status"] = "diverged"
    assert analyze(table, filled).refused["range_m"].startswith("1 of 384 runs have no finite range_m (1 diverged; sim_id 5)")
    table.loc[5, "status"] = "ok"
    # a constant output has nothing to apportion
    table["peak_tension_N"] = 7.0
    assert "is 7 in every run: no variance" in analyze(table, defn).refused["peak_tension_N"]
    # a table that is not the design's (a row missing, or another design's points) is refused
    with pytest.raises(ScenarioError, match="needs every run of the design, sim_id 0 to 383"):
        analyze(table.drop(index=3), defn)
    other = synthetic_table(ishigami_sweep(tmp_path, samples=64, seed=4))
    with pytest.raises(ScenarioError, match="its values are not this design's points"):
        analyze(other, defn)


def test_a_study_analysed_on_its_first_rows_is_the_smaller_study(tmp_path):
    """by_samples analyses N = 256's table at 64, 128, 256: its N = 64 rows are exactly what a
    study drawn at N = 64 analyses to, and the intervals narrow with N."""
    from sweeps.sensitivity.by_samples import main, widest_by_samples
    table = synthetic_table(ishigami_sweep(tmp_path, samples=256))
    widest = widest_by_samples(table, ishigami_sweep(tmp_path, samples=256), smallest=64)
    assert list(widest["samples"].unique()) == [64, 128, 256] and set(widest["output"]) == {"range_m", "peak_tension_N"}
    alone = analyze(synthetic_table(ishigami_sweep(tmp_path, samples=64)), ishigami_sweep(tmp_path, samples=64))
    at64 = widest[(widest.samples == 64) & (widest.output == "range_m")].iloc[0]
    assert at64.widest_ST == 2 * alone.table("range_m")["ST_conf"].max() and at64.runs == 64 * (len(ISHIGAMI_AXES) + 2)
    st = widest[widest.output == "range_m"]["widest_ST"].to_numpy()
    assert st[0] > st[1] > st[2]
    with pytest.raises(ScenarioError, match="smallest = 512 is invalid"):
        widest_by_samples(table, ishigami_sweep(tmp_path, samples=256), smallest=512)
    assert main([str(tmp_path / "nowhere")]) == 2


def test_an_output_grouped_by_an_input_over_the_independent_draws(tmp_path):
    """by_input keeps A and B of each Saltelli block (2 N draws, no input value shared between
    two of them, as the one-at-a-time rows would share all but one) and bins them by quartile:
    the additive output 2 x1 + x2 has the quartile means 2 x (-3, -1, 1, 3) pi / 4."""
    from sweeps.sensitivity.by_input import binned, draws, main
    defn = ishigami_sweep(tmp_path, samples=256)
    table = synthetic_table(defn)
    d = draws(table, defn)
    assert len(d) == 2 * 256 and all(d[k].nunique() == len(d) for k, _, _ in ISHIGAMI_AXES)
    s2 = ishigami_sweep(tmp_path, samples=64, extra="second_order = true")  # 2 D + 2 runs a block, B still last
    d2 = draws(synthetic_table(s2), s2)
    assert len(d2) == 2 * 64 and all(d2[k].nunique() == len(d2) for k, _, _ in ISHIGAMI_AXES)
    got = binned(table, defn, "peak_tension_N", "pullout.beta")
    assert got["runs"].tolist() == [128] * 4 and got["input_low"].is_monotonic_increasing
    assert np.allclose(got["mean"], np.array([-3, -1, 1, 3]) * math.pi / 2, atol=0.06)
    share = binned(table, defn, "peak_tension_N", "pullout.beta", bins=1, above=0.0)["share_above"].iloc[0]
    assert share == (d["peak_tension_N"] > 0).mean() and 0.45 < share < 0.55  # 2 x1 + x2 > 0: half
    with pytest.raises(ScenarioError, match="input = 'thrust.scale' is invalid: must be one of pullout.beta"):
        binned(table, defn, "peak_tension_N", "thrust.scale")
    assert main([str(tmp_path / "nowhere"), "range_m", "pullout.beta"]) == 2


def test_the_report_tabulates_every_outputs_total_indices(tmp_path):
    """One table of ST +- conf, an input per row (the largest sum of ST first: Ishigami's x1,
    then x2, x3, the dummy at exactly 0), an output per column, in sensitivity.md."""
    from sweeps.sensitivity.report import markdown, total_indices
    defn = ishigami_sweep(tmp_path, samples=256)
    res = analyze(synthetic_table(defn), defn)
    table = total_indices(res).set_index("input")
    assert list(table.index) == ["pullout.beta", "line.cn", "line.ct", "rocket_aero.cd0"]
    assert list(table.columns) == ["range_m", "peak_tension_N"]
    x1 = res.table("range_m").set_index("input").loc["pullout.beta"]
    assert table.at["pullout.beta", "range_m"] == f"{x1.ST:.3f} ± {x1.ST_conf:.3f}"
    assert table.at["rocket_aero.cd0", "range_m"] == "0" and table.at["line.ct", "peak_tension_N"] == "0"
    assert f"| pullout.beta | {table.at['pullout.beta', 'range_m']} |" in markdown(res, defn)


def test_a_poorly_paired_sobol_design_is_flagged():
    """Few Sobol' points over many inputs pair an input's A and B columns badly (the shipped
    study's 15 planar inputs at N = 64: r = -0.74 for the 15th, thrust.scale): an output of that
    input alone then gets S1 near 1.7, and only the design check says so."""
    import tomllib
    data = tomllib.loads(sweeps.load_sweep("sweep_sensitivity_baseline").source_text)
    data["axes"] = [a for a in data["axes"] if a["key"] not in ("environment.crosswind", "launch.azimuth_deg")]
    assert len(data["axes"]) == 15 and data["axes"][-1]["key"] == "thrust.scale"
    data["design"] = {**data["design"], "samples": 64, "outputs": ["range_m"], "resamples": 100}
    del data["design"]["nan_as"]  # it names an output this test does not analyse
    defn = sweeps.sweep_from_dict(data)
    res = analyze(_linear(defn), defn)
    assert res.table("range_m").set_index("input").loc["thrust.scale", "S1"] > 1.5
    (warn,) = [w for w in res.warnings if w.startswith("design:")]
    assert "thrust.scale (r = -0.74)" in warn and "at N = 64" in warn
    data["design"]["samples"] = 256  # enough points: no warning, and S1 = 1
    defn = sweeps.sweep_from_dict(data)
    assert not [w for w in analyze(_linear(defn), defn).warnings if w.startswith("design:")]


def _linear(defn):
    table = points(defn).reset_index()
    for key in SUMMARY_KEYS:
        table[key] = np.nan
    table["status"], table["error"] = "ok", ""
    table["range_m"] = 100 * table["thrust.scale"]
    return table[storage.result_columns(defn)]


# -- the one sampling module ----------------------------------------------------------------------
DIST_AXES = """
[[axes]]
key = "environment.wind"
distribution = "normal"
mean = 0.0
std = 2.0
[[axes]]
key = "arrest.stiffness"
bounds = [2500.0, 10000.0]
distribution = "log-uniform"
[[axes]]
key = "launch.elevation_deg"
distribution = "normal"
mean = 35.0
std = 1.0
bounds = [34.0, 37.0]
[[axes]]
key = "thrust"
values = ["neutral", "regressive", "progressive"]
[[axes]]
key = "thrust.scale"
linspace = [0.95, 1.05, 3]
"""


def test_hypercube_draws_each_distribution_one_point_per_stratum(tmp_path):
    n = 60
    defn = sweeps.load_sweep(write(tmp_path, f'base = "baseline"\n[design]\nkind = "lhs"\nsamples = {n}\nseed = 5\n'
                                   + DIST_AXES))
    table = points(defn)
    wind, k, elev = defn.axes[:3]
    cdfs = {"environment.wind": stats.norm(0.0, 2.0).cdf,
            "arrest.stiffness": stats.loguniform(2500.0, 10000.0).cdf,
            "launch.elevation_deg": stats.truncnorm(-1.0, 2.0, loc=35.0, scale=1.0).cdf,
            "thrust.scale": lambda x: (x - 0.95) / 0.1}
    for key, cdf in cdfs.items():
        strata = np.floor(cdf(table[key].to_numpy()) * n + 1e-9).astype(int)
        assert sorted(strata) == list(range(n)), key  # exactly one point in each equal-probability stratum
    assert table["launch.elevation_deg"].between(34.0, 37.0).all()
    assert table["thrust"].value_counts().to_dict() == {"case 1 (neutral)": 20, "case 4 (regressive)": 20,
                                                        "case 3 (progressive)": 20}
    # the thrust scale survives a thrust-profile axis (the profile's curve is scaled again)
    scen = sweeps.build_scenarios(defn, table)
    for (_, row), sc in zip(table.iterrows(), scen):
        assert sc.thrust.scale == row["thrust.scale"] and sc.thrust.name == row["thrust"]
    assert sweeps.validate_points(defn, table) == n


def test_sobol_design_is_salibs_own_and_reproducible(tmp_path):
    from SALib.sample import sobol
    defn = ishigami_sweep(tmp_path, samples=32)
    table = points(defn)
    problem = {"num_vars": 4, "names": [k for k, _, _ in ISHIGAMI_AXES], "bounds": [[lo, hi] for _, lo, hi in ISHIGAMI_AXES]}
    direct = sobol.sample(problem, 32, calc_second_order=False, scramble=True, seed=3)
    np.testing.assert_allclose(table.to_numpy(dtype=float), direct, rtol=1e-11)
    assert points(defn).equals(table) and len(table) == defn.n_runs == 32 * 6
    # the normal quantile of a levels-free axis, and the levels of a levels axis, from one unit column
    u = np.array([0.1, 0.5, 0.99])
    wind = sweeps.load_sweep(write(tmp_path, 'base = "baseline"\n[design]\nkind = "lhs"\nsamples = 3\n' + DIST_AXES,
                                   "d.toml")).axes
    assert to_values(wind[0], u) == pytest.approx(list(stats.norm(0, 2).ppf(u)))
    assert to_values(wind[3], u) == ["case 1 (neutral)", "case 4 (regressive)", "case 3 (progressive)"]


def test_fingerprint_keeps_analysis_settings_out(tmp_path):
    a = ishigami_sweep(tmp_path, samples=32)
    b = sweeps.sweep_from_dict({**_toml(a), "design": {**_toml(a)["design"], "resamples": 200}})
    c = sweeps.sweep_from_dict({**_toml(a), "design": {**_toml(a)["design"], "seed": 4}})
    assert a.fingerprint == b.fingerprint != c.fingerprint  # resume may re-analyse, not re-sample
    m = ishigami_sweep(tmp_path, kind="morris", samples=8)
    assert m.fingerprint != ishigami_sweep(tmp_path, kind="morris", samples=16).fingerprint  # Morris does not extend


def _toml(defn):
    import tomllib
    return tomllib.loads(defn.source_text)


# -- bad design parameters --------------------------------------------------------------------------
AXIS = '[[axes]]\nkey = "pullout.beta"\nbounds = [0.5, 1.0]\n'
BAD = [
    ("N not a power of 2", '[design]\nkind = "sobol"\nsamples = 1000\n' + AXIS,
     "design.samples = 1000 is invalid: must be a power of 2 >= 2"),
    ("sobol without N", '[design]\nkind = "sobol"\n' + AXIS, "design.samples = (missing) is invalid: must be a power of 2"),
    ("morris with one trajectory", '[design]\nkind = "morris"\nsamples = 1\n' + AXIS,
     "design.samples = 1 is invalid: must be an integer >= 2 (number of Morris trajectories"),
    ("odd Morris levels", '[design]\nkind = "morris"\nsamples = 8\nlevels = 5\n' + AXIS,
     "design.levels = 5 is invalid: must be an even integer between 2 and 100"),
    ("second order on morris", '[design]\nkind = "morris"\nsamples = 8\nsecond_order = true\n' + AXIS,
     "design.second_order = True is invalid: must be absent for kind = 'morris' (it is a setting of sobol)"),
    ("outputs on a grid", '[design]\nkind = "grid"\noutputs = ["range_m"]\n[[axes]]\nkey = "pullout.beta"\nvalues = [0.5]\n',
     "design.outputs = ['range_m'] is invalid: must be absent for kind = 'grid'"),
    ("unknown output", '[design]\nkind = "sobol"\nsamples = 8\noutputs = ["range"]\n' + AXIS,
     "design.outputs = 'range' is invalid: must be a numeric summary key"),
    ("boolean output", '[design]\nkind = "sobol"\nsamples = 8\noutputs = ["arrest_broken"]\n' + AXIS,
     "design.outputs = 'arrest_broken' is invalid: must be a numeric summary key"),
    ("bad confidence", '[design]\nkind = "sobol"\nsamples = 8\nconfidence = 95\n' + AXIS,
     "design.confidence = 95 is invalid: must be a number >= 0.5 and < 1"),
    ("too few resamples", '[design]\nkind = "sobol"\nsamples = 8\nresamples = 5\n' + AXIS,
     "design.resamples = 5 is invalid: must be an integer between 10 and 100000"),
    ("nan_as for an output not analysed", '[design]\nkind = "sobol"\nsamples = 8\noutputs = ["range_m"]\n'
                                          'nan_as = { peak_arrest_force_N = 0.0 }\n' + AXIS,
     "design.nan_as = 'peak_arrest_force_N' is invalid: must be one of design.outputs (range_m)"),
    ("nan_as not a number", '[design]\nkind = "sobol"\nsamples = 8\noutputs = ["range_m"]\nnan_as = { range_m = "zero" }\n'
                            + AXIS, "design.nan_as.range_m = 'zero' is invalid: must be a finite number"),
    ("nan_as not a table", '[design]\nkind = "sobol"\nsamples = 8\nnan_as = 0.0\n' + AXIS,
     "design.nan_as = 0.0 is invalid: must be a table of output = number"),
    ("normal without std", '[design]\nkind = "sobol"\nsamples = 8\n[[axes]]\nkey = "environment.wind"\n'
                           'distribution = "normal"\nmean = 0.0\n',
     "axes[0].std = (missing) is invalid: must be a number: distribution = 'normal' needs mean and std"),
    ("normal with a zero std", '[design]\nkind = "sobol"\nsamples = 8\n[[axes]]\nkey = "environment.wind"\n'
                               'distribution = "normal"\nmean = 0.0\nstd = 0\n',
     "axes[0].std = 0 is invalid: must be a finite number > 0"),
    ("mean without normal", '[design]\nkind = "sobol"\nsamples = 8\n[[axes]]\nkey = "environment.wind"\n'
                            'bounds = [-1, 1]\nmean = 0.0\n', "axes[0].mean = 0.0 is invalid: must be absent unless"),
    ("unknown distribution", '[design]\nkind = "sobol"\nsamples = 8\n[[axes]]\nkey = "environment.wind"\n'
                             'bounds = [-1, 1]\ndistribution = "beta"\n',
     "axes[0].distribution = 'beta' is invalid: must be 'uniform', 'log-uniform' or 'normal'"),
    ("log-uniform through zero", '[design]\nkind = "sobol"\nsamples = 8\n[[axes]]\nkey = "environment.wind"\n'
                                 'bounds = [-1, 1]\ndistribution = "log-uniform"\n',
     "axes[0].distribution = 'log-uniform' is invalid: must be used with an interval of positive numbers"),
    ("bounds reversed", '[design]\nkind = "sobol"\nsamples = 8\n[[axes]]\nkey = "environment.wind"\nbounds = [1, -1]\n',
     "axes[0].bounds = [1, -1] is invalid: must be [low, high] with numbers low < high"),
    ("bounds out of the field's range", '[design]\nkind = "sobol"\nsamples = 8\n[[axes]]\nkey = "launch.elevation_deg"\n'
                                        'bounds = [30, 95]\n', "axes[0] (launch.elevation_deg): launch.elevation_deg = 95.0 is invalid"),
    ("bounds on an integer field", '[design]\nkind = "sobol"\nsamples = 8\n[[axes]]\nkey = "outputs.history_every"\n'
                                   'bounds = [1, 20]\n', "axes[0].bounds = [1, 20] is invalid: must be levels"),
    ("bounds in a grid", AXIS, "axes[0] = 'pullout.beta' is invalid: must be an axis with levels"),
    ("unbounded normal in morris", '[design]\nkind = "morris"\nsamples = 8\n[[axes]]\nkey = "environment.wind"\n'
                                   'distribution = "normal"\nmean = 0.0\nstd = 1.0\n',
     "axes[0].distribution = 'normal' is invalid: must be bounded for kind = 'morris'"),
]


@pytest.mark.parametrize("label,text,message", BAD, ids=[b[0] for b in BAD])
def test_bad_design_parameters_are_one_line_errors(tmp_path, label, text, message):
    with pytest.raises(ScenarioError) as info:
        sweeps.load_sweep(write(tmp_path, 'base = "baseline"\n' + text))
    assert message in str(info.value) and "\n" not in str(info.value)


def test_shipped_study_is_valid():
    defn = sweeps.load_sweep("sweep_sensitivity_baseline")
    assert defn.design == "sobol" and len(defn.axes) == 17
    assert defn.n_runs == defn.samples * 19 and defn.samples & (defn.samples - 1) == 0
    assert {"environment.crosswind", "launch.azimuth_deg"} <= {a.key for a in defn.axes}
    assert defn.options.outputs == ("range_m", "laydown_far_m", "laydown_straightness", "peak_tension_powered_N",
                                    "peak_arrest_force_N", "segments_deployed", "laydown_offset_max_abs_m",
                                    "impact_z_m")
    assert defn.options.nan_as == (("peak_arrest_force_N", 0.0),)
    assert sweeps.load_sweep("sensitivity_baseline").fingerprint == defn.fingerprint


# -- real sweeps ------------------------------------------------------------------------------------
# Short flights: the baseline with a 30 m line (20 m explosive, 10 m rope), about 2 s to the
# impact, 0.8 s to full deployment; the arresting rope then holds the rocket at about 15 m.
SHORT = "\n" + short_line()
ONE_AXIS = """
name = "one-axis"
base = "baseline"
[design]
kind = "sobol"
samples = 64
seed = 11
outputs = ["range_m", "flight_time_s"]
[[axes]]
key = "thrust.scale"
bounds = [0.95, 1.05]
[[axes]]
key = "outputs.history_every"   # changes what a history would sample, nothing a summary holds
values = [5, 10, 20]
[run]
batch_size = 64
""" + SHORT


@pytest.fixture(scope="module")
def one_axis_run(tmp_path_factory):
    """The real sweep, interrupted after two of its four batches and resumed (as any sweep)."""
    d = tmp_path_factory.mktemp("one_axis")
    defn = sweeps.load_sweep(write(d, ONE_AXIS))

    def stop_after_two(index, path):
        if index == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweeps.run_sweep(defn, d / "out", on_part=stop_after_two)
    run = sweeps.run_sweep(defn, d / "out", resume=True)
    assert run.batches_skipped == 2 and run.batches_run == 2
    return defn, run


def test_real_sweep_one_axis_has_s1_near_one_and_the_dummy_st_zero(one_axis_run):
    defn, run = one_axis_run
    assert run.status_counts() == {"ok": 256}
    res, paths = write_sensitivity(run.out_dir, run.out_dir)  # from results.parquet and its metadata alone
    t = res.table("range_m").set_index("input")
    scale, dummy = t.loc["thrust.scale"], t.loc["outputs.history_every"]
    # range depends on the thrust scale alone: S1 = ST = 1, and the dummy's ST is 0 within its
    # interval. Measured at N = 64 (model v3): S1 1.0039 +- 0.29, ST 1.0013 +- 0.24 (the bootstrap
    # assumes independent points; the scrambled Sobol' points do much better), so 0.02 is 5 times
    # the error of S1.
    assert abs(scale.S1 - 1.0) <= min(scale.S1_conf, 0.02) and abs(scale.ST - 1.0) <= min(scale.ST_conf, 0.02)
    assert dummy.ST == 0.0 and dummy.S1 == 0.0  # bit-identical runs: exactly 0
    assert {"indices.csv", "sensitivity.md", "sensitivity.json", "sensitivity_range_m.png"} <= set(paths)
    csv = pd.read_csv(paths["indices.csv"])
    assert set(csv.output) == {"range_m", "flight_time_s"} and len(csv) == 4
    md = paths["sensitivity.md"].read_text()
    assert "256 runs (256 ok)" in md and "| thrust.scale |" in md
    assert_plotted(paths["sensitivity_range_m.png"])


def test_cli_rewrites_the_sensitivity_from_the_table(one_axis_run, tmp_path):
    _, run = one_axis_run
    r = subprocess.run([sys.executable, "-m", "miclic.cli", "sweep", "--from-table", str(run.out_dir / "results.parquet"),
                        "-o", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "sensitivity: range_m: most influential thrust.scale" in r.stdout
    assert (tmp_path / "sensitivity" / "sensitivity.md").is_file()
    _, direct = write_sensitivity(run.out_dir, tmp_path / "direct")  # not the other test's files: order-free
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "sensitivity" / "indices.csv"),
                                  pd.read_csv(direct["indices.csv"]))


def test_a_sobol_study_extends_to_a_larger_n_by_resume(tmp_path):
    """The Saltelli rows of N are the first rows of 2N: raising samples and resuming flies only the
    new batches, and the extended table begins with the first one."""
    small = sweeps.load_sweep(write(tmp_path, ONE_AXIS.replace("samples = 64", "samples = 16")
                                    .replace("batch_size = 64", "batch_size = 32"), "n16.toml"))
    first = sweeps.run_sweep(small, tmp_path / "out")
    large = sweeps.load_sweep(write(tmp_path, ONE_AXIS.replace("samples = 64", "samples = 32")
                                    .replace("batch_size = 64", "batch_size = 32"), "n32.toml"))
    ran = []
    run = sweeps.run_sweep(large, tmp_path / "out", resume=True, on_part=lambda i, p: ran.append(i))
    assert sorted(ran) == [2, 3] and run.batches_skipped == 2 and len(run.table) == 128
    pd.testing.assert_frame_equal(run.table.iloc[:64], first.table)
    other_seed = sweeps.load_sweep(write(tmp_path, ONE_AXIS.replace("seed = 11", "seed = 12")
                                         .replace("batch_size = 64", "batch_size = 32"), "seed.toml"))
    with pytest.raises(ScenarioError, match="come from a different sweep"):
        sweeps.run_sweep(other_seed, tmp_path / "out", resume=True)


MORRIS = """
name = "morris"
base = "baseline"
[design]
kind = "morris"
samples = 10
seed = 2
outputs = ["range_m"]
[[axes]]
key = "line.ct"
bounds = [0.015, 0.025]
[[axes]]
key = "thrust.scale"
bounds = [0.95, 1.05]
[[axes]]
key = "environment.air_density"
bounds = [1.2, 1.25]
[run]
batch_size = 40
""" + SHORT


def test_real_morris_screening_ranks_the_thrust_scale_first_for_range(tmp_path):
    defn = sweeps.load_sweep(write(tmp_path, MORRIS))
    run = sweeps.run_sweep(defn, tmp_path / "out")
    res, _ = write_sensitivity(run.out_dir, run.out_dir, defn)
    t = res.table("range_m")
    assert t.input[0] == "thrust.scale"
    assert t.mu_star[0] - t.mu_star_conf[0] > t.mu_star[1] + t.mu_star_conf[1]  # first by more than the intervals
