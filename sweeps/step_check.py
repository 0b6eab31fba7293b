"""Every sweep measures its own step error: after the run, K of its points, spread over the design,
are flown again at a quarter of the step, and the largest difference per output is kept with the
sweep (sweep.json's "step_check") and printed.

The points are K of the sweep's `ok` runs evenly spaced in sim_id order (a grid's rows run through
every axis; a Latin hypercube's or Sobol design's rows are spread over the design already).
Differences are absolute and relative (to the larger magnitude of the two); outputs of the rest
phase (`end = "rest"`) are not converged pointwise and are labelled so (docs/MODEL.md section 5).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from miclic.loader import apply_overrides
from miclic.outputs import NUMERIC_SUMMARY_KEYS, SUMMARY

from . import storage
from .definition import SweepDefinition

DEFAULT_POINTS = 8
STEP_FACTOR = 4  # the check's step is dt / STEP_FACTOR
#: Outputs of the rest phase: ensemble numbers, not converged in dt (MODEL.md 5).
REST_PHASE = ("rest_time_s", "rocket_rest_x_m")
#: Outputs the line's slack whip moves: the explosive section's rear end, still in the air at the
#: impact, sets the first three, and its landing the ground's work and with it the mechanical
#: energy's change. They converge in dt slowly, and on steep launches not at all down to
#: 1.25e-4 s (docs/MODEL_NOTES.md, "The near end of the lay-down"), so their differences are
#: noted as such.
SLACK_WHIP = ("laydown_near_m", "laydown_straightness", "laydown_max_height_m", "energy_ground_J",
              "energy_mechanical_change_J")
#: The outputs printed first: what a designer reads off a sweep.
HEADLINE = ("range_m", "impact_z_m", "laydown_far_m", "laydown_near_m", "laydown_offset_max_abs_m",
            "peak_tension_powered_N", "peak_arrest_force_N", "full_deployment_time_s", "energy_residual_rel")


def pick(table: pd.DataFrame, k: int) -> list[int]:
    """sim_ids of k `ok` runs evenly spaced in sim_id order (fewer if the sweep has fewer)."""
    ok = table.loc[table["status"] == "ok", "sim_id"].sort_values().to_numpy()
    if k <= 0 or len(ok) == 0:
        return []
    if len(ok) <= k:
        return [int(s) for s in ok]
    return [int(ok[i]) for i in np.unique(np.round(np.linspace(0, len(ok) - 1, k)).astype(int))]


def step_check(defn: SweepDefinition, table: pd.DataFrame, k: int = DEFAULT_POINTS, arch: str | None = None,
               solver=None) -> dict[str, Any]:
    """Fly k of the sweep's points at a quarter of their step and compare with their rows.

    Returns {"points", "sim_ids", "step_factor", "outputs": {key: {"max_abs", "max_rel", "sim_id",
    "unit", "converged", "note"}}, "statuses"} (JSON-ready; `note`: how to read that difference,
    see `reading`)."""
    from .design import build_scenarios, points
    from .runner import tmm_solver

    ids = pick(table, k)
    if not ids:
        return {"points": 0, "sim_ids": [], "step_factor": STEP_FACTOR, "outputs": {}, "statuses": {}}
    rows = points(defn).loc[ids]
    fine = [apply_overrides(sc, {"integration.dt": sc.integration.dt / STEP_FACTOR})
            for sc in build_scenarios(defn, rows)]
    summary = (solver or tmm_solver)(fine, arch or defn.arch).reset_index(drop=True)
    coarse = table.set_index("sim_id").loc[ids].reset_index()
    rest = any(sc.integration.end == "rest" for sc in fine)
    outputs = {}
    for key in NUMERIC_SUMMARY_KEYS:
        if key not in coarse.columns:
            continue
        a = pd.to_numeric(coarse[key], errors="coerce").to_numpy(float)
        b = pd.to_numeric(summary[key], errors="coerce").to_numpy(float)
        both = np.isfinite(a) & np.isfinite(b)
        if not both.any():
            continue
        diff = np.abs(a - b)
        scale = np.maximum(np.abs(a), np.abs(b))
        rel = np.where(scale > 0, diff / np.where(scale > 0, scale, 1.0), 0.0)
        j = int(np.argmax(np.where(both, diff, -1.0)))
        outputs[key] = {"max_abs": float(np.max(diff[both])), "max_rel": float(np.max(rel[both])),
                        "sim_id": ids[j], "unit": SUMMARY[key][0],
                        "converged": not (rest and key in REST_PHASE), "note": reading(key, rest)}
    statuses = {str(s): int(n) for s, n in summary["status"].value_counts().items()}
    return {"points": len(ids), "sim_ids": ids, "step_factor": STEP_FACTOR, "outputs": outputs, "statuses": statuses}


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
    path = Path(out_dir) / storage.MANIFEST
    payload = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    payload["step_check"] = result
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(payload, indent=2, default=str), encoding="utf-8")
    os.replace(tmp, path)
    return path


def format_report(result: dict[str, Any], limit: int = 6) -> str:
    """The check in a few lines: the headline outputs' largest differences, then the worst others."""
    if not result["points"]:
        return "step check: no 'ok' run to check"
    outs = result["outputs"]
    lines = [f"step check: {result['points']} points flown again at dt/{result['step_factor']} "
             f"(sim_ids {', '.join(map(str, result['sim_ids']))}); largest differences:"]
    shown = [k for k in HEADLINE if k in outs]
    others = sorted((k for k in outs if k not in shown), key=lambda k: -outs[k]["max_rel"])[:limit]
    for key in shown + others:
        o = outs[key]
        unit = f" {o['unit']}" if o["unit"] not in ("", "1") else ""
        note = f"  ({o['note']})" if o.get("note") else ""
        lines.append(f"  {key}: {o['max_abs']:.3g}{unit} ({o['max_rel']:.2g} relative, sim {o['sim_id']}){note}")
    if set(result["statuses"]) != {"ok"}:
        lines.append(f"  statuses at the finer step: {result['statuses']}")
    return "\n".join(lines)
