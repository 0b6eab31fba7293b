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


def _t(kind, measured=0.0, margin=3.0, unit=""):
    return Tolerance(kind, measured, margin, unit)


# Measured on paper_2019 cases 1-4 and baseline case 1 (model version 3, runs to the impact),
# TMM at dt = 1e-3 s against Exudyn at 5e-4 s, on 2026-12-16 (the largest of the three is
# `measured`; docs/CROSSCHECK.md has each case's). Exudyn at 5e-4 s against 2.5e-4 s (baseline case 1)
# moves every quantity by less than these, except the ground's ledger term (2.2e-4 of the motor's
# work against 6.0e-4 measured here): the reference is converged in its step at this level.
FLIGHT_TOLERANCES: dict[str, Tolerance] = {
    "range_m": _t("rel", 1.2e-5),
    "flight_time_s": _t("rel", 9.8e-6),
    "rocket_rest_x_m": _t("rel", 1.2e-5),
    "peak_tension_N": _t("rel", 2.9e-4),
    # case 1's peak is a plateau before burnout: its time moves by 0.025 s in Exudyn alone
    "peak_tension_time_s": _t("abs", 0.026, unit="s"),
    "peak_tension_powered_N": _t("rel", 2.9e-4),
    "segments_at_burnout": _t("exact", unit="1"),
    "full_deployment_time_s": _t("rel", 1.3e-5),
    "vy_at_full_deployment_mps": _t("abs", 1.5e-3, unit="m/s"),
    "max_abs_aoa_powered_deg": _t("abs", 2.8e-3, unit="deg"),
    # at the launch state in four cases (identical), later in case 3
    "peak_tail_acceleration_mps2": _t("rel", 6.1e-7),
    "peak_arrest_force_N": _t("rel", 4.9e-5),
    "arrest_broken": _t("exact", unit="1"),
    # no measured case breaks its rope: one step of each solver (the break is tested in each solver)
    "arrest_break_time_s": _t("abs", 1e-3, margin=1.5, unit="s"),
    "segments_deployed": _t("exact", unit="1"),
    # the section's rear end: not converged in dt in paper case 4 (TMM alone moves 0.33 m between
    # dt = 1e-3 s and 2.5e-4 s, docs/MODEL_NOTES.md), so its tolerance is wide
    "laydown_near_m": _t("abs", 0.16, unit="m"),
    "laydown_far_m": _t("abs", 3.0e-3, unit="m"),
    "laydown_straightness": _t("abs", 1.5e-3, unit="1"),
    "laydown_max_height_m": _t("abs", 0.13, unit="m"),
    "energy_thrust_J": _t("of_thrust", 1.1e-4),
    "energy_aero_rocket_J": _t("of_thrust", 5.4e-6),
    "energy_aero_line_J": _t("of_thrust", 1.5e-4),
    "energy_ground_J": _t("of_thrust", 6.0e-4, margin=1.6),  # 1.6: within the mark, 1e-3 of the motor's work
    "energy_pickup_J": _t("of_thrust", 1.8e-6),
    "energy_arrest_J": _t("of_thrust", 5.4e-5),
    "energy_mass_loss_J": _t("of_thrust", 3.3e-6),
    "energy_mechanical_change_J": _t("of_thrust", 5.4e-4, margin=1.8),
}

#: History columns: max over the common samples (events dropped: compare.max_history_difference).
HISTORY_TOLERANCES: dict[str, Tolerance] = {
    "tension_N": _t("of_peak", 6.6e-3),
    "x": _t("abs", 1.9e-3, unit="m"),
    "y": _t("abs", 1.8e-3, unit="m"),
    # the tail only while the line pays out: once the rope has caught it, the rope's end whips
    # and is dragged back near the box, and its path is not converged in the step (TMM alone,
    # dt = 1e-3 s against 2.5e-4 s: 1.6 m in x, 2.0 m in y on paper_2019 case 1, 0.17 m on
    # baseline), so it is not compared point by point (docs/CROSSCHECK.md)
    "tail_x deploying": _t("abs", 1.8e-3, unit="m"),
    "tail_y deploying": _t("abs", 6.3e-4, unit="m"),
}

#: Each solver's own ledger residual (not a difference between them): an upper bound.
RESIDUAL_BOUNDS = {"tmm": 2e-5, "exudyn": 3e-5}  # measured: TMM 1.0-1.7e-5 (docs/MODEL_NOTES.md), Exudyn 5.9-6.4e-6 at 5e-4 s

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
