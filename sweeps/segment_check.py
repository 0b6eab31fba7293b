"""Every sweep states its discretisation error beside its step error (issue 29): after the run, K
of its points, spread over the design, are flown again at half their segment length l_s / 2, and
the largest difference per output is kept with the sweep (sweep.json's "segment_check") and
printed beside the step check.

The points are picked as the step check picks them (sweeps.recheck.pick: K `ok` runs evenly spaced
in sim_id order). The finer flights also shorten the step, to dt x 2^-1.25 = 0.42 dt, as
`miclic convergence` does (`level_step`: the step shrinks faster than the segment, so the
explicit RK4 stays stable, the energy ledger holds and the step error, which the step check
measures, stays out of the difference). A difference is not the segment error of l_s
itself: for convergence of order p that error is the difference / (1 - 2^-p), twice the
difference at first order, 4/3 of it at second; `miclic convergence` measures the order. The segment counts
(segments_at_burnout, segments_deployed) double by definition and are not compared.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from . import recheck
from .definition import SweepDefinition
from .step_check import reading  # the same notes: the rest phase, the slack whip

DEFAULT_POINTS = 4
SEGMENT_FACTOR = 2  # the check's segment length is l_s / SEGMENT_FACTOR, its step level_step(dt, 1 / SEGMENT_FACTOR)
#: A segment `ratio` times as long flies dt x ratio^STEP_EXPONENT: the ledger's step error on a
#: chain that touches the ground goes as dt^4 l_s^-5 (docs/MODEL_NOTES.md), so 5/4 keeps it level.
STEP_EXPONENT = 1.25
#: Counts of segments: they scale with 1 / l_s by definition and are no output to compare.
SEGMENT_COUNTS = ("segments_at_burnout", "segments_deployed")


def level_step(dt: float, ratio: float) -> float:
    """The step (s) for a segment `ratio` times as long as the one flown at step dt (s)."""
    return dt * ratio ** STEP_EXPONENT


def finer(sc) -> dict[str, float]:
    """The overrides of a point flown again: half the segment length, the step level_step gives."""
    return {"line.segment_length": sc.line.segment_length / SEGMENT_FACTOR,
            "integration.dt": level_step(sc.integration.dt, 1.0 / SEGMENT_FACTOR)}


def segment_check(defn: SweepDefinition, table: pd.DataFrame, k: int = DEFAULT_POINTS, arch: str | None = None,
                  solver=None) -> dict[str, Any]:
    """Fly k of the sweep's points at l_s / 2 (and 0.42 dt, `finer`) and compare with their rows.

    Returns {"points", "sim_ids", "segment_factor", "step_factor", "outputs": {key: {"max_abs",
    "median_abs", "max_rel", "sim_id", "unit", "converged", "note"}}, "statuses"} (JSON-ready)."""
    result = recheck.fly_again(defn, table, k, finer, reading, skip=SEGMENT_COUNTS, arch=arch, solver=solver)
    return {"points": result["points"], "sim_ids": result["sim_ids"], "segment_factor": SEGMENT_FACTOR,
            "step_factor": 1.0 / level_step(1.0, 1.0 / SEGMENT_FACTOR), "outputs": result["outputs"], "statuses": result["statuses"]}


def record(out_dir: str | Path, result: dict[str, Any]) -> Path:
    """Add the check to the sweep's sweep.json (written atomically)."""
    return recheck.record(out_dir, "segment_check", result)


def format_report(result: dict[str, Any], limit: int = 6, step: dict[str, Any] | None = None) -> str:
    """The check in a few lines, each output's step check difference beside it when `step` is given."""
    return recheck.format_report(result, "segment check", f"l_s/{SEGMENT_FACTOR} and dt x {level_step(1.0, 1.0 / SEGMENT_FACTOR):.2f}", limit,
                                 beside=step, beside_name="step check")
