"""Sweeps run with the real TMM kernel: rows and statuses, a diverging run as a row, the Dask
backend on a real 2-worker LocalCluster (equal results; a worker killed mid-sweep loses and
duplicates nothing), resume after an interrupted sweep. `miclic sweep` on the same sweep, each
call a new process (one of them killed mid-sweep), is in test_sweep_cli.py."""

from __future__ import annotations

import os
import signal
import textwrap

import pandas as pd
import pytest

import sweeps
import warm_kernels
from conftest import short_line
from miclic import ScenarioError
from miclic.outputs import SUMMARY_KEYS
from sweeps import storage

import tmm_taichi as tmm  # noqa: E402 -- a broken install must fail here, never skip

# A short line (20 m explosive + 10 m rope) keeps each run cheap. rocket.diameter = 5 m is an
# absurd rocket whose aerodynamic moment, over J = 12.8 kg m^2, is far too stiff for RK4 at
# dt = 1e-3 s: those runs blow up within 0.02 s, the kernel reports them as 'diverged' and the
# others go on.
SWEEP = """
name = "test-small"
base = "paper_2019"
""" + short_line() + """
[[axes]]
key = "thrust"
values = ["neutral", "regressive"]
[[axes]]
key = "launch.elevation_deg"
range = [30, 50, 10]
[[axes]]
key = "line.sections[0].linear_mass"
values = [6.0, 8.0]
[[axes]]
key = "rocket.diameter"
values = [0.13, 5.0]
[run]
batch_size = 5
[envelope]
quantities = ["range_m"]  # one quantity map, not nine: test_sweep_envelope draws each kind of figure
"""
N_RUNS = 24


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "small.toml"
    path.write_text(textwrap.dedent(SWEEP), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def local_run(sweep_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    return sweeps.run_sweep(sweeps.load_sweep(sweep_file), out)


def test_local_sweep_rows_and_statuses(local_run):
    df = local_run.table
    assert len(df) == N_RUNS and df["sim_id"].tolist() == list(range(N_RUNS))
    assert list(df.columns) == ["sim_id", "thrust", "launch.elevation_deg", "line.sections[0].linear_mass",
                                "rocket.diameter", *SUMMARY_KEYS, "error"]
    assert local_run.n_batches == 5 and len(storage.existing_parts(local_run.out_dir)) == 5
    stiff = df["rocket.diameter"] == 5.0
    # the diverging runs are rows with their status and the time it happened, not the end of the sweep
    assert (df.loc[stiff, "status"] == "diverged").all()
    # with the solver's reason: the blow-up leaves a bound of miclic.bounds before it is non-finite
    assert df.loc[stiff, "error"].str.contains(r" at t = [0-9.e-]+ s \(miclic.bounds\)$").all()
    assert df.loc[stiff, "end_time_s"].gt(0).all() and df.loc[stiff, "range_m"].isna().all()
    assert df.loc[~stiff, "status"].isin(["ok", "t_max"]).all() and (df.loc[~stiff, "error"] == "").all()
    assert df.loc[~stiff & (df["status"] == "ok"), "range_m"].gt(0).all()
    stored, meta = storage.read_results(local_run.out_dir)
    pd.testing.assert_frame_equal(stored, df)
    assert meta["sweep"]["name"] == "test-small" and meta["units"]["rocket.diameter"] == "m"


def test_rows_match_direct_kernel_calls(local_run, sweep_file):
    """A run's row does not depend on its batch: compare with one simulate_batch of 3 points."""
    defn = sweeps.load_sweep(sweep_file)
    table = sweeps.points(defn).iloc[[0, 13, 22]]
    direct = tmm.simulate_batch(sweeps.build_scenarios(defn, table)).summary
    rows = local_run.table.iloc[[0, 13, 22]].reset_index(drop=True)
    for key in ("range_m", "flight_time_s", "peak_tension_N", "end_time_s"):
        pd.testing.assert_series_equal(rows[key], direct[key].astype(float), check_names=False)


def test_existing_results_need_resume_or_overwrite(local_run, sweep_file):
    defn = sweeps.load_sweep(sweep_file)
    with pytest.raises(ScenarioError, match="already holds 5 result parts; pass --resume"):
        sweeps.run_sweep(defn, local_run.out_dir)
    other = sweeps.load_sweep(sweep_file, overrides={"pullout.beta": 0.5})
    with pytest.raises(ScenarioError, match="come from a different sweep"):
        sweeps.run_sweep(other, local_run.out_dir, resume=True)
    # resume of a finished sweep runs nothing and gathers the same table
    again = sweeps.run_sweep(defn, local_run.out_dir, resume=True)
    assert again.batches_run == 0 and again.batches_skipped == 5
    pd.testing.assert_frame_equal(again.table, local_run.table)


def test_resume_after_an_interrupted_sweep(local_run, sweep_file, tmp_path):
    defn = sweeps.load_sweep(sweep_file)

    def stop_after_two(index, path):
        if index == 1:
            raise KeyboardInterrupt  # Ctrl-C between batches 2 and 3

    with pytest.raises(KeyboardInterrupt):
        sweeps.run_sweep(defn, tmp_path, on_part=stop_after_two)
    parts = storage.existing_parts(tmp_path)
    assert [p.name for p in parts] == ["part-00000.parquet", "part-00001.parquet"]
    stamps = {p.name: p.stat().st_mtime_ns for p in parts}
    ran = []
    run = sweeps.run_sweep(defn, tmp_path, resume=True, on_part=lambda i, p: ran.append(i))
    assert sorted(ran) == [2, 3, 4] and run.batches_skipped == 2
    assert {p.name: p.stat().st_mtime_ns for p in parts} == stamps  # the first two were not redone
    pd.testing.assert_frame_equal(run.table, local_run.table)


def test_dask_local_cluster_equals_in_process_and_survives_a_killed_worker(sweep_file, local_run, tmp_path):
    from sweeps.backends import DaskBackend

    defn = sweeps.load_sweep(sweep_file)
    # its workers' kernel (half the cores each) cached first: else both compile it, and the
    # killed one's successor a third time
    warm_kernels.fly(threads=max(1, (os.cpu_count() or 1) // 2))
    with DaskBackend(n_workers=2) as backend:
        assert backend.scheduler_address.startswith("tcp://127.0.0.1:")
        run = sweeps.run_sweep(defn, tmp_path / "dask", backend=backend)
        pd.testing.assert_frame_equal(run.table, local_run.table)
        assert run.backend == "dask"

        killed = []

        def kill_a_worker(index, path):
            if not killed:
                pids = backend.client.run(os.getpid)
                addr, pid = sorted(pids.items())[0]
                os.kill(pid, signal.SIGKILL)
                killed.append(addr)

        run = sweeps.run_sweep(defn, tmp_path / "dask-kill", backend=backend, batch_size=2, on_part=kill_a_worker)
        assert killed
        assert run.table["sim_id"].tolist() == list(range(N_RUNS))
        pd.testing.assert_frame_equal(run.table, local_run.table)
        assert len(storage.existing_parts(tmp_path / "dask-kill")) == 12


def test_step_check_says_which_differences_are_not_a_step_error():
    """The rest phase's outputs (ensemble numbers, with end = rest) and those the line's slack whip
    moves (slow to converge) carry a note, in sweep.json and in the printout; other outputs none."""
    from sweeps import step_check

    assert step_check.reading("range_m", rest=False) == step_check.reading("range_m", rest=True) == ""
    assert "slack whip" in step_check.reading("laydown_near_m", rest=False)
    assert "rest phase" in step_check.reading("rocket_rest_x_m", rest=True)
    assert step_check.reading("rocket_rest_x_m", rest=False) == ""  # ended at the impact: a plain output

    def out(key):
        return {"max_abs": 0.5, "median_abs": 0.25, "max_rel": 0.01, "sim_id": 3, "unit": "m", "converged": True,
                "note": step_check.reading(key, rest=False)}

    text = step_check.format_report({"points": 1, "sim_ids": [3], "step_factor": 4, "statuses": {"ok": 1},
                                     "outputs": {k: out(k) for k in ("range_m", "laydown_near_m")}})
    lines = {line.split(":")[0].strip(): line for line in text.splitlines()[1:]}
    assert lines["range_m"].endswith("sim 3, median 0.25 m)")
    assert lines["laydown_near_m"].endswith("(moved by the line's slack whip at the impact: slow to converge in dt, "
                                            "docs/MODEL_NOTES.md)")
