"""The `miclic` command end to end: real files out, clear one-line errors, no tracebacks.

Most calls go through `miclic.cli.main` in this process (the same code path as the console
script, without a new interpreter and kernel compile per call); an exception escaping `main`
would be the traceback a user sees, so each error case checks that `main` returned 2 with one
line on stderr. Four calls run as subprocesses: the help text, the unreachable scheduler, the
missing GPU and bench (a process holds one Taichi runtime, with its arch and threads).
"""

import json
import re
import subprocess
import sys
import tomllib
from importlib import metadata

import pandas as pd
import pytest

import miclic
from conftest import run_cli as cli
from conftest import short_line
from miclic.loader import scenario_from_dict
from figure_checks import assert_plotted


def one_line_error(rc, err, expect):
    assert rc == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and expect in lines[0], err


def test_run_records_what_made_it_and_replaces_only_its_own_files(capsys, tmp_path):
    out = tmp_path / "run"
    rc, stdout, err = cli(capsys, "run", "paper_2019", "--case", "all", "--set", "integration.t_max=1.0", "-o", out)
    assert rc == 0, err
    assert "segments_at_burnout" in stdout and "case 4 (regressive)" in stdout
    data = json.loads((out / "summary.json").read_text())
    assert isinstance(data["summary"], list) and len(data["summary"]) == 4 and data["units"]["range_m"] == "m"
    assert {d["status"] for d in data["summary"]} == {"t_max"}
    assert data["overrides"] == {"integration.t_max": 1.0} and data["case"] == "all"
    assert data["arch"] == "cpu" and data["dt_s"] == [1e-3] * 4
    prov = data["provenance"]
    assert prov["miclic"] == metadata.version("miclic") and prov["taichi"] == metadata.version("taichi")
    assert prov["exudyn"] == metadata.version("exudyn") and prov["python"] == sys.version.split()[0]
    assert prov["git"] is None or len(prov["git"]["commit"]) == 40
    assert "--case all" in data["command"]
    # the recorded TOML is the scenario that ran: loading it gives the same Scenario
    for rec, case in zip(data["scenarios"], (1, 2, 3, 4)):
        sc = miclic.load_scenario("paper_2019", {"thrust.case": case, "integration.t_max": 1.0})
        assert scenario_from_dict(tomllib.loads(rec["toml"])) == sc
    hist = pd.read_csv(out / "history.csv")
    assert set(hist["run"]) == {d["run"] for d in data["summary"]}
    units = pd.read_csv(out / "history_units.csv", keep_default_na=False).set_index("column")["unit"]
    assert list(units.index) == list(hist.columns) and units["t"] == "s" and units["tension_N"] == "N"
    assert units["phi_1"] == "rad"
    flight = ("flight_path", "tension", "aoa", "velocity", "tail_acceleration", "segments")
    for png in flight:
        assert_plotted(out / f"{png}.png")
    # a second run into the same directory replaces exactly the first run's files
    rc, _, err = cli(capsys, "run", "validation_chain", "--set", "line.sections[0].length=5", "--set",
                     "outputs.phi_segments=[1, 5]", "--set", "integration.t_max=0.2", "-q", "--out", out)
    assert rc == 0, err
    assert not any((out / f"{png}.png").exists() for png in flight)  # no stale figure of the other scenario
    assert (out / "angles.png").exists()
    summary = json.loads((out / "summary.json").read_text())["summary"]
    assert len(summary) == 1 and summary[0]["status"] == "t_max" and summary[0]["energy_drift_rel"] < 1e-9
    listed = json.loads((out / ".miclic-files.json").read_text())["files"]
    assert sorted(p.name for p in out.iterdir() if p.name != ".miclic-files.json") == listed


def test_print_scenario_shows_the_resolved_scenario_and_runs_nothing(capsys, tmp_path):
    rc, stdout, err = cli(capsys, "run", "baseline", "--case", "regressive", "--set", "launch.elevation_deg=40",
                          "--print-scenario", "-o", tmp_path / "none")
    assert rc == 0, err
    want = miclic.load_scenario("baseline", {"thrust.case": 4, "launch.elevation_deg": 40})
    assert scenario_from_dict(tomllib.loads(stdout)) == want
    assert not (tmp_path / "none").exists()


def test_version_comes_from_the_package_metadata(capsys):
    rc, stdout, _ = cli(capsys, "--version")
    assert rc == 0 and stdout.strip() == f"miclic {metadata.version('miclic')}"


def test_rerun_a_sweep_row_with_its_history(capsys, tmp_path):
    sweep = tmp_path / "tiny.toml"
    sweep.write_text('name = "tiny"\nbase = "baseline"\n' + short_line(integration__t_max=2.5)
                     + '[[axes]]\nkey = "launch.elevation_deg"\nvalues = [30.0, 45.0]\n')
    rc, _, err = cli(capsys, "sweep", sweep, "-o", tmp_path / "sw", "--no-progress", "--no-envelope", "-q")
    assert rc == 0, err
    rc, stdout, err = cli(capsys, "run", "--from-sweep", tmp_path / "sw", "--sim-id", 1, "-o", tmp_path / "one")
    assert rc == 0, err
    row = pd.read_parquet(tmp_path / "sw" / "results.parquet").set_index("sim_id").loc[1]
    rec = json.loads((tmp_path / "one" / "summary.json").read_text())
    got = rec["summary"][0]
    assert rec["from_sweep"]["sim_id"] == 1 and "launch" in rec["scenarios"][0]["toml"]
    assert tomllib.loads(rec["scenarios"][0]["toml"])["launch"]["elevation_deg"] == 45.0
    assert got["status"] == row["status"]
    for key in ("range_m", "flight_time_s", "peak_tension_N", "segments_deployed", "end_time_s"):
        value = float("nan") if got[key] is None else got[key]  # JSON null is a NaN of the table
        assert value == pytest.approx(row[key], rel=1e-12, nan_ok=True), key
    assert re.search(r"largest relative difference 0$", stdout, re.M)  # exactly 0 (0.0003 would also start with 0)
    assert (tmp_path / "one" / "history.csv").is_file() and (tmp_path / "one" / "flight_path.png").is_file()


@pytest.mark.parametrize("args, expect", [
    (["run", "paper_2019", "--set", "rocket.mass=-5"], "rocket.mass = -5.0 is invalid: must be a finite number > 0 kg"),
    (["run", "paper_2019", "--set", "rocket.wings=2"], "unknown key 'wings'"),
    (["run", "paper_2019", "--set", "integration.dt=0.1"], "integration.dt = 0.1 is invalid"),
    (["run", "paper_2019", "--case", "9"], "thrust.case = 9 is invalid"),
    (["run", "paper_2019", "--set", "thrust.eng=/nonexistent/motor.eng"], "cannot be read"),
    (["run", "nowhere.toml"], "no such file"),
    (["run", "validation_chain", "--case", "1"], "has no rocket"),
    (["run", "paper_2019", "--set", "elevation"], "KEY=VALUE"),
    (["run", "baseline", "--case", "4", "--set", "thrust.case=1"], "both choose the thrust curve"),
    (["run", "baseline", "--sim-id", "3"], "--sim-id = 3 is invalid without --from-sweep"),
    (["run", "--from-sweep", "{tmp}"], "--from-sweep needs --sim-id"),
    (["run", "--from-sweep", "{tmp}", "--sim-id", "0"], "holds no sweep.json"),
    (["run", "baseline", "-o", "{file}"], "is an existing file; must be a directory"),
    (["run", "baseline", "-o", "{file}/sub"], "is a file, so no directory can be made under it"),
    (["run", "baseline", "-o", "{foreign}"], "holds files that miclic run did not write (notes.txt)"),
    (["run", "{empty}"], "is incomplete: it has no based_on and lacks [environment], [rocket]"),
    (["run", "{partial}"], "lacks [environment], [rocket_aero], [thrust]"),
    (["sweep", "--resume", "--overwrite"], "argument --overwrite: not allowed with argument --resume"),
    (["sweep", "-o", "{file}"], "is an existing file; must be a directory"),
    (["sweep", "--workers", "2"], "--workers = 2 is invalid without --backend dask"),
    (["sweep", "--scheduler", "tcp://h:1", "--workers", "2"], "--workers = 2 is invalid with --scheduler"),
    (["sweep", "--scheduler", "tcp://h:1", "--backend", "local"], "is invalid with --backend local"),
    (["sweep", "--scheduler", "head:8786"], "must be tcp://HOST:PORT"),
    (["sweep", "--from-table", "{tmp}", "--resume"], "--resume is invalid with --from-table"),
    (["sweep", "--min-straightness", "2"], "envelope.min_laydown_straightness = 2.0 is invalid"),
    (["crosscheck", "--arch", "gpu"], "argument --arch: invalid choice: 'gpu'"),
    (["crosscheck", "--quick", "-o", "{file}"], "is an existing file; must be a directory"),
    (["calibrate", "calibrate_paper_2019", "-o", "{file}"], "is an existing file; must be a directory"),
    (["bench", "--repeat", "0"], "argument --repeat: 0 is invalid: must be an integer >= 1"),
    (["bench", "--threads", "0"], "argument --threads: 0 is invalid"),
    (["bench", "--batch", "5", "0"], "argument --batch: 0 is invalid"),
    (["sweep", "--batch-size", "0"], "argument --batch-size: 0 is invalid"),
    (["sweep", "--workers", "zero"], "argument --workers: 'zero' is invalid: must be an integer >= 1"),
])
def test_bad_input_is_one_clear_line(capsys, tmp_path, args, expect):
    (tmp_path / "file").write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("mine")
    (tmp_path / "empty.toml").write_text("")
    (tmp_path / "partial.toml").write_text('name = "half"\n[rocket]\nmass = 60.0\n[line]\nsegment_length = 1.0\n'
                                           '[ground]\n[pullout]\n[arrest]\n[launch]\n[integration]\n')
    names = {"tmp": tmp_path, "file": tmp_path / "file", "foreign": tmp_path / "foreign",
             "empty": tmp_path / "empty.toml", "partial": tmp_path / "partial.toml"}
    args = [a.format(**names) for a in args]
    if "-o" not in args:  # a command that wrongly ran would write here, not into ./results
        args += ["-o", str(tmp_path / "out")]
    rc, _, err = cli(capsys, *args)
    one_line_error(rc, err, expect)
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_unreachable_scheduler_is_one_line_and_quick(tmp_path):
    r = subprocess.run([sys.executable, "-m", "miclic.cli", "sweep", "--scheduler", "tcp://127.0.0.1:9", "-o",
                        str(tmp_path / "sw"), "--no-progress", "-q"], capture_output=True, text=True, timeout=60)
    one_line_error(r.returncode, r.stderr, "--scheduler = 'tcp://127.0.0.1:9' is unavailable: no Dask scheduler "
                                           "answered within 3 s")
    assert "Traceback" not in r.stdout + r.stderr and not (tmp_path / "sw" / "parts").exists()


@pytest.mark.skipif(__import__("shutil").which("nvidia-smi") is not None, reason="this machine has a GPU")
def test_missing_gpu_is_one_clear_line(tmp_path):
    # a subprocess: this test process holds a CPU Taichi runtime
    r = subprocess.run([sys.executable, "-m", "miclic.cli", "run", "paper_2019", "--arch", "cuda", "--set",
                        "integration.t_max=0.1", "--out", str(tmp_path / "gpu")], capture_output=True, text=True,
                       timeout=300)
    # Taichi itself logs two warnings ([W ...]) before our line
    assert r.returncode == 2 and "arch = 'cuda' is unavailable" in r.stderr.splitlines()[-1]
    assert "Traceback" not in r.stderr


def test_help_lists_every_command_and_every_command_takes_o_and_q():
    r = subprocess.run([sys.executable, "-m", "miclic.cli", "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0
    from miclic.cli import build_parser
    # the README's commands, written out: a list taken from the code under test could lose one unseen
    commands = ("run", "sweep", "crosscheck", "reproduce", "bench", "calibrate", "aim-off", "convergence")
    for cmd in commands:
        assert re.search(rf"\b{cmd}\b", r.stdout), cmd
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert set(sub.choices) == set(commands)
    for name in commands:
        flags = {o for a in sub.choices[name]._actions for o in a.option_strings}
        assert {"-o", "--out", "-q", "--quiet"} <= flags, name


def test_bench_prints_one_json_line_per_batch_and_writes_it(tmp_path):
    # a subprocess: bench initialises Taichi itself (one thread here, no offline cache)
    r = subprocess.run([sys.executable, "-m", "miclic.cli", "bench", "--batch", "5", "--threads", "1", "-o",
                        str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    (line,) = r.stdout.strip().splitlines()
    rec = json.loads(line)
    assert {"batch", "sims_per_s", "ns_per_segment_stage", "compile_s", "arch"} <= rec.keys()
    assert rec["batch"] == 5 and rec["cores"] == 1 and rec["lanes"] == 4 and rec["sims_per_s"] > 0
    assert rec["segment_stages_per_sim"] > 1.5e6  # a whole paper flight was simulated
    assert json.loads((tmp_path / "bench.jsonl").read_text()) == rec
