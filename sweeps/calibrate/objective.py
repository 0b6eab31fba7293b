"""The objective: fly parameter points in every variant in ONE batch, read the targets, score them.

    ev = objective.evaluate(defn, values)     # values: (points, parameters) array in SI units
    ev.objective                               # (points,) sum of squared scaled residuals

A target's residual is (fitted - observed) / scale. A number the flight does not give (the line
never fully deploys before t_max, the run diverged, an invalid parameter combination) gets the
residual `defn.missing_residual` (10 by default, as the reproduction's distance counts it), so a
missing number costs as much as one 10 scales off, and the objective stays finite. The normalised
distance is sqrt(objective / number of targets): the reproduction's distance (root mean square of
the scaled residuals) when the targets and scales are the paper's.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from miclic import ScenarioError
from miclic.loader import apply_overrides

from ..reproduce import metrics as M
from .definition import CalibrationDefinition, Target

log = logging.getLogger(__name__)


@dataclass
class Evaluation:
    """values: (points, targets) fitted numbers (NaN = missing); residuals: scaled, missing ones set
    to the missing residual; objective: (points,); flights; kernel_s and wall_s (build + kernel + read)."""

    values: np.ndarray
    residuals: np.ndarray
    objective: np.ndarray
    flights: int
    kernel_s: float
    wall_s: float


def quantity(target: Target, summary: dict, history: pd.DataFrame | None) -> float:
    """The target's number from one flight (NaN if the flight does not give it)."""
    q = target.quantity
    if q == "tension_before_N":
        return M.tension_jump(history, target.at)[0]
    if q == "tension_after_N":
        return M.tension_jump(history, target.at)[1]
    if q == "tension_peak_after_N":
        return M.tension_jump(history, target.at)[2]
    if q == "mean_powered_tension_N":
        return M.mean_powered_tension(history)
    if q == "coast_tension_N":
        return M.coast_tension(history, _float(summary.get("full_deployment_time_s")))
    if q == "early_aoa_deg":
        return M.early_aoa(history, target.window or M.EARLY_AOA_WINDOW_S)
    return _float(summary.get(q))


def _float(x) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return math.nan
    return v if math.isfinite(v) else math.nan


def scenarios_for(defn: CalibrationDefinition, values: np.ndarray, variant_scenarios=None):
    """[(point, variant, Scenario)] for every valid point x variant; invalid points are left out."""
    variant_scenarios = variant_scenarios or defn.variant_scenarios()
    keys = [p.key for p in defn.parameters]
    out = []
    for i, row in enumerate(np.atleast_2d(values)):
        over = {k: float(v) for k, v in zip(keys, row)}
        try:
            built = [(i, name, apply_overrides(sc, over, defn.base_dir)) for name, sc in variant_scenarios.items()]
        except ScenarioError as exc:
            log.warning("point %d left out (its numbers count as missing): %s", i, exc)
            continue
        out.extend(built)
    return out


def evaluate(defn: CalibrationDefinition, values: np.ndarray, variant_scenarios=None) -> Evaluation:
    """Fly every point (row of `values`, SI units) in every variant, in one simulate_batch call."""
    import tmm_taichi

    t0 = time.perf_counter()
    values = np.atleast_2d(np.asarray(values, dtype=float))
    runs = scenarios_for(defn, values, variant_scenarios)
    hist_variants = {t.variant for t in defn.targets if t.needs_history}
    fitted = np.full((len(values), len(defn.targets)), np.nan)
    kernel_s = 0.0
    if runs:
        hist = [j for j, (_, v, _) in enumerate(runs) if v in hist_variants]
        res = tmm_taichi.simulate_batch([sc for _, _, sc in runs], history=hist, arch=defn.arch)
        kernel_s = res.wall_s
        rows = res.summary.to_dict(orient="records")
        by_point: dict[int, dict[str, int]] = {}
        for j, (i, v, _) in enumerate(runs):
            by_point.setdefault(i, {})[v] = j
        for i, flights in by_point.items():
            for k, t in enumerate(defn.targets):
                j = flights[t.variant]
                fitted[i, k] = quantity(t, rows[j], res.histories.get(j))
    residuals, objective = score(defn, fitted)
    return Evaluation(fitted, residuals, objective, len(runs), kernel_s, time.perf_counter() - t0)


def score(defn: CalibrationDefinition, fitted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(scaled residuals with missing ones = missing_residual, objective = their sum of squares)."""
    observed = np.array([t.observed for t in defn.targets])
    scale = np.array([t.scale for t in defn.targets])
    r = (fitted - observed) / scale
    r = np.where(np.isnan(r), defn.missing_residual, r)
    return r, np.sum(r * r, axis=-1)


def distance(defn: CalibrationDefinition, objective) -> np.ndarray | float:
    """Normalised distance: root mean square scaled residual, sqrt(objective / number of targets)."""
    return np.sqrt(np.asarray(objective) / len(defn.targets))
