"""Scenario files say what they are based on or are complete, and a Scenario written as TOML
(what summary.json records) loads back as the same Scenario."""

from __future__ import annotations

import dataclasses
import tomllib

import pytest

import miclic
from miclic import ScenarioError
from miclic.loader import scenario_from_dict
from miclic.scenario_toml import scenario_to_toml


def test_based_on_applies_the_file_over_its_base(tmp_path):
    (tmp_path / "m.eng").write_text("; motor\nM1 130 1000 0 15 60 test\n0.0 9000\n2.0 11000\n")
    (tmp_path / "a.toml").write_text('based_on = "baseline"\n[launch]\nelevation_deg = 40.0\n'
                                     '[thrust]\neng = "m.eng"\n')
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "b.toml").write_text('based_on = "../a.toml"\nname = "bee"\n[rocket]\nmass = 61.0\n'
                                '[outputs]\nphi_segments = [1, 30]\n[[line.sections]]\nlength = 30.0\nlinear_mass = 6.0\nexplosive = true\n')
    base = miclic.load_scenario("baseline")
    a = miclic.load_scenario(tmp_path / "a.toml")
    assert a.name == "a" and a.launch.elevation_deg == 40.0 and a.thrust.name == "M1"  # the eng found beside a.toml
    assert dataclasses.replace(a, name=base.name, launch=base.launch, thrust=base.thrust) == base
    b = miclic.load_scenario(sub / "b.toml", {"rocket.x_cg": 0.7})
    assert b.name == "bee" and b.rocket.mass == 61.0 and b.rocket.x_cg == 0.7 and b.thrust.name == "M1"
    assert b.rocket.inertia == base.rocket.inertia and b.launch.elevation_deg == 40.0
    assert len(b.line.sections) == 1 and b.line.n_segments == 30  # an array of tables replaces the base's


@pytest.mark.parametrize("text, message", [
    ("", "is incomplete: it has no based_on and lacks [environment], [rocket], [rocket_aero], [thrust], [line]"),
    ('kind = "pinned_chain"\n[environment]\n[line]\n', "lacks [ground], [integration]; start it with based_on"),
    ('based_on = 3\n', "based_on = 3 is invalid: must be a shipped scenario name"),
    ('based_on = "nowhere"\n', "scenario = 'nowhere' is invalid"),
    ('based_on = "loop.toml"\n', "the files are based on each other in a loop"),
    ('based_on = "baseline"\n[rocket]\nmas = 1\n', "rocket.mas = 1 is invalid: unknown key"),
    ('based_on = "baseline"\n[launch]\nelevation_deg = 95.0\n', "launch.elevation_deg = 95.0 is invalid"),
])
def test_a_file_neither_complete_nor_based_on_is_one_line(tmp_path, text, message):
    path = tmp_path / "loop.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as err:
        miclic.load_scenario(path)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_shipped_scenarios_are_complete_and_load():
    for name in ("baseline", "fielded", "paper_2019", "validation_chain"):
        assert miclic.load_scenario(name).name == name


@pytest.mark.parametrize("name, overrides", [
    ("baseline", {}),
    ("fielded", {}),  # based_on baseline: written out complete
    ("paper_2019", {"thrust.case": 2, "thrust.scale": 1.05, "environment.atmosphere": "isa",
                    "line.sections[0].linear_mass": 6.25, "arrest.break_load": 8e4}),
    ("validation_chain", {"line.sections[0].length": 7.0, "outputs.phi_segments": [1, 7]}),
])
def test_scenario_to_toml_round_trips(name, overrides):
    sc = miclic.load_scenario(name, overrides)
    text = scenario_to_toml(sc)
    assert scenario_from_dict(tomllib.loads(text)) == sc
    assert "based_on" not in text  # complete on its own


def test_round_trip_through_a_file(tmp_path):
    sc = miclic.load_scenario("baseline", {"thrust.table": [[0.0, 5000.0], [1.5, 9000.0], [3.0, 0.0]]})
    (tmp_path / "s.toml").write_text(scenario_to_toml(sc))
    assert miclic.load_scenario(tmp_path / "s.toml") == sc
