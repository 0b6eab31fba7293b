"""The output schema every solver follows (docs/MODEL.md section 11): names, units, meanings."""

from __future__ import annotations

import numpy as np

#: Summary record, one per simulation: key -> (unit, meaning).
SUMMARY: dict[str, tuple[str, str]] = {
    "status": ("", "'ok' (the end condition of integration.end was met), 't_max', or 'diverged'"),
    "range_m": ("m", "x of the rocket's centre of mass at the impact (base or nose at the ground): its distance along the lane"),
    "impact_z_m": ("m", "z of the rocket's centre of mass at the impact: its sideways offset from the lane's centre line (+ right)"),
    "flight_time_s": ("s", "time of the impact"),
    "landed_time_s": ("s", "end = 'landed': when every point of the explosive section began to lie within "
                      "integration.landed_height of the ground and slower than landed_speed for landed_hold "
                      "(NaN: never; the run ends landed_hold + detonation_delay later)"),
    "rest_time_s": ("s", "end = 'rest': time the run ended at rest (NaN for end = 'impact' or if never); ensemble number only"),
    "rocket_rest_x_m": ("m", "x of the rocket's centre of mass at the end of the run"),
    "peak_tension_N": ("N", "largest |f_1|, the force at the rocket base, sampled every step"),
    "peak_tension_time_s": ("s", "when peak_tension_N happened"),
    "peak_tension_powered_N": ("N", "largest |f_1| while the thrust is positive (the bridle's design load)"),
    "burnout_time_s": ("s", "last time the thrust is positive (NaN if the run ended before it)"),
    "segments_at_burnout": ("1", "segments deployed at burnout (NaN if the run ended before it)"),
    "full_deployment_time_s": ("s", "time the last segment deployed (NaN if never)"),
    "vy_at_full_deployment_mps": ("m/s", "rocket vertical velocity at full deployment"),
    "max_abs_aoa_powered_deg": ("deg", "largest |angle of attack| while the thrust is positive"),
    "peak_tail_acceleration_mps2": ("m/s^2", "largest tail-point acceleration while the line is still coming out"),
    "peak_arrest_force_N": ("N", "largest arresting-rope tension (NaN without arrest or if the line never fully deployed)"),
    "arrest_broken": ("", "whether the arresting rope broke (false without a break load)"),
    "arrest_break_time_s": ("s", "when the rope broke (NaN if it did not)"),
    "segments_deployed": ("1", "segments deployed at the end"),
    "laydown_near_m": ("m", "smallest x over the explosive section's points at the end (NaN unless fully deployed)"),
    "laydown_far_m": ("m", "largest x over the explosive section's points at the end (NaN unless fully deployed)"),
    "laydown_straightness": ("1", "distance between the explosive section's end points / its length (1: straight)"),
    "laydown_offset_min_m": ("m", "smallest z over the explosive section's points at the end: its sideways extent from the lane's centre line (NaN unless fully deployed)"),
    "laydown_offset_max_m": ("m", "largest z over the explosive section's points at the end (NaN unless fully deployed)"),
    "laydown_offset_max_abs_m": ("m", "the larger of |laydown_offset_min_m| and |laydown_offset_max_m|: how far the charge strays from the lane's centre line"),
    "laydown_max_height_m": ("m", "largest y over the explosive section's points at the end"),
    "energy_thrust_J": ("J", "work of the thrust, integral of F u . v_R"),
    "energy_aero_rocket_J": ("J", "work of the rocket's aerodynamics, integral of (D + L) . v_R + M q"),
    "energy_aero_line_J": ("J", "work of the line's aerodynamics"),
    "energy_ground_J": ("J", "work of every ground force (segment points, rocket base and nose)"),
    "energy_pickup_J": ("J", "work of the pull-out force plus the energy each new segment brings in (> 0: created)"),
    "energy_arrest_J": ("J", "work of the arresting rope on the tail"),
    "energy_mass_loss_J": ("J", "energy the burnt propellant carries away, integral of mdot (|v_R|^2/2 + g y_R) + Jdot q^2/2"),
    "energy_mechanical_change_J": ("J", "E_end - E_0 of the rocket and the deployed line"),
    "energy_residual_rel": ("1", "|E_end - E_0 - sum of the terms| / sum of the terms' magnitudes"),
    "energy_drift_rel": ("1", "validation chain: max |E - E0| / (total weight x total length)"),
    "end_time_s": ("s", "time the run ended (impact, rest, t_max or divergence)"),
}
#: The work and flux terms of the energy ledger (MODEL.md section 12), in the order they are summed.
ENERGY_TERMS = ("energy_thrust_J", "energy_aero_rocket_J", "energy_aero_line_J", "energy_ground_J",
                "energy_pickup_J", "energy_arrest_J", "energy_mass_loss_J")
SUMMARY_KEYS = tuple(SUMMARY)


def energy_residual(change, terms):
    """`energy_residual_rel` (MODEL.md section 12): |change - sum of the terms| / sum of their
    magnitudes, NaN where every term is 0. change: J, shape (...); terms: J, shape (..., 7)."""
    terms = np.asarray(terms, dtype=float)
    scale = np.abs(terms).sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(scale > 0, np.abs(np.asarray(change, dtype=float) - terms.sum(axis=-1)) / scale, np.nan)


#: The summary keys that hold numbers (what envelopes and sensitivity studies can use).
NUMERIC_SUMMARY_KEYS = tuple(k for k in SUMMARY_KEYS if k not in ("status", "arrest_broken"))

#: History columns, sampled every `outputs.history_every` steps: column -> unit.
HISTORY: dict[str, str] = {
    "t": "s", "x": "m", "y": "m", "z": "m", "vx": "m/s", "vy": "m/s", "vz": "m/s",
    "theta_deg": "deg", "yaw_deg": "deg", "aoa_deg": "deg", "sideslip_deg": "deg",
    "thrust_N": "N", "mass_kg": "kg", "tension_N": "N", "segments_deployed": "1",
    "tail_x": "m", "tail_y": "m", "tail_z": "m", "tail_ax": "m/s^2", "tail_ay": "m/s^2", "tail_az": "m/s^2",
}
HISTORY_COLUMNS = tuple(HISTORY)
#: The history columns model version 4 added (docs/MODEL.md 11): a version 3 file has them at 0.
HISTORY_V4_COLUMNS = ("z", "vz", "yaw_deg", "sideslip_deg", "tail_z", "tail_az")
#: The summary keys version 4 added (NaN in a version 3 file: its runs were never asked for them).
SUMMARY_V4_KEYS = ("impact_z_m", "laydown_offset_min_m", "laydown_offset_max_m", "laydown_offset_max_abs_m")

#: Extra history columns of the TMM solver for balance-law checks (rocket + deployed line).
BALANCE: dict[str, str] = {"momentum_x": "kg m/s", "momentum_y": "kg m/s", "momentum_z": "kg m/s", "energy_J": "J"}


def as_version_4(history):
    """A history table (DataFrame) of a version 3 run as a version 4 one: the columns version 4
    added (z, vz, yaw_deg, sideslip_deg, tail_z, tail_az, momentum_z) filled with 0, since a
    version 3 flight lies in the vertical plane (docs/MODEL.md 11), in the version 4 order."""
    out = history.copy()
    for col in (*HISTORY_V4_COLUMNS, "momentum_z"):
        if col not in out.columns:
            out[col] = 0.0
    known = set(HISTORY) | set(BALANCE)
    labels = [c for c in out.columns if c not in known and not c.startswith("phi_")]  # e.g. miclic run's `run`
    ordered = [c for c in HISTORY if c in out.columns] + [c for c in BALANCE if c in out.columns]
    return out[labels + ordered + [c for c in out.columns if c.startswith("phi_")]]


def read_history(path):
    """A history.csv written by `miclic run` (any model version) as a version 4 table."""
    import pandas as pd

    return as_version_4(pd.read_csv(path))


def phi_column(k: int) -> str:
    """History column of the absolute angle of segment k (1-based), rad."""
    return f"phi_{k}"


def history_units(phi_segments) -> dict[str, str]:
    units = dict(HISTORY) | BALANCE
    units.update({phi_column(k): "rad" for k in phi_segments})
    return units
