"""The output schema every solver follows (docs/MODEL.md section 11): names, units, meanings."""

from __future__ import annotations

#: Summary record, one per simulation: key -> (unit, meaning).
SUMMARY: dict[str, tuple[str, str]] = {
    "status": ("", "'ok' (rocket reached the ground), 't_max', or 'diverged'"),
    "range_m": ("m", "x of the rocket's centre of mass at ground impact"),
    "flight_time_s": ("s", "time of ground impact"),
    "peak_tension_N": ("N", "largest |f_1|, the force at the rocket base, sampled every step"),
    "peak_tension_time_s": ("s", "when peak_tension_N happened"),
    "burnout_time_s": ("s", "last time the thrust is positive"),
    "segments_at_burnout": ("1", "segments deployed at burnout"),
    "full_deployment_time_s": ("s", "time the last segment deployed (NaN if never)"),
    "vy_at_full_deployment_mps": ("m/s", "rocket vertical velocity at full deployment"),
    "max_abs_aoa_powered_deg": ("deg", "largest |angle of attack| while the thrust is positive"),
    "peak_tail_acceleration_mps2": ("m/s^2", "largest tail-point acceleration while the line is still coming out"),
    "peak_arrest_force_N": ("N", "largest arresting-link force (NaN without arrest)"),
    "segments_deployed": ("1", "segments deployed at the end"),
    "energy_drift_rel": ("1", "validation chain: max |E - E0| / (total weight x total length)"),
    "end_time_s": ("s", "time the run ended (impact, t_max or divergence)"),
}
SUMMARY_KEYS = tuple(SUMMARY)

#: History columns, sampled every `outputs.history_every` steps: column -> unit.
HISTORY: dict[str, str] = {
    "t": "s", "x": "m", "y": "m", "vx": "m/s", "vy": "m/s", "theta_deg": "deg", "aoa_deg": "deg",
    "thrust_N": "N", "mass_kg": "kg", "tension_N": "N", "segments_deployed": "1",
    "tail_x": "m", "tail_y": "m", "tail_ax": "m/s^2", "tail_ay": "m/s^2",
}
HISTORY_COLUMNS = tuple(HISTORY)

#: Extra history columns of the TMM solver for balance-law checks (rocket + deployed line).
BALANCE: dict[str, str] = {"momentum_x": "kg m/s", "momentum_y": "kg m/s", "energy_J": "J"}


def phi_column(k: int) -> str:
    """History column of the absolute angle of segment k (1-based), rad."""
    return f"phi_{k}"


def history_units(phi_segments) -> dict[str, str]:
    units = dict(HISTORY) | BALANCE
    units.update({phi_column(k): "rad" for k in phi_segments})
    return units
