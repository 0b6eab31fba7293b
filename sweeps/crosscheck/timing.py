"""Wall time per step against N on the validation chain (the paper's Fig. 3) and the Fig. 4 angles."""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

import miclic

from .cases import chain_case
from .runs import blas_threads

log = logging.getLogger(__name__)
TIMING_NS = (10, 25, 50, 100, 150, 200)


def _timing_scenario(n: int, t_max: float) -> miclic.Scenario:
    sc = chain_case(n).scenario
    return miclic.apply_overrides(sc, {"integration.t_max": t_max, "outputs.history_every": 1000})


def _time_once(solver: str, sc: miclic.Scenario, batch: int, arch: str | None) -> tuple[float, int]:
    """(wall time s, simulations) of one timed run."""
    if solver == "tmm":
        import tmm_taichi
        t0 = time.perf_counter()
        tmm_taichi.simulate(sc, history=False, arch=arch)
        return time.perf_counter() - t0, 1
    if solver == "tmm_batch":
        import tmm_taichi
        t0 = time.perf_counter()
        tmm_taichi.simulate_batch([sc] * batch, history=False, arch=arch)
        return time.perf_counter() - t0, batch
    if solver == "kane":
        import reference_kane
        with blas_threads(1):
            return reference_kane.simulate(sc, history=False).wall_time_s, 1
    if solver == "exudyn":
        import reference_exudyn
        res = reference_exudyn.simulate(sc, history=False, dt=sc.integration.dt)
        return res.wall_time_s - res.build_time_s, 1  # the time loop, like Kane's
    raise ValueError(f"unknown solver {solver!r}")


def timing(ns=TIMING_NS, t_max: float = 0.2, batch: int = 64, solvers=("tmm", "tmm_batch", "kane", "exudyn"),
           arch: str | None = None, repeats: int = 3, progress=None) -> pd.DataFrame:
    """Wall time per step (s) against N on the validation chain, all solvers at dt = 1e-3 s.

    tmm: one simulation; tmm_batch: a batch of `batch` identical chains, time per simulation;
    kane (numpy's OpenBLAS on one thread), exudyn: one simulation. TMM gets a warm-up run first
    (its kernel compile is excluded).
    Each point is the fastest of `repeats` runs (the least disturbed by other load).
    Rows: solver, n_segments, steps, wall_s, s_per_step.
    """
    rows = []
    for n in ns:
        sc = _timing_scenario(n, t_max)
        steps = int(round(t_max / sc.integration.dt))
        for solver in solvers:
            if solver.startswith("tmm"):
                _time_once(solver, sc, batch, arch)  # compile / warm-up
            best = min((_time_once(solver, sc, batch, arch) for _ in range(max(1, repeats))), key=lambda x: x[0])
            wall, per = best
            rows.append(dict(solver=solver, n_segments=n, steps=steps, wall_s=wall, s_per_step=wall / per / steps))
            log.info("timing %s N=%d: %.3g s/step", solver, n, wall / per / steps)
            if progress is not None:
                progress(f"{solver} N={n}")
    return pd.DataFrame(rows)


def fitted_slopes(df: pd.DataFrame, n_min: int = 100) -> dict[str, float]:
    """Slope of log(s_per_step) against log(N) per solver, fitted over N >= n_min."""
    out = {}
    for solver, g in df.groupby("solver", sort=False):
        g = g[g.n_segments >= n_min]
        if len(g) >= 2:
            out[solver] = float(np.polyfit(np.log(g.n_segments), np.log(g.s_per_step), 1)[0])
    return out


LABELS = {"tmm": "Riccati-TMM (Taichi), 1 run", "tmm_batch": "Riccati-TMM, per run in a batch",
          "kane": "Kane (dense, numpy)", "exudyn": "Exudyn (redundant, gen.-alpha)"}


def plot_timing(df: pd.DataFrame, *, ax=None, path=None, n_min: int = 100):
    """Log-log wall time per step against N with fitted slopes (paper Fig. 3). Returns the Figure."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = ax.figure if ax is not None else plt.figure(figsize=(6.4, 4.4))
    ax = ax or fig.add_subplot(111)
    slopes = fitted_slopes(df, n_min)
    for solver, g in df.groupby("solver", sort=False):
        label = f"{LABELS.get(solver, solver)}: slope {slopes.get(solver, math.nan):.2f}"
        ax.loglog(g.n_segments, g.s_per_step, "o-", label=label)
    ax.set_xlabel("number of segments N")
    ax.set_ylabel("wall time per step (s)")
    ax.set_title(f"Validation chain: cost per step (slopes fitted for N >= {n_min})", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
    return fig


def plot_phi(histories: dict[str, pd.DataFrame], ks=(1, 50), *, path=None):
    """phi_k(t) of every solver, one panel per k (paper Fig. 4). histories: solver -> DataFrame."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(ks), 1, figsize=(6.4, 2.6 * len(ks)), sharex=True, squeeze=False)
    styles = {"tmm": ("-", 2.5), "kane": ("--", 1.5), "exudyn": (":", 1.5)}
    for ax, k in zip(axes[:, 0], ks):
        for solver, h in histories.items():
            ls, lw = styles.get(solver, ("-", 1.0))
            ax.plot(h["t"], h[f"phi_{k}"], ls, lw=lw, label=solver)
        ax.set_ylabel(f"phi_{k} (rad)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    axes[0, 0].set_title("Validation chain N = 100: absolute angles of segments " + " and ".join(map(str, ks)), fontsize=10)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
    return fig
