"""Every script in examples/ runs as docs/API.md prints it, at its reduced size (--small: a
30 m line, few points), and writes what its docstring promises into the directory it is given."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from figure_checks import assert_plotted

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

#: script -> the files it promises under --out (relative paths)
PROMISES = {
    "single_flight.py": ["summary.csv", "history.csv", "flight_path.png", "top_view.png", "tension.png"],
    "elevation_crosswind.py": ["elevation_crosswind.csv", "offset_vs_elevation.png", "top_view.png"],
    "custom_sweep.py": ["sweep/results.parquet", "sweep/envelope/best_designs.csv", "sweep/envelope/best_designs.md",
                        "sweep/figures/sweep_laydown_far_m.png"],
    "lane_monte_carlo.py": ["lane/results.parquet", "lane/lane/probability.csv", "lane/lane/probability.md",
                            "lane/figures/lane_convergence.png", "lane/figures/lane_topview.png"],
    "convergence.py": ["convergence.csv", "convergence.json", "convergence.png"],
}


def test_every_example_is_tested():
    scripts = {p.name for p in EXAMPLES.glob("*.py") if not p.name.startswith("_")}
    assert scripts == set(PROMISES)


def run_example(name, out, *extra):
    r = subprocess.run([sys.executable, str(EXAMPLES / name), "--small", "--out", str(out), *extra],
                       capture_output=True, text=True, timeout=300, cwd=out.parent)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-4000:]
    assert "Traceback" not in r.stderr
    for rel in PROMISES[name]:
        path = out / rel
        assert path.is_file() and path.stat().st_size > 0, rel
        if path.suffix == ".png":
            assert_plotted(path)
    # nothing outside --out: the working directory holds only the output folder
    assert sorted(p.name for p in out.parent.iterdir()) == [out.name]
    return r.stdout


@pytest.mark.parametrize("name", sorted(PROMISES))
def test_example_runs_small(name, tmp_path):
    out = run_example(name, tmp_path / "out")
    if name == "single_flight.py":
        s = pd.read_csv(tmp_path / "out" / "summary.csv")
        assert s["status"].iloc[0] == "ok" and 20.0 < s["range_m"].iloc[0] < 30.0  # a 30 m line
        assert s["impact_z_m"].iloc[0] > 0.0  # the 2 m/s cross-wind blows towards +z
    elif name == "elevation_crosswind.py":
        t = pd.read_csv(tmp_path / "out" / "elevation_crosswind.csv")
        assert list(t["elevation_deg"]) == [30.0, 40.0, 50.0] and (t["status"] == "ok").all()
        assert (t["impact_z_m"] > 0).all()
    elif name == "custom_sweep.py":
        r = pd.read_parquet(tmp_path / "out" / "sweep" / "results.parquet")
        assert len(r) == 8 and (r["status"] == "ok").all()
    elif name == "lane_monte_carlo.py":
        p = pd.read_csv(tmp_path / "out" / "lane" / "lane" / "probability.csv")
        assert p["n_runs"].iloc[0] == 16 and 0.0 <= p["P_low"].iloc[0] <= p["P"].iloc[0] <= p["P_high"].iloc[0]
        assert "P(clear lane) =" in out
    elif name == "convergence.py":
        c = pd.read_csv(tmp_path / "out" / "convergence.csv")
        assert {"range_m", "laydown_far_m"} <= set(c["output"])
        assert {"ls_1", "ls_0.5", "ls_0.25", "extrapolated", "gci_abs_default"} <= set(c.columns)


def test_api_page_names_every_example_and_only_real_names():
    import importlib
    import re

    page = (EXAMPLES.parent / "docs" / "API.md").read_text(encoding="utf-8")
    assert set(re.findall(r"examples/(\w+\.py)", page)) == set(PROMISES)
    # every dotted name of the packages that the page quotes resolves (a rename fails here)
    names = set(re.findall(r"\b((?:miclic|tmm_taichi|sweeps)(?:\.[A-Za-z_]\w*)+)", page))
    assert len(names) > 20
    for name in sorted(names):
        parts = name.split(".")
        for k in range(len(parts), 0, -1):  # the longest importable prefix, then attributes
            try:
                obj = importlib.import_module(".".join(parts[:k]))
            except ImportError:
                continue
            for attr in parts[k:]:
                obj = getattr(obj, attr, None)
                assert obj is not None, f"docs/API.md names {name}, which does not exist"
            break
