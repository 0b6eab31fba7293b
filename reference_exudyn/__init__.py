"""reference_exudyn: the whole MICLIC model (docs/MODEL.md) in Exudyn, redundant coordinates.

One planar rigid body per segment and one for the rocket, 2D revolute joints (Lagrange
multipliers), generalized-alpha (implicit, index 3). `simulate(scenario)` takes a
`miclic.Scenario` of kind "miclic" or "pinned_chain" and returns an `ExudynResult` with the
summary (miclic.SUMMARY_KEYS) and history (miclic.HISTORY_COLUMNS + phi_k). Choices are
documented in docs/REFERENCES.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

import miclic

from .settings import ExudynSettings


@dataclass
class ExudynResult:
    """summary: dict (miclic.SUMMARY_KEYS); history: DataFrame; wall_time_s: s; n_steps: accepted steps
    (a step split by a deployment event counts twice); dt: step, s; stats: solver counters;
    build_time_s: the part of wall_time_s spent building and assembling the initial system, s."""

    summary: dict
    history: pd.DataFrame
    wall_time_s: float
    n_steps: int
    dt: float
    stats: dict
    build_time_s: float = 0.0


def simulate(scenario: miclic.Scenario, history: bool = True, settings: ExudynSettings | None = None,
             dt: float | None = None) -> ExudynResult:
    """Simulate one scenario in Exudyn. dt (s) overrides the settings' step."""
    from .driver import simulate_scenario

    settings = settings or ExudynSettings()
    if dt is not None:
        settings = ExudynSettings(**{**settings.__dict__, "dt": dt})
    summary, hist, wall, steps, drv = simulate_scenario(scenario, settings, history)
    return ExudynResult(summary, hist, wall, steps, drv.dt, {**drv.stats, "solves": drv.n_solves}, drv.build_time_s)


def exudyn_version() -> str:
    """The installed Exudyn version (for reports; Exudyn is imported only in this package)."""
    import exudyn

    return exudyn.__version__


__all__ = ["ExudynResult", "ExudynSettings", "exudyn_version", "simulate"]
