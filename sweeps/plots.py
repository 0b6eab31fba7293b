"""Envelope figures. Each function takes data (a results table or an envelope table) and returns a
matplotlib Figure; with `path` it also saves it (PNG). Nothing here runs a simulation.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from miclic.outputs import SUMMARY  # noqa: E402

from .definition import EnvelopeSpec  # noqa: E402
from .envelope import feasible, profiles, quantity_grid  # noqa: E402

LABELS = {
    "launch.elevation_deg": "elevation [deg]",
    "line.sections[0].linear_mass": "explosive linear mass [kg/m]",
    "range_m": "range [m]",
    "flight_time_s": "flight time [s]",
    "peak_tension_N": "peak tension [kN]",
    "max_abs_aoa_powered_deg": "max |AoA| powered [deg]",
}
SCALE = {"peak_tension_N": 1e-3, "peak_arrest_force_N": 1e-3}


def label(key: str) -> str:
    if key in LABELS:
        return LABELS[key]
    unit = SUMMARY.get(key, ("",))[0]
    return f"{key} [{unit}]" if unit and unit != "1" else key


def plot_quantity_maps(df: pd.DataFrame, quantity: str, spec: EnvelopeSpec, *, best: pd.DataFrame | None = None,
                       path: str | Path | None = None, cmap: str = "viridis"):
    """One heatmap panel per profile of `quantity` over x (elevation) and y (linear mass).

    Shared colour scale; thin contour lines; the feasible region (status 'ok' within the tension
    and AoA limits) outlined in white; the best feasible elevation per linear mass as red dots
    when `best` (from envelope.best_designs) is given. Runs that did not land are blank.
    """
    profs = profiles(df, spec)
    scale = SCALE.get(quantity, 1.0)
    grids = {p: quantity_grid(df, quantity, spec, p) * scale for p in profs}
    finite = np.concatenate([g.to_numpy().ravel() for g in grids.values()])
    finite = finite[np.isfinite(finite)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    ncols = min(len(profs), 2) if len(profs) != 3 else 3
    nrows = math.ceil(len(profs) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 3.9 * nrows), squeeze=False, sharex=True,
                             sharey=True, constrained_layout=True)
    ok = feasible(df, spec)
    mesh = None
    for ax, prof in zip(axes.ravel(), profs):
        grid = grids[prof]
        xs, ys = grid.columns.to_numpy(float), grid.index.to_numpy(float)
        z = np.ma.masked_invalid(grid.to_numpy(float))
        ax.set_facecolor("0.85")  # cells of runs that did not land ('t_max', 'diverged', 'error')
        mesh = ax.pcolormesh(_edges(xs), _edges(ys), z, cmap=cmap, vmin=vmin, vmax=vmax, shading="flat")
        if len(xs) > 1 and len(ys) > 1 and np.isfinite(z).sum() > 3:
            ax.contour(xs, ys, z, levels=8, colors="k", linewidths=0.5, alpha=0.6)
            sub = df[df[spec.by] == prof]
            fz = pd.DataFrame({"x": sub[spec.x], "y": sub[spec.y], "f": ok.loc[sub.index].astype(float)}).pivot_table(
                index="y", columns="x", values="f").reindex(index=grid.index, columns=grid.columns)
            f = fz.to_numpy(float)
            if np.nanmin(f) < 0.5 < np.nanmax(f):
                ax.contour(xs, ys, f, levels=[0.5], colors="w", linewidths=1.8)
        if best is not None:
            b = best[best[spec.by] == prof]
            ax.plot(b[f"best_{spec.x}"], b[spec.y], "o", color="tab:red", ms=3.5, label="best feasible")
        ax.set_title(str(prof))
        ax.set_xlabel(label(spec.x))
        ax.set_ylabel(label(spec.y))
    for ax in axes.ravel()[len(profs):]:
        ax.set_visible(False)
    if mesh is not None:
        fig.colorbar(mesh, ax=axes.ravel().tolist(), label=label(quantity), shrink=0.9)
    fig.suptitle(f"{label(quantity)}: feasible region (white) for peak tension <= {spec.max_peak_tension_N / 1e3:g} kN, "
                 f"|AoA| <= {spec.max_abs_aoa_deg:g} deg; grey: did not land", fontsize=10)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_best_designs(best: pd.DataFrame, spec: EnvelopeSpec, *, path: str | Path | None = None):
    """Best feasible elevation and the range it gives, against linear mass, one line per profile."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    bx = f"best_{spec.x}"
    for prof, group in best.groupby(spec.by, sort=False):
        a1.plot(group[spec.y], group[bx], "o-", ms=3, label=str(prof))
        a2.plot(group[spec.y], group[spec.objective], "o-", ms=3, label=str(prof))
    a1.set_xlabel(label(spec.y))
    a1.set_ylabel(f"best {label(spec.x)}")
    a2.set_xlabel(label(spec.y))
    a2.set_ylabel(f"{label(spec.objective)} at best")
    a2.legend(fontsize=8)
    fig.suptitle(f"Best feasible design (peak tension <= {spec.max_peak_tension_N / 1e3:g} kN, "
                 f"|AoA| <= {spec.max_abs_aoa_deg:g} deg)", fontsize=10)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around sorted cell centres (half-way between neighbours)."""
    c = np.asarray(centres, float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])
