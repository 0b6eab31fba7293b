"""The cross-wind outputs of a grid sweep with an `environment.crosswind` axis:

    envelope/wind_limit.csv|md          per design, the largest feasible cross-wind (wind_limit)
    figures/crosswind_wind_limit.png    the wind limit against elevation, per profile
    figures/crosswind_offsets.png       the charge's sideways band against elevation, a few winds
    figures/crosswind_top_view.png      laid lines from above, per profile, a few winds

The top view re-flies one design per profile (its best still-air elevation, else the middle one)
at a few of the swept winds, with line snapshots: the results table holds no line positions.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from ..definition import SweepDefinition
from ..envelope import best_designs, markdown_table
from ..plots import limits_text, spread
from ..report import limit_sources
from .figures import plot_offset_bands, plot_top_view, plot_wind_limit
from .wind_limit import CROSSWIND, design_columns, wind_limits

log = logging.getLogger(__name__)

UNITS = {"wind_limit_mps": "m/s", "wind_below_mps": "m/s", "wind_above_mps": "m/s", "offset_at_limit_m": "m"}


def has_crosswind_axis(defn: SweepDefinition) -> bool:
    return defn.design == "grid" and CROSSWIND in [a.key for a in defn.axes]


def write_crosswind(df: pd.DataFrame, out_dir: str | Path, defn: SweepDefinition, top_view: bool = True,
                    arch: str | None = None) -> dict[str, Path]:
    """Write the wind-limit table and the cross-wind figures of a grid sweep's results."""
    spec = defn.envelope
    out_dir = Path(out_dir)
    tables, figures = out_dir / "envelope", out_dir / "figures"
    tables.mkdir(parents=True, exist_ok=True)
    figures.mkdir(parents=True, exist_ok=True)
    design = design_columns(df, [a.key for a in defn.axes])
    wl = wind_limits(df, spec, design)
    paths = {"wind_limit.csv": tables / "wind_limit.csv", "wind_limit.md": tables / "wind_limit.md"}
    wl.to_csv(paths["wind_limit.csv"], index=False)
    lane = limit_sources(spec)["max_laydown_offset_abs_m"]
    paths["wind_limit.md"].write_text(
        "### Wind limit: the largest cross-wind at which each design is still feasible\n\n"
        f"{limits_text(spec)}; status 'ok'. Lane limit {spec.max_laydown_offset_abs_m:g} m: {lane}.\n\n"
        "Interpolated linearly between the two flown winds that bracket it on the measure of the constraint "
        "that fails (`interpolated`); `at_edge`: feasible at every wind flown, the limit is higher (extend the "
        "wind axis); NaN: infeasible in still air. Cross-winds blow to +z; the other sign is the mirror image.\n\n"
        + markdown_table(wl, units=UNITS), encoding="utf-8")
    jobs = {"crosswind_wind_limit.png": lambda p: plot_wind_limit(wl, spec, path=p),
            "crosswind_offsets.png": lambda p: plot_offset_bands(df, spec, path=p)}
    if top_view:
        lines = top_view_lines(df, defn, arch)
        jobs["crosswind_top_view.png"] = lambda p: plot_top_view(
            lines, spec.max_laydown_offset_abs_m, path=p,
            title=f"The laid line seen from above {defn.laydown_state()} (one design per profile, best still-air elevation)")
    for name, draw in jobs.items():
        plt.close(draw(figures / name))
        paths[name] = figures / name
    log.info("cross-wind: wind limits of %d designs, %d figures", len(wl), len(jobs))
    return paths


def top_view_designs(df: pd.DataFrame, defn: SweepDefinition, n_winds: int = 3) -> pd.DataFrame:
    """The sweep points to re-fly for the top view: per profile, the best feasible elevation in the
    smallest wind (else the middle elevation), at n_winds winds spread over the axis."""
    spec = defn.envelope
    winds = sorted(df[CROSSWIND].unique())
    pick = spread(winds, n_winds)
    calm = df[df[CROSSWIND] == winds[0]]
    best = best_designs(calm, spec) if spec.y == CROSSWIND else None
    xs = sorted(df[spec.x].unique())
    rows = []
    for prof in dict.fromkeys(df[spec.by]):
        x = math.nan
        if best is not None:
            b = best[best[spec.by] == prof][f"best_{spec.x}"].dropna()
            x = float(b.iloc[0]) if len(b) else math.nan
        x = xs[len(xs) // 2] if math.isnan(x) else x
        sub = df[(df[spec.by] == prof) & (df[spec.x] == x) & (df[CROSSWIND].isin(pick))]
        rows.append(sub)
    return pd.concat(rows)


def top_view_lines(df: pd.DataFrame, defn: SweepDefinition, arch: str | None = None) -> dict[str, dict]:
    """{panel title: {wind: "end" snapshot (n+1, 6)}} of the top-view designs, flown again."""
    from ..runner import fly_again

    picks = top_view_designs(df, defn)
    _, res = fly_again(defn, [int(i) for i in picks["sim_id"]], arch)
    spec = defn.envelope
    lines: dict[str, dict] = {}
    for k, (_, row) in enumerate(picks.iterrows()):
        title = f"{row[spec.by]}, {row[spec.x]:g} deg" if spec.x.endswith("_deg") else f"{row[spec.by]}, {row[spec.x]:g}"
        lines.setdefault(title, {})[float(row[CROSSWIND])] = res.snapshots[k]["end"]
    return lines
