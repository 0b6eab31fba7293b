"""`miclic reproduce`: a reduced run (--quick) end to end, and the pieces it is built from."""

import contextlib
import io
import math

import numpy as np
import pandas as pd
import pytest

from miclic.cli import main
from sweeps.reproduce import metrics, paper, sensitivity
from figure_checks import assert_plotted

FIGURES = ("fig3_timing", "fig4_angles", "fig5_aoa", "fig6_tension", "fig7_flight_paths", "fig8_tension_2_4",
           "fig9_velocity", "fig10_tail_acceleration", "sensitivity")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """`miclic reproduce --quick` in this process (no interpreter or kernel start of its own):
    the output folder and (exit status, stdout, stderr)."""
    out = tmp_path_factory.mktemp("repro")
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        rc = main(["reproduce", "--quick", "--out", str(out)])
    return out, (rc, stdout.getvalue(), stderr.getvalue())


def test_quick_run_writes_page_and_figures(quick):
    out, (rc, stdout, stderr) = quick
    assert rc == 0, stderr
    assert f"wrote {out / 'REPRODUCTION.md'}" in stdout
    for name in FIGURES:
        assert_plotted(out / "figures" / f"repro_{name}.png")
    page = (out / "REPRODUCTION.md").read_text()
    assert "Reduced run (`--quick`)" in page
    for name in FIGURES:
        assert f"(figures/repro_{name}.png)" in page


def test_quick_table_has_the_paper_values(quick):
    out, _ = quick
    page = (out / "REPRODUCTION.md").read_text()
    assert "| quantity | case | unit | paper | ours | ours - paper |" in page
    for k in paper.CASES:  # the paper's numbers, as printed in the table
        assert f"| segments deployed at burnout (t = 2 s) | {k} | 1 | {paper.SEGMENTS_AT_BURNOUT[k]} |" in page
        assert f"| full-deployment time (150 segments out) | {k} | s | {paper.FULL_DEPLOYMENT_TIME_S[k]:.2f} |" in page
        assert f"| {k} | m/s | {paper.VY_AT_FULL_DEPLOYMENT_MPS[k]:.2f} |" in page
    assert "| case 2: base tension just before t = 0.75 s | 2 | kN | 5.00 |" in page
    assert "| case 2: base tension just after t = 0.75 s | 2 | kN | 15.00 |" in page
    assert "| case 4: mean base tension, powered phase | 4 | kN | 7.00 |" in page
    table = pd.read_csv(out / "figures" / "repro_numbers.csv")
    numeric = table[table.unit != "case"]
    assert len(numeric) == 15
    assert np.isfinite(numeric.ours).all() and np.allclose(numeric.difference, numeric.ours - numeric.paper)
    segs = numeric[numeric.unit == "1"]
    assert (segs.ours.between(60, 150)).all()  # a real flight, not a placeholder
    assert "## Sensitivity to what the paper does not give" in page and "### Closest to the paper" in page


def _history(t, tension, thrust):
    return pd.DataFrame({"t": t, "tension_N": tension, "thrust_N": thrust})


def test_tension_jump_and_mean_definitions():
    t = np.round(np.arange(0, 2.01, 0.01), 2)
    thrust = np.where((t >= 0.75) & (t < 1.25), 16e3, 8e3)
    thrust[-1] = 0.0
    tension = np.where(thrust == 16e3, 12e3 + 1e3 * (t - 0.75), 6e3)
    before, after, peak = metrics.tension_jump(_history(t, tension, thrust))
    assert (before, after) == (6e3, 12e3) and peak == pytest.approx(12.49e3)
    assert metrics.mean_powered_tension(_history(t, np.full_like(t, 7e3), thrust)) == pytest.approx(7e3)


def test_distance_is_zero_at_the_paper_and_counts_missing_numbers():
    m = dict(paper.targets())
    assert sensitivity.distance(m) == 0.0
    m["full_deployment_time_s_c3"] += sensitivity.SCALES["full_deployment_time_s"]  # one scale off in one of 15
    assert sensitivity.distance(m) == pytest.approx(math.sqrt(1 / 15))
    m["vy_at_full_deployment_mps_c1"] = math.nan
    assert sensitivity.distance(m, "vy") == pytest.approx(sensitivity.MISSING_TERM / 2)


def test_numbers_table_signs_and_best_case():
    m = dict(paper.targets())
    m["segments_at_burnout_c4"] = 107.0
    m.update(best_case_by_criterion=4.0, best_case_by_range=3.0)
    table = metrics.numbers_table(m)
    row = table[(table.unit == "1") & (table.case == 4)].iloc[0]
    assert row.difference == 4.0 and row.relative_difference == pytest.approx(4 / 103)
    assert table[table.unit == "m/s"].relative_difference.isna().all()
    best = table[table.unit == "case"]
    assert list(best.difference) == [0.0, 1.0]
    assert "**differs**" in metrics.to_markdown(table)


def test_lhs_variants_are_seeded_and_inside_the_box():
    a = sensitivity.lhs_variants(sensitivity.PARAMETERS, 8, seed=3)
    b = sensitivity.lhs_variants(sensitivity.PARAMETERS, 8, seed=3)
    assert [v.values for v in a] == [v.values for v in b]
    for p in sensitivity.PARAMETERS:
        vals = [v.values[p.key] for v in a]
        assert min(vals) >= p.low and max(vals) <= p.high
        assert len({int((x - p.low) / (p.high - p.low) * 8) for x in vals}) == 8  # one per stratum
    centre = {p.key: sensitivity.baseline_value(p.key) for p in sensitivity.PARAMETERS}
    for v in sensitivity.lhs_variants(sensitivity.PARAMETERS, 4, seed=1, around=centre, shrink=0.1):
        for p in sensitivity.PARAMETERS:
            assert abs(v.values[p.key] - centre[p.key]) <= 0.1 * (p.high - p.low) + 1e-9
