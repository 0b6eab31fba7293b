"""The design envelope, computed from a stored results table alone (no simulation here).

For each thrust profile (`by`), over elevation (`x`) x explosive linear mass (`y`):
- `quantity_grid`: a quantity as a y-by-x table (NaN where the run did not end with status 'ok'),
- `best_designs`: per (profile, linear mass), the elevation that maximises the range among the
  feasible runs: status 'ok', peak tension <= `max_peak_tension_N`, powered-flight angle of
  attack <= `max_abs_aoa_deg` (sweeps.definition.EnvelopeSpec holds the defaults),
- `profile_summary`: per profile, the best feasible design over all linear masses,
- `markdown_table`: any of these as a pipe table a report can paste.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from miclic import ScenarioError

from .definition import EnvelopeSpec

TENSION = "peak_tension_N"
AOA = "max_abs_aoa_powered_deg"


def check_columns(df: pd.DataFrame, spec: EnvelopeSpec) -> None:
    needed = [spec.x, spec.y, spec.by, "status", spec.objective, TENSION, AOA, *spec.quantities]
    missing = [c for c in dict.fromkeys(needed) if c not in df.columns]
    if missing:
        have = ", ".join(c for c in df.columns if c not in ("sim_id", "error"))
        raise ScenarioError(f"envelope columns {missing} are invalid: not in the results table (it has {have}); "
                            "set [envelope] x, y, by to axis keys of the sweep")


def feasible(df: pd.DataFrame, spec: EnvelopeSpec) -> pd.Series:
    """Runs that landed ('ok') within the tension and angle-of-attack limits."""
    return ((df["status"] == "ok") & (df[TENSION] <= spec.max_peak_tension_N)
            & (df[AOA].abs() <= spec.max_abs_aoa_deg))


def profiles(df: pd.DataFrame, spec: EnvelopeSpec) -> list:
    """Values of the `by` column in their first-appearance order (the sweep file's order)."""
    return list(dict.fromkeys(df[spec.by]))


def quantity_grid(df: pd.DataFrame, quantity: str, spec: EnvelopeSpec, profile) -> pd.DataFrame:
    """quantity over y (rows, ascending) x x (columns, ascending) for one profile; NaN unless 'ok'."""
    sub = df[df[spec.by] == profile]
    values = sub[quantity].where(sub["status"] == "ok")
    grid = pd.DataFrame({spec.y: sub[spec.y], spec.x: sub[spec.x], quantity: values}).pivot_table(
        index=spec.y, columns=spec.x, values=quantity, aggfunc="mean", dropna=False)
    return grid.sort_index().sort_index(axis=1)


def best_designs(df: pd.DataFrame, spec: EnvelopeSpec) -> pd.DataFrame:
    """Per (profile, linear mass): the feasible elevation of largest range, and its outputs.

    Columns: by, y, `best_<x>`, the objective and the other outputs there, `n_feasible` and
    `n_runs` (runs at that profile and mass), `limited_by` (what rules out the unconstrained
    optimum: '' if it is feasible, else 'tension', 'aoa', 'status' or a combination).
    """
    check_columns(df, spec)
    ok = feasible(df, spec)
    rows = []
    outs = list(dict.fromkeys([spec.objective, "flight_time_s", TENSION, AOA]))
    for profile in profiles(df, spec):
        sub = df[df[spec.by] == profile]
        for y in sorted(sub[spec.y].unique()):
            group = sub[sub[spec.y] == y]
            fe = group[ok.loc[group.index]]
            row = {spec.by: profile, spec.y: y}
            if len(fe) and fe[spec.objective].notna().any():
                best = fe.loc[fe[spec.objective].idxmax()]
                row[f"best_{spec.x}"] = best[spec.x]
                row.update({k: best[k] for k in outs})
            else:
                row[f"best_{spec.x}"] = math.nan
                row.update({k: math.nan for k in outs})
            row["n_feasible"] = int(len(fe))
            row["n_runs"] = int(len(group))
            row["limited_by"] = _limited_by(group, spec)
            rows.append(row)
    return pd.DataFrame(rows)


def _limited_by(group: pd.DataFrame, spec: EnvelopeSpec) -> str:
    """Why the largest-range run of the group (any status 'ok') is not feasible, '' if it is."""
    landed = group[group["status"] == "ok"]
    if landed.empty or landed[spec.objective].isna().all():
        return "status"
    top = landed.loc[landed[spec.objective].idxmax()]
    why = []
    if not top[TENSION] <= spec.max_peak_tension_N:
        why.append("tension")
    if not abs(top[AOA]) <= spec.max_abs_aoa_deg:
        why.append("aoa")
    return "+".join(why)


def profile_summary(best: pd.DataFrame, spec: EnvelopeSpec) -> pd.DataFrame:
    """Per profile: the best feasible design over all linear masses and how many masses have one."""
    rows = []
    bx = f"best_{spec.x}"
    for profile, group in best.groupby(spec.by, sort=False):
        have = group[group[bx].notna()]
        row = {spec.by: profile, "masses_with_feasible_design": int(len(have)), "masses": int(len(group))}
        if len(have):
            top = have.loc[have[spec.objective].idxmax()]
            row.update({spec.y: top[spec.y], bx: top[bx], spec.objective: top[spec.objective],
                        TENSION: top[TENSION], AOA: top[AOA]})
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
    if v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA:
        return "-"
    if isinstance(v, (float, np.floating)):
        return f"{v:.{digits}g}" if abs(v) < 10 ** digits else f"{v:.0f}"
    return str(v)
