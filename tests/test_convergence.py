"""`miclic convergence` (issue 29 item 3): the numbers of sweeps.convergence.gci against analytic
sequences phi(h) = phi_0 + a h^p (Roache's three levels and Eca and Hoekstra's least squares),
the classification of oscillatory, divergent and rounding-level sequences, the command end to end
on a 30 m line (CSV, JSON with provenance, PNG, the printed table), its bad input as one line,
and diverged levels reported as diverged (with a stand-in solver that flies nothing)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

import miclic
from conftest import run_cli
from sweeps.convergence import gci, report, run_study
from sweeps.convergence import study as study_module
from figure_checks import assert_plotted

H5 = np.array([1.0, 0.5, 0.25, 0.125, 0.0625])
SHORT = ["--set", "line.sections[0].length=20", "--set", "line.sections[1].length=10",
         "--set", "outputs.phi_segments=[]"]


def power_law(h, phi0=144.5, a=-2.0, p=1.0):
    return phi0 + a * np.asarray(h) ** p


# ---------------------------------------------------------------------------------------------
# the numbers


@pytest.mark.parametrize("p", [0.6, 1.0, 1.37, 2.0, 3.2])
@pytest.mark.parametrize("a", [-2.0, 0.03])
def test_roache_recovers_the_order_the_limit_and_the_default_levels_error(p, a):
    values = power_law(H5[:3], a=a, p=p)
    r = gci.roache(values)
    assert r.kind == "monotonic"
    assert r.order == pytest.approx(p, abs=1e-10)
    assert r.extrapolated == pytest.approx(144.5, abs=1e-10)
    assert r.R == pytest.approx(2.0 ** -p, rel=1e-9)
    # the GCI of the default (coarsest) level is Fs times its true error, for an exact power law
    assert r.gci_abs == pytest.approx(1.25 * abs(a), rel=1e-10)
    assert r.gci_rel == pytest.approx(1.25 * abs(a) / abs(values[0]), rel=1e-10)
    assert r.error_default == pytest.approx(a, rel=1e-9)


def test_roache_by_hand():
    """phi = 10, 11, 11.5 (h = 1, 0.5, 0.25): e_c = -1, e_f = -0.5, R = 0.5, p = 1, the limit 12 and
    GCI = 1.25 x 1 x 2 / (2 - 1) = 2.5 (written out, not derived from the module's own formulas:
    a wrong order formula, ln r in the wrong place or the ratio turned over, fails here)."""
    r = gci.roache([10.0, 11.0, 11.5])
    assert (r.R, r.order, r.extrapolated, r.gci_abs) == (0.5, 1.0, 12.0, 2.5)
    assert r.gci_rel == 0.25
    r = gci.roache([10.0, 11.0, 11.25])  # R = 1/4: p = 2, limit 11 + 0.25 x 4/3 = 11.3333
    assert r.order == pytest.approx(2.0, abs=1e-14) and r.extrapolated == pytest.approx(34 / 3, abs=1e-12)
    assert r.gci_abs == pytest.approx(1.25 * 4 / 3, abs=1e-12)


def test_roache_classifies_oscillatory_divergent_and_rounding():
    osc = gci.roache(144.5 + 2.0 * (-0.5) ** np.arange(3))  # 146.5, 143.5, 145: R = -1/2
    assert osc.kind == "oscillatory" and osc.R == -0.5 and osc.order == pytest.approx(1.0)
    # the oscillation's centre, from the series of signed differences (not Richardson with |R|)
    assert osc.extrapolated == pytest.approx(144.5, abs=1e-12)
    assert osc.gci_abs == pytest.approx(1.25 * 2.0, abs=1e-12)
    for values in ([1.0, 1.1, 1.3], [1.0, 1.1, 0.85], [1.0, 1.0, 1.2]):  # growing differences, or none then one
        d = gci.roache(values)
        assert d.kind == "divergent", values
        assert math.isnan(d.order) and math.isnan(d.extrapolated) and math.isnan(d.gci_abs)
    flat = gci.roache([3.0, 3.0 + 1e-14, 3.0])
    assert flat.kind == "converged-to-rounding" and flat.extrapolated == 3.0 and flat.gci_abs < 1e-13
    exact = gci.roache([2.0, 1.0, 1.0])  # the two finest agree: an infinite order, the finest is the limit
    assert exact.kind == "monotonic" and exact.order == math.inf and exact.extrapolated == 1.0
    assert exact.gci_abs == 1.25


@pytest.mark.parametrize("p", [0.7, 1.0, 1.5, 2.0])
def test_least_squares_recovers_p_and_phi0_and_reduces_to_the_gci(p):
    values = power_law(H5, a=-2.0, p=p)
    ls = gci.least_squares(H5, values)
    assert ls.kind == "monotonic" and ls.fit is ls.free_fit and ls.fit.form == "p free"
    assert ls.order == pytest.approx(p, abs=1e-6)
    assert ls.extrapolated == pytest.approx(144.5, abs=1e-6)
    assert ls.fit.sigma < 1e-6 < ls.data_range and ls.safety == 1.25
    # no scatter: U of the default level is 1.25 |alpha h^p| = 1.25 x 2, the GCI
    assert ls.uncertainty_default == pytest.approx(2.5, rel=1e-5)
    assert ls.uncertainty[-1] == pytest.approx(1.25 * 2.0 * 0.0625 ** p, rel=1e-4)


def test_least_squares_outside_the_order_range_and_with_scatter_takes_the_safety_factor_3():
    steep = gci.least_squares(H5, power_law(H5, p=3.0))
    assert steep.order == pytest.approx(3.0, abs=1e-5) and steep.safety == 3.0
    assert steep.fit.form in ("p = 2", "p = 1 and 2")  # the paper's fixed-order fits above p = 2.1
    shallow = gci.least_squares(H5, power_law(H5, p=0.3))
    assert shallow.order == pytest.approx(0.3, abs=1e-5) and shallow.safety == 3.0
    assert shallow.fit.form in ("p = 1", "p = 1 and 2")
    rng = np.random.default_rng(1)
    noisy = power_law(H5, p=1.0) + rng.normal(0.0, 0.4, len(H5))  # scatter about the size of the trend
    ls = gci.least_squares(H5, noisy)
    assert ls.safety == 3.0 and ls.uncertainty_default > 1.25 * 2.0
    if ls.fit.sigma >= ls.data_range:  # the paper's poor-fit branch: U = 3 sigma / Delta (eps + sigma + |res|)
        eps = abs(float(ls.fit.error(H5[0])))
        res = abs(noisy[0] - float(ls.fit(H5[0])))
        assert ls.uncertainty_default == pytest.approx(3 * ls.fit.sigma / ls.data_range * (eps + ls.fit.sigma + res))


def test_least_squares_classifies_oscillatory_divergent_and_rounding():
    assert gci.least_squares(H5, 144.5 + 2.0 * (-0.5) ** np.arange(5)).kind == "oscillatory"
    div = gci.least_squares(H5, [1.0, 2.0, 4.0, 8.0, 16.0])
    assert div.kind == "divergent" and div.safety == 3.0 and div.uncertainty_default >= 3 * 15.0
    flat = gci.least_squares(H5, np.full(5, 7.0))
    assert flat.kind == "converged-to-rounding" and flat.extrapolated == 7.0
    with pytest.raises(ValueError, match="four or more levels"):
        gci.least_squares(H5[:3], [1.0, 2.0, 3.0])


# ---------------------------------------------------------------------------------------------
# the study, with a stand-in solver (no flight): outputs that follow a power law in l_s


def law_solver(diverge=()):
    """A solver whose outputs are power laws in each flight's l_s (range: 144.5 - 1.5 l_s^1.6;
    deployment time: 3.63 - 0.02 l_s^2, and a tiny step error), with `diverge` the (level l_s,
    dt) pairs that end diverged."""
    def solve(scenarios, arch="cpu"):
        rows = []
        for sc in scenarios:
            h, dt = sc.line.segment_length, sc.integration.dt
            if any(math.isclose(h, a) and math.isclose(dt, b) for a, b in diverge):
                rows.append({"status": "diverged", "end_time_s": 1.0})
                continue
            rows.append({"status": "ok", "range_m": 144.5 - 1.5 * h ** 1.6 + 3e-3 * dt,
                         "full_deployment_time_s": 3.63 - 0.02 * h ** 2 + 1e-2 * dt,
                         "impact_z_m": 0.0, "segments_deployed": round(150 / h), "end_time_s": 5.0,
                         "peak_arrest_force_N": 73000.0 + 800.0 * h + (5000.0 if sc.line.payout == "discrete" else 0.0)})
        df = pd.DataFrame(rows)
        df.attrs["divergence"] = ["a stand-in blow-up" if r["status"] != "ok" else "" for r in rows]
        return df
    return solve


def baseline(**over):
    return miclic.load_scenario("baseline", over)


def test_a_study_of_power_laws_recovers_them_and_checks_its_step():
    lines = []
    st = run_study(baseline(), levels=4, payouts=("continuous", "discrete"), solver=law_solver(), say=lines.append)
    # 4 levels x 2 pay-outs and the two step checks, planned with dt x (l / l_s)^1.25
    assert [(f.level, f.segment_length, f.payout, f.step_check) for f in st.flights[:4]] == [
        (1, 1.0, "continuous", False), (2, 0.5, "continuous", False),
        (3, 0.25, "continuous", False), (4, 0.125, "continuous", False)]
    assert [f.dt for f in st.flights[:4]] == pytest.approx([1e-3, 4.2045e-4, 1.7678e-4, 7.4325e-5], rel=1e-4)
    assert st.flights[-1].step_check and st.flights[-1].dt == pytest.approx(7.4325e-5 / 2, rel=1e-4)
    assert st.flights[-1].scenario.line.payout == "discrete" and st.flights[0].scenario.line.payout == "continuous"
    assert lines[0].startswith("convergence: 10 flights in one batch") and len(lines) == 11
    by = {(o.key, o.payout): o for o in st.outputs}
    assert "segments_deployed" not in {o.key for o in st.outputs}  # counts of segments are no output
    rng = by["range_m", "continuous"]
    assert rng.roache.order == pytest.approx(1.6, abs=1e-3) and rng.least_squares.order == pytest.approx(1.6, abs=1e-3)
    assert rng.extrapolated == pytest.approx(144.5, abs=1e-5) and rng.kind == "monotonic"
    assert rng.step_ok is True and rng.step_difference == pytest.approx(3e-3 * 7.4325e-5 / 2, rel=1e-4)
    assert by["impact_z_m", "continuous"].kind == "converged-to-rounding"
    assert by["impact_z_m", "continuous"].step_ok is None
    assert by["full_deployment_time_s", "discrete"].roache.order == pytest.approx(2.0, abs=1e-3)
    # both pay-outs: their limits side by side
    comp = {c["output"]: c for c in st.comparison()}
    assert comp["peak_arrest_force_N"]["difference"] == pytest.approx(-5000.0, abs=1e-6)
    table = report.format_table(st)
    assert "pay-out continuous:" in table and "pay-out discrete:" in table
    assert "the two pay-outs' extrapolated limits:" in table and "p (LS)" in table


def test_a_step_check_that_fails_is_flagged():
    def solve(scenarios, arch="cpu"):
        df = law_solver()(scenarios, arch)
        df["range_m"] += [1e3 * sc.integration.dt for sc in scenarios]  # a step error as big as the segments'
        return df
    st = run_study(baseline(), levels=3, solver=solve)
    rng = next(o for o in st.outputs if o.key == "range_m")
    assert rng.step_ok is False
    assert "FLAG" in report.format_table(st) and "step error not below 0.1" in report.format_table(st)


def test_a_diverged_level_is_reported_as_diverged_never_as_a_number():
    st = run_study(baseline(), levels=4, solver=law_solver(diverge=[(0.125, 1e-3 * 0.125 ** 1.25)]))
    rng = next(o for o in st.outputs if o.key == "range_m")
    assert rng.values[3] is None and rng.statuses[3] == "diverged"
    assert rng.roache is not None and rng.least_squares is None  # levels 1-3 still give Roache's GCI
    assert any("least squares: level 4 diverged" in n for n in rng.not_done)
    notes = st.notes()
    assert any(n.startswith("level 4 (l_s = 0.125 m, dt = 7.43254e-05 s, continuous) ended diverged: a stand-in "
                            "blow-up; not done") and "the least-squares fit" in n for n in notes)
    rows = report.rows(st).set_index("output")
    assert rows.loc["range_m", "ls_0.125"] == "diverged"
    table = report.format_table(st)
    assert "diverged" in table and "note: level 4" in table
    # level 2 diverged: no three-level GCI at all
    st = run_study(baseline(), levels=3, solver=law_solver(diverge=[(0.5, 1e-3 * 0.5 ** 1.25)]))
    rng = next(o for o in st.outputs if o.key == "range_m")
    assert rng.roache is None and rng.kind == "diverged" and "Roache's GCI: level 2 diverged" in rng.not_done[0]


def test_the_command_says_when_the_default_level_itself_diverges(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(study_module, "tmm_solver", law_solver(diverge=[(1.0, 1e-3)]))
    rc, out, err = run_cli(capsys, "convergence", "baseline", "-o", tmp_path / "c", "--no-plots")
    assert rc == 2 and (tmp_path / "c" / "convergence.json").is_file()  # the table and the files, then the error
    assert err.strip().splitlines()[-1] == (
        "miclic convergence: error: integration.dt = 0.001 is invalid for this scenario: its own level "
        "(line.segment_length = 1 m, continuous pay-out) diverged at it, so no level has a limit to converge to; "
        "must be a step at which the scenario flies (try integration.dt = 0.0005)")
    assert "diverged" in out


# ---------------------------------------------------------------------------------------------
# bad input: one line naming the field, the value and what is allowed, exit status 2


@pytest.mark.parametrize("args, message", [
    (["--levels", "2"], "--levels = 2 is invalid: must be an integer >= 3"),
    (["--levels", "x"], "argument --levels: invalid int value: 'x'"),
    (["--payout", "sideways"], "argument --payout: invalid choice: 'sideways'"),
    (["--case", "all"], "--case = 'all' is invalid for a convergence study: must be one case"),
    (["--set", "line.segment_length=0.3"], "level 1 of --levels 3 (the scenario's own segment length): "
                                           "line.sections[0].length = 100.0 is invalid: must be a whole number"),
    (["--levels", "7"], "level 7 of --levels 7 (line.segment_length = 0.015625 m = l_s / 64, integration.dt = "
                        "5.52427e-06 s): line.sections = '9600 segments' is invalid: must be at most 5000 segments"),
    (["--set", "integration.dt=2e-5", "--levels", "6"], "level 5 of --levels 6 (line.segment_length = 0.0625 m = "
                                                        "l_s / 16, integration.dt = 6.25e-07 s): integration.dt"),
    (["--set", "thrust.case=2", "--case", "1"], "--set 'thrust.case=2' is invalid with --case = '1'"),
])
def test_bad_input_is_one_line(capsys, tmp_path, args, message):
    rc, out, err = run_cli(capsys, "convergence", "baseline", "-o", tmp_path / "never", *args)
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1 and message in err, err
    assert not (tmp_path / "never").exists()


# ---------------------------------------------------------------------------------------------
# end to end on a 30 m line, flown


def test_the_command_flies_the_levels_and_writes_csv_json_png(capsys, tmp_path):
    out = tmp_path / "conv"
    rc, stdout, err = run_cli(capsys, "convergence", "baseline", "--case", "1", *SHORT, "--payout", "both", "-o", out)
    assert rc == 0, err
    assert "convergence: 8 flights in one batch" in err and "level 3 (l_s = 0.25 m, dt = 0.000176777 s, discrete): ok" in err
    assert "pay-out continuous:" in stdout and "pay-out discrete:" in stdout
    assert "the two pay-outs' extrapolated limits:" in stdout and "range_m [m]" in stdout
    assert f"wrote {out / 'convergence.csv'}, {out / 'convergence.json'}, {out / 'convergence.png'}" in stdout
    csv = pd.read_csv(out / "convergence.csv")
    assert set(csv["payout"]) == {"continuous", "discrete"}
    assert not csv.duplicated(["output", "payout"]).any() and len(csv) == 2 * csv["output"].nunique()
    assert {"ls_1", "ls_0.5", "ls_0.25", "order", "extrapolated", "gci_abs_default", "gci_rel_default", "kind",
            "step_ok"} <= set(csv.columns)
    assert "segments_deployed" not in set(csv["output"]) and "range_m" in set(csv["output"])
    data = json.loads((out / "convergence.json").read_text())
    assert data["provenance"]["miclic"] and data["provenance"]["git"] is not None
    assert data["command"].startswith("miclic convergence baseline --case 1")
    assert data["overrides"]["line.sections[0].length"] == 20 and data["case"] == "1"
    assert [lv["segment_length_m"] for lv in data["levels"]] == [1.0, 0.5, 0.25]
    assert [lv["dt_s"] for lv in data["levels"]] == pytest.approx([1e-3, 4.2045e-4, 1.7678e-4], rel=1e-4)
    assert len(data["flights"]) == 8 and all(f["status"] == "ok" for f in data["flights"])
    assert "[line]" in data["scenario_toml"] and data["comparison"]
    rng = next(o for o in data["outputs"] if o["output"] == "range_m" and o["payout"] == "continuous")
    assert len(rng["values"]) == 3 and rng["kind"] in gci.KINDS and rng["step_check"]["difference"] is not None
    png = out / "convergence.png"
    assert_plotted(png)
    # into its own directory again: its files replaced; a directory of other files is refused
    rc, _, err = run_cli(capsys, "convergence", "baseline", *SHORT, "-o", out, "-q", "--no-plots")
    assert rc == 0, err
    assert not png.exists()
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "mine.txt").write_text("x")
    rc, _, err = run_cli(capsys, "convergence", "baseline", *SHORT, "-o", tmp_path / "other")
    assert rc == 2 and "holds files that miclic convergence did not write (mine.txt)" in err
