"""The `miclic` command end to end: real files out, clear one-line errors, no tracebacks."""

import json
import subprocess
import sys

import pandas as pd
import pytest


def miclic(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "miclic.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


def test_run_writes_summary_history_and_figures(tmp_path):
    out = tmp_path / "run"
    r = miclic("run", "paper_2019", "--case", "all", "--set", "integration.t_max=1.0", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "segments_at_burnout" in r.stdout and "case 4 (regressive)" in r.stdout
    data = json.loads((out / "summary.json").read_text())
    assert len(data["summary"]) == 4 and data["units"]["range_m"] == "m"
    assert {d["status"] for d in data["summary"]} == {"t_max"}
    hist = pd.read_csv(out / "history.csv")
    assert set(hist["run"]) == {d["run"] for d in data["summary"]}
    for png in ("flight_path", "tension", "aoa", "velocity", "tail_acceleration", "segments"):
        assert (out / f"{png}.png").stat().st_size > 10_000


def test_run_validation_chain(tmp_path):
    r = miclic("run", "validation_chain", "--set", "line.sections[0].length=5", "--set", "outputs.phi_segments=[1, 5]",
               "--set", "integration.t_max=0.2", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())["summary"]
    assert summary["status"] == "t_max" and summary["energy_drift_rel"] < 1e-9
    assert (tmp_path / "angles.png").exists()


@pytest.mark.parametrize("args, expect", [
    (["run", "paper_2019", "--set", "rocket.mass=-5"], "rocket.mass = -5.0 is invalid: must be a finite number > 0 kg"),
    (["run", "paper_2019", "--set", "rocket.wings=2"], "unknown key 'wings'"),
    (["run", "paper_2019", "--set", "integration.dt=0.1"], "integration.dt = 0.1 is invalid"),
    (["run", "paper_2019", "--case", "9"], "thrust.case = 9 is invalid"),
    (["run", "paper_2019", "--set", "thrust.eng=/nonexistent/motor.eng"], "cannot be read"),
    (["run", "nowhere.toml"], "no such file"),
    (["run", "validation_chain", "--case", "1"], "has no rocket"),
    (["run", "paper_2019", "--set", "elevation"], "KEY=VALUE"),
])
def test_bad_input_is_one_clear_line(tmp_path, args, expect):
    r = miclic(*args, "--out", str(tmp_path))
    assert r.returncode == 2
    assert expect in r.stderr
    assert "Traceback" not in r.stderr + r.stdout


@pytest.mark.skipif(__import__("shutil").which("nvidia-smi") is not None, reason="this machine has a GPU")
def test_missing_gpu_is_one_clear_line(tmp_path):
    r = miclic("run", "paper_2019", "--arch", "cuda", "--set", "integration.t_max=0.1", "--out", str(tmp_path))
    assert r.returncode == 2
    assert "arch = 'cuda' is unavailable" in r.stderr and "Traceback" not in r.stderr


def test_help_lists_every_command():
    r = miclic("--help")
    assert r.returncode == 0
    for cmd in ("run", "sweep", "crosscheck", "reproduce", "bench"):
        assert cmd in r.stdout


def test_bench_prints_one_json_line_per_batch():
    r = miclic("bench", "--batch", "5", "--threads", "1")
    assert r.returncode == 0, r.stderr
    (line,) = r.stdout.strip().splitlines()
    rec = json.loads(line)
    assert {"batch", "sims_per_s", "ns_per_segment_stage", "compile_s", "arch"} <= rec.keys()
    assert rec["batch"] == 5 and rec["cores"] == 1 and rec["lanes"] == 4 and rec["sims_per_s"] > 0
    assert rec["segment_stages_per_sim"] > 1.5e6  # a whole paper flight was simulated
    bad = miclic("bench", "--threads", "0")
    assert bad.returncode == 2 and "--threads = 0 is invalid" in bad.stderr and "Traceback" not in bad.stderr
