"""Envelope tables and figures from a stored results table alone (no solver involved): a table
with known optima is written as Parquet the way a sweep writes it, read back, and checked."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pandas as pd
import pytest

import sweeps
from miclic import ScenarioError
from miclic.outputs import SUMMARY_KEYS
from sweeps import storage
from sweeps.definition import EnvelopeSpec
from sweeps.envelope import best_designs, feasible, markdown_table, profile_summary, quantity_grid
from sweeps.runner import assemble_rows

X, Y, BY = "launch.elevation_deg", "line.sections[0].linear_mass", "thrust"
PROFILES = ["case 1 (neutral)", "case 4 (regressive)"]


def synthetic_definition(tmp_path):
    path = tmp_path / "env.toml"
    path.write_text(textwrap.dedent("""
        name = "envelope-test"
        base = "paper_2019"
        [[axes]]
        key = "thrust"
        values = ["neutral", "regressive"]
        [[axes]]
        key = "launch.elevation_deg"
        range = [20, 60, 5]
        [[axes]]
        key = "line.sections[0].linear_mass"
        values = [5.0, 7.0, 9.0]
        [envelope]
        max_peak_tension_N = 12000.0
        max_abs_aoa_deg = 10.0
        """))
    return sweeps.load_sweep(path)


def synthetic_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Known physics-free outputs: range peaks at 45 deg, tension grows with elevation and mass."""
    e = table[X].to_numpy()
    lam = table[Y].to_numpy()
    reg = (table[BY] == PROFILES[1]).to_numpy()
    out = pd.DataFrame({k: np.full(len(table), np.nan) for k in SUMMARY_KEYS})
    out["status"] = "ok"
    out["range_m"] = 150.0 * np.sin(np.radians(2 * e)) * (7.0 / lam) * np.where(reg, 1.1, 1.0)
    out["flight_time_s"] = 6.0 * np.sin(np.radians(e))
    out["peak_tension_N"] = 1000.0 * lam * (1.0 + e / 60.0)  # 12 kN limit: at 9 kg/m only e <= 20
    out["max_abs_aoa_powered_deg"] = np.where(reg, 5.0, 8.0 + (e - 20.0) / 10.0)  # neutral: e <= 40
    out.loc[(e == 60) & (lam == 5.0), "status"] = "t_max"
    out["end_time_s"] = out["flight_time_s"]
    out["segments_at_burnout"] = 98
    out["segments_deployed"] = 150
    return out


@pytest.fixture
def stored(tmp_path):
    defn = synthetic_definition(tmp_path)
    table = sweeps.points(defn)
    rows = assemble_rows(defn, table, synthetic_summary(table), [""] * len(table))
    out = tmp_path / "out"
    for b in sweeps.batches(len(rows), 20):
        storage.write_part(out, defn, b.index, rows.iloc[b.start:b.stop])
    storage.gather(out, defn, len(sweeps.batches(len(rows), 20)))
    return defn, out


def test_best_elevation_per_profile_and_mass_from_the_stored_table(stored):
    defn, out = stored
    df, meta = storage.read_results(out / "results.parquet")
    assert meta["version"] and meta["units"]["peak_tension_N"] == "N" and meta["units"][Y] == "kg/m"
    spec = EnvelopeSpec(max_peak_tension_N=12000.0, max_abs_aoa_deg=10.0)
    best = best_designs(df, spec).set_index([BY, Y])
    col = f"best_{X}"
    # regressive: AoA never binds; tension 1000 lam (1 + e/60) <= 12000
    assert best.loc[(PROFILES[1], 5.0), col] == 45.0 and best.loc[(PROFILES[1], 5.0), "limited_by"] == ""
    assert best.loc[(PROFILES[1], 7.0), col] == 40.0  # 7000 (1 + 45/60) = 12250 N > 12000 N at 45 deg
    assert best.loc[(PROFILES[1], 7.0), "limited_by"] == "tension"
    assert best.loc[(PROFILES[1], 9.0), col] == 20.0 and best.loc[(PROFILES[1], 9.0), "limited_by"] == "tension"
    # neutral: AoA 8 + (e - 20)/10 <= 10 -> e <= 40
    assert best.loc[(PROFILES[0], 5.0), col] == 40.0 and best.loc[(PROFILES[0], 5.0), "limited_by"] == "aoa"
    assert best.loc[(PROFILES[0], 9.0), col] == 20.0
    assert best.loc[(PROFILES[0], 9.0), "limited_by"] == "tension+aoa"
    r = best.loc[(PROFILES[0], 5.0)]
    assert r["range_m"] == pytest.approx(150.0 * math.sin(math.radians(80)) * 7 / 5)
    assert r["n_runs"] == 9 and r["n_feasible"] == 5


def test_best_designs_recomputes_with_other_limits_and_reports_none_feasible(stored):
    _, out = stored
    df, _ = storage.read_results(out)
    loose = best_designs(df, EnvelopeSpec(max_peak_tension_N=math.inf, max_abs_aoa_deg=math.inf))
    assert set(loose[f"best_{X}"]) == {45.0}
    none = best_designs(df, EnvelopeSpec(max_peak_tension_N=1.0))
    assert none[f"best_{X}"].isna().all() and (none["n_feasible"] == 0).all()
    summary = profile_summary(none, EnvelopeSpec(max_peak_tension_N=1.0))
    assert list(summary["masses_with_feasible_design"]) == [0, 0]


def test_quantity_grid_blanks_runs_that_did_not_land(stored):
    _, out = stored
    df, _ = storage.read_results(out)
    grid = quantity_grid(df, "range_m", EnvelopeSpec(), PROFILES[0])
    assert list(grid.index) == [5.0, 7.0, 9.0] and list(grid.columns) == [20.0 + 5 * k for k in range(9)]
    assert math.isnan(grid.loc[5.0, 60.0]) and grid.loc[7.0, 45.0] == pytest.approx(150.0)
    ok = feasible(df, EnvelopeSpec())
    assert not ok[(df[X] == 60) & (df[Y] == 5.0)].any()


def test_write_envelope_tables_and_figures_from_the_file(stored):
    _, out = stored
    paths = sweeps.write_envelope(out / "results.parquet", out)  # limits from the stored [envelope]
    for name in ("best_designs.csv", "best_designs.md", "profile_summary.md", "range_m.csv", "sweep_range_m.png",
                 "sweep_flight_time_s.png", "sweep_peak_tension_N.png", "sweep_best_designs.png"):
        assert paths[name].is_file() and paths[name].stat().st_size > 0, name
    best = pd.read_csv(paths["best_designs.csv"])
    assert len(best) == 6 and best[f"best_{X}"].tolist()[:3] == [40.0, 40.0, 20.0]
    md = paths["best_designs.md"].read_text()
    assert "peak tension <= 12000 N" in md and "| thrust | line.sections[0].linear_mass [kg/m] |" in md
    wide = pd.read_csv(paths["peak_tension_N.csv"])
    assert list(wide.columns[:3]) == [BY, Y, "20.0"] and len(wide) == 6
    # CLI overrides of the limits
    paths = sweeps.write_envelope(out / "results.parquet", out, max_abs_aoa_deg=100.0)
    best = pd.read_csv(paths["best_designs.csv"])
    assert best[f"best_{X}"].tolist()[:3] == [45.0, 40.0, 20.0]


def test_envelope_of_a_table_without_the_axes_is_a_clear_error(stored):
    _, out = stored
    df, _ = storage.read_results(out)
    with pytest.raises(ScenarioError, match=r"envelope columns \['pullout.beta'\] are invalid"):
        best_designs(df, EnvelopeSpec(y="pullout.beta"))


def test_markdown_table_format():
    text = markdown_table(pd.DataFrame({"a": [1.23456, math.nan], "b": ["x", "y"]}), units={"a": "m"})
    assert text.splitlines() == ["| a [m] | b |", "|---|---|", "| 1.235 | x |", "| - | y |"]
