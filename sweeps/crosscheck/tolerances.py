"""The cross-check's tolerances, each set from a measured agreement times a stated margin.

A tolerance is `margin x measured`, where `measured` is the largest difference between TMM
(RK4, dt = 1e-3 s) and Exudyn (generalized-alpha, its default step) over the measured cases, in
the tolerance's own measure (`kind`):

- "rel": |a - b| / |b|, b the reference's value;
- "abs": |a - b| in the quantity's unit;
- "of_thrust": |a - b| / the reference's energy_thrust_J (the ledger's terms: a fraction of the
  motor's work, so that a small term is not held to a relative tolerance it cannot meet);
- "of_peak": for histories, max over the common samples of |a - b| / the reference's peak;
- "exact": a == b (counts, booleans).

Where both are NaN a row passes; where one is NaN and the other a number, it fails. The measured
values and where they came from are in docs/CROSSCHECK.md; `tolerance_table()` prints them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: The largest margin the project allows between measured agreement and tolerance.
MAX_MARGIN = 5.0


@dataclass(frozen=True)
class Tolerance:
    """margin x measured in the measure `kind`; note: why it differs from the full line's, if it does."""

    kind: str
    measured: float = 0.0
    margin: float = 3.0
    unit: str = ""
    note: str = ""

    def __post_init__(self):
        assert self.kind in ("rel", "abs", "of_thrust", "of_peak", "exact"), self.kind
        assert 1.0 <= self.margin <= MAX_MARGIN, f"margin {self.margin} outside [1, {MAX_MARGIN}]"

    @property
    def limit(self) -> float:
        return 0.0 if self.kind == "exact" else self.measured * self.margin

    def difference(self, a: float, b: float, scale: float = math.nan) -> float:
        """The difference in this tolerance's measure (scale: energy_thrust_J or the peak)."""
        d = abs(a - b)
        if self.kind == "rel":
            return d / abs(b) if b != 0.0 else (0.0 if d == 0.0 else math.inf)
        if self.kind in ("of_thrust", "of_peak"):
            return d / abs(scale)
        return d

    def passes(self, a: float, b: float, scale: float = math.nan) -> bool:
        na, nb = math.isnan(a), math.isnan(b)
        if na or nb:
            return na and nb
        if self.kind == "exact":
            return a == b
        return bool(self.difference(a, b, scale) <= self.limit)

    def text(self) -> str:
        if self.kind == "exact":
            return "exact"
        what = {"rel": "rel", "abs": f"abs {self.unit}".strip(), "of_thrust": "x motor work",
                "of_peak": "x peak"}[self.kind]
        return f"{what} {self.limit:.2g} ({self.margin:g} x {self.measured:.2g})"


def _t(kind, measured=0.0, margin=3.0, unit="", note=""):
    return Tolerance(kind, measured, margin, unit, note)


# The full line (150 segments): measured on paper_2019 cases 1-4, baseline case 1 and the three
# version 4 flights (baseline case 1 in a 5 m/s cross-wind, the same with the p = 1/7 wind profile,
# azimuth 10 deg against a -5 m/s cross-wind), runs to the impact, TMM at dt = 1e-3 s against the
# Exudyn reference in space at 5e-4 s, on 2026-12-21 (`measured` is the largest over the eight;
# docs/CROSSCHECK.md has each case's). Exudyn at 5e-4 s against 2.5e-4 s (the cross-wind case)
# moves every quantity by less than these (docs/CROSSCHECK.md, step study).
FLIGHT_TOLERANCES: dict[str, Tolerance] = {
    "range_m": _t("rel", 9.0e-6),
    "flight_time_s": _t("rel", 9.8e-6),
    "rocket_rest_x_m": _t("rel", 9.0e-6),
    "peak_tension_N": _t("rel", 2.9e-4),
    "peak_tension_time_s": _t("abs", 0.026, unit="s",
                              note="case 1's peak is a plateau before burnout: its time moves by 0.025 s in Exudyn alone"),
    "peak_tension_powered_N": _t("rel", 2.9e-4),
    "segments_at_burnout": _t("exact", unit="1"),
    "full_deployment_time_s": _t("rel", 1.3e-5),
    "vy_at_full_deployment_mps": _t("abs", 1.5e-3, unit="m/s"),
    "max_abs_aoa_powered_deg": _t("abs", 2.8e-3, unit="deg"),
    "peak_tail_acceleration_mps2": _t("rel", 6.1e-7, note="at the launch state in most cases (identical), later in "
                                                          "paper case 3"),
    "peak_arrest_force_N": _t("rel", 4.9e-5),
    "arrest_broken": _t("exact", unit="1"),
    "arrest_break_time_s": _t("abs", 5.0e-4, unit="s",
                              note="measured on baseline_case1_rope_break, the only case that breaks its rope: one step "
                                   "of the reference, as it must be: the break is found at the end of a step (MODEL.md "
                                   "4) and TMM's grid (1e-3 s) is a subset of Exudyn's (5e-4 s), so the two differ by "
                                   "0 or 5e-4 s"),
    "landed_time_s": _t("abs", 5.0e-4, unit="s",
                        note="end = landed (docs/MODEL.md 15.3), tested at grid points: measured on a landed short "
                             "line (tests/test_reference_exudyn_v6.py), one step of the reference, as for the break"),
    "segments_deployed": _t("exact", unit="1"),
    "laydown_near_m": _t("abs", 0.13, unit="m",
                         note="the section's rear end, in the slack whip: not converged in dt in paper case 4 (TMM "
                              "alone moves 0.33 m between dt = 1e-3 s and 2.5e-4 s, docs/MODEL_NOTES.md)"),
    "laydown_far_m": _t("abs", 3.0e-3, unit="m"),
    "laydown_straightness": _t("abs", 1.2e-3, unit="1"),
    "laydown_max_height_m": _t("abs", 0.13, unit="m"),
    "energy_thrust_J": _t("of_thrust", 1.1e-4),
    "energy_aero_rocket_J": _t("of_thrust", 4.3e-6),
    "energy_aero_line_J": _t("of_thrust", 1.5e-4),
    "energy_ground_J": _t("of_thrust", 6.1e-4, margin=1.6, note="margin 1.6: within the issue's mark, 1e-3 of the "
                                                               "motor's work"),
    "energy_pickup_J": _t("of_thrust", 1.8e-6),
    "energy_arrest_J": _t("of_thrust", 5.4e-5),
    "energy_mass_loss_J": _t("of_thrust", 3.3e-6),
    "energy_mechanical_change_J": _t("of_thrust", 5.4e-4, margin=1.8),
    # version 4 (0 in both solvers in the plane): measured on the three cross-wind flights
    "impact_z_m": _t("abs", 2.3e-4, unit="m", note="version 4, the three cross-wind flights: the azimuth case's, its "
                                                   "impact 22.5 m off the lane (1e-5 of it, as the range)"),
    "laydown_offset_min_m": _t("abs", 3.4e-2, unit="m",
                               note="the charge's box end (the wind blows it to +z, so its smallest z), where the slack "
                                    "whip lands, like laydown_near_m: TMM alone moves it by 7-27 mm between dt = 1e-3 s "
                                    "and 2.5e-4 s on these flights"),
    "laydown_offset_max_m": _t("abs", 3.0e-4, unit="m", note="the charge's far end (the azimuth case's)"),
    "laydown_offset_max_abs_m": _t("abs", 3.0e-4, unit="m", note="the far end, as laydown_offset_max_m"),
}

#: History columns: max over the common samples (events dropped: compare.max_history_difference).
HISTORY_TOLERANCES: dict[str, Tolerance] = {
    "tension_N": _t("of_peak", 8.2e-3),
    "x": _t("abs", 2.6e-3, unit="m"),
    "y": _t("abs", 1.8e-3, unit="m"),
    # the tail only while the line pays out: once the rope has caught it, the rope's end whips
    # and is dragged back near the box, and its path is not converged in the step (TMM alone,
    # dt = 1e-3 s against 2.5e-4 s: 1.6 m in x, 2.0 m in y on paper_2019 case 1, 0.17 m on
    # baseline), so it is not compared point by point (docs/CROSSCHECK.md)
    "tail_x deploying": _t("abs", 1.8e-3, unit="m", note="while the line pays out (the arrested tail whips)"),
    "tail_y deploying": _t("abs", 6.3e-4, unit="m", note="while the line pays out"),
    "z": _t("abs", 2.1e-4, unit="m", note="version 4, the three cross-wind flights: the azimuth case's"),
    "tail_z deploying": _t("abs", 1.0e-5, unit="m", note="version 4, while the line pays out: the azimuth case's"),
    # the tail after a rope break (rows only where one broke)
    "tail_x freed": _t("abs", 0.12, unit="m",
                       note="after a rope break, measured on baseline_case1_rope_break: first order in the step, like "
                            "the break (TMM alone moves it by 0.13 m between dt = 1e-3 s and 2.5e-4 s); no freed "
                            "tail_z row, since no case measures one (that break is planar)"),
    "tail_y freed": _t("abs", 0.19, unit="m", note="as tail_x freed (TMM alone: 0.22 m)"),
}

_SHORT = "the reference's own step error, Exudyn 5e-4 against 2.5e-4 s (plain and cross-wind cases): "
_BREAK = "TMM alone, 1e-3 against 2.5e-4 s: "
_WHIP = "the reference's own step error, Exudyn 5e-4 against 2.5e-4 s: "

#: Overrides of the full line's tolerances per tolerance set (Case.tolerance_set): where a set's
#: measured agreement is larger than the full line's, its tolerance is its own measured x 3.
SET_OVERRIDES: dict[str, dict[str, Tolerance]] = {
    "full_line": {},
    "short_line": {
        "range_m": _t("rel", 2.2e-4, note=_SHORT + "1.7e-4 and 3.4e-4; TMM alone, 1e-3 against 2.5e-4 s: "
                                               "3e-5 to 1.3e-4"),
        "flight_time_s": _t("rel", 1.2e-4, note=_SHORT + "1.1e-4 and 1.8e-4"),
        "rocket_rest_x_m": _t("rel", 2.2e-4, note="the range (a run to the impact)"),
        "laydown_far_m": _t("abs", 5.3e-3, unit="m", note=_SHORT + "3.3e-3 and 7.3e-3 m"),
        "laydown_straightness": _t("abs", 6.9e-3, unit="1", note=_SHORT + "7e-4 and 8e-4; TMM alone up to 1.7e-3"),
        "impact_z_m": _t("abs", 2.6e-4, unit="m", note=_SHORT + "4.8e-4 m"),
        # the box end of the charge, where the whip lands (like laydown_near_m)
        "laydown_offset_max_m": _t("abs", 9.5e-3, unit="m",
                                   note="the charge's box end (launched left of the lane: its largest z), where the "
                                        "slack whip lands, like laydown_near_m; " + _SHORT + "6.6e-3 m; TMM alone 1.1e-2 m"),
        "tension_N": _t("of_peak", 1.6e-2, note=_SHORT + "9.5e-3 and 2.0e-2 of the peak"),
        "x": _t("abs", 6.0e-3, unit="m", note=_SHORT + "4.4e-3 and 8.5e-3 m"),
        "y": _t("abs", 2.5e-3, unit="m", note=_SHORT + "2.2e-3 and 4.0e-3 m"),
        "z": _t("abs", 4.0e-4, unit="m", note=_SHORT + "7.4e-4 m"),
    },
    "slack_whip": {
        "range_m": _t("rel", 1.3e-3, note=_WHIP + "range 6.9e-4"),
        "flight_time_s": _t("rel", 4.0e-4, note=_WHIP + "1.8e-4"),
        "rocket_rest_x_m": _t("rel", 1.3e-3, note="the range (a run to the impact)"),
        "laydown_far_m": _t("abs", 3.1e-2, unit="m", note=_WHIP + "1.7e-2 m"),
        "laydown_max_height_m": _t("abs", 0.17, unit="m", note=_WHIP + "0.22 m"),
        "energy_aero_rocket_J": _t("of_thrust", 1.3e-5, note=_WHIP + "7e-6 of the motor's work"),
        "energy_ground_J": _t("of_thrust", 8.6e-4, note=_WHIP + "2.1e-3 of the motor's work"),
        "energy_mechanical_change_J": _t("of_thrust", 9.5e-4, note=_WHIP + "2.2e-3 of the motor's work"),
        "tension_N": _t("of_peak", 2.1e-2, note=_WHIP + "1.7e-2 of the peak"),
        "x": _t("abs", 3.8e-2, unit="m", note=_WHIP + "2.0e-2 m"),
        "y": _t("abs", 1.7e-2, unit="m", note=_WHIP + "8.8e-3 m"),
    },
    "rope_break": {
        "range_m": _t("rel", 2.8e-4, note=_BREAK + "4.2e-4"),
        "flight_time_s": _t("rel", 2.0e-5, note=_BREAK + "3.2e-5"),
        "rocket_rest_x_m": _t("rel", 2.8e-4, note="the range (a run to the impact)"),
        "laydown_far_m": _t("abs", 5.7e-2, unit="m", note=_BREAK + "8.7e-2 m"),
        "energy_aero_rocket_J": _t("of_thrust", 7.4e-6, note=_BREAK + "1.1e-5 of the motor's work"),
        "energy_arrest_J": _t("of_thrust", 8.2e-4, note=_BREAK + "1.2e-3 of the motor's work: the rope's work stops at "
                                                             "the break"),
        "energy_mechanical_change_J": _t("of_thrust", 8.6e-4, note=_BREAK + "1.4e-3 of the motor's work"),
        "x": _t("abs", 5.4e-2, unit="m", note=_BREAK + "8.1e-2 m; the rocket's x agrees to 1.2e-4 m until the break"),
        "y": _t("abs", 5.4e-3, unit="m", note=_BREAK + "7.8e-3 m"),
    },
    "thrust_scale": {
        "peak_tension_N": _t("rel", 4.3e-3, note="a spike at 1.165 s while the rope turns the rocket over (version 5); "
                                                 "the reference's own step error, Exudyn 5e-4 against 2.5e-4 s: 2.7e-3 "
                                                 "(24692 -> 24624 N, towards TMM's 24585.6 N, which moves by 1e-5 from "
                                                 "1e-3 to 1.25e-4 s)"),
        "peak_tension_powered_N": _t("rel", 4.3e-3, note="the same spike (under thrust)"),
    },
    "landed": {
        "rocket_rest_x_m": _t("rel", 6.7e-5, note="the rocket's slide after its impact on the Hunt-Crossley ground; the "
                                                  "reference's own step error, Exudyn 5e-4 against 2.5e-4 s: 9.4e-3 m "
                                                  "(5.6e-5), towards TMM, which moves by 6.6e-5 m from 1e-3 to 1.25e-4 s"),
        "laydown_far_m": _t("abs", 1.1e-2, unit="m", note="the rocket's slide (the line's far end follows it: the same "
                                                          "1.1e-2 m); Exudyn alone moves it by 9.4e-3 m, as rocket_rest_x_m"),
        "peak_tension_N": _t("rel", 1.4e-3, note="at 5.4735 s, as the rocket lands (its nose on the Hunt-Crossley "
                                                 "ground jerks the line); Exudyn 5e-4 against 2.5e-4 s: 5.8e-4 (42612 -> "
                                                 "42588 N, towards TMM's 42555 N, which moves by 2e-5 from 1e-3 to "
                                                 "1.25e-4 s)"),
        "x": _t("abs", 1.1e-2, unit="m", note="the rocket's slide on the ground after its impact, as rocket_rest_x_m"),
    },
}
#: A set's base: its overrides apply on top of the base's (full line: none).
SET_BASES = {"slack_whip": "short_line", "thrust_scale": "short_line"}

#: Where each set's measured values come from (TMM dt = 1e-3 s against Exudyn 5e-4 s, 2026-12-21).
MEASURED_ON: dict[str, str] = {
    "full_line": ("Measured on paper_2019 cases 1-4, baseline case 1, baseline_case1_crosswind, "
                  "baseline_case1_crosswind_profile and baseline_case1_azimuth (runs to the impact; the rope's break "
                  "time and freed tail on baseline_case1_rope_break), TMM at dt = 1e-3 s against Exudyn at 5e-4 s, "
                  "2026-12-21; `measured` is the largest over the cases."),
    "short_line": ("Measured on the 20 m + 10 m line of baseline case 1: as shipped, with a tailwind, a headwind, a "
                   "static pull-out force, thrust.scale 1.05 and a cross-wind with the launcher turned into it (TMM at "
                   "1e-3 s against Exudyn at 5e-4 s, 2026-12-21); where the short line's largest difference exceeds "
                   "the full line's measured one, it replaces it (margin 3); every other row is the full line's. Why "
                   "it is looser: the short line is fully out at 0.82 s, under thrust, so the rope catches the rocket "
                   "at 62 kN and turns it over (|AoA| up to 171 deg), a violent flight in which neither solver is as "
                   "well converged as on the full line, the reference least: Exudyn at 5e-4 s against 2.5e-4 s moves "
                   "these quantities by as much as TMM and Exudyn differ (the 'why' column), TMM at 1e-3 s against "
                   "2.5e-4 s by less (range 3e-5 to 1.3e-4 against 2.9e-6 on the full line)."),
    "slack_whip": ("Measured on baseline_case1_short_slack alone (the short line with 5 m of slack), on top of the "
                   "short line's set: where its difference exceeds that set's measured one. Why: the slack rope goes "
                   "slack again after its catch and the tail whips back past the box (tail_x down to -1.7 m at "
                   "2.1 s), dragging the late flight; the rocket's x agrees to 2.4e-5 m until 1.8 s, and its late "
                   "flight is not converged in the reference's step: Exudyn at 5e-4, 2.5e-4 and 1.25e-4 s gives a range "
                   "of 25.3705, 25.3879 and 25.3996 m, slower than first order towards TMM's 25.4030-25.4088 m (1e-3 "
                   "to 1.25e-4 s); the 'why' column has the reference's own step error per quantity."),
    "rope_break": ("Measured on baseline_case1_rope_break alone (the full line, break load 50 kN), on top of the full "
                   "line's set: where its difference exceeds the full line's measured one. Why: the break is found at "
                   "the end of a step (MODEL.md 4), not located inside it, so the freed flight is first order in dt "
                   "and follows the break time, which the two solvers place 5e-4 s apart (3.9010 and 3.9005 s); the "
                   "rocket's x agrees to 1.2e-4 m until the break and drifts apart linearly after it. TMM alone moves "
                   "these quantities by more than the two solvers differ (the 'why' column)."),
    "thrust_scale": ("Measured on baseline_case1_short_thrust_scale alone (the short line, the motor 5 % above its "
                     "table), on top of the short line's set, with model version 5 (2026-12-22): its peak tension, a "
                     "spike as the rope turns the rocket over, is where the reference is least converged in its step."),
    "landed": ("Measured on baseline_case1_landed alone (the full line on the Hunt-Crossley ground, a 20 kN brake over "
               "25 m, run on to the landed state at 8.183 s; TMM at 1e-3 s with contact substeps, Exudyn at 5e-4 s, "
               "2026-12-22), on top of the full line's set: where its difference exceeds the full line's measured one. "
               "Why: the rocket lands at 30 m/s and slides; its slide, which the line's far end follows, is where the "
               "reference's step error shows (the 'why' column), while the landed time, the straightness and the "
               "flight to the impact agree as closely as on the full line."),
}


def _overrides(name: str) -> dict[str, Tolerance]:
    base = SET_BASES.get(name)
    return {**(_overrides(base) if base else {}), **SET_OVERRIDES[name]}


def tolerance_set(name: str) -> tuple[dict[str, Tolerance], dict[str, Tolerance]]:
    """(summary tolerances, history tolerances) of a tolerance set: the full line's with the set's
    overrides (and its base's, SET_BASES)."""
    over = _overrides(name)
    flight = {q: over.get(q, t) for q, t in FLIGHT_TOLERANCES.items()}
    history = {q: over.get(q, t) for q, t in HISTORY_TOLERANCES.items()}
    return flight, history


#: Each solver's own ledger residual (not a difference between them): an upper bound.
#: Exudyn's: 3 x its largest at 5e-4 s with version 5 (3.6e-5 on baseline_case1_azimuth, 2026-12-22; 5.9-6.4e-6 with
#: version 4): its own step error, fourth order (baseline_case1_crosswind: 2.6e-5 at 5e-4 s, 1.5e-6 at 2.5e-4 s)
RESIDUAL_BOUNDS = {"tmm": 2e-5, "exudyn": 1.1e-4}  # TMM's is the project's mark: measured 1.0-1.9e-5 (docs/MODEL_NOTES.md)

#: The chain's angles: TMM vs Kane (the same RK4 at the same step) and vs Exudyn (rad).
CHAIN_TOLERANCES_RAD = {"kane": 1e-8, "exudyn": 1e-5}
#: Energy drift bound per solver on the chain, max |E - E0| / (total weight x length).
CHAIN_ENERGY = {"tmm": 1e-8, "kane": 1e-8, "exudyn": 1e-6}
CHAIN_NOTE = ("TMM vs Kane 1e-8 rad and TMM vs Exudyn 1e-5 rad on the chain (max over the 0.01 s history samples "
              "of the absolute angle difference; measured 5e-11 and 1e-6 rad)")


def tolerance_table(set_name: str = "full_line") -> list[tuple[str, str, str, str, str]]:
    """(quantity, measure, measured, tolerance, note) rows for the docs: every row of the full line,
    or a set's overrides only."""
    rows = []
    if set_name == "full_line":
        groups = (FLIGHT_TOLERANCES, {f"history {q}": t for q, t in HISTORY_TOLERANCES.items()})
    else:
        over = SET_OVERRIDES[set_name]  # the set's own (its base's are listed under the base)
        groups = ({q: t for q, t in over.items() if q in FLIGHT_TOLERANCES},
                  {f"history {q}": t for q, t in over.items() if q in HISTORY_TOLERANCES})
    for group in groups:
        for q, t in group.items():
            rows.append((q, t.kind, "" if t.kind == "exact" else f"{t.measured:.2g}", t.text(), t.note))
    return rows
