"""Sensitivity bar charts with their confidence intervals. Data in (a SensitivityResult's table of
one output), Figure out; with `path` the figure is also saved (PNG). Nothing here runs a flight.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def plot_sobol(df: pd.DataFrame, output: str, *, confidence: float = 0.95, title: str = "", ax=None,
               path: str | Path | None = None):
    """S1 and ST of each input (rows of `df`: input, S1, S1_conf, ST, ST_conf), as horizontal bars
    with their intervals, most important input at the top; `title` says what the study was."""
    df = df.sort_values("ST", ascending=True, kind="stable")
    fig, ax = _axes(ax, len(df))
    y = np.arange(len(df))
    h = 0.38
    ax.barh(y + h / 2, df["ST"], h, xerr=df["ST_conf"], color="#1f77b4", ecolor="k", capsize=2, label="ST (total)")
    ax.barh(y - h / 2, df["S1"], h, xerr=df["S1_conf"], color="#ff7f0e", ecolor="k", capsize=2,
            label="S1 (first order)")
    ax.axvline(0.0, color="k", lw=0.8)
    return _finish(fig, ax, df["input"], f"Sobol index of {output} (bars: {confidence:.0%} bootstrap interval)",
                   title, path)


def plot_morris(df: pd.DataFrame, output: str, unit: str = "", *, confidence: float = 0.95, title: str = "",
                ax=None, path: str | Path | None = None):
    """Morris mu* (with its interval) and sigma of each input, as horizontal bars, most
    important input at the top."""
    df = df.sort_values("mu_star", ascending=True, kind="stable")
    fig, ax = _axes(ax, len(df))
    y = np.arange(len(df))
    h = 0.38
    ax.barh(y + h / 2, df["mu_star"], h, xerr=df["mu_star_conf"], color="#1f77b4", ecolor="k", capsize=2,
            label="mu* (mean |elementary effect|)")
    ax.barh(y - h / 2, df["sigma"], h, color="#2ca02c", label="sigma (interactions, non-linearity)")
    shown_unit = f" [{unit}]" if unit and unit != "1" else ""
    return _finish(fig, ax, df["input"],
                   f"Morris screening of {output}{shown_unit} per unit-cube step (bars: {confidence:.0%} interval)",
                   title, path)


def _axes(ax, n: int):
    if ax is not None:
        return ax.figure, ax
    fig, ax = plt.subplots(figsize=(8.0, 1.2 + 0.42 * n), layout="constrained")
    return fig, ax


def _finish(fig, ax, inputs, xlabel: str, title: str, path):
    """The labels every chart has (inputs on y, most important at the top), then the PNG."""
    ax.set_yticks(np.arange(len(inputs)), inputs)
    ax.set_xlabel(xlabel)
    if title:
        ax.set_title(title, fontsize=9)
    ax.legend(loc="lower right")
    ax.grid(axis="x", alpha=0.3)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
    return fig
