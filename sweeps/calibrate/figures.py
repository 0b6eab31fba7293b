"""Figures of a calibration; each takes data and returns a Figure (written to `path` if given)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def fig_convergence(history: pd.DataFrame, n_targets: int, *, path=None):
    """Best-so-far normalised distance against flights, one line per restart (dots: each
    generation's best); and each restart's CMA step size sigma (box units) against generation."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    for r, d in history.groupby("restart"):
        line, = ax.plot(d["flights"], np.sqrt(d["best_so_far"] / n_targets), label=f"restart {r}")
        ax.plot(d["flights"], np.sqrt(d["generation_best"] / n_targets), ".", ms=3, color=line.get_color(), alpha=0.4)
        bx.plot(d["generation"], d["sigma"], color=line.get_color(), label=f"restart {r}")
    ax.set_yscale("log")
    ax.set_xlabel("flights (all restarts) [1]")
    ax.set_ylabel("normalised distance, best so far [1]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    bx.set_yscale("log")
    bx.set_xlabel("generation [1]")
    bx.set_ylabel("CMA-ES step size sigma [box fraction]")
    bx.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def fig_profiles(profile: pd.DataFrame, fit: pd.DataFrame, labels: dict[str, str] | None = None, *, path=None):
    """Normalised distance along each parameter's box with the others at the fit (a slice), the fit
    (dot) and +-1 Gauss-Newton standard error (band) where finite."""
    keys = list(dict.fromkeys(profile["parameter"]))
    n = len(keys)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.8 * rows), squeeze=False)
    fitted = fit.set_index("parameter")
    for ax, key in zip(axes.flat, keys):
        d = profile[profile["parameter"] == key]
        ax.plot(d["value"], d["distance"], "-o", ms=3)
        v, se = fitted.loc[key, "value"], fitted.loc[key, "std_error"]
        if np.isfinite(se):
            ax.axvspan(v - se, v + se, color="C1", alpha=0.2, lw=0)
        ax.plot([v], [fitted.loc[key, "distance"]], "o", color="C1")
        ax.set_xlabel((labels or {}).get(key, key), fontsize=8)
        ax.set_ylabel("distance [1]", fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
