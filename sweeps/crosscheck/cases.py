"""The cross-check's cases: validation chains, full flights of the shipped scenarios, their variants
(model version 4's cross-range inputs, the inputs of issue 22.2), and ensembles of runs to rest.

A flight case is named `<base>_case<k>[_short][_<variant>]`: base `paper` (paper_2019) or
`baseline`, thrust case k = 1..4, `_short` for a 20 m + 10 m line (30 segments instead of 150),
and a variant of VARIANTS (the scenario overrides it adds). The variant `rest` makes an ensemble
case (runs to rest, compared on statistics only: docs/MODEL.md section 5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import miclic


@dataclass(frozen=True)
class Variant:
    """Scenario overrides a case adds to its base scenario, and what they exercise."""

    overrides: dict
    exercises: str
    tolerance_set: str | None = None  # on the full line; None: "full_line"
    short_tolerance_set: str | None = None  # on the short line; None: "short_line"


#: The variants measured in docs/CROSSCHECK.md, each with the scenario overrides it adds.
VARIANTS: dict[str, Variant] = {
    # version 4: the flight in space
    "crosswind": Variant({"environment.crosswind": 5.0},
                         "a 5 m/s cross-wind from the left (w_z = +5 m/s): the flight and the lay-down leave the plane"),
    "crosswind_profile": Variant({"environment.crosswind": 5.0, "environment.wind_profile_exponent": 1 / 7},
                                 "the 5 m/s cross-wind at 10 m with the open-ground height profile (p = 1/7): every "
                                 "segment and the rocket see the wind at their own height"),
    "azimuth": Variant({"environment.crosswind": -5.0, "launch.azimuth_deg": 10.0},
                       "the launcher turned 10 deg to the right against a -5 m/s cross-wind (from the right)"),
    "crosswind_azimuth": Variant({"environment.crosswind": 5.0, "launch.azimuth_deg": -5.0},
                                 "a 5 m/s cross-wind with the launcher turned 5 deg into it"),
    # issue 22.2: inputs no solver pair had compared
    "tailwind": Variant({"environment.wind": 5.0}, "a 5 m/s tailwind (w_x = +5 m/s)"),
    "headwind": Variant({"environment.wind": -5.0}, "a 5 m/s headwind (w_x = -5 m/s)"),
    "static_force": Variant({"pullout.static_force": 500.0},
                            "a static pull-out force T_0 = 500 N (regularised by tanh(|v|/v_f))"),
    "slack": Variant({"arrest.slack_length": 5.0}, "an arresting rope with 5 m of slack (L_slack = 5 m)",
                     short_tolerance_set="slack_whip"),
    "thrust_scale": Variant({"thrust.scale": 1.05}, "the motor 5 % above its table (thrust.scale = 1.05)",
                            short_tolerance_set="thrust_scale"),
    "rope_break": Variant({"arrest.break_load": 5.0e4},
                          "a break load of 50 kN, below the rope's 74 kN peak: the rope breaks during the arrest "
                          "and the tail flies free", tolerance_set="rope_break"),
    # issue 33: the charge where it lies when fired (docs/MODEL.md 15), point by point (it converges)
    "landed": Variant({"ground.model": "hunt_crossley", "arrest.model": "brake", "arrest.brake_force": 2.0e4,
                       "arrest.brake_length": 25.0, "integration.end": "landed", "integration.t_max": 15.0,
                       "integration.contact_substeps": 16},
                      "the Hunt-Crossley ground, a 20 kN brake over 25 m (the arrest study's straightest) and the run "
                      "on to the landed state (end = landed; TMM with contact substeps)",
                      tolerance_set="landed"),
    "rest": Variant({"integration.end": "rest"},
                    "runs to rest (the chaotic rest phase): an ensemble of nearby launches, compared on the mean "
                    "and spread of rocket_rest_x_m and rest_time_s only"),
}


@dataclass(frozen=True)
class Ensemble:
    """Nearby flights of one scenario, `key` set to each value: `values` for TMM (cheap, so more
    members), `reference_values` for the reference. Both span the same interval uniformly, so both
    solvers sample the same distribution of inputs."""

    key: str
    values: tuple[float, ...]
    reference_values: tuple[float, ...]

    def members(self, scenario: miclic.Scenario, reference: bool = False) -> list[miclic.Scenario]:
        vals = self.reference_values if reference else self.values
        return [miclic.apply_overrides(scenario, {self.key: float(v)}) for v in vals]


def uniform_ensemble(key: str, centre: float, half_width: float, n: int, n_reference: int) -> Ensemble:
    """n (TMM) and n_reference (reference) values spread evenly over centre +- half_width; the
    reference's are every (n / n_reference)-th of TMM's grid, centred in its blocks."""
    grid = centre + half_width * np.linspace(-1.0, 1.0, n)
    step = n // n_reference
    assert step * n_reference == n, "n must be a multiple of n_reference"
    return Ensemble(key, tuple(grid.tolist()), tuple(grid[step // 2::step].tolist()))


#: The rest ensemble: the launch elevation spread over 35 +- 0.5 deg (TMM 32 flights, Exudyn 8).
REST_ENSEMBLE = uniform_ensemble("launch.elevation_deg", 35.0, 0.5, 32, 8)


@dataclass(frozen=True)
class Case:
    """A scenario and the references it is checked against ('kane', 'exudyn').

    tolerance_set: the key of tolerances.TOLERANCE_SETS its rows are held to; ensemble: nearby
    runs compared on statistics only (None: one run, compared point by point)."""

    name: str
    scenario: miclic.Scenario
    references: tuple[str, ...]
    description: str = ""
    tolerance_set: str = "full_line"
    ensemble: Ensemble | None = None
    overrides: tuple[tuple[str, object], ...] = ()  # what the case sets on its base scenario (for the docs)

    @property
    def is_chain(self) -> bool:
        return self.scenario.kind == "pinned_chain"

    @property
    def is_ensemble(self) -> bool:
        return self.ensemble is not None


SHORT_LINE = {"outputs.phi_segments": [1, 30], "line.sections[0].length": 20.0, "line.sections[1].length": 10.0}


def chain_case(n: int) -> Case:
    """Validation chain of N rods; phi_1 and phi_50 (phi_N if N < 50) are compared."""
    ks = [1, 50] if n >= 50 else [1, n]
    sc = miclic.load_scenario("validation_chain", {"outputs.phi_segments": [1], "line.sections[0].length": float(n)})
    sc = miclic.apply_overrides(sc, {"outputs.phi_segments": ks})
    return Case(f"chain_{n}", sc, ("kane", "exudyn"), f"validation chain, N = {n}, 2 s")


def flight_case(base: str, k: int, short: bool = False, overrides: dict | None = None, variant: str | None = None) -> Case:
    """Thrust case k of the shipped scenario `base` (paper_2019 or baseline), a full flight to the
    impact; short=True uses a 20 m + 10 m line (30 segments); variant: a key of VARIANTS (its
    overrides are applied, then `overrides`)."""
    v = VARIANTS[variant] if variant else None
    over = {"thrust.case": k, **(v.overrides if v else {}), **(overrides or {})}
    prefix = "paper" if base == "paper_2019" else base
    desc = f"{base} case {k}"
    name = f"{prefix}_case{k}"
    if short:
        over.update(SHORT_LINE)
        desc += ", line shortened to 20 m + 10 m"
        name += "_short"
    if variant:
        name += f"_{variant}"
        desc += f"; {v.exercises}"
    tol = ((v.short_tolerance_set if short else v.tolerance_set) if v else None) or ("short_line" if short else "full_line")
    shown = tuple((key, val) for key, val in over.items() if key not in SHORT_LINE and key != "thrust.case")
    sc = miclic.load_scenario(base, over)
    ensemble = REST_ENSEMBLE if sc.integration.end == "rest" else None
    return Case(name, sc, ("exudyn",), desc, tol, ensemble, shown)


def paper_case(k: int, short: bool = False) -> Case:
    """paper_2019 (beta = 0.25) thrust case k."""
    return flight_case("paper_2019", k, short)


def baseline_case(k: int, short: bool = False, variant: str | None = None) -> Case:
    """baseline (beta = 0.5) thrust case k."""
    return flight_case("baseline", k, short, variant=variant)


#: Version 4 on the full line (150 segments, about 100-150 s of Exudyn each).
V4_CASES = ("baseline_case1_crosswind", "baseline_case1_crosswind_profile", "baseline_case1_azimuth")
#: Issue 22.2's inputs: short lines (about 30 s of Exudyn each), the rope break on the full line
#: (a break on the short line frees the rocket under thrust: a 300-700 m flight), the rest ensemble.
INPUT_CASES = ("baseline_case1_short", "baseline_case1_short_tailwind", "baseline_case1_short_headwind",
               "baseline_case1_short_static_force", "baseline_case1_short_slack", "baseline_case1_short_thrust_scale",
               "baseline_case1_short_crosswind_azimuth", "baseline_case1_rope_break", "baseline_case1_short_rest")
#: Issue 33: where the charge lies when fired (docs/MODEL.md 15), on the full line, point by point.
LANDED_CASES = ("baseline_case1_landed",)
#: Model version 3 on the full line.
V3_CASES = ("paper_case1", "paper_case2", "paper_case3", "paper_case4", "baseline_case1")


def default_cases() -> list[Case]:
    """`miclic crosscheck`'s cases, those docs/CROSSCHECK.md quotes: chain N = 10, paper_2019 cases
    1-4 and baseline case 1 (version 3), the version 4 flights, issue 22.2's inputs and issue 33's landed
    flight."""
    return [chain_case(10), *(case_by_name(n) for n in (*V3_CASES, *V4_CASES, *INPUT_CASES, *LANDED_CASES))]


def quick_cases() -> list[Case]:
    """The default test run's: chain N = 10 and the short line in a cross-wind with the launcher
    turned into it (30 segments through full deployment, the arrest and the flip of the rocket,
    to the impact; about 30 s of Exudyn)."""
    return [chain_case(10), case_by_name("baseline_case1_short_crosswind_azimuth")]


def case_by_name(name: str) -> Case:
    """'chain_<N>', or '<paper|baseline>_case<k>[_short][_<variant>]' (variant: a key of VARIANTS)."""
    try:
        if name.startswith("chain_"):
            return chain_case(int(name[6:]))
        for prefix, base in (("paper_case", "paper_2019"), ("baseline_case", "baseline")):
            if name.startswith(prefix):
                rest = name[len(prefix):]
                k, sep, tail = rest.partition("_")
                short = tail == "short" or tail.startswith("short_")
                variant = tail[6:] if tail.startswith("short_") else ("" if short else tail)
                if (sep and not tail) or (tail.startswith("short_") and not variant) or \
                        (variant and variant not in VARIANTS) or int(k) not in (1, 2, 3, 4):
                    break
                return flight_case(base, int(k), short=short, variant=variant or None)
    except (ValueError, miclic.ScenarioError):
        pass
    raise miclic.ScenarioError(f"case = {name!r} is invalid: must be chain_<N>, or paper_case<1-4> or baseline_case<1-4>, "
                               f"optionally with _short, then optionally _<variant> with a variant of: "
                               f"{', '.join(VARIANTS)}")
