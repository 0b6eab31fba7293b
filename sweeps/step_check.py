"""Every sweep measures its own step error: after the run, K of its points, spread over the design,
are flown again at a quarter of the step, and the largest difference per output is kept with the
sweep (sweep.json's "step_check") and printed.

The points are K of the sweep's `ok` runs evenly spaced in sim_id order (a grid's rows run through
every axis; a Latin hypercube's or Sobol design's rows are spread over the design already).
Differences are absolute and relative (to the larger magnitude of the two); outputs of the rest
phase (`end = "rest"`) are not converged pointwise and are labelled so (docs/MODEL.md section 5).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from .definition import SweepDefinition
from .recheck import HEADLINE, REST_PHASE, fly_again, pick
from . import recheck

__all__ = ["DEFAULT_POINTS", "HEADLINE", "REST_PHASE", "SLACK_WHIP", "STEP_FACTOR", "format_report", "pick", "reading",
           "record", "step_check"]

DEFAULT_POINTS = 8
STEP_FACTOR = 4  # the check's step is dt / STEP_FACTOR
#: Outputs the line's slack whip moves: the explosive section's rear end, still in the air at the
#: impact, sets the first three, and its landing the ground's work and with it the mechanical
#: energy's change. They converge in dt slowly, and on steep launches not at all down to
#: 1.25e-4 s (docs/MODEL_NOTES.md, "The near end of the lay-down"), so their differences are
#: noted as such.
SLACK_WHIP = ("laydown_near_m", "laydown_straightness", "laydown_max_height_m", "energy_ground_J",
              "energy_mechanical_change_J")


def step_check(defn: SweepDefinition, table: pd.DataFrame, k: int = DEFAULT_POINTS, arch: str | None = None,
               solver=None) -> dict[str, Any]:
    """Fly k of the sweep's points at a quarter of their step and compare with their rows.

    Returns {"points", "sim_ids", "step_factor", "outputs": {key: {"max_abs", "median_abs", "max_rel", "sim_id",
    "unit", "converged", "note"}}, "statuses"} (JSON-ready; `note`: how to read that difference,
    see `reading`)."""
    result = fly_again(defn, table, k, lambda sc: {"integration.dt": sc.integration.dt / STEP_FACTOR}, reading,
                       arch=arch, solver=solver)
    return {"points": result["points"], "sim_ids": result["sim_ids"], "step_factor": STEP_FACTOR,
            "outputs": result["outputs"], "statuses": result["statuses"]}


def reading(key: str, rest: bool) -> str:
    """How to read an output's difference between the two steps: '' for a step error like any
    other, else what makes it no such error (the rest phase's ensemble numbers, the slack whip)."""
    if rest and key in REST_PHASE:
        return "rest phase: not converged pointwise, an ensemble number"
    if key in SLACK_WHIP:
        return "moved by the line's slack whip at the impact: slow to converge in dt, docs/MODEL_NOTES.md"
    return ""


def record(out_dir: str | Path, result: dict[str, Any]) -> Path:
    """Add the check to the sweep's sweep.json (written atomically)."""
    return recheck.record(out_dir, "step_check", result)


def format_report(result: dict[str, Any], limit: int = 6) -> str:
    """The check in a few lines: the headline outputs' largest differences, then the worst others."""
    return recheck.format_report(result, "step check", f"dt/{result.get('step_factor', STEP_FACTOR)}", limit)
