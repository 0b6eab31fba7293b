"""Envelope figures. Each function takes data (a results table or an envelope table) and returns a
matplotlib Figure; with `path` it also saves it (PNG). Nothing here runs a simulation.

Conventions a reader can rely on in every figure: infeasible designs are hatched (and washed out),
runs that did not land are grey, the best feasible design is a red dot, an optimum on the edge
of a swept axis is a red open triangle ("extend the axis": it is not an interior optimum), and
every marker and line is in the legend.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402

from miclic.outputs import SUMMARY  # noqa: E402

from .definition import EnvelopeSpec  # noqa: E402
from .envelope import AXIS_NAMES, feasible, profiles, quantity_grid  # noqa: E402

LABELS = {
    "launch.elevation_deg": "elevation [deg]",
    "line.sections[0].linear_mass": "explosive linear mass [kg/m]",
    "range_m": "range [m]",
    "flight_time_s": "flight time [s]",
    "peak_tension_N": "peak tension (whole flight) [kN]",
    "peak_tension_powered_N": "peak tension while powered [kN]",
    "peak_arrest_force_N": "peak arrest force [kN]",
    "max_abs_aoa_powered_deg": "max |AoA| powered [deg]",
    "laydown_near_m": "lay-down near end x [m]",
    "laydown_far_m": "lay-down far end x [m]",
    "laydown_straightness": "lay-down straightness [-]",
    "full_deployment_time_s": "full deployment time [s]",
    "environment.crosswind": "cross-wind [m/s]",
    "launch.azimuth_deg": "launch azimuth [deg]",
    "laydown_offset_max_abs_m": "charge's largest sideways offset [m]",
}
SCALE = {"peak_tension_N": 1e-3, "peak_tension_powered_N": 1e-3, "peak_arrest_force_N": 1e-3}
HATCH = "////"
BEST = dict(marker="o", color="tab:red", ms=4.5, ls="none")
AT_BOUND = dict(marker="^", mfc="none", mec="tab:red", mew=1.4, ms=7, ls="none")


def label(key: str) -> str:
    if key in LABELS:
        return LABELS[key]
    unit = SUMMARY.get(key, ("",))[0]
    return f"{key} [{unit}]" if unit and unit != "1" else key


def limits_text(spec: EnvelopeSpec) -> str:
    """The feasibility rule in one line (figure titles and table headers)."""
    parts = []
    if spec.require_full_deployment:
        parts.append("line fully out")
    if spec.require_rope_intact:
        parts.append("rope intact")
    limits = ((spec.max_peak_tension_powered_N, f"powered tension <= {spec.max_peak_tension_powered_N / 1e3:g} kN"),
              (spec.max_peak_arrest_force_N, f"arrest force <= {spec.max_peak_arrest_force_N / 1e3:g} kN"),
              (spec.max_abs_aoa_deg, f"|AoA| <= {spec.max_abs_aoa_deg:g} deg"))
    parts += [text for value, text in limits if math.isfinite(value)]
    if spec.min_laydown_straightness > 0:
        parts.append(f"straightness >= {spec.min_laydown_straightness:g}")
    if math.isfinite(spec.max_laydown_offset_abs_m):
        parts.append(f"charge within {spec.max_laydown_offset_abs_m:g} m of the lane's centre line")
    return "feasible: " + ", ".join(parts)


def _feasible_grid(df: pd.DataFrame, spec: EnvelopeSpec, prof, grid: pd.DataFrame) -> np.ndarray:
    """1.0 where the run is feasible, 0.0 where not, on the quantity grid's cells."""
    sub = df[df[spec.by] == prof]
    ok = feasible(sub, spec).astype(float)  # row by row: the profile's rows alone
    f = pd.DataFrame({"x": sub[spec.x], "y": sub[spec.y], "f": ok}).pivot_table(index="y", columns="x", values="f")
    return f.reindex(index=grid.index, columns=grid.columns).to_numpy(float)


def _hatch_cells(ax, xs: np.ndarray, ys: np.ndarray, mask: np.ndarray, wash: bool = True) -> None:
    """Hatch (and wash out) exactly the cells where mask is True: one rectangle per run of cells
    in a row, all of them in one collection per layer (a patch each costs a tenth of a second
    per figure in matplotlib's bookkeeping)."""
    xe, ye = _edges(xs), _edges(ys)
    boxes = []
    for j in range(mask.shape[0]):
        i = 0
        while i < mask.shape[1]:
            if not mask[j, i]:
                i += 1
                continue
            k = i
            while k + 1 < mask.shape[1] and mask[j, k + 1]:
                k += 1
            boxes.append(((xe[i], ye[j]), xe[k + 1] - xe[i], ye[j + 1] - ye[j]))
            i = k + 1
    if not boxes:
        return
    if wash:
        ax.add_collection(PatchCollection([Rectangle(*b) for b in boxes], facecolor="white", alpha=0.45, lw=0),
                          autolim=False)
    ax.add_collection(PatchCollection([Rectangle(*b) for b in boxes], facecolor="none", hatch=HATCH,
                                      edgecolor="0.25", lw=0), autolim=False)


def _best_markers(ax, best: pd.DataFrame | None, spec: EnvelopeSpec, prof) -> None:
    if best is None:
        return
    b = best[best[spec.by] == prof]
    bx = f"best_{spec.x}"
    inner = b[b["at_bound"] == ""]
    edge = b[b["at_bound"] != ""]
    ax.plot(inner[bx], inner[spec.y], **BEST)
    ax.plot(edge[bx], edge[spec.y], **AT_BOUND)


def _legend_handles(spec: EnvelopeSpec, contours: bool, best: bool) -> list:
    x = AXIS_NAMES.get(spec.x, spec.x)
    handles = [Patch(facecolor="white", edgecolor="0.25", hatch=HATCH,
                     label="infeasible (hatched; which limit: sweep_constraints.png)"),
               Patch(facecolor="0.85", edgecolor="0.6", label="no value: did not land or line not fully out (grey)")]
    if contours:
        handles.append(Line2D([], [], color="k", lw=0.6, alpha=0.6, label="contour lines of the quantity"))
    if best:
        handles += [Line2D([], [], **BEST, label=f"best feasible {x} for the objective ({spec.objective})"),
                    Line2D([], [], **AT_BOUND, label=f"best at the edge of the {x} axis: extend the axis")]
    return handles


def plot_quantity_maps(df: pd.DataFrame, quantity: str, spec: EnvelopeSpec, *, best: pd.DataFrame | None = None,
                       path: str | Path | None = None, cmap: str = "viridis"):
    """One heatmap panel per profile of `quantity` over x (elevation) and y (linear mass).

    Shared colour scale; thin contour lines; infeasible cells hatched and washed out; runs that
    did not land grey; with `best` (from envelope.best_designs) the best feasible x per y as red
    dots, or red open triangles where that optimum is on the edge of the swept x axis.
    """
    profs = profiles(df, spec)
    scale = SCALE.get(quantity, 1.0)
    grids = {p: quantity_grid(df, quantity, spec, p) * scale for p in profs}
    ranges = {p: _finite_range(g.to_numpy(float)) for p, g in grids.items()}
    vmin, vmax = _finite_range(np.concatenate([g.to_numpy(float).ravel() for g in grids.values()]))
    # one colour scale for all panels, unless it would flatten each panel's own variation (the
    # profiles' ranges hardly overlap, as for the powered tension): then one scale per panel
    spans = [hi - lo for lo, hi in ranges.values()]
    per_panel = len(profs) > 1 and max(spans) > 0 and (vmax - vmin) > 4 * max(spans)
    fig, axes = _panel_grid(len(profs), 5.4, 1.0)
    mesh = None
    drew_contours = False
    for ax, prof in zip(axes.ravel(), profs):
        grid = grids[prof]
        xs, ys = grid.columns.to_numpy(float), grid.index.to_numpy(float)
        z = np.ma.masked_invalid(grid.to_numpy(float))
        lo, hi = ranges[prof] if per_panel else (vmin, vmax)
        ax.set_facecolor("0.85")  # cells of runs that did not land ('t_max', 'diverged', 'error')
        mesh = ax.pcolormesh(_edges(xs), _edges(ys), z, cmap=cmap, vmin=lo, vmax=hi, shading="flat")
        if per_panel:
            fig.colorbar(mesh, ax=ax, label=label(quantity), shrink=0.9)
        if len(xs) > 1 and len(ys) > 1 and np.isfinite(z.filled(np.nan)).sum() > 3 and hi > lo:
            cs = ax.contour(xs, ys, z, levels=8, colors="k", linewidths=0.5, alpha=0.6)
            ax.clabel(cs, fontsize=6.5, fmt="%.4g")
            drew_contours = True
        f = _feasible_grid(df, spec, prof, grid)
        _hatch_cells(ax, xs, ys, (f < 0.5) & np.isfinite(z.filled(np.nan)))
        _best_markers(ax, best, spec, prof)
        ax.set_title(str(prof))
        ax.set_xlabel(label(spec.x))
        ax.set_ylabel(label(spec.y))
        ax.set_xlim(_edges(xs)[0], _edges(xs)[-1])
        ax.set_ylim(_edges(ys)[0], _edges(ys)[-1])
    if mesh is not None and not per_panel:
        fig.colorbar(mesh, ax=axes.ravel().tolist(), label=label(quantity), shrink=0.9)
    fig.legend(handles=_legend_handles(spec, drew_contours, best is not None), loc="outside lower center",
               ncol=3, fontsize=8, frameon=False)
    scale_note = " (colour scale per panel: the profiles' ranges differ)" if per_panel else ""
    fig.suptitle(f"{label(quantity)}{scale_note}\n{limits_text(spec)}", fontsize=9.5)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_best_designs(best: pd.DataFrame, spec: EnvelopeSpec, *, path: str | Path | None = None):
    """Best feasible x (elevation) and the objective there, against y (linear mass), one line per
    profile; points where the optimum is on the edge of the x axis are open triangles."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.5, 4.4), constrained_layout=True)
    bx = f"best_{spec.x}"
    handles = []
    for k, (prof, group) in enumerate(best.groupby(spec.by, sort=False)):
        colour = f"C{k}"
        edge = group["at_bound"] != ""
        for ax, col in ((a1, bx), (a2, spec.objective)):
            ax.plot(group[spec.y], group[col], "-", color=colour, lw=1.2)
            ax.plot(group[spec.y][~edge], group[col][~edge], "o", color=colour, ms=3.5)
            ax.plot(group[spec.y][edge], group[col][edge], "^", mfc="none", mec=colour, ms=6.5, mew=1.3)
        none = group[bx].notna().sum() == 0  # drawn as nothing: the legend must say why
        handles.append(Line2D([], [], color=colour, marker="o", ms=3.5,
                              label=f"{prof}: no feasible design" if none else str(prof)))
    handles += [Line2D([], [], color="0.3", marker="o", ls="none", ms=3.5, label="interior optimum"),
                Line2D([], [], color="0.3", marker="^", mfc="none", ls="none", ms=6.5,
                       label=f"optimum at the edge of the {AXIS_NAMES.get(spec.x, spec.x)} axis: extend it")]
    a1.set_xlabel(label(spec.y))
    a1.set_ylabel(f"best {label(spec.x)}")
    a2.set_xlabel(label(spec.y))
    a2.set_ylabel(f"{label(spec.objective)} at the best {AXIS_NAMES.get(spec.x, spec.x)}")
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(f"Best feasible design, objective: {spec.sense} {spec.objective}\n{limits_text(spec)}", fontsize=9.5)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def spread(values, n: int = 3) -> list:
    """n of the distinct `values` spread over their sorted range (smallest, middle, largest for n = 3)."""
    vs = sorted(set(values))
    if len(vs) <= n:
        return vs
    return [vs[round(k * (len(vs) - 1) / (n - 1))] for k in range(n)]


def laydown_masses(df: pd.DataFrame, spec: EnvelopeSpec, n: int = 3) -> list[float]:
    """n linear masses spread over the swept ones (smallest, middle, largest for n = 3)."""
    return spread(df[spec.y], n)


def plot_laydown(df: pd.DataFrame, spec: EnvelopeSpec, *, masses: list[float] | None = None,
                 path: str | Path | None = None):
    """Where the explosive section lies: per profile, one vertical bar per elevation from
    laydown_near_m to laydown_far_m, for a few linear masses side by side (solid where the design
    is feasible, faded where it is not), with a thin line through the far ends. Runs without a
    lay-down (line not fully out, or not landed) leave gaps."""
    profs = profiles(df, spec)
    masses = laydown_masses(df, spec) if masses is None else masses
    ok = feasible(df, spec)
    xs_all = np.sort(df[spec.x].unique().astype(float))
    step = float(np.min(np.diff(xs_all))) if len(xs_all) > 1 else 1.0
    offsets = (np.arange(len(masses)) - (len(masses) - 1) / 2) * step * 0.8 / max(len(masses), 1)
    fig, axes = _panel_grid(len(profs), 5.6, 0.9)
    for ax, prof in zip(axes.ravel(), profs):
        sub = df[(df[spec.by] == prof) & (df["status"] == "ok")]
        for k, m in enumerate(masses):
            g = sub[sub[spec.y] == m].sort_values(spec.x)
            x = g[spec.x].to_numpy(float) + offsets[k]
            near, far = g["laydown_near_m"].to_numpy(float), g["laydown_far_m"].to_numpy(float)
            f = ok.loc[g.index].to_numpy(bool)
            colour = f"C{k}"
            ax.vlines(x[f], near[f], far[f], color=colour, lw=1.8)
            ax.vlines(x[~f], near[~f], far[~f], color=colour, lw=1.8, alpha=0.25)
            ax.plot(x, far, "-", color=colour, lw=0.7, alpha=0.8)
        ax.set_title(str(prof))
        ax.set_xlabel(label(spec.x))
        ax.set_ylabel("x on the ground [m]")
        ax.grid(alpha=0.3)
    unit = "kg/m" if spec.y.endswith("linear_mass") else ""
    handles = [Line2D([], [], color=f"C{k}", lw=1.8, label=f"{AXIS_NAMES.get(spec.y, spec.y)} {m:g} {unit}".strip())
               for k, m in enumerate(masses)]
    handles += [Line2D([], [], color="0.3", lw=1.8, label="bar: explosive section, near to far end (feasible)"),
                Line2D([], [], color="0.3", lw=1.8, alpha=0.25, label="faded bar: infeasible design"),
                Line2D([], [], color="0.3", lw=0.7, label="line through the far ends (laydown_far_m)")]
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(f"Where the explosive section lies on the ground, against elevation\n{limits_text(spec)}",
                 fontsize=9.5)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def _panel_grid(n: int, width: float, below: float):
    """A figure of n panels (one per profile) sharing their axes: two columns, or one row of
    three; `width` inches a panel, `below` inches for the legend; unused panels hidden."""
    ncols = 3 if n == 3 else min(n, 2)
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(width * ncols, 3.9 * nrows + below), squeeze=False, sharex=True,
                             sharey=True, constrained_layout=True)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig, axes


def _finite_range(values: np.ndarray) -> tuple[float, float]:
    v = np.asarray(values, float).ravel()
    v = v[np.isfinite(v)]
    return (float(v.min()), float(v.max())) if v.size else (0.0, 1.0)


#: Colours of the constraint map, in CONSTRAINTS order.
CONSTRAINT_COLOURS = {"landed": "0.55", "deployed": "tab:brown", "rope_intact": "tab:purple",
                      "powered_tension": "tab:red", "arrest_force": "tab:orange", "aoa": "tab:blue",
                      "straightness": "tab:green", "lane": "tab:cyan"}


def plot_constraints(df: pd.DataFrame, spec: EnvelopeSpec, *, best: pd.DataFrame | None = None,
                     path: str | Path | None = None):
    """Why each design is infeasible: per profile, every cell coloured by the first constraint it
    fails (in the order of envelope.CONSTRAINTS), white where it is feasible; a cell that fails
    more than one is hatched. With `best`, the best designs as in the other maps."""
    from matplotlib.colors import ListedColormap

    from .envelope import CONSTRAINTS, constraints

    profs = profiles(df, spec)
    names = list(CONSTRAINTS)
    sat = constraints(df, spec)
    fails = (~sat).to_numpy()
    first = np.where(fails.any(axis=1), fails.argmax(axis=1) + 1, 0)  # 0: feasible
    several = fails.sum(axis=1) > 1
    codes = pd.DataFrame({"x": df[spec.x], "y": df[spec.y], "by": df[spec.by], "c": first, "m": several})
    cmap = ListedColormap(["white", *[CONSTRAINT_COLOURS[n] for n in names]])
    fig, axes = _panel_grid(len(profs), 5.4, 1.0)
    for ax, prof in zip(axes.ravel(), profs):
        sub = codes[codes["by"] == prof]
        c = sub.pivot_table(index="y", columns="x", values="c", aggfunc="max").sort_index().sort_index(axis=1)
        m = sub.pivot_table(index="y", columns="x", values="m", aggfunc="max").reindex_like(c)
        xs, ys = c.columns.to_numpy(float), c.index.to_numpy(float)
        ax.pcolormesh(_edges(xs), _edges(ys), c.to_numpy(float), cmap=cmap, vmin=-0.5, vmax=len(names) + 0.5,
                      shading="flat")
        _hatch_cells(ax, xs, ys, m.to_numpy(bool), wash=False)
        _best_markers(ax, best, spec, prof)
        ax.set_title(str(prof))
        ax.set_xlabel(label(spec.x))
        ax.set_ylabel(label(spec.y))
    handles = [Patch(facecolor="white", edgecolor="0.5", label="feasible")]
    handles += [Patch(facecolor=CONSTRAINT_COLOURS[n], label=f"fails {n}") for n in names]
    handles.append(Patch(facecolor="white", edgecolor="0.25", hatch=HATCH, label="fails more than one (colour: first)"))
    if best is not None:
        handles += _legend_handles(spec, False, True)[-2:]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(f"Which constraint rules each design out (the first failed, in the order listed)\n"
                 f"{limits_text(spec)}", fontsize=9.5)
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
