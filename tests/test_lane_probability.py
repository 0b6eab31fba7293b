"""The chance of a clear lane (sweeps.lane_probability, docs/SWEEPS.md): the Wilson interval at
known values, its coverage of a known probability under the study's Latin-hypercube sampling, the
outcome of each run, a small study through `miclic sweep`, and one-line errors for a bad [lane]."""

from __future__ import annotations

import contextlib
import io
import math
import shutil
import textwrap
from statistics import NormalDist

import numpy as np
import pandas as pd
import pytest

import sweeps
from conftest import run_cli, short_line
from miclic import ScenarioError
from sweeps.definition import Axis
from sweeps.design import to_values, unit_latin_hypercube
from sweeps.lane import LANE_LIMIT_M, lane_cleared
from sweeps.lane_probability import LaneSpec, lane_probability, outcomes, wilson_interval
from sweeps.lane_probability.analysis import convergence_sizes
from figure_checks import assert_plotted


# -- the interval ----------------------------------------------------------------------------

@pytest.mark.parametrize("k, n, low, high", [
    (50, 100, 0.4038, 0.5962),   # the textbook case: p = 1/2, n = 100
    (1, 10, 0.0179, 0.4042),     # Brown, Cai and DasGupta's small-n example region
    (0, 100, 0.0, 0.0370),       # k = 0: z^2 / (n + z^2) above, 0 below
    (100, 100, 0.9630, 1.0),
    (171, 256, 0.6082, 0.7228),
])
def test_wilson_interval_at_known_values(k, n, low, high):
    iv = wilson_interval(k, n, 0.95)
    assert iv.p == k / n
    assert iv.low == pytest.approx(low, abs=5e-5) and iv.high == pytest.approx(high, abs=5e-5)


@pytest.mark.parametrize("k, n, conf", [(3, 7, 0.95), (50, 100, 0.9), (171, 256, 0.99), (1, 1000, 0.95)])
def test_wilson_ends_are_where_the_score_test_just_rejects(k, n, conf):
    """Each inner end p solves |k/n - p| = z sqrt(p (1 - p) / n): the interval's definition, not its closed form."""
    z = NormalDist().inv_cdf(0.5 + conf / 2)
    iv = wilson_interval(k, n, conf)
    for p in (iv.low, iv.high):
        assert abs(k / n - p) == pytest.approx(z * math.sqrt(p * (1 - p) / n), rel=1e-9)
    assert iv.low < k / n < iv.high


def test_wilson_rejects_impossible_counts():
    for k, n, conf, field in ((5, 4, 0.95, "k = 5"), (0, 0, 0.95, "n = 0"), (1, 2, 1.0, "confidence = 1.0")):
        with pytest.raises(ValueError, match=f"^{field} is invalid"):
            wilson_interval(k, n, conf)


def test_the_interval_covers_a_known_probability_under_latin_hypercube_sampling():
    """The synthetic case with a known answer: the study's wind model (two independent normal
    components of std sigma, drawn by the shared sampling module's Latin hypercube and normal
    quantiles) and two events of it with known probabilities: 'the speed is under r' (the
    Rayleigh CDF 1 - exp(-r^2 / (2 sigma^2)) = 0.6) and 'the wind blows within 50 deg of +z' (a
    uniform direction: 100/360). Over 1000 seeds the 95 % interval of 100 points, and of their
    first 25 (a convergence row), covers the true value in at least 93 % of them. (An interval
    0.8 times as wide covers the second event in 90 % of the seeds at n = 25: this fails.)"""
    sigma = 2.5
    r = sigma * math.sqrt(-2 * math.log(1 - 0.6))
    axis = Axis(key="environment.crosswind", values=(), spec="distribution", distribution="normal", mean=0.0, std=sigma)
    events = {"speed < r": (lambda cw, w: np.hypot(cw, w) < r, 1 - math.exp(-r * r / (2 * sigma * sigma))),
              "within 50 deg of +z": (lambda cw, w: np.abs(np.arctan2(w, cw)) < math.radians(50), 100 / 360)}
    assert events["speed < r"][1] == pytest.approx(0.6)
    seeds, sizes = 1000, (25, 100)
    covered = {(e, n): 0 for e in events for n in sizes}
    means = {e: [] for e in events}
    for seed in range(seeds):
        u = unit_latin_hypercube(100, 3, seed)  # a third, unused input: a hypercube in more dimensions than the event
        cw, w = np.asarray(to_values(axis, u[:, 0])), np.asarray(to_values(axis, u[:, 1]))
        for e, (event, p_true) in events.items():
            hit = event(cw, w)
            means[e].append(hit.mean())
            for n in sizes:
                iv = wilson_interval(int(hit[:n].sum()), n)
                covered[e, n] += iv.low <= p_true <= iv.high
    for e, (_, p_true) in events.items():
        assert np.mean(means[e]) == pytest.approx(p_true, abs=0.005)  # unbiased
    for key, c in covered.items():
        assert c / seeds >= 0.93, (key, c / seeds)


# -- the outcome of a run ----------------------------------------------------------------------

def test_each_run_fails_for_its_first_reason():
    df = pd.DataFrame({
        "sim_id": range(6),
        "status": ["ok", "diverged", "ok", "ok", "ok", "ok"],
        "laydown_offset_max_abs_m": [0.5, np.nan, np.nan, 2.0, 0.5, 2.0],
        "laydown_far_m": [130.0, np.nan, np.nan, 130.0, 110.0, 110.0],
    })
    spec = LaneSpec(max_offset_m=1.75, min_far_m=120.0, source="test")
    got = outcomes(df, spec)
    assert list(got) == ["cleared", "not ok", "not fully out", "off lane", "short", "off lane"]
    assert (got == "cleared").equals(lane_cleared(df, 1.75, 120.0).rename("lane_outcome"))
    res = lane_probability(df, spec)
    assert res.interval.k == 1 and res.interval.n == 6
    assert res.counts == {"not ok": 1, "not fully out": 1, "off lane": 2, "short": 1}
    assert list(res.convergence["n_runs"]) == [6]


def test_convergence_rows_double_from_25_up_to_all():
    assert convergence_sizes(1024) == [25, 50, 100, 200, 400, 800, 1024]
    assert convergence_sizes(200) == [25, 50, 100, 200]
    assert convergence_sizes(10) == [10]


# -- a small study through the sweep machinery ---------------------------------------------------

STUDY = """
name = "lane_small"
base = "baseline"
{short}
[design]
kind = "lhs"
samples = 32
seed = 7

[[axes]]
key = "environment.crosswind"
distribution = "normal"
mean = 0.0
std = 2.5

[[axes]]
key = "environment.wind"
distribution = "normal"
mean = 0.0
std = 2.5

[[axes]]
key = "launch.azimuth_deg"
distribution = "normal"
mean = 0.0
std = 0.5

[[axes]]
key = "pullout.beta"
distribution = "normal"
mean = 0.5
std = 0.15
bounds = [0.5, 1.0]

[lane]
# this 20 m charge lies about 23.8 +- 0.4 m far with offsets of 0.3 +- 0.2 m: limits that split it
max_offset_m = {limit}
min_far_m = 23.6
source = "test limits for a 20 m charge"
topview_runs = 8
"""


def write_study(tmp_path, limit="0.3", name="lane.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(STUDY.format(short=short_line(), limit=limit)), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def study(tmp_path_factory, tmm):
    """The small study flown once through `miclic sweep` in this process: (its file, its output
    folder, (exit status, stdout, stderr)). Each test that reads it works alone."""
    from miclic.cli import main

    tmp = tmp_path_factory.mktemp("lane_study")
    path, out = write_study(tmp), tmp / "out"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        rc = main(["sweep", str(path), "-o", str(out), "--no-progress", "--step-check", "0", "--segment-check", "0"])
    return path, out, (rc, stdout.getvalue(), stderr.getvalue())


def test_a_small_study_gives_the_fraction_of_cleared_runs(study):
    path, out, (rc, stdout, err) = study
    assert rc == 0, err
    df, _ = sweeps.read_results(out / "results.parquet")
    cleared = lane_cleared(df, 0.3, 23.6)
    prob = pd.read_csv(out / "lane" / "probability.csv").iloc[0]
    assert prob["n_runs"] == len(df) == 32
    assert prob["cleared"] == cleared.sum() and prob["P"] == pytest.approx(cleared.mean())
    assert 0 < cleared.sum() < 32  # the limits split this sample: the test can tell P from 0 or 1
    iv = wilson_interval(int(cleared.sum()), 32)
    assert (prob["P_low"], prob["P_high"]) == pytest.approx((iv.low, iv.high))
    assert prob[["n_not_ok", "n_not_fully_out", "n_off_lane", "n_short"]].sum() == 32 - cleared.sum()
    conv = pd.read_csv(out / "lane" / "convergence.csv")
    assert list(conv["n_runs"]) == [25, 32] and conv["P"].iloc[-1] == pytest.approx(cleared.mean())
    assert conv["cleared"].iloc[0] == cleared[df["sim_id"] < 25].sum()
    assert f"lane: P = {cleared.mean():.4f}" in stdout
    md = (out / "lane" / "probability.md").read_text()
    assert "Wilson interval" in md and "test limits for a 20 m charge" in md and "Owen 1997" in md
    # the top view: the first 8 runs flown again, the same lay-downs as the table's
    lines = pd.read_parquet(out / "lane" / "topview.parquet")
    assert sorted(lines["sim_id"].unique()) == list(range(8))
    assert "give the table's lay-down offsets" in md
    again = lines.groupby("sim_id")["laydown_offset_max_abs_m"].first()
    np.testing.assert_allclose(again, df.set_index("sim_id")["laydown_offset_max_abs_m"].iloc[:8], atol=1e-9)
    assert (lines.groupby("sim_id")["point"].max() == 20).all()  # 20 segments of 1 m: 21 points
    for fig in ("lane_convergence.png", "lane_topview.png"):
        assert_plotted(out / "figures" / fig)


def test_the_report_is_rewritten_from_the_table_without_flying(study, capsys, tmp_path):
    """On a copy of the study's folder (the fixture's stays as flown), so it runs alone or in any
    order (it used to skip when run alone). The lane table is removed before, so it is rewritten,
    not left over. Fails on (spot-checked): `miclic sweep --from-table` of a lane study not
    writing the lane report (miclic/commands/sweep.py's `_write_lane(table, out, fly=False)`
    removed)."""
    _, flown, (rc, _, err) = study
    assert rc == 0, err
    out = tmp_path / "out"
    shutil.copytree(flown, out)
    before = (out / "lane" / "probability.csv").read_text()
    (out / "lane" / "probability.csv").unlink()
    (out / "figures" / "lane_topview.png").unlink()
    rc, stdout, err = run_cli(capsys, "sweep", "--from-table", out / "results.parquet")
    assert rc == 0, err
    assert (out / "lane" / "probability.csv").read_text() == before
    assert (out / "figures" / "lane_topview.png").exists()
    # into another folder: the study's stored top view is found next to its table
    other = out.parent / "other"
    rc, stdout, err = run_cli(capsys, "sweep", "--from-table", out / "results.parquet", "-o", other)
    assert rc == 0, err
    assert (other / "lane" / "probability.csv").read_text() == before
    assert (other / "figures" / "lane_topview.png").exists() and (other / "lane" / "topview.parquet").exists()


# -- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("change, message", [
    ({"max_offset_m": -1.0}, "lane.max_offset_m = -1.0 is invalid: must be a finite number > 0"),
    ({"max_offset_m": math.inf}, "lane.max_offset_m = inf is invalid: must be a finite number > 0"),
    ({"min_far_m": "far"}, "lane.min_far_m = 'far' is invalid: must be a finite number"),
    ({"source": ""}, "lane.source = '' is invalid: must be a non-empty string"),
    ({"confidence": 1.5}, "lane.confidence = 1.5 is invalid: must be a number >= 0.5 and < 1"),
    ({"topview_runs": -3}, "lane.topview_runs = -3 is invalid: must be an integer between 0 and 2000"),
    ({"width": 3.0}, "lane.width = 3.0 is invalid: unknown key"),
])
def test_a_bad_lane_table_names_its_field(change, message):
    data = {"base": "baseline", "design": {"kind": "lhs", "samples": 4},
            "axes": [{"key": "environment.crosswind", "distribution": "normal", "mean": 0.0, "std": 1.0}],
            "lane": {"max_offset_m": 1.75, "source": "s", **change}}
    with pytest.raises(ScenarioError) as exc:
        sweeps.sweep_from_dict(data)
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_a_lane_table_needs_a_source_and_a_latin_hypercube():
    axes = [{"key": "environment.crosswind", "values": [0.0, 1.0]}]
    with pytest.raises(ScenarioError, match=r"^lane.source = \(missing\) is invalid"):
        sweeps.sweep_from_dict({"base": "baseline", "design": {"kind": "lhs", "samples": 4}, "axes": axes,
                                "lane": {"max_offset_m": 1.0}})
    with pytest.raises(ScenarioError, match=r"^lane = 'a \[lane\] table' is invalid: must be used with design.kind = 'lhs'"):
        sweeps.sweep_from_dict({"base": "baseline", "axes": axes, "lane": {"source": "s"}})


def test_the_dry_run_states_the_lane_criterion(tmp_path, capsys):
    rc, stdout, err = run_cli(capsys, "sweep", write_study(tmp_path), "-o", tmp_path / "o", "--dry-run")
    assert rc == 0, err
    assert "lane: |z| <= 0.3 m, far end at x >= 23.6 m; 95% Wilson interval; top view of 8 runs" in stdout


def test_the_cli_refuses_a_negative_lane_limit_before_flying(tmp_path, capsys):
    rc, _, err = run_cli(capsys, "sweep", write_study(tmp_path, limit="-0.5"), "-o", tmp_path / "o")
    assert rc == 2 and "lane.max_offset_m = -0.5 is invalid: must be a finite number > 0" in err
    assert not (tmp_path / "o" / "results.parquet").exists()


def test_the_shipped_study_states_its_inputs():
    defn = sweeps.load_sweep("sweep_lane_probability")
    assert defn.design == "lhs" and defn.lane.max_offset_m == LANE_LIMIT_M and defn.lane.min_far_m == 120.0
    axes = {a.key: a for a in defn.axes}
    cw, w = axes["environment.crosswind"], axes["environment.wind"]
    assert cw.distribution == w.distribution == "normal" and cw.mean == w.mean == 0.0 and cw.std == w.std
    assert all(a.distribution == "normal" for a in defn.axes)
    assert axes["pullout.beta"].interval == (0.5, 1.0)  # a physical pick-up: beta >= 1/2
    assert defn.to_dict()["lane"]["source"] == defn.lane.source
