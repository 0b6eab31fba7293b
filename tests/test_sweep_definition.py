"""Sweep definitions and designs: the shipped default, grid and Latin hypercube expansion, and
every kind of bad sweep file rejected before any run with a message naming field and value."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

import miclic
import sweeps
from miclic import ScenarioError
from sweeps.design import batches, build_scenarios, points, validate_points

SMALL = """
name = "small"
base = "paper_2019"
[[axes]]
key = "thrust"
values = ["neutral", 4]
[[axes]]
key = "launch.elevation_deg"
range = [30, 50, 10]
[[axes]]
key = "line.sections[0].linear_mass"
linspace = [5.0, 9.0, 5]
"""


def write(tmp_path, text: str, name: str = "sweep.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def test_default_sweep_has_2788_runs_over_the_documented_axes():
    defn = sweeps.load_sweep("sweep_default")
    assert defn.n_runs == 2788
    thrust, elev, lam = defn.axes
    assert thrust.values == ("case 1 (neutral)", "case 2 (dual thrust)", "case 3 (progressive)", "case 4 (regressive)")
    assert elev.key == "launch.elevation_deg" and elev.values[0] == 20.0 and elev.values[-1] == 60.0
    assert len(elev.values) == 41 and elev.unit == "deg"
    assert lam.key == "line.sections[0].linear_mass" and lam.unit == "kg/m"
    assert lam.values == tuple(5.0 + 0.25 * k for k in range(17))  # 9.0 included despite rounding
    assert len(points(defn)) == 2788
    assert sweeps.load_sweep("default").fingerprint == defn.fingerprint  # short name
    assert defn.base == "fielded" and defn.base_scenario().pullout.beta == 0.5  # baseline where the charge lies when fired
    env = defn.envelope
    assert env.objective == "laydown_far_m" and env.sense == "max"
    assert (env.max_peak_tension_powered_N, env.max_peak_arrest_force_N, env.max_abs_aoa_deg,
            env.min_laydown_straightness) == (15000.0, 100000.0, 10.0, 0.9)
    assert {"peak_tension_powered_N", "peak_arrest_force_N", "laydown_near_m", "laydown_far_m",
            "laydown_straightness", "full_deployment_time_s", "range_m", "peak_tension_N"} <= set(env.quantities)


def test_grid_expansion_order_and_scenarios(tmp_path):
    defn = sweeps.load_sweep(write(tmp_path, SMALL))
    table = points(defn)
    assert len(table) == defn.n_runs == 2 * 3 * 5
    assert list(table.columns) == ["thrust", "launch.elevation_deg", "line.sections[0].linear_mass"]
    assert table.index.name == "sim_id" and list(table.index) == list(range(30))
    # last axis fastest
    assert list(table["line.sections[0].linear_mass"][:5]) == [5.0, 6.0, 7.0, 8.0, 9.0]
    assert list(table["thrust"][:15].unique()) == ["case 1 (neutral)"]
    # each row's scenario carries its values, everything else from the base
    scen = build_scenarios(defn, table)
    base = miclic.load_scenario("paper_2019")
    for (sim_id, row), sc in zip(table.iterrows(), scen):
        assert sc.thrust.name == row["thrust"]
        assert sc.launch.elevation_deg == row["launch.elevation_deg"]
        assert sc.line.sections[0].linear_mass == row["line.sections[0].linear_mass"]
        assert sc.line.sections[1] == base.line.sections[1] and sc.rocket == base.rocket
    assert scen[-1].thrust == miclic.ThrustCurve.paper_case(4)


def test_batches_partition_every_run_once():
    plan = batches(2788, 500)
    assert [b.size for b in plan] == [500] * 5 + [288]
    ids = [i for b in plan for i in range(b.start, b.stop)]
    assert ids == list(range(2788))


def lhs_text(samples=40, seed=7):
    return SMALL + f"""
[design]
kind = "lhs"
samples = {samples}
seed = {seed}
"""


def test_latin_hypercube_counts_strata_and_seed(tmp_path):
    defn = sweeps.load_sweep(write(tmp_path, lhs_text()))
    a, b = points(defn), points(sweeps.load_sweep(write(tmp_path, lhs_text(), "again.toml")))
    assert len(a) == defn.n_runs == 40
    assert a.equals(b)  # same file, same seed: the same points
    c = points(sweeps.load_sweep(write(tmp_path, lhs_text(seed=8), "other.toml")))
    assert not a.equals(c)
    # continuous axis: exactly one point in each of the 40 strata of [5, 9]
    lam = a["line.sections[0].linear_mass"].to_numpy()
    assert lam.min() >= 5.0 and lam.max() <= 9.0
    assert sorted(np.floor((lam - 5.0) / 4.0 * 40).astype(int)) == list(range(40))
    elev = a["launch.elevation_deg"].to_numpy()
    assert sorted(np.floor((elev - 30.0) / 20.0 * 40).astype(int)) == list(range(40))
    # levels axis: each thrust profile equally often
    assert a["thrust"].value_counts().to_dict() == {"case 1 (neutral)": 20, "case 4 (regressive)": 20}
    assert validate_points(defn, a) == 40


def test_fixed_overrides_and_cli_set(tmp_path):
    path = write(tmp_path, SMALL + '\n[set]\n"pullout.beta" = 0.5\n"integration.t_max" = 12.0\n')
    defn = sweeps.load_sweep(path, overrides={"launch.speed": 8.0})
    base = defn.base_scenario()
    assert base.pullout.beta == 0.5 and base.integration.t_max == 12.0 and base.launch.speed == 8.0
    assert all(s.pullout.beta == 0.5 for s in build_scenarios(defn, points(defn)))


def test_thrust_axis_takes_eng_files(tmp_path):
    (tmp_path / "motors").mkdir()
    (tmp_path / "motors" / "m1.eng").write_text("; test motor\nM1 130 1000 0 15 60 test\n0.0 9000\n2.0 11000\n")
    defn = sweeps.load_sweep(write(tmp_path, """
        base = "paper_2019"
        [[axes]]
        key = "thrust"
        values = ["regressive", "motors/m1.eng"]
        """))
    assert defn.axes[0].values == ("case 4 (regressive)", "M1")
    scen = build_scenarios(defn, points(defn))
    assert scen[1].thrust.thrust_N == (9000.0, 11000.0)


@pytest.mark.parametrize("name", ["sweep_default", "sweep_crosswind", "sweep_lane_probability"])
def test_the_design_studies_fly_the_fielded_state(name):
    """docs/SWEEPS.md, "The fielded state": the default, cross-wind and lane studies report where the charge
    lies when fired (the Hunt-Crossley ground, the arrest study's 20 kN brake over 25 m, the landed end with its
    hold, the contact substeps), all three from the shipped scenario `fielded`, on every point; baseline itself
    keeps the impact end."""
    defn = sweeps.load_sweep(name)
    assert defn.base == "fielded"
    sc = build_scenarios(defn, points(defn).iloc[[0, -1]])
    for s in sc:
        assert (s.ground.model, s.arrest.model, s.arrest.brake_force, s.arrest.brake_length) == ("hunt_crossley", "brake", 2e4, 25.0)
        assert (s.integration.end, s.integration.contact_substeps, s.integration.dt) == ("landed", 16, 1e-3)
        assert s.integration.landed_hold == 0.5 and s.integration.landed_height == s.line.segment_length == 1.0
    assert defn.laydown_state() == "at rest on the ground"  # what the top views' titles say
    assert miclic.load_scenario("baseline").integration.end == "impact"
    assert sweeps.load_sweep("sweep_uncertainty_lhs").laydown_state() == "at the impact"


def test_definition_is_stored_as_json():
    defn = sweeps.load_sweep("sweep_default")
    d = defn.to_dict()
    assert d["n_runs"] == 2788 and d["axes"][1]["unit"] == "deg" and "[[axes]]" in d["source_text"]


BAD = [
    ("unknown top-level key", 'base = "paper_2019"\nfoo = 1\n[[axes]]\nkey = "launch.elevation_deg"\nvalues = [30]\n',
     "foo = 1 is invalid: unknown key"),
    ("unknown axis field", 'base = "paper_2019"\n[[axes]]\nkey = "launch.elevation_deg"\nvalue = [30]\n',
     "axes[0].value = [30] is invalid: unknown key; allowed keys are key, values, linspace, range"),
    ("unknown scenario key", 'base = "paper_2019"\n[[axes]]\nkey = "launch.elevation"\nvalues = [30]\n',
     "unknown key 'elevation'"),
    ("empty values", 'base = "paper_2019"\n[[axes]]\nkey = "launch.elevation_deg"\nvalues = []\n',
     "axes[0].values = [] is invalid: must be a non-empty array"),
    ("empty linspace", 'base = "paper_2019"\n[[axes]]\nkey = "launch.elevation_deg"\nlinspace = [20, 60, 0]\n',
     "axes[0].linspace = [20, 60, 0] is invalid: must be n >= 1"),
    ("empty range", 'base = "paper_2019"\n[[axes]]\nkey = "launch.elevation_deg"\nrange = [60, 20, 1]\n',
     "axes[0].range = [60, 20, 1] is invalid: must be a range with at least one value"),
    ("wrong type in values", 'base = "paper_2019"\n[[axes]]\nkey = "launch.elevation_deg"\nvalues = [30, "steep"]\n',
     "launch.elevation_deg = 'steep' is invalid: must be a finite number"),
    ("wrong type of range", 'base = "paper_2019"\n[[axes]]\nkey = "launch.elevation_deg"\nrange = "20-60"\n',
     "axes[0].range = '20-60' is invalid: must be [start, stop, step] with numbers"),
    ("value out of bounds", 'base = "paper_2019"\n[[axes]]\nkey = "launch.elevation_deg"\nrange = [60, 95, 5]\n',
     "launch.elevation_deg = 90.0 is invalid: must be a finite number > 0 and < 90 deg"),
    ("no axes", 'base = "paper_2019"\n', "axes = (missing) is invalid: must be a non-empty array"),
    ("no base", '[[axes]]\nkey = "launch.elevation_deg"\nvalues = [30]\n', "base = (missing) is invalid"),
    ("unknown base", 'base = "paper_2020"\n[[axes]]\nkey = "launch.elevation_deg"\nvalues = [30]\n',
     "scenario = 'paper_2020' is invalid"),
    ("two specs", 'base = "paper_2019"\n[[axes]]\nkey = "launch.elevation_deg"\nvalues = [30]\nrange = [1, 2, 1]\n',
     "must be exactly one of values, linspace"),
    ("duplicate axis", 'base = "paper_2019"\n[[axes]]\nkey = "launch.speed"\nvalues = [3]\n'
                       '[[axes]]\nkey = "launch.speed"\nvalues = [4]\n', "axes[1].key = 'launch.speed' is invalid"),
    ("bad thrust case", 'base = "paper_2019"\n[[axes]]\nkey = "thrust"\nvalues = ["neutral", "boost"]\n',
     "axes[0].values[1]: thrust.case = 'boost' is invalid: must be one of"),
    ("missing eng file", 'base = "paper_2019"\n[[axes]]\nkey = "thrust"\nvalues = ["nope.eng"]\n',
     "axes[0].values[0] = 'nope.eng' is invalid: must be an existing .eng file"),
    ("lhs without samples", 'base = "paper_2019"\n[design]\nkind = "lhs"\n[[axes]]\nkey = "launch.speed"\nrange = [3, 6, 1]\n',
     "design.samples = (missing) is invalid: must be an integer between 1"),
    ("unknown design", 'base = "paper_2019"\n[design]\nkind = "fast"\n[[axes]]\nkey = "launch.speed"\nvalues = [3]\n',
     "design.kind = 'fast' is invalid: must be 'grid', 'lhs', 'sobol' or 'morris'"),
    ("bad batch size", 'base = "paper_2019"\n[run]\nbatch_size = 0\n[[axes]]\nkey = "launch.speed"\nvalues = [3]\n',
     "run.batch_size = 0 is invalid: must be an integer between 1"),
    ("bad envelope limit", 'base = "paper_2019"\n[envelope]\nmax_peak_arrest_force_N = -1\n[[axes]]\nkey = "launch.speed"\n'
                           'values = [3]\n', "envelope.max_peak_arrest_force_N = -1 is invalid: must be a number > 0"),
    ("version-2 envelope key", 'base = "paper_2019"\n[envelope]\nmax_peak_tension_N = 1e4\n[[axes]]\nkey = "launch.speed"\n'
                               'values = [3]\n', "envelope.max_peak_tension_N = 10000.0 is invalid: must be left out: "
                                                  "model version 3 replaced it by max_peak_tension_powered_N"),
    ("envelope axis not swept", 'base = "paper_2019"\n[envelope]\nx = "launch.speed"\n[[axes]]\nkey = "pullout.beta"\n'
                                'values = [0.3]\n', "envelope.x = 'launch.speed' is invalid: must be one of the axis keys"),
    ("not TOML", 'base = "paper_2019\n', "is not valid TOML"),
]


@pytest.mark.parametrize("label,text,message", BAD, ids=[b[0] for b in BAD])
def test_bad_sweep_files_are_rejected_with_a_clear_message(tmp_path, label, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        sweeps.load_sweep(path)
    assert message in str(info.value)


def test_invalid_combination_is_found_before_any_run(tmp_path):
    # each value is valid against the base, but rocket.mass 14 with propellant 15 is not
    defn = sweeps.load_sweep(write(tmp_path, """
        base = "paper_2019"
        [[axes]]
        key = "rocket.mass"
        values = [60.0, 14.0]
        [[axes]]
        key = "rocket.propellant_mass"
        values = [10.0, 15.0]
        """))
    with pytest.raises(ScenarioError, match=r"sweep point sim_id=3 \(rocket.mass=14.0, rocket.propellant_mass=15.0\)"):
        validate_points(defn)


def test_unknown_sweep_name():
    with pytest.raises(ScenarioError, match="sweep = 'nonesuch' is invalid: must be a sweep TOML file or one of"):
        sweeps.load_sweep("nonesuch")


def test_shipped_lhs_sweep_is_valid_and_continuous():
    defn = sweeps.load_sweep("sweep_uncertainty_lhs")
    table = points(defn)
    assert defn.design == "lhs" and len(table) == 256
    beta = table["pullout.beta"]
    assert beta.between(0.1, 1.0).all() and beta.nunique() == 256  # sampled between the levels
    assert validate_points(defn, table) == 256
    assert "sweep_uncertainty_lhs" in sweeps.shipped_sweeps()
