"""The problem definition: TOML loading, overrides, thrust curves, and every kind of bad input."""

import dataclasses
import math

import pytest

import miclic
from miclic import ScenarioError, ThrustCurve
from miclic.loader import parse_assignments


def test_paper_scenario_matches_model_md_section_8():
    sc = miclic.load_scenario("paper_2019")
    assert sc.kind == "miclic"
    assert sc.rocket.mass == 60.0 and sc.rocket.propellant_mass == 15.0
    assert sc.launch.elevation_deg == 35.0 and sc.launch.speed == 5.0
    assert sc.line.n_segments == 150 and sc.line.total_mass == pytest.approx(725.0)
    assert sc.pullout.beta == 0.25 and sc.integration.dt == 1e-3
    assert sc.effective_exhaust_velocity == pytest.approx(20000.0 / 15.0)


def test_validation_chain_scenario():
    sc = miclic.load_scenario("validation_chain")
    assert sc.kind == "pinned_chain" and sc.line.n_segments == 100
    assert sc.outputs.phi_segments == (1, 50)
    assert not sc.ground.enabled and sc.environment.density == 0.0


def test_dotted_overrides_and_order_independence():
    sc = miclic.load_scenario("paper_2019", {"line.sections[0].linear_mass": 6.5, "launch.elevation_deg": 40,
                                             "thrust.case": "regressive"})
    assert sc.line.sections[0].linear_mass == 6.5 and isinstance(sc.launch.elevation_deg, float)
    assert sc.thrust.thrust_at(0.0) == 12e3
    # cross-table checks run after all overrides: shrinking the chain and its history list together works
    a = miclic.load_scenario("validation_chain", {"line.sections[0].length": 10, "outputs.phi_segments": [1, 10]})
    b = miclic.load_scenario("validation_chain", {"outputs.phi_segments": [1, 10], "line.sections[0].length": 10})
    assert a == b


def test_cli_assignments_parse_toml_values():
    got = parse_assignments(["a.b=1", "c=2.5", "d=[1, 2]", "e=regressive", "f=true"])
    assert got == {"a.b": 1, "c": 2.5, "d": [1, 2], "e": "regressive", "f": True}
    with pytest.raises(ScenarioError, match="KEY=VALUE"):
        parse_assignments(["novalue"])


def test_replace_makes_validated_variants():
    sc = miclic.load_scenario("paper_2019")
    sc2 = dataclasses.replace(sc, launch=dataclasses.replace(sc.launch, elevation_deg=45))
    assert sc2.launch.elevation_deg == 45.0 and sc.launch.elevation_deg == 35.0
    with pytest.raises(ScenarioError, match="launch.elevation_deg"):
        dataclasses.replace(sc.launch, elevation_deg=95)


@pytest.mark.parametrize("override, field, allowed", [
    ({"rocket.mass": -1}, "rocket.mass", "> 0"),
    ({"rocket.mass": 0}, "rocket.mass", "> 0"),
    ({"line.sections[1].linear_mass": 0.0}, "line.sections[1].linear_mass", "> 0"),
    ({"rocket.propellant_mass": 70}, "rocket.propellant_mass", "< rocket.mass"),
    ({"line.sections[0].length": 10.5}, "line.sections[0].length", "whole number"),
    ({"line.segment_length": 0.7}, "line.sections[0].length", "whole number"),
    ({"line.payout": "sideways"}, "line.payout", "'continuous' or 'discrete'"),
    ({"integration.dt": 0.5}, "integration.dt", "<= 0.01"),
    ({"integration.dt": 0.0}, "integration.dt", ">= 1e-06"),
    ({"rocket.foo": 1}, "rocket.foo", "allowed keys are mass"),
    ({"nonsense": 1}, "nonsense", "allowed keys are"),
    ({"rocket.mass": "heavy"}, "rocket.mass", "finite number"),
    ({"launch.elevation_deg": math.nan}, "launch.elevation_deg", "finite"),
    ({"arrest.model": "rubber"}, "arrest.model", "'rope' or 'brake' or 'none'"),
    ({"arrest.model": "elastic"}, "arrest.model", "'rope' (energy_return = 1 makes it elastic)"),
    ({"arrest.damping": 100.0}, "arrest.damping", "removed in model version 3"),
    ({"arrest.energy_return": 0.0}, "arrest.energy_return", "> 0 and <= 1"),
    ({"arrest.slack_length": -1.0}, "arrest.slack_length", ">= 0"),
    ({"arrest.break_load": -5.0}, "arrest.break_load", ">= 0"),
    ({"pullout.static_force": -1.0}, "pullout.static_force", ">= 0"),
    ({"rocket.length": 0.5}, "rocket.x_cg", "<= rocket.length = 0.5 m"),
    ({"integration.end": "landing"}, "integration.end", "'impact' or 'rest'"),
    ({"integration.rest_energy": 0.0}, "integration.rest_energy", "> 0"),
    ({"line.sections[1].explosive": True}, "line.sections", "at most one explosive section"),
    ({"line.sections[0].explosive": "yes"}, "line.sections[0].explosive", "true or false"),
    ({"thrust.scale": 20.0}, "thrust.scale", "<= 10"),
    ({"outputs.phi_segments": [0]}, "outputs.phi_segments[0]", ">= 1"),
    ({"outputs.phi_segments": [151]}, "outputs.phi_segments[0]", "between 1 and 150"),
    ({"thrust.table": []}, "thrust.table", "at least two"),
    ({"thrust.table": [[0, 1000], [1, 2000], [0.5, 1000]]}, "thrust.table[2].t", "non-decreasing"),
    ({"thrust.table": [[0, 1000], [1, -5]]}, "thrust.table[1].F", ">= 0"),
    ({"thrust.table": [[0, 0], [1, 0]]}, "thrust.table", "positive total impulse"),
    ({"thrust.case": 7}, "thrust.case", "1, 2, 3, 4"),
    ({"thrust.case": "sideways"}, "thrust.case", "neutral"),
])
def test_bad_input_names_field_value_and_allowed(override, field, allowed):
    with pytest.raises(ScenarioError) as err:
        miclic.load_scenario("paper_2019", override)
    msg = str(err.value)
    assert field in msg and allowed in msg and "invalid" in msg


def test_unknown_toml_keys_and_tables(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[rocket]\nmass = 60.0\nmas = 3\n')
    with pytest.raises(ScenarioError, match=r"rocket\.mas = 3 is invalid: unknown key"):
        miclic.load_scenario(bad)
    bad.write_text('[rockett]\nmass = 60.0\n')
    with pytest.raises(ScenarioError, match="unknown top-level key"):
        miclic.load_scenario(bad)
    bad.write_text('[rocket\nmass = 60.0\n')
    with pytest.raises(ScenarioError, match="not valid TOML"):
        miclic.load_scenario(bad)
    with pytest.raises(ScenarioError, match="TOML file or one of baseline, fielded, paper_2019"):
        miclic.load_scenario("no_such_scenario")


def test_paper_thrust_cases_have_20_kNs_in_2_s():
    for case in (1, 2, 3, 4):
        tc = ThrustCurve.paper_case(case)
        assert tc.total_impulse_Ns == pytest.approx(20e3)
        assert tc.burnout_time_s == 2.0
    dual = ThrustCurve.paper_case("dual")
    assert dual.thrust_at(0.7499) == 8e3 and dual.thrust_at(0.75) == 16e3  # right-continuous jump
    assert dual.thrust_at(1.25) == 8e3 and dual.thrust_at(2.5) == 0.0
    assert dual.breakpoints_s == (0.0, 0.75, 1.25, 2.0)
    prog = ThrustCurve.paper_case(3)
    assert prog.thrust_at(1.0) == pytest.approx(10e3)
    assert prog.impulse_at(1.0) == pytest.approx(8e3 + 1e3)  # integral of 8 + 2t kN over [0, 1]


def test_eng_file_parsing(tmp_path):
    eng = tmp_path / "m.eng"
    eng.write_text("; a test motor\nM1000 130 1000 0 15.0 60.0 Test\n  0.1 9000\n 1.0 10000\n 2.0 0\n;end\n")
    tc = ThrustCurve.from_eng(eng)
    assert tc.name == "M1000"
    assert tc.times_s[0] == 0.0 and tc.thrust_N[0] == 0.0  # the implied leading (0, 0)
    assert tc.total_impulse_Ns == pytest.approx(0.5 * 0.1 * 9000 + 0.5 * 0.9 * 19000 + 0.5 * 1.0 * 10000)
    sc = miclic.load_scenario("paper_2019", {"thrust.eng": str(eng)})
    assert sc.thrust.burnout_time_s == 2.0


@pytest.mark.parametrize("content, expect", [
    ("", "empty"),
    ("M1000 130 1000\n0.1 9000\n", "7 fields"),
    ("M1000 130 1000 0 15.0 60.0 Test\n0.1 lots\n", "data line 2"),
    ("M1000 130 1000 0 15.0 60.0 Test\n", "at least one thrust point"),
])
def test_unreadable_eng_files(tmp_path, content, expect):
    eng = tmp_path / "bad.eng"
    eng.write_text(content)
    with pytest.raises(ScenarioError, match=expect):
        ThrustCurve.from_eng(eng)
    with pytest.raises(ScenarioError, match="cannot be read"):
        ThrustCurve.from_eng(tmp_path / "missing.eng")


def test_isa_density():
    env = miclic.Environment(atmosphere="isa")
    assert env.density == pytest.approx(1.225, rel=1e-3)
    assert miclic.Environment(atmosphere="isa", launch_altitude=1000.0).density == pytest.approx(1.112, rel=2e-3)


def test_override_order_within_a_table_does_not_matter():
    a = miclic.load_scenario("paper_2019", {"rocket.mass": 14.0, "rocket.propellant_mass": 10.0})
    b = miclic.load_scenario("paper_2019", {"rocket.propellant_mass": 10.0, "rocket.mass": 14.0})
    assert a == b and a.rocket.mass == 14.0
    with pytest.raises(ScenarioError, match="rocket.propellant_mass = 20.0 is invalid: must be < rocket.mass"):
        miclic.load_scenario("paper_2019", {"rocket.mass": 14.0, "rocket.propellant_mass": 20.0})
    with pytest.raises(ScenarioError, match="index 5 must be between 0 and 1"):
        miclic.load_scenario("paper_2019", {"line.sections[5].length": 10.0})


def test_a_folder_named_like_a_shipped_scenario_does_not_shadow_it(tmp_path, monkeypatch):
    """`miclic sweep` run in a folder holding an output folder called sweep_default still finds
    the shipped sweep; a folder given as a scenario is one line."""
    from miclic.loader import resolve_toml

    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper_2019").mkdir()
    assert resolve_toml("paper_2019").name == "paper_2019.toml"
    (tmp_path / "outputs").mkdir()
    with pytest.raises(ScenarioError, match="'outputs' is invalid: it is a folder"):
        miclic.load_scenario("outputs")
