"""The design envelope, computed from a stored results table alone (no simulation here).

For each thrust profile (`by`), over elevation (`x`) x explosive linear mass (`y`):
- `constraints`: per run, which of the envelope's constraints hold (sweeps.definition.EnvelopeSpec),
- `feasible`: all of them,
- `quantity_grid`: a quantity as a y-by-x table (NaN where the run did not end with status 'ok'),
- `best_designs`: per (profile, linear mass), the feasible elevation that optimises the objective,
  with `limited_by` (the binding constraint) and `at_bound` (an optimum on the edge of a swept
  axis, which is not an interior optimum: the axis should be extended),
- `profile_summary`: per profile, the best feasible design over all linear masses,
- `markdown_table`: any of these as a pipe table a report can paste.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from miclic import ScenarioError

from .definition import EnvelopeSpec
from .lane import OFFSET

POWERED = "peak_tension_powered_N"
ARREST = "peak_arrest_force_N"
AOA = "max_abs_aoa_powered_deg"
STRAIGHT = "laydown_straightness"
DEPLOYED = "full_deployment_time_s"
BROKEN = "arrest_broken"

#: Constraint name -> what it means (the order is the order limited_by lists them in).
CONSTRAINTS = {
    "landed": "the run ended normally (status 'ok')",
    "deployed": "the line fully deployed",
    "rope_intact": "the arresting rope did not break",
    "powered_tension": "peak tension while powered <= max_peak_tension_powered_N",
    "arrest_force": "peak arrest force <= max_peak_arrest_force_N",
    "aoa": "max |angle of attack| while powered <= max_abs_aoa_deg",
    "straightness": "lay-down straightness >= min_laydown_straightness",
    "lane": "the charge's largest sideways offset <= max_laydown_offset_abs_m (where a lane limit is set)",
}
#: The constraints that limit a measure: name -> (column, EnvelopeSpec limit field, +1 for an
#: upper limit, -1 for a lower one); the others (landed, deployed, rope_intact) are yes or no.
MEASURED = {
    "powered_tension": (POWERED, "max_peak_tension_powered_N", +1),
    "arrest_force": (ARREST, "max_peak_arrest_force_N", +1),
    "aoa": (AOA, "max_abs_aoa_deg", +1),
    "straightness": (STRAIGHT, "min_laydown_straightness", -1),
    "lane": (OFFSET, "max_laydown_offset_abs_m", +1),
}
#: Short axis names for the notes ("at the lower bound of elevation").
AXIS_NAMES = {"launch.elevation_deg": "elevation", "line.sections[0].linear_mass": "explosive linear mass",
              "environment.crosswind": "cross-wind", "launch.azimuth_deg": "azimuth"}


def check_columns(df: pd.DataFrame, spec: EnvelopeSpec) -> None:
    needed = [spec.x, spec.y, spec.by, "status", spec.objective, POWERED, ARREST, AOA, STRAIGHT, DEPLOYED, BROKEN,
              *spec.quantities, *([OFFSET] if math.isfinite(spec.max_laydown_offset_abs_m) else [])]
    missing = [c for c in dict.fromkeys(needed) if c not in df.columns]
    if missing:
        have = ", ".join(c for c in df.columns if c not in ("sim_id", "error"))
        raise ScenarioError(f"envelope columns {missing} are invalid: not in the results table (it has {have}); "
                            "set [envelope] x, y, by to axis keys of the sweep (a table of model version 2 "
                            "lacks the version-3 outputs: re-run the sweep)")


def constraints(df: pd.DataFrame, spec: EnvelopeSpec) -> pd.DataFrame:
    """One boolean column per constraint (CONSTRAINTS), True where it holds. A NaN output fails
    its limit (unknown is not safe), except the arrest force, which is NaN when there is no rope."""
    out = pd.DataFrame(index=df.index)
    out["landed"] = df["status"] == "ok"
    out["deployed"] = df[DEPLOYED].notna() if spec.require_full_deployment else True
    broken = df[BROKEN].astype("boolean").fillna(False).astype(bool)
    out["rope_intact"] = ~broken if spec.require_rope_intact else True
    out["powered_tension"] = df[POWERED] <= spec.max_peak_tension_powered_N
    out["arrest_force"] = ~(df[ARREST] > spec.max_peak_arrest_force_N)
    out["aoa"] = df[AOA].abs() <= spec.max_abs_aoa_deg
    out["straightness"] = (df[STRAIGHT] >= spec.min_laydown_straightness) if spec.min_laydown_straightness > 0 else True
    lane = spec.max_laydown_offset_abs_m
    out["lane"] = (df[OFFSET] <= lane) if math.isfinite(lane) else True
    return out[list(CONSTRAINTS)].astype(bool)


def feasible(df: pd.DataFrame, spec: EnvelopeSpec) -> pd.Series:
    """Runs for which every constraint holds."""
    return constraints(df, spec).all(axis=1)


def profiles(df: pd.DataFrame, spec: EnvelopeSpec) -> list:
    """Values of the `by` column in their first-appearance order (the sweep file's order)."""
    return list(dict.fromkeys(df[spec.by]))


def quantity_grid(df: pd.DataFrame, quantity: str, spec: EnvelopeSpec, profile) -> pd.DataFrame:
    """quantity over y (rows, ascending) x x (columns, ascending) for one profile; NaN unless 'ok'."""
    sub = df[df[spec.by] == profile]
    values = pd.to_numeric(sub[quantity], errors="coerce").where(sub["status"] == "ok")
    grid = pd.DataFrame({spec.y: sub[spec.y], spec.x: sub[spec.x], quantity: values}).pivot_table(
        index=spec.y, columns=spec.x, values=quantity, aggfunc="mean", dropna=False)
    return grid.sort_index().sort_index(axis=1)


def _best_index(values: pd.Series, sense: str):
    """Index label of the best value that is not NaN (max or min), None if there is none."""
    v = pd.to_numeric(values, errors="coerce").to_numpy(float)
    p = _best_position(v, ~np.isnan(v), sense)
    return None if p is None else values.index[p]


def _better(a: float, b: float, sense: str) -> bool:
    """a better than b by more than rounding (b NaN: any finite a is better)."""
    if not math.isfinite(a):
        return False
    if not math.isfinite(b):
        return True
    tol = 1e-9 * max(abs(a), abs(b), 1.0)
    return a > b + tol if sense == "max" else a < b - tol


def binding(group: pd.DataFrame, sat: pd.DataFrame, spec: EnvelopeSpec) -> str:
    """The constraint(s) that bind in this group: those whose relaxation alone gives a better
    objective than the feasible optimum ('+'-joined). If none binds alone but the unconstrained
    optimum is infeasible, the ones it violates, joined. '' when the unconstrained optimum is
    feasible; 'no_finite_objective' when no run has one."""
    obj = pd.to_numeric(group[spec.objective], errors="coerce").to_numpy(float)
    has = ~np.isnan(obj)
    if not has.any():
        return "no_finite_objective"
    holds = sat[list(CONSTRAINTS)].to_numpy(bool)  # numpy, not pandas: called per group, 0.4 s of the envelope
    ok = holds.all(axis=1)
    i_best = _best_position(obj, has & ok, spec.sense)
    best = obj[i_best] if i_best is not None else math.nan
    i_free = _best_position(obj, has, spec.sense)
    if ok[i_free] or not _better(float(obj[i_free]), best, spec.sense):
        return ""
    names = []
    for j, c in enumerate(CONSTRAINTS):
        relaxed = np.delete(holds, j, axis=1).all(axis=1)
        i = _best_position(obj, has & relaxed, spec.sense)
        if i is not None and _better(float(obj[i]), best, spec.sense):
            names.append(c)
    if not names:
        names = [c for j, c in enumerate(CONSTRAINTS) if not holds[i_free, j]]
    return "+".join(names)


def _best_position(values: np.ndarray, where: np.ndarray, sense: str) -> int | None:
    """Position of the best of values[where] (max or min; the first of equals, as pandas' idxmax),
    None if `where` selects nothing."""
    candidates = np.flatnonzero(where)
    if candidates.size == 0:
        return None
    v = values[candidates]
    return int(candidates[np.argmax(v) if sense == "max" else np.argmin(v)])


def axis_bound(value, values) -> str:
    """'lower' or 'upper' when `value` is the smallest or largest of the swept `values`, else ''."""
    vs = sorted(set(float(v) for v in values))
    if len(vs) < 2 or value is None or not math.isfinite(float(value)):
        return ""
    return "lower" if float(value) == vs[0] else "upper" if float(value) == vs[-1] else ""


def bound_note(bounds: dict[str, str]) -> str:
    """'at the lower bound of elevation: extend the axis' for each axis the optimum sits on the edge of."""
    parts = [f"at the {b} bound of {AXIS_NAMES.get(k, k)}" for k, b in bounds.items() if b]
    return "; ".join(parts) + (": extend the axis" if len(parts) == 1 else ": extend the axes") if parts else ""


def best_designs(df: pd.DataFrame, spec: EnvelopeSpec) -> pd.DataFrame:
    """Per (profile, linear mass): the feasible elevation with the best objective, and its outputs.

    Columns: by, y, `best_<x>`, the objective and the other quantities there, `n_feasible` and
    `n_runs` (runs at that profile and mass), `limited_by` (the binding constraint, see
    `binding`), `at_bound` ('lower'/'upper' when the optimum is at the edge of the swept x axis:
    then the sweep has not found an interior optimum) and `note` (the same in words).
    """
    check_columns(df, spec)
    sat = constraints(df, spec)
    ok = sat.all(axis=1)
    xs = df[spec.x].unique()
    bx = f"best_{spec.x}"
    outs = list(dict.fromkeys([spec.objective, *spec.quantities, AOA]))
    rows = []
    for profile in profiles(df, spec):
        sub = df[df[spec.by] == profile]
        for y in sorted(sub[spec.y].unique()):
            group = sub[sub[spec.y] == y]
            row = {spec.by: profile, spec.y: y}
            i = _best_index(group[spec.objective][ok.loc[group.index]], spec.sense)
            if i is not None:
                best = group.loc[i]
                row[bx] = best[spec.x]
                row.update({k: best[k] for k in outs})
            else:
                row[bx] = math.nan
                row.update({k: math.nan for k in outs})
            row["n_feasible"] = int(ok.loc[group.index].sum())
            row["n_runs"] = int(len(group))
            row["limited_by"] = binding(group, sat.loc[group.index], spec)
            row["at_bound"] = axis_bound(row[bx], xs) if i is not None else ""
            row["note"] = bound_note({spec.x: row["at_bound"]})
            rows.append(row)
    return pd.DataFrame(rows)


def profile_summary(best: pd.DataFrame, spec: EnvelopeSpec, df: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per profile: the best feasible design over all linear masses, how many masses have one,
    and whether it sits on the edge of a swept axis (x from the table, y from `df` or `best`)."""
    rows = []
    bx = f"best_{spec.x}"
    ys = (df if df is not None else best)[spec.y].unique()
    for profile, group in best.groupby(spec.by, sort=False):
        have = group[group[bx].notna()]
        row = {spec.by: profile, "masses_with_feasible_design": int(len(have)), "masses": int(len(group))}
        i = _best_index(have[spec.objective], spec.sense) if len(have) else None
        if i is not None:
            top = have.loc[i]
            row.update({spec.y: top[spec.y], bx: top[bx], spec.objective: top[spec.objective]})
            row.update({k: top[k] for k in (POWERED, ARREST, AOA, STRAIGHT) if k in top.index})
            row["limited_by"] = top["limited_by"]
            bounds = {spec.x: top["at_bound"], spec.y: axis_bound(top[spec.y], ys)}
            row["at_bound"] = "+".join(f"{b} {AXIS_NAMES.get(k, k)}" for k, b in bounds.items() if b)
            row["note"] = bound_note(bounds)
        rows.append(row)
    return pd.DataFrame(rows)


def markdown_table(df: pd.DataFrame, digits: int = 4, units: dict[str, str] | None = None) -> str:
    """A pipe table with numbers to `digits` significant figures (units in the header if given)."""
    units = units or {}
    head = [f"{c} [{units[c]}]" if units.get(c) else str(c) for c in df.columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for row in df.itertuples(index=False, name=None):
        lines.append("| " + " | ".join(_fmt(v, digits) for v in row) + " |")
    return "\n".join(lines) + "\n"


def _fmt(v, digits: int) -> str:
    if v is None or v is pd.NA or (isinstance(v, (float, np.floating)) and math.isnan(v)):
        return "-"
    if isinstance(v, (float, np.floating)):
        return f"{v:.{digits}g}" if abs(v) < 10 ** digits else f"{v:.0f}"
    return str(v)
