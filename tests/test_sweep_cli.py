"""`miclic sweep` end to end on the small sweep of test_sweep_run.py: resume after the process is
killed between batches (and after Ctrl-C), in a process of its own; in this one (miclic.cli.main,
as in test_cli.py), the outputs and where they are said to be, the envelope again from the stored
table, a refused rerun, bad input before anything runs, and the Exudyn cross-check of a diverged run."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pandas as pd

import sweeps
from sweeps import storage
from conftest import run_cli
from test_sweep_run import N_RUNS, local_run, sweep_file  # noqa: F401 -- the module's fixtures


def _start_cli_sweep(sweep_file, out, *extra):
    return subprocess.Popen([sys.executable, "-m", "miclic.cli", "sweep", str(sweep_file), "--out", str(out),
                             "--batch-size", "1", "--no-progress", "--no-envelope", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_parts(proc, out, n):
    deadline = time.monotonic() + 120
    while len(storage.existing_parts(out)) < n and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)


def test_resume_after_the_process_is_killed_between_batches(sweep_file, local_run, tmp_path):
    out = tmp_path / "killed"
    proc = _start_cli_sweep(sweep_file, out)
    try:
        _wait_for_parts(proc, out, 3)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.communicate()
    before = storage.existing_parts(out)
    assert 3 <= len(before) < N_RUNS, "the sweep should have been killed part-way"
    assert not (out / "results.parquet").exists()
    stamps = {p.name: p.stat().st_mtime_ns for p in before}

    # resumed from the CLI, then interrupted with Ctrl-C: exit 130 and a hint to resume
    proc = _start_cli_sweep(sweep_file, out, "--resume")
    try:
        _wait_for_parts(proc, out, len(before) + 2)
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate()
    if proc.returncode != 0:  # (it may have finished before the signal came)
        assert proc.returncode == 130 and "run the same command with --resume to continue" in err, err
    middle = storage.existing_parts(out)
    assert {p.name: p.stat().st_mtime_ns for p in before} == {p.name: p.stat().st_mtime_ns for p in middle[:len(before)]}

    run = sweeps.run_sweep(sweeps.load_sweep(sweep_file), out, resume=True, batch_size=1)
    assert run.batches_skipped == len(middle) and run.batches_run == N_RUNS - len(middle)
    assert {p.name: p.stat().st_mtime_ns for p in before} == stamps  # the first parts were never redone
    assert run.table["sim_id"].tolist() == list(range(N_RUNS))  # none lost, none twice
    pd.testing.assert_frame_equal(run.table, local_run.table)


def test_cli_runs_a_sweep_and_prints_where_the_outputs_are(sweep_file, tmp_path, capsys):
    out = tmp_path / "cli"
    rc, stdout, err = run_cli(capsys, "sweep", sweep_file, "--out", out, "--no-progress", "--max-powered-tension",
                              "50000", "--batch-size", "12")
    assert rc == 0, err
    assert f"24 runs: " in stdout and "12 diverged" in stdout
    assert str(out / "results.parquet") in stdout and "envelope tables:" in stdout
    assert "sweep_range_m.png" in stdout and (out / "figures" / "sweep_range_m.png").is_file()
    assert "% of the wall time" in stdout and (out / "figures" / "sweep_laydown.png").is_file()
    assert "powered tension <= 50 kN" in (out / "envelope" / "best_designs.md").read_text()
    assert (out / "envelope" / "best_designs.md").is_file() and (out / "results.csv").is_file()
    # the sweep's own step error, by default on 8 of its ok runs (12 here), printed and kept
    assert "step check: 8 points flown again at dt/4" in stdout and "range_m:" in stdout
    assert json.loads((out / "sweep.json").read_text())["step_check"]["points"] == 8
    best = pd.read_csv(out / "envelope" / "best_designs.csv")
    assert len(best) == 4  # 2 profiles x 2 linear masses
    # envelope again from the stored table alone, other limits
    rc, _, err = run_cli(capsys, "sweep", "--from-table", out / "results.parquet", "--max-aoa", "1")
    assert rc == 0, err
    md = (out / "envelope" / "best_designs.md").read_text()
    # the stored [envelope] (with the run's --max-powered-tension in it), then this call's flag
    assert "powered tension <= 50 kN" in md and "|AoA| <= 1 deg" in md
    # a second run without --resume is refused, with the way out in the message
    rc, _, err = run_cli(capsys, "sweep", sweep_file, "--out", out, "--no-progress")
    assert rc == 2 and "pass --resume to continue that sweep or --overwrite" in err


def test_cli_crosscheck_count_is_checked_before_running(sweep_file, tmp_path, capsys):
    rc, _, err = run_cli(capsys, "sweep", sweep_file, "--out", tmp_path / "o", "--crosscheck", "0")
    assert rc == 2 and "--crosscheck = 0 is invalid: must be between 1 and 24" in err
    assert not (tmp_path / "o").exists()


def test_cli_rejects_a_bad_sweep_file_before_running(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "paper_2019"\n[[axes]]\nkey = "launch.elevation_deg"\nvalues = []\n')
    rc, _, err = run_cli(capsys, "sweep", bad, "--out", tmp_path / "o")
    assert rc == 2 and "axes[0].values = [] is invalid: must be a non-empty array" in err
    assert not (tmp_path / "o").exists()
    rc, stdout, _ = run_cli(capsys, "sweep", "--dry-run", "-o", tmp_path / "dry")  # not ./results: it is probed
    assert rc == 0 and "2788 runs" in stdout and "valid; nothing run" in stdout
    assert "(base fielded)" in stdout and "lay-down outputs at rest on the ground" in stdout


def test_cli_crosscheck_compares_a_diverged_run_too(sweep_file, tmp_path, capsys):
    """K = 2 takes one run that TMM reports 'diverged' (rocket.diameter = 5 m, RK4 past its limit)
    and one that landed. The implicit Exudyn reference flies the stiff rocket, so the status row
    of the diverged run fails and the command exits 1: a wrong divergence is caught."""
    out = tmp_path / "cc"
    rc, _, err = run_cli(capsys, "sweep", sweep_file, "--out", out, "--no-progress", "--no-envelope",
                         "--crosscheck", "2")
    table = pd.read_csv(out / "crosscheck_sweep.csv")
    assert {"quantity", "tmm", "reference_value", "abs_diff", "passed"} <= set(table.columns)
    assert table["case"].nunique() == 2 and "range_m" in set(table["quantity"])
    stiff = table[table["case"].str.contains("rocket.diameter=5.0")]
    status = stiff[stiff["quantity"].str.startswith("status")]
    assert len(status) == 1 and status["quantity"].iloc[0].startswith("status (diverged / ")
    assert not status["passed"].iloc[0] and rc == 1, err
