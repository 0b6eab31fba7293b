"""One plot function per paper figure (Figs. 3-10) and the sensitivity figure.

Each takes data (histories, snapshots, tables) and returns a matplotlib Figure; `path` also saves
it as PNG. Nothing here runs a simulation. Figs. 3 and 4 reuse `sweeps.crosscheck`'s plots, the
flight figures reuse `miclic.plots` where they fit.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from miclic import plots  # noqa: E402
from sweeps import crosscheck as cc  # noqa: E402

from . import paper  # noqa: E402
from .sensitivity import baseline_value  # noqa: E402

DPI = 110


def case_label(k: int) -> str:
    return f"case {k} ({paper.CASE_NAMES[k]})"


def _labelled(histories: Mapping[int, pd.DataFrame], cases=None) -> dict[str, pd.DataFrame]:
    return {case_label(k): h for k, h in histories.items() if cases is None or k in cases}


def _save(fig, path):
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=DPI)
    return fig


def fig3_timing(timing: pd.DataFrame, *, path=None, n_min: int = 25):
    """Wall time per step against N, log-log, per solver (paper Fig. 3)."""
    fig = cc.plot_timing(timing, n_min=n_min)
    fig.axes[0].set_ylabel("wall time per step [s]")
    fig.axes[0].set_xlabel("number of segments N [1]")
    fig.axes[0].set_title(f"Fig. 3: validation chain, cost per step (slopes fitted for N >= {n_min})", fontsize=10)
    return _save(fig, path)


def fig4_angles(histories: Mapping[str, pd.DataFrame], ks: Sequence[int] = (1, 50), *, path=None):
    """phi_1 and phi_50 of the N = 100 chain from each solver, one panel each (paper Fig. 4)."""
    fig = cc.plot_phi(dict(histories), tuple(ks))
    for ax, k in zip(fig.axes, ks):
        ax.set_ylabel(f"phi_{k} [rad]")
    fig.axes[-1].set_xlabel("time t [s]")
    fig.axes[0].set_title("Fig. 4: validation chain N = 100, absolute angles of segments "
                          + " and ".join(map(str, ks)), fontsize=10)
    return _save(fig, path)


def fig5_aoa(histories: Mapping[int, pd.DataFrame], *, path=None):
    """Rocket angle of attack in the powered phase, cases 1-4 (paper Fig. 5)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    plots.plot_aoa(_labelled(histories), tmax=paper.BURN_TIME_S, ax=ax)
    ax.set_title("Fig. 5: rocket angle of attack, powered phase")
    return _save(fig, path)


def fig6_tension(histories: Mapping[int, pd.DataFrame], tmax: float, *, path=None):
    """Force at the rocket base, cases 1-4, until the line is out (paper Fig. 6)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    plots.plot_tension(_labelled(histories), tmax=tmax, ax=ax)
    ax.axvline(paper.BURN_TIME_S, color="0.5", lw=0.8, ls=":")
    ax.set_title("Fig. 6: tension at the rocket base (dotted: burnout)")
    return _save(fig, path)


def fig7_flight_paths(histories: Mapping[int, pd.DataFrame], snapshots: Mapping[int, Mapping[str, np.ndarray]],
                      full_times: Mapping[int, float], *, path=None):
    """Rocket path and the line (base, then every hinge) at t = 2 s and at full deployment (Fig. 7)."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 7.5))
    for ax, which, title in ((axes[0], "burnout", "(a) t = 2 s (burnout)"),
                             (axes[1], "full_deployment", "(b) full deployment, N = 150")):
        for j, (k, h) in enumerate(histories.items()):
            t_end = paper.BURN_TIME_S if which == "burnout" else full_times.get(k, np.nan)
            d = h[h["t"] <= t_end + 1e-9] if np.isfinite(t_end) else h
            ax.plot(d["x"], d["y"], color=f"C{j}", lw=1.4, label=f"{case_label(k)}: rocket path")
            pts = snapshots.get(k, {}).get(which)
            if pts is not None and len(pts):
                ax.plot(pts[:, 0], pts[:, 1], color=f"C{j}", lw=0.9, ls="--", marker=".", ms=1.5)
                ax.plot(pts[0, 0], pts[0, 1], "o", color=f"C{j}", ms=4)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("downrange x [m]")
        ax.set_ylabel("height y [m]")
        ax.set_title(f"Fig. 7{title}; dashed: the line, dot: rocket base", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    return _save(fig, path)


def fig8_tension_cases(histories: Mapping[int, pd.DataFrame], m: Mapping[str, float], *, path=None):
    """Base tension in the powered phase, (a) case 2 and (b) case 4, with the paper's levels (Fig. 8)."""
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for ax, k in zip(axes, (2, 4)):
        h = histories[k]
        d = h[h["t"] <= paper.BURN_TIME_S + 1e-9]
        ax.plot(d["t"], d["tension_N"] / 1e3, color="C0", label=f"ours, {case_label(k)}")
        if k == 2:
            ax.hlines([paper.CASE2_TENSION_BEFORE_N / 1e3], 0, paper.CASE2_JUMP_TIME_S, colors="C3", ls="--",
                      label="paper: about 5 kN before, 15 kN after t = 0.75 s")
            ax.hlines([paper.CASE2_TENSION_AFTER_N / 1e3], paper.CASE2_JUMP_TIME_S, 1.25, colors="C3", ls="--")
            ax.plot([paper.CASE2_JUMP_TIME_S] * 2, [m["case2_tension_before_N"] / 1e3, m["case2_tension_after_N"] / 1e3],
                    "o", color="C1", label="ours: samples either side of 0.75 s")
        else:
            ax.axhline(paper.CASE4_MEAN_POWERED_TENSION_N / 1e3, color="C3", ls="--", label="paper: about 7 kN average")
            ax.axhline(m["case4_mean_powered_tension_N"] / 1e3, color="C1", ls=":",
                       label=f"ours: mean {m['case4_mean_powered_tension_N'] / 1e3:.2f} kN")
        ax.set_ylabel("tension at rocket base [kN]")
        ax.set_title(f"Fig. 8({'a' if k == 2 else 'b'}): {case_label(k)}, powered phase", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    axes[-1].set_xlabel("time t [s]")
    return _save(fig, path)


def fig9_velocity(histories: Mapping[int, pd.DataFrame], tmax: float, *, path=None):
    """Rocket velocity components, cases 2 and 4 (paper Fig. 9)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    plots.plot_velocity(_labelled(histories, (2, 4)), tmax=tmax, ax=ax)
    ax.axvline(paper.BURN_TIME_S, color="0.5", lw=0.8, ls=":")
    ax.set_ylabel("rocket velocity [m/s]")
    ax.set_title("Fig. 9: rocket velocity components vx, vy (dotted: burnout)")
    return _save(fig, path)


def fig10_tail_acceleration(histories: Mapping[int, pd.DataFrame], *, path=None):
    """Acceleration of the tail point (last deployed hinge, at the box) while the line comes out,
    cases 2 and 4 (paper Fig. 10): (a) magnitude, (b) vertical component."""
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    sel = _labelled(histories, (2, 4))
    plots.plot_tail_acceleration(sel, ax=axes[0])
    axes[0].set_ylabel("|tail acceleration| [m/s^2]")
    axes[0].set_title("Fig. 10(a): tail-point acceleration magnitude while the line comes out", fontsize=10)
    for j, (name, h) in enumerate(sel.items()):
        d = h[h["segments_deployed"] < h["segments_deployed"].max()]
        axes[1].plot(d["t"], d["tail_ay"], color=f"C{j}", label=name)
    axes[1].set_ylabel("tail acceleration y [m/s^2]")
    axes[1].set_xlabel("time t [s]")
    axes[1].set_title("Fig. 10(b): its vertical component (the paper's y-double-dot)", fontsize=10)
    axes[1].grid(True, alpha=0.3)
    axes[1].legend(fontsize=8)
    return _save(fig, path)


SENS_PANELS = (("segments_at_burnout", "mean segments at burnout [1]"),
               ("full_deployment_time_s", "mean full-deployment time [s]"),
               ("vy_at_full_deployment_mps", "mean vy at full deployment [m/s]"))


def case_mean(df: pd.DataFrame, key: str) -> pd.Series:
    """Mean over the four cases of `<key>_c<k>` for each row."""
    return df[[f"{key}_c{k}" for k in paper.CASES]].mean(axis=1, skipna=False)


def fig_sensitivity(oat: pd.DataFrame, params, *, path=None):
    """One-at-a-time sensitivity: case-mean segments at burnout, full-deployment time and vy at full
    deployment against each parameter, normalised to its search box; paper's means dashed."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    base = oat.iloc[0]
    targets = paper.targets()
    for ax, (key, label) in zip(axes, SENS_PANELS):
        for j, p in enumerate(params):
            col = f"value:{p.key}"
            if col not in oat:
                continue
            rows = oat[oat[col].notna()]
            b = baseline_value(p.key)
            xs = np.array([b, *rows[col]])
            ys = np.array([case_mean(base.to_frame().T, key).iloc[0], *case_mean(rows, key)])
            order = np.argsort(xs)
            u = (xs[order] - p.low) / (p.high - p.low)
            ax.plot(u, ys[order], "o-", color=f"C{j}", ms=3, label=p.label)
        ax.axhline(np.mean([targets[f"{key}_c{k}"] for k in paper.CASES]), color="k", ls="--", lw=1, label="paper")
        ax.set_xlabel("parameter, normalised to its search box [1]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=6)
    fig.suptitle("Sensitivity, one parameter at a time (the others at the shipped values)", fontsize=10)
    return _save(fig, path)
