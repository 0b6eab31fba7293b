"""What a sweep's checks of its own error share (sweeps.step_check: the step; sweeps.segment_check:
the segment length): K of its `ok` points flown again with a finer discretisation, the largest
difference per output against the sweep's own rows, recorded in sweep.json under the check's
name and printed in a few lines.

Differences are absolute and relative (to the larger magnitude of the two); outputs of the rest
phase (`end = "rest"`) are not converged pointwise and are labelled so (docs/MODEL.md section 5).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pandas as pd

from miclic.loader import apply_overrides
from miclic.outputs import NUMERIC_SUMMARY_KEYS, SUMMARY
from miclic.scenario import Scenario

from . import storage
from .definition import SweepDefinition

#: Outputs of the rest phase: ensemble numbers, not converged in dt (MODEL.md 5).
REST_PHASE = ("rest_time_s", "rocket_rest_x_m")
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


def fly_again(defn: SweepDefinition, table: pd.DataFrame, k: int, finer: Callable[[Scenario], dict],
              note: Callable[[str, bool], str], skip: tuple[str, ...] = (), arch: str | None = None,
              solver=None) -> dict[str, Any]:
    """Fly k of the sweep's points again with the overrides `finer(scenario)` and compare with
    their rows: {"points", "sim_ids", "outputs": {key: {"max_abs", "median_abs", "max_rel", "sim_id",
    "unit", "converged", "note"}}, "statuses"} (JSON-ready; the differences are absolute, in the unit; `note(key, rest)`: how to read that
    difference; `skip`: outputs not compared)."""
    from .design import build_scenarios, points
    from .runner import tmm_solver

    ids = pick(table, k)
    if not ids:
        return {"points": 0, "sim_ids": [], "outputs": {}, "statuses": {}}
    again = [apply_overrides(sc, finer(sc)) for sc in build_scenarios(defn, points(defn).loc[ids])]
    summary = (solver or tmm_solver)(again, arch or defn.arch).reset_index(drop=True)
    rows = table.set_index("sim_id").loc[ids].reset_index()
    rest = any(sc.integration.end == "rest" for sc in again)
    outputs = {}
    for key in NUMERIC_SUMMARY_KEYS:
        if key not in rows.columns or key in skip:
            continue
        a = pd.to_numeric(rows[key], errors="coerce").to_numpy(float)
        b = pd.to_numeric(summary[key], errors="coerce").to_numpy(float)
        both = np.isfinite(a) & np.isfinite(b)
        if not both.any():
            continue
        diff = np.abs(a - b)
        scale = np.maximum(np.abs(a), np.abs(b))
        rel = np.where(scale > 0, diff / np.where(scale > 0, scale, 1.0), 0.0)
        j = int(np.argmax(np.where(both, diff, -1.0)))
        outputs[key] = {"max_abs": float(np.max(diff[both])), "median_abs": float(np.median(diff[both])),
                        "max_rel": float(np.max(rel[both])),
                        "sim_id": ids[j], "unit": SUMMARY[key][0],
                        "converged": not (rest and key in REST_PHASE), "note": note(key, rest)}
    statuses = {str(s): int(n) for s, n in summary["status"].value_counts().items()}
    return {"points": len(ids), "sim_ids": ids, "outputs": outputs, "statuses": statuses}


def record(out_dir: str | Path, name: str, result: dict[str, Any]) -> Path:
    """Add a check to the sweep's sweep.json under `name` (written atomically)."""
    path = Path(out_dir) / storage.MANIFEST
    payload = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    payload[name] = result
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(payload, indent=2, default=str), encoding="utf-8")
    os.replace(tmp, path)
    return path


def format_report(result: dict[str, Any], name: str, how: str, limit: int = 6,
                  beside: dict[str, Any] | None = None, beside_name: str = "") -> str:
    """A check in a few lines: the headline outputs' largest differences, then the worst others;
    `beside`: another check's result whose difference per output is shown on the same line."""
    if not result["points"]:
        return f"{name}: no 'ok' run to check"
    outs = result["outputs"]
    lines = [f"{name}: {result['points']} points flown again at {how} "
             f"(sim_ids {', '.join(map(str, result['sim_ids']))}); largest differences:"]
    shown = [k for k in HEADLINE if k in outs]
    others = sorted((k for k in outs if k not in shown), key=lambda k: -outs[k]["max_rel"])[:limit]
    other = (beside or {}).get("outputs", {})
    for key in shown + others:
        o = outs[key]
        unit = f" {o['unit']}" if o["unit"] not in ("", "1") else ""
        note = f"  ({o['note']})" if o.get("note") else ""
        side = f"; {beside_name} {other[key]['max_abs']:.3g}{unit}" if key in other else ""
        lines.append(f"  {key}: {o['max_abs']:.3g}{unit} ({o['max_rel']:.2g} relative, sim {o['sim_id']}, "
                     f"median {o['median_abs']:.3g}{unit}){side}{note}")
    if set(result["statuses"]) != {"ok"}:
        lines.append(f"  statuses of the runs flown again: {result['statuses']}")
    return "\n".join(lines)
