"""The cross-wind studies (issue 20): the lane constraint, the wind limit per design and the aim-off.

Every check that can be made against a direct flight is: the wind limit a study interpolates is
confirmed by flights just below and above it, and the aim-off's azimuth flown with `miclic run`
gives the offsets the aim-off reported. Short lines (30 m) keep the flights to about 2 s.
"""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

import sweeps
import tmm_taichi
from conftest import run_cli as cli
from conftest import short_line
from miclic.loader import apply_overrides
from sweeps.crosswind import CROSSWIND, wind_limits
from sweeps.crosswind.report import write_crosswind
from sweeps.definition import EnvelopeSpec
from sweeps.envelope import constraints
from sweeps.lane import LANE_LIMIT_M, OFFSET, lane_cleared
from figure_checks import assert_plotted

LIMIT = 0.25  # m: a lane limit the short line crosses between 2 and 4 m/s of cross-wind at 35 deg


def sweep_file(tmp_path, winds, elevations, limit=LIMIT, name="wind"):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\nbase = "baseline"\n' + short_line() + f"""
[[axes]]
key = "thrust"
values = ["neutral"]
[[axes]]
key = "environment.crosswind"
values = {json.dumps(winds)}
[[axes]]
key = "launch.elevation_deg"
values = {json.dumps(elevations)}
[envelope]
x = "launch.elevation_deg"
y = "environment.crosswind"
by = "thrust"
max_abs_aoa_deg = inf
max_peak_tension_powered_N = inf
min_laydown_straightness = 0.0
max_laydown_offset_abs_m = {limit}
lane_source = "a test limit"
""", encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def wind_sweep(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wind_sweep")
    defn = sweeps.load_sweep(sweep_file(tmp, [0.0, 2.0, 4.0, 6.0, 8.0], [35.0]))
    run = sweeps.run_sweep(defn, tmp / "out")
    return defn, run.table, tmp


def test_lane_constraint_holds_where_the_offset_is_within_the_limit(wind_sweep):
    defn, df, _ = wind_sweep
    sat = constraints(df, defn.envelope)
    assert (sat["lane"] == (df[OFFSET] <= LIMIT)).all()
    assert sat["lane"].tolist() == [True, True, False, False, False]  # offsets 0, 0.11, 0.26, 0.45, 0.67 m
    no_lane = constraints(df, EnvelopeSpec(y=CROSSWIND, max_abs_aoa_deg=math.inf))
    assert no_lane["lane"].all()  # inf: no lane constraint (every version 3 sweep)
    assert lane_cleared(df, LIMIT).tolist() == sat["lane"].tolist()


def test_the_wind_limit_is_confirmed_by_direct_flights_either_side(wind_sweep):
    """Measured: the limit interpolated between 2 and 4 m/s is 3.5817 m/s (model version 5, the
    continuous pay-out; 3.8325 m/s with version 4's), where a direct flight
    has its offset 1.6 mm under the limit (the offset's curvature in the wind): 0.02 m/s of wind.
    Flights 0.1 m/s either side (5x that) must fall on either side of the lane limit."""
    defn, df, _ = wind_sweep
    wl = wind_limits(df, defn.envelope, ["thrust", "launch.elevation_deg"])
    row = wl.iloc[0]
    assert row["limited_by"] == "lane" and row["interpolated"] and not row["at_edge"]
    assert (row["wind_below_mps"], row["wind_above_mps"]) == (2.0, 4.0)
    w = float(row["wind_limit_mps"])
    base = defn.base_scenario()
    offsets = []
    for wind in (w - 0.1, w, w + 0.1):
        sc = apply_overrides(base, {"environment.crosswind": wind, "launch.elevation_deg": 35.0})
        offsets.append(tmm_taichi.simulate(sc, history=False).summary[OFFSET])
    assert offsets[0] < LIMIT < offsets[2]
    assert abs(offsets[1] - LIMIT) < 3 * 1.6e-3


def test_wind_limit_at_the_edge_without_wind_and_not_interpolated():
    spec = EnvelopeSpec(y=CROSSWIND, max_abs_aoa_deg=math.inf, max_laydown_offset_abs_m=1.0)
    winds = [0.0, 2.0, 4.0]

    def table(offsets, deployed=(1, 1, 1), elevation=30.0):
        return pd.DataFrame({
            "thrust": "p", "launch.elevation_deg": elevation, CROSSWIND: winds, "status": "ok",
            OFFSET: offsets, "full_deployment_time_s": [1.0 if d else math.nan for d in deployed],
            "arrest_broken": False, "peak_tension_powered_N": 1.0, "peak_arrest_force_N": 1.0,
            "max_abs_aoa_powered_deg": 1.0, "laydown_straightness": 1.0, "laydown_far_m": 100.0})

    def limit(df):
        return wind_limits(df, spec, ["thrust", "launch.elevation_deg"]).iloc[0]

    edge = limit(table([0.0, 0.3, 0.6]))
    assert edge["at_edge"] and edge["wind_limit_mps"] == 4.0 and "extend the wind axis" in edge["note"]
    lane = limit(table([0.0, 0.5, 1.5]))
    assert lane["interpolated"] and lane["wind_limit_mps"] == pytest.approx(3.0)  # 0.5 + (1.5 - 0.5) / 2
    calm = limit(table([1.2, 1.5, 2.0]))
    assert math.isnan(calm["wind_limit_mps"]) and calm["limited_by"] == "lane"
    out = limit(table([0.0, 0.5, math.nan], deployed=(1, 1, 0)))
    assert not out["interpolated"] and out["wind_limit_mps"] == 2.0 and out["limited_by"] == "deployed+lane"


def test_wind_limit_of_an_axis_with_negative_winds_walks_each_side_from_still_air():
    """Winds -4 ... 4 m/s (issue 32: the walk used to start at the most negative wind, infeasible,
    and answered NaN): each side is walked from still air in |w_z|, the smaller limit is the
    design's (a magnitude), and the note names the side and the other side's limit. A walk from
    the smallest wind fails here (NaN); one that ignores the negative side gives 3.0."""
    spec = EnvelopeSpec(y=CROSSWIND, max_abs_aoa_deg=math.inf, max_laydown_offset_abs_m=1.0)
    winds = [-4.0, -2.0, 0.0, 2.0, 4.0]
    # offsets |z|: from the right the charge drifts faster (the launcher turned to the left, say)
    offsets = [2.0, 0.8, 0.0, 0.5, 1.5]
    df = pd.DataFrame({
        "thrust": "p", "launch.elevation_deg": 30.0, CROSSWIND: winds, "status": "ok", OFFSET: offsets,
        "full_deployment_time_s": 1.0, "arrest_broken": False, "peak_tension_powered_N": 1.0,
        "peak_arrest_force_N": 1.0, "max_abs_aoa_powered_deg": 1.0, "laydown_straightness": 1.0,
        "laydown_far_m": 100.0})
    row = wind_limits(df.sample(frac=1.0, random_state=1), spec, ["thrust", "launch.elevation_deg"]).iloc[0]
    # right side: 0.8 at 2, 2.0 at 4 -> 1.0 at 2 + 2 x 0.2 / 1.2 = 2.333; left side: 3.0
    assert row["wind_limit_mps"] == pytest.approx(2.0 + 2.0 * 0.2 / 1.2) and row["interpolated"]
    assert "from the right (w_z < 0)" in row["note"] and "from the left (w_z > 0): 3 m/s" in row["note"]
    # mirror images agree: the limit is the positive side's
    mirror = df.assign(**{OFFSET: [1.5, 0.5, 0.0, 0.5, 1.5]})
    row = wind_limits(mirror, spec, ["thrust", "launch.elevation_deg"]).iloc[0]
    assert row["wind_limit_mps"] == pytest.approx(3.0)


def test_the_crosswind_outputs_are_written(wind_sweep):
    defn, df, tmp = wind_sweep
    paths = write_crosswind(df, tmp / "report", defn)
    written = pd.read_csv(paths["wind_limit.csv"])
    assert written["wind_limit_mps"].iloc[0] == pytest.approx(3.5817, abs=1e-4)  # version 5 (version 4: 3.8325)
    assert "a test limit" in paths["wind_limit.md"].read_text()
    # the wind-limit map of this one-design sweep is a single marker (0.04 % of its pixels coloured, about what
    # its legend alone has): its content is the table checked above, its file only that it is a PNG
    assert paths["crosswind_wind_limit.png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in ("crosswind_offsets.png", "crosswind_top_view.png"):
        assert_plotted(paths[name])


def test_from_table_rewrites_the_same_wind_limits(capsys, wind_sweep, tmp_path):
    defn, df, tmp = wind_sweep
    rc, out, err = cli(capsys, "sweep", "--from-table", tmp / "out" / "results.parquet", "-o", tmp_path / "again")
    assert rc == 0, err
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "again" / "envelope" / "wind_limit.csv"),
                                  wind_limits(df, defn.envelope, ["thrust", "launch.elevation_deg"]),
                                  check_dtype=False)
    assert (tmp_path / "again" / "figures" / "crosswind_top_view.png").is_file()


def test_aim_off_flown_with_miclic_run_gives_the_reported_offsets(capsys, tmp_path):
    path = sweep_file(tmp_path, [0.0, 5.0], [40.0], name="aim")
    rc, out, err = cli(capsys, "aim-off", path, "-o", tmp_path / "aim", "--tol", "1e-4")
    assert rc == 0, err
    df = pd.read_csv(tmp_path / "aim" / "aim_off.csv")
    record = json.loads((tmp_path / "aim" / "aim_off.json").read_text())
    assert record["provenance"]["taichi"] and record["sweep"]["name"] == "aim" and record["tol_m"] == 1e-4
    assert (df["aim_status"] == "converged").all() and record["residual_max_m"] <= 1e-4
    calm, windy = df.iloc[0], df.iloc[1]
    assert calm["aim_azimuth_deg"] == 0.0 and calm["iterations"] == 0  # centred as given: the mirror image
    assert windy["aim_azimuth_deg"] < 0 and windy["iterations"] >= 1  # a wind to +z: aim to -z
    assert windy["offset_max_abs_aimed_m"] < 0.5 * windy["offset_max_abs_unaimed_m"]
    rc, out, err = cli(capsys, "run", "baseline", "--set", "line.sections[0].length=20",
                       "--set", "line.sections[1].length=10", "--set", "environment.crosswind=5",
                       "--set", "outputs.phi_segments=[]", "--set", "launch.elevation_deg=40",
                       "--set", f"launch.azimuth_deg={float(windy['aim_azimuth_deg'])!r}",
                       "--no-plots", "-o", tmp_path / "run")
    assert rc == 0, err
    summary = pd.read_csv(tmp_path / "run" / "summary.csv").iloc[0]
    middle = 0.5 * (summary["laydown_offset_min_m"] + summary["laydown_offset_max_m"])
    assert abs(middle - windy["charge_middle_m"]) < 1e-9
    assert abs(summary[OFFSET] - windy["offset_max_abs_aimed_m"]) < 1e-9


def test_aim_off_from_a_stored_sweep_flies_only_the_aimed_points(capsys, wind_sweep, tmp_path):
    defn, df, tmp = wind_sweep
    rc, out, err = cli(capsys, "aim-off", "--from-sweep", tmp / "out", "-o", tmp_path / "stored")
    assert rc == 0, err
    rc, out, err = cli(capsys, "aim-off", sweep_file(tmp_path, [0.0, 2.0, 4.0, 6.0, 8.0], [35.0]), "-o", tmp_path / "flown")
    assert rc == 0, err
    stored, flown = (pd.read_csv(tmp_path / d / "aim_off.csv") for d in ("stored", "flown"))
    pd.testing.assert_frame_equal(stored, flown)  # the sweep's rows are the first iterate, bit for bit
    a, b = (json.loads((tmp_path / d / "aim_off.json").read_text())["flights"] for d in ("stored", "flown"))
    assert b - a == len(df)  # the first launch was not flown again
    rc, out, err = cli(capsys, "aim-off", "--from-sweep", tmp / "out", "--set", "launch.elevation_deg=30", "-o",
                       tmp_path / "x")
    assert rc == 2 and "--from-sweep is invalid with a SWEEP or --set" in err


def test_aim_off_refuses_an_azimuth_axis_and_a_bad_tolerance(capsys, tmp_path):
    path = tmp_path / "az.toml"
    path.write_text('name = "az"\nbase = "baseline"\n[[axes]]\nkey = "launch.azimuth_deg"\nvalues = [0.0, 5.0]\n')
    rc, out, err = cli(capsys, "aim-off", path, "-o", tmp_path / "o")
    assert rc == 2 and "launch.azimuth_deg" in err and len(err.strip().splitlines()) == 1
    rc, out, err = cli(capsys, "aim-off", "--tol", "-1", "-o", tmp_path / "o")
    assert rc == 2 and "--tol" in err and "must be a finite number > 0" in err


def test_the_shipped_lane_limits_are_the_cleared_strip_less_the_vehicle_lane():
    """The 1.75 m is written in sweeps.lane and in each shipped study's file: they must agree."""
    assert LANE_LIMIT_M == 4.0 - 2.25
    assert sweeps.load_sweep("sweep_crosswind").envelope.max_laydown_offset_abs_m == LANE_LIMIT_M
    assert sweeps.load_sweep("sweep_lane_probability").lane.max_offset_m == LANE_LIMIT_M
