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


# Measured on paper_2019 cases 1-4 and baseline case 1 (model version 3, runs to the impact),
# TMM at dt = 1e-3 s against Exudyn at 5e-4 s (`miclic crosscheck --write-docs`, 2026-12-16).
# Where a measured difference is below what the reference's own step error allows (Exudyn at
# 5e-4 s against 2.5e-4 s, docs/CROSSCHECK.md), that step error is the measurement.
FLIGHT_TOLERANCES: dict[str, Tolerance] = {
    "range_m": _t("rel", 4e-5),
    "flight_time_s": _t("rel", 4e-5),
    "rocket_rest_x_m": _t("rel", 4e-5),
    "peak_tension_N": _t("rel", 2e-4),
    "peak_tension_time_s": _t("abs", 1e-3, unit="s", note="the sample of the peak: one step apart at most"),
    "peak_tension_powered_N": _t("rel", 2e-4),
    "segments_at_burnout": _t("exact", unit="1"),
    "full_deployment_time_s": _t("rel", 4e-5),
    "vy_at_full_deployment_mps": _t("abs", 2e-3, unit="m/s"),
    "max_abs_aoa_powered_deg": _t("abs", 2e-3, unit="deg"),
    "peak_tail_acceleration_mps2": _t("rel", 2e-3),
    "peak_arrest_force_N": _t("rel", 2e-4),
    "arrest_broken": _t("exact", unit="1"),
    "arrest_break_time_s": _t("abs", 1e-3, unit="s"),
    "segments_deployed": _t("exact", unit="1"),
    "laydown_near_m": _t("abs", 0.05, unit="m"),
    "laydown_far_m": _t("abs", 0.01, unit="m"),
    "laydown_straightness": _t("abs", 3e-4, unit="1"),
    "laydown_max_height_m": _t("abs", 0.02, unit="m"),
    "energy_thrust_J": _t("of_thrust", 1e-5),
    "energy_aero_rocket_J": _t("of_thrust", 1e-5),
    "energy_aero_line_J": _t("of_thrust", 1e-4),
    "energy_ground_J": _t("of_thrust", 2e-4),
    "energy_pickup_J": _t("of_thrust", 1e-4),
    "energy_arrest_J": _t("of_thrust", 1e-4),
    "energy_mass_loss_J": _t("of_thrust", 1e-5),
    "energy_mechanical_change_J": _t("of_thrust", 2e-4),
}

#: History columns: max over the common samples (events dropped: compare.max_history_difference).
HISTORY_TOLERANCES: dict[str, Tolerance] = {
    "tension_N": _t("of_peak", 5e-3),
    "x": _t("abs", 5e-3, unit="m"),
    "y": _t("abs", 5e-3, unit="m"),
    # the tail while the line pays out (deterministic), and once arrested: after the rope's recoil
    # the rope end is dragged back over the ground near the box, where the line's rear part is
    # sensitive (docs/MODEL_NOTES.md, the lay-down's near end), so its agreement is looser
    "tail_x deploying": _t("abs", 0.05, unit="m"),
    "tail_y deploying": _t("abs", 0.05, unit="m"),
    "tail_x arrested": _t("abs", 0.35, unit="m"),
    "tail_y arrested": _t("abs", 0.05, unit="m"),
}

#: Each solver's own ledger residual (not a difference between them): an upper bound.
RESIDUAL_BOUNDS = {"tmm": 2e-5, "exudyn": 1e-3}

#: The chain's angles: TMM vs Kane (the same RK4 at the same step) and vs Exudyn (rad).
CHAIN_TOLERANCES_RAD = {"kane": 1e-8, "exudyn": 1e-5}
#: Energy drift bound per solver on the chain, max |E - E0| / (total weight x length).
CHAIN_ENERGY = {"tmm": 1e-8, "kane": 1e-8, "exudyn": 1e-6}
CHAIN_NOTE = ("TMM vs Kane 1e-8 rad and TMM vs Exudyn 1e-5 rad on the chain (max over the 0.01 s history samples "
              "of the absolute angle difference; measured 5e-11 and 1e-6 rad)")


def tolerance_table() -> list[tuple[str, str, str, str]]:
    """(quantity, measure, measured, tolerance) rows for the docs."""
    rows = []
    for group in (FLIGHT_TOLERANCES, HISTORY_TOLERANCES):
        for q, t in group.items():
            rows.append((q, t.kind, "" if t.kind == "exact" else f"{t.measured:.2g}", t.text()))
    return rows
