"""sweeps.crosscheck and `miclic crosscheck`: the table, its tolerances, the exit status, timing."""

import argparse
import math

import numpy as np
import pandas as pd
import pytest

import miclic
from miclic.commands import crosscheck as cmd
from sweeps import crosscheck as cc


# -- the table logic, on synthetic runs (no solver) ----------------------------------------------
def fake_paper_runs(factor=1.0, segments=100):
    case = cc.paper_case(1, short=True)
    base = {"status": "ok", "range_m": 100.0, "flight_time_s": 5.0, "peak_tension_N": 1e4, "segments_at_burnout": 100,
            "full_deployment_time_s": 3.0, "max_abs_aoa_powered_deg": 5.0}
    other = dict(base, range_m=100.0 * factor, segments_at_burnout=segments)
    cr = cc.CaseRuns(case, {"tmm": cc.SolverRun("tmm", other, None, 0.1, 1e-3),
                            "exudyn": cc.SolverRun("exudyn", base, None, 10.0, 5e-4)})
    return [cr]


def test_tolerance_rule():
    t = cc.Tolerance(abs=0.1, rel=0.02)
    assert t.passes(10.19, 10.0) and not t.passes(10.21, 10.0)
    assert t.passes(0.05, 0.0) and not t.passes(0.2, 0.0)
    assert cc.Tolerance(abs=1.0).passes(101, 100) and not cc.Tolerance(abs=1.0).passes(102, 100)
    assert t.passes(math.nan, math.nan) and not t.passes(1.0, math.nan)


def test_table_rows_pass_and_fail_per_quantity():
    ok = cc.compare(fake_paper_runs(1.004, 101))
    assert list(ok.columns) == cc.TABLE_COLUMNS
    assert ok.passed.all()
    bad = cc.compare(fake_paper_runs(1.006, 102))
    failed = set(bad.loc[~bad.passed, "quantity"])
    assert failed == {"range_m", "segments_at_burnout"}
    row = bad.set_index("quantity").loc["range_m"]
    assert row.abs_diff == pytest.approx(0.6) and row.rel_diff == pytest.approx(0.006)
    assert row.reference_time_s == 10.0 and row.tolerance == "rel 0.005"
    assert "**FAIL**" in cc.to_markdown(bad)
    assert "2 row(s) FAIL" in cc.headline(bad) and "all rows pass" in cc.headline(ok)
    assert "## Largest difference per quantity" in cc.crosscheck_markdown(bad)


def test_history_difference_uses_common_sample_times():
    a = pd.DataFrame({"t": [0.0, 0.01, 0.02, 0.03], "phi_1": [0.0, 1.0, 2.0, 3.0]})
    b = pd.DataFrame({"t": [0.0, 0.02, 0.0300000001], "phi_1": [0.0, 2.5, 3.0]})
    d, n = cc.max_history_difference(a, b, "phi_1")
    assert n == 3 and d == pytest.approx(0.5)


def cli_args(tmp_path, **over):
    p = argparse.ArgumentParser()
    cmd.add_arguments(p)
    args = p.parse_args(["--quick", "-o", str(tmp_path)])
    for k, v in over.items():
        setattr(args, k, v)
    return args


def test_cli_exits_non_zero_on_a_failed_row(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cc, "run_cases", lambda *a, **k: fake_paper_runs(1.006))
    assert cmd.main(cli_args(tmp_path)) == 1
    assert (tmp_path / "crosscheck.csv").is_file() and (tmp_path / "crosscheck.md").is_file()
    table = pd.read_csv(tmp_path / "crosscheck.csv")
    assert (~table.passed).sum() == 1
    monkeypatch.setattr(cc, "run_cases", lambda *a, **k: fake_paper_runs(1.001))
    assert cmd.main(cli_args(tmp_path)) == 0
    assert "| range_m |" not in capsys.readouterr().err


def test_case_names():
    assert cc.case_by_name("chain_25").scenario.line.n_segments == 25
    assert cc.case_by_name("chain_25").scenario.outputs.phi_segments == (1, 25)
    assert cc.case_by_name("chain_100").scenario.outputs.phi_segments == (1, 50)
    short = cc.case_by_name("paper_case3_short")
    assert short.scenario.line.n_segments == 30 and short.scenario.thrust.name.startswith("case 3")
    with pytest.raises(miclic.ScenarioError, match="chain_<N>"):
        cc.case_by_name("paper_case9x")


def test_timing_and_plots(tmp_path):
    pytest.importorskip("tmm_taichi")
    df = cc.timing(ns=(3, 6), t_max=0.005, batch=4)
    assert set(df.solver) == {"tmm", "tmm_batch", "kane", "exudyn"}
    assert (df.s_per_step > 0).all() and (df.steps == 5).all()
    slopes = cc.fitted_slopes(df, n_min=1)
    assert set(slopes) == set(df.solver)
    cc.plot_timing(df, path=tmp_path / "t.png", n_min=1)
    h = pd.DataFrame({"t": np.linspace(0, 1, 5), "phi_1": np.zeros(5), "phi_50": np.ones(5)})
    cc.plot_phi({"tmm": h, "kane": h}, path=tmp_path / "p.png")
    assert (tmp_path / "t.png").stat().st_size > 1000 and (tmp_path / "p.png").stat().st_size > 1000


# -- the real solvers ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def quick_table():
    pytest.importorskip("tmm_taichi")
    return cc.compare(cc.run_cases(cc.quick_cases()))


def test_quick_cases_meet_the_tolerances(quick_table):
    """chain N = 10 (TMM vs Kane 1e-8 rad, vs Exudyn 1e-5 rad) and the shortened paper case 1."""
    t = quick_table
    assert set(t.case) == {"chain_10", "paper_case1_short"}
    assert len(t) == 6 + 7
    failed = t.loc[~t.passed, ["case", "quantity", "reference", "abs_diff", "tolerance"]]
    assert failed.empty, failed.to_string()
    kane = t[(t.reference == "kane") & t.quantity.str.startswith("phi")]
    assert (kane.abs_diff < 1e-8).all()
    exu = t[(t.reference == "exudyn") & (t.case == "chain_10") & t.quantity.str.startswith("phi")]
    assert (exu.abs_diff < 1e-5).all()
    assert (t.reference_time_s > 0).all()


@pytest.mark.slow
def test_all_issue_cases_meet_the_tolerances():
    t = cc.compare(cc.run_cases(cc.default_cases()))
    failed = t.loc[~t.passed, ["case", "quantity", "reference", "abs_diff", "tolerance"]]
    assert failed.empty, failed.to_string()
