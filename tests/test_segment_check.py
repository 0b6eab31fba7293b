"""`miclic sweep --segment-check K` (issue 29 item 4): K of a sweep's ok points flown again at half
the segment length and half the step, the largest difference per output recorded in sweep.json
beside the step check's and printed beside it; 0 skips it; refused with --from-table."""

from __future__ import annotations

import json
import textwrap

import pandas as pd
import pytest

import sweeps
from conftest import run_cli, short_line
from sweeps import segment_check


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    """Four points of a 30 m line (two elevations x two explosive masses)."""
    path = tmp_path_factory.mktemp("segcheck") / "small.toml"
    path.write_text(textwrap.dedent("""
        name = "segment-check"
        base = "baseline"
        [[axes]]
        key = "launch.elevation_deg"
        values = [30.0, 40.0]
        [[axes]]
        key = "line.sections[0].linear_mass"
        values = [6.0, 7.0]
        """) + short_line(), encoding="utf-8")
    return path


def test_the_finer_flights_halve_the_segment_and_the_step_and_skip_the_segment_counts(sweep_file):
    defn = sweeps.load_sweep(sweep_file)
    table = pd.DataFrame({"sim_id": [0, 1, 2, 3], "status": ["ok", "diverged", "ok", "ok"],
                          "range_m": [20.0, float("nan"), 21.0, 22.0], "segments_deployed": [30, 0, 30, 30]})
    flown = []

    def solver(scenarios, arch):
        flown.extend(scenarios)
        return pd.DataFrame({"status": ["ok"] * len(scenarios), "range_m": [20.5, 21.0, 22.25][:len(scenarios)],
                             "segments_deployed": [60] * len(scenarios)})

    res = segment_check.segment_check(defn, table, k=3, solver=solver)
    assert res["sim_ids"] == [0, 2, 3] and res["segment_factor"] == 2 and res["step_factor"] == pytest.approx(2 ** 1.25)
    assert [(sc.line.segment_length, sc.integration.dt) for sc in flown] == [(0.5, pytest.approx(1e-3 * 0.5 ** 1.25))] * 3
    assert flown[1].launch.elevation_deg == 40.0 and flown[1].line.sections[0].linear_mass == 6.0  # sim 2's point
    assert set(res["outputs"]) == {"range_m"}  # segment counts double by definition: not compared
    assert res["outputs"]["range_m"]["max_abs"] == 0.5 and res["outputs"]["range_m"]["sim_id"] == 0
    text = segment_check.format_report(res, step={"outputs": {"range_m": {"max_abs": 1.5e-4}}})
    assert text.startswith("segment check: 3 points flown again at l_s/2 and dt x 0.42 (sim_ids 0, 2, 3)")
    assert res["outputs"]["range_m"]["median_abs"] == 0.25  # |20.5 - 20|, |21 - 21|, |22.25 - 22|
    assert "range_m: 0.5 m (0.024 relative, sim 0, median 0.25 m); step check 0.00015 m" in text


def test_a_sweep_records_its_segment_check_beside_its_step_check(sweep_file, tmp_path, capsys):
    out = tmp_path / "out"
    rc, stdout, err = run_cli(capsys, "sweep", sweep_file, "-o", out, "--no-progress", "--no-envelope",
                              "--step-check", "2", "--segment-check", "2")
    assert rc == 0, err
    manifest = json.loads((out / "sweep.json").read_text())
    seg, step = manifest["segment_check"], manifest["step_check"]
    assert seg["points"] == 2 and seg["sim_ids"] == [0, 3] and seg["statuses"] == {"ok": 2}
    rng = seg["outputs"]["range_m"]
    assert rng["unit"] == "m" and rng["max_abs"] > 0 and rng["note"] == ""
    # the discretisation error of l_s = 1 m is far above the step error of dt = 1e-3 s
    assert rng["max_abs"] > 10 * step["outputs"]["range_m"]["max_abs"]
    assert "segments_deployed" not in seg["outputs"] and "slack whip" in seg["outputs"]["laydown_near_m"]["note"]
    assert stdout.index("step check: 2 points") < stdout.index("segment check: 2 points flown again at l_s/2 and dt x 0.42")
    line = next(x for x in stdout.splitlines() if x.strip().startswith("range_m:") and "step check" in x)
    assert f"{rng['max_abs']:.3g} m" in line
    # 0 skips it; --from-table runs nothing and refuses it
    rc, stdout, err = run_cli(capsys, "sweep", sweep_file, "-o", tmp_path / "none", "--no-progress", "--no-envelope",
                              "--step-check", "0", "--segment-check", "0")
    assert rc == 0, err
    assert "segment check" not in stdout and "segment_check" not in json.loads((tmp_path / "none" / "sweep.json").read_text())
    rc, _, err = run_cli(capsys, "sweep", "--from-table", out / "results.parquet", "--segment-check", "2")
    assert rc == 2 and "--segment-check is invalid with --from-table" in err
