"""Envelope tables and figures from a stored results table alone (no solver involved): a table
with known optima and known binding constraints is written as Parquet the way a sweep writes it,
read back, and checked against what the formulas below give by hand."""

from __future__ import annotations

import dataclasses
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
from sweeps.envelope import (axis_bound, best_designs, constraints, feasible, markdown_table, profile_summary,
                             quantity_grid)
from sweeps.plots import plot_constraints, plot_laydown, plot_quantity_maps
from sweeps.runner import assemble_rows
from figure_checks import assert_plotted

X, Y, BY = "launch.elevation_deg", "line.sections[0].linear_mass", "thrust"
PROFILES = ["case 1 (neutral)", "case 4 (regressive)"]


def synthetic_definition(tmp_path):
    path = tmp_path / "env.toml"
    path.write_text(textwrap.dedent("""
        name = "envelope-test"
        base = "baseline"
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
        max_peak_tension_powered_N = 12000.0
        max_peak_arrest_force_N = 90000.0
        max_abs_aoa_deg = 10.0
        """))
    return sweeps.load_sweep(path)


def synthetic_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Known physics-free outputs whose optima and binding constraints follow by hand:
    lay-down far end peaks at 45 deg (a small tilt breaks the 40/50 tie); powered tension
    1000 lam (1 + e/60) <= 12 kN holds for e <= 84 (lam 5), e <= 42.9 (lam 7), e <= 20 (lam 9);
    neutral AoA 8 + (e - 20)/10 <= 10 for e <= 40; regressive arrest force 50 kN + 1 kN/deg
    <= 90 kN for e <= 40; (60 deg, 5 kg/m) did not land; at (60 deg, 9 kg/m) the line never
    fully deployed; the neutral profile's rope broke at (20 deg, 9 kg/m)."""
    e = table[X].to_numpy(float)
    lam = table[Y].to_numpy(float)
    reg = (table[BY] == PROFILES[1]).to_numpy()
    out = pd.DataFrame({k: np.full(len(table), np.nan) for k in SUMMARY_KEYS})
    out["status"] = np.where((e == 60) & (lam == 5.0), "t_max", "ok")
    far = (100.0 + 60.0 * np.sin(np.radians(2 * e)) + 0.1 * e) * (7.0 / lam) * np.where(reg, 1.1, 1.0)
    deployed = ~((e == 60) & (lam == 9.0))
    out["full_deployment_time_s"] = np.where(deployed, 3.0, np.nan)
    out["laydown_far_m"] = np.where(deployed, far, np.nan)
    out["laydown_straightness"] = np.where(deployed, 0.95, np.nan)
    out["laydown_near_m"] = out["laydown_far_m"] - 95.0
    out["range_m"] = far + 10.0
    out["flight_time_s"] = 6.0 * np.sin(np.radians(e))
    out["peak_tension_powered_N"] = 1000.0 * lam * (1.0 + e / 60.0)
    out["peak_tension_N"] = out["peak_tension_powered_N"] * 2.0
    out["peak_arrest_force_N"] = np.where(deployed, np.where(reg, 50e3 + 1e3 * e, 40e3), np.nan)
    out["arrest_broken"] = (~reg) & (e == 20) & (lam == 9.0)
    out["max_abs_aoa_powered_deg"] = np.where(reg, 5.0, 8.0 + (e - 20.0) / 10.0)
    out["end_time_s"] = out["flight_time_s"]
    out["segments_at_burnout"] = 98
    out["segments_deployed"] = np.where(deployed, 150, 140)
    return out


def far(e, lam, reg):
    return (100.0 + 60.0 * math.sin(math.radians(2 * e)) + 0.1 * e) * 7.0 / lam * (1.1 if reg else 1.0)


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


SPEC = EnvelopeSpec(max_peak_tension_powered_N=12000.0, max_peak_arrest_force_N=90000.0, max_abs_aoa_deg=10.0)


def test_best_design_and_binding_constraint_per_profile_and_mass(stored):
    defn, out = stored
    df, meta = storage.read_results(out / "results.parquet")
    assert meta["version"] and meta["units"]["peak_arrest_force_N"] == "N" and meta["units"][Y] == "kg/m"
    best = best_designs(df, SPEC).set_index([BY, Y])
    col = f"best_{X}"
    expect = {  # (profile, mass): best elevation, limited_by, at_bound
        (PROFILES[1], 5.0): (40.0, "arrest_force", ""),
        (PROFILES[1], 7.0): (40.0, "powered_tension+arrest_force", ""),  # neither binds alone: both at 45 deg
        (PROFILES[1], 9.0): (20.0, "powered_tension", "lower"),
        (PROFILES[0], 5.0): (40.0, "aoa", ""),
        (PROFILES[0], 7.0): (40.0, "powered_tension+aoa", ""),
        (PROFILES[0], 9.0): (math.nan, "rope_intact+powered_tension", ""),  # 20 deg broke the rope, 25+ too tense
    }
    for key, (e, why, bound) in expect.items():
        row = best.loc[key]
        assert (math.isnan(e) and math.isnan(row[col])) or row[col] == e, key
        assert row["limited_by"] == why and row["at_bound"] == bound, (key, row["limited_by"], row["at_bound"])
    assert best.loc[(PROFILES[1], 9.0), "note"] == "at the lower bound of elevation: extend the axis"
    r = best.loc[(PROFILES[0], 5.0)]
    assert r["laydown_far_m"] == pytest.approx(far(40, 5.0, False))
    assert r["n_runs"] == 9 and r["n_feasible"] == 5  # 20-40 deg; 60 deg did not land
    assert best.loc[(PROFILES[0], 9.0), "n_feasible"] == 0


def test_each_constraint_and_the_profile_summary_flags_an_edge(stored):
    _, out = stored
    df, _ = storage.read_results(out)
    sat = constraints(df, SPEC)
    at = lambda p, e, lam: sat[(df[BY] == p) & (df[X] == e) & (df[Y] == lam)].iloc[0]
    assert not at(PROFILES[0], 60, 5.0)["landed"] and not at(PROFILES[0], 60, 9.0)["deployed"]
    assert not at(PROFILES[0], 20, 9.0)["rope_intact"] and at(PROFILES[1], 20, 9.0)["rope_intact"]
    assert at(PROFILES[0], 60, 9.0)["arrest_force"]  # no rope load recorded (NaN): not a violation
    assert not at(PROFILES[1], 45, 5.0)["arrest_force"] and not at(PROFILES[0], 45, 5.0)["aoa"]
    summary = profile_summary(best_designs(df, SPEC), SPEC, df).set_index(BY)
    # the lightest charge flies furthest: the optimum over masses is on the edge of the mass axis
    assert summary.loc[PROFILES[1], Y] == 5.0 and summary.loc[PROFILES[1], f"best_{X}"] == 40.0
    assert summary.loc[PROFILES[1], "at_bound"] == "lower explosive linear mass"
    assert summary.loc[PROFILES[1], "note"] == "at the lower bound of explosive linear mass: extend the axis"
    assert axis_bound(60.0, [20.0, 40.0, 60.0]) == "upper" and axis_bound(40.0, [20.0, 40.0, 60.0]) == ""


def test_other_limits_objective_and_sense(stored):
    _, out = stored
    df, _ = storage.read_results(out)
    loose = EnvelopeSpec(max_peak_tension_powered_N=math.inf, max_peak_arrest_force_N=math.inf,
                         max_abs_aoa_deg=math.inf, min_laydown_straightness=0.0)
    assert set(best_designs(df, loose)[f"best_{X}"]) == {45.0}
    assert set(best_designs(df, loose)["limited_by"]) == {""}
    # straightness 1 - (e - 20)/200 >= 0.899 holds up to 40 deg: it binds
    bent = df.assign(laydown_straightness=1.0 - (df[X] - 20.0) / 200.0)
    spec = dataclasses.replace(loose, min_laydown_straightness=0.899)
    best = best_designs(bent, spec)
    assert set(best[f"best_{X}"]) == {40.0} and set(best["limited_by"]) == {"straightness"}
    # minimising the flight time puts the optimum on the lower edge of elevation
    quick = best_designs(df, dataclasses.replace(loose, objective="flight_time_s", sense="min"))
    quick = quick.set_index([BY, Y])
    broke = (PROFILES[0], 9.0)  # its rope broke at 20 deg: 25 deg is the feasible optimum, inside the axis
    assert quick.loc[broke, f"best_{X}"] == 25.0 and quick.loc[broke, "at_bound"] == ""
    rest = quick.drop(index=[broke])
    assert set(rest[f"best_{X}"]) == {20.0} and set(rest["at_bound"]) == {"lower"}
    none = best_designs(df, dataclasses.replace(SPEC, max_peak_tension_powered_N=1.0))
    assert none[f"best_{X}"].isna().all() and (none["n_feasible"] == 0).all()
    assert list(profile_summary(none, SPEC)["masses_with_feasible_design"]) == [0, 0]


@pytest.mark.parametrize("change, message", [
    ({"min_laydown_straightness": 1.5}, "envelope.min_laydown_straightness = 1.5 is invalid"),
    ({"max_peak_arrest_force_N": 0}, "envelope.max_peak_arrest_force_N = 0 is invalid"),
    ({"sense": "best"}, "envelope.sense = 'best' is invalid"),
    ({"objective": "status"}, "envelope.objective = 'status' is invalid"),
    ({"require_rope_intact": "yes"}, "envelope.require_rope_intact = 'yes' is invalid"),
])
def test_bad_envelope_settings_are_one_line(change, message):
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(")):
        dataclasses.replace(SPEC, **change)


def test_quantity_grid_blanks_runs_that_did_not_land(stored):
    _, out = stored
    df, _ = storage.read_results(out)
    grid = quantity_grid(df, "range_m", SPEC, PROFILES[0])
    assert list(grid.index) == [5.0, 7.0, 9.0] and list(grid.columns) == [20.0 + 5 * k for k in range(9)]
    assert math.isnan(grid.loc[5.0, 60.0]) and grid.loc[7.0, 45.0] == pytest.approx(far(45, 7.0, False) + 10)


def _hatched_area(ax) -> float:
    """The data area the hatched rectangles of a map panel cover (the hatched collection's paths)."""
    return sum(path.get_extents().width * path.get_extents().height
               for c in ax.collections if c.get_hatch() for path in c.get_paths())


def test_maps_hatch_exactly_the_infeasible_cells_and_label_every_mark(stored):
    _, out = stored
    df, _ = storage.read_results(out)
    best = best_designs(df, SPEC)
    fig = plot_quantity_maps(df, "laydown_far_m", SPEC, best=best)
    ok = feasible(df, SPEC)
    for ax, prof in zip(fig.axes, PROFILES):
        sub = df[df[BY] == prof]
        landed = (sub["status"] == "ok") & sub["laydown_far_m"].notna()
        expected = int((landed & ~ok.loc[sub.index]).sum())
        hatched = _hatched_area(ax) / (5.0 * 2.0)
        assert hatched == pytest.approx(expected), prof
        assert expected > 0
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[0].startswith("infeasible (hatched") and labels[1].startswith("no value: did not land")
    assert any("edge of the elevation axis" in t for t in labels) and any("best feasible" in t for t in labels)
    assert any("contour" in t for t in labels)
    lay = plot_laydown(df, SPEC)
    labels = [t.get_text() for t in lay.legends[0].get_texts()]
    assert labels[:3] == ["explosive linear mass 5 kg/m", "explosive linear mass 7 kg/m",
                          "explosive linear mass 9 kg/m"]
    assert "faded bar: infeasible design" in labels and any("near to far end" in t for t in labels)


def test_best_designs_figure_says_when_a_profile_has_no_feasible_design(stored):
    from sweeps.plots import plot_best_designs

    _, out = stored
    df, _ = storage.read_results(out)
    tight = dataclasses.replace(SPEC, max_abs_aoa_deg=7.0)  # the neutral AoA is 8 deg and more: none feasible
    labels = [t.get_text() for t in plot_best_designs(best_designs(df, tight), tight).legends[0].get_texts()]
    assert labels[:2] == [f"{PROFILES[0]}: no feasible design", PROFILES[1]]


def test_constraint_map_colours_each_cell_by_its_first_failed_constraint(stored):
    _, out = stored
    df, _ = storage.read_results(out)
    fig = plot_constraints(df, SPEC)
    fails = ~constraints(df, SPEC)
    names = list(fails.columns)
    for ax, prof in zip(fig.axes, PROFILES):
        sub = fails[df[BY] == prof]
        codes = np.where(sub.any(axis=1), sub.to_numpy().argmax(axis=1) + 1, 0)
        grid = pd.DataFrame({"x": df.loc[sub.index, X], "y": df.loc[sub.index, Y], "c": codes}).pivot_table(
            index="y", columns="x", values="c")
        assert (np.asarray(ax.collections[0].get_array()).reshape(grid.shape) == grid.to_numpy()).all(), prof
    # e.g. the neutral profile at (45 deg, 5 kg/m) fails only the AoA limit
    at = fails[(df[BY] == PROFILES[0]) & (df[X] == 45) & (df[Y] == 5.0)].iloc[0]
    assert list(at[at].index) == ["aoa"]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[0] == "feasible" and all(f"fails {n}" in labels for n in names)


def test_maps_use_one_colour_scale_unless_it_would_flatten_the_panels(stored):
    _, out = stored
    df, _ = storage.read_results(out)
    shared = plot_quantity_maps(df, "peak_tension_powered_N", SPEC)
    assert len(shared.axes) == 3 and "per panel" not in shared._suptitle.get_text()  # 2 panels + 1 colour bar
    apart = df.assign(peak_tension_powered_N=df["peak_tension_powered_N"] + np.where(df[BY] == PROFILES[1], 1e6, 0))
    split = plot_quantity_maps(apart, "peak_tension_powered_N", SPEC)
    assert len(split.axes) == 4 and "colour scale per panel" in split._suptitle.get_text()


def test_write_envelope_tables_and_figures_from_the_file(stored):
    _, out = stored
    # limits from the stored [envelope]; two of its maps (each figure takes seconds here)
    paths = sweeps.write_envelope(out / "results.parquet", out, quantities=("laydown_far_m", "peak_arrest_force_N"))
    for name in ("best_designs.csv", "best_designs.md", "profile_summary.md", "laydown_far_m.csv",
                 "sweep_laydown_far_m.png", "sweep_peak_arrest_force_N.png", "sweep_laydown.png",
                 "sweep_best_designs.png"):
        assert paths[name].is_file() and paths[name].stat().st_size > 0, name
        if name.endswith(".png"):
            assert_plotted(paths[name])
    best = pd.read_csv(paths["best_designs.csv"])
    assert len(best) == 6 and best[f"best_{X}"].tolist()[:2] == [40.0, 40.0] and math.isnan(best[f"best_{X}"][2])
    assert best["limited_by"].tolist()[:3] == ["aoa", "powered_tension+aoa", "rope_intact+powered_tension"]
    md = paths["best_designs.md"].read_text()
    assert "arrest force <= 90 kN" in md and "| thrust | line.sections[0].linear_mass [kg/m] |" in md
    assert "max_peak_arrest_force_N` = 90000" in md
    wide = pd.read_csv(paths["peak_arrest_force_N.csv"])
    assert list(wide.columns[:3]) == [BY, Y, "20.0"] and len(wide) == 6
    # overrides of the limits, as `miclic sweep --from-table` passes them
    paths = sweeps.write_envelope(out / "results.parquet", out, max_abs_aoa_deg=100.0, figures=False)
    assert not any(k.endswith(".png") for k in paths)
    best = pd.read_csv(paths["best_designs.csv"])
    assert best[f"best_{X}"].tolist()[:2] == [45.0, 40.0]


def test_envelope_of_a_table_without_the_axes_is_a_clear_error(stored):
    _, out = stored
    df, _ = storage.read_results(out)
    with pytest.raises(ScenarioError, match=r"envelope columns \['pullout.beta'\] are invalid"):
        best_designs(df, EnvelopeSpec(y="pullout.beta"))


def test_markdown_table_format():
    text = markdown_table(pd.DataFrame({"a": [1.23456, math.nan], "b": ["x", "y"]}), units={"a": "m"})
    assert text.splitlines() == ["| a [m] | b |", "|---|---|", "| 1.235 | x |", "| - | y |"]


def test_figures_drawn_side_by_side_are_those_drawn_here(stored, tmp_path):
    """Two processes taking figures from a shared counter draw every figure (it fails when the
    counter skips one), the same bytes as one process drawing them all; the tables, written
    meanwhile, are the same too."""
    _, out = stored
    quantities = ("laydown_far_m", "peak_arrest_force_N")
    here = sweeps.write_envelope(out / "results.parquet", tmp_path / "here", quantities=quantities, workers=1)
    apart = sweeps.write_envelope(out / "results.parquet", tmp_path / "apart", quantities=quantities, workers=2)
    assert sorted(here) == sorted(apart) and len([k for k in here if k.endswith(".png")]) == 5
    for name, path in here.items():
        assert apart[name].read_bytes() == path.read_bytes(), name
