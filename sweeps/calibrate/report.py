"""Tables of a calibration (residuals, parameters, correlations) as DataFrames and Markdown."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

import miclic

from .definition import QUANTITIES, CalibrationDefinition

RESIDUAL_COLUMNS = ["target", "variant", "quantity", "unit", "observed", "fitted", "scale", "scaled_residual"]


def unit_of(quantity: str) -> str:
    if quantity in QUANTITIES:
        return quantity.rsplit("_", 1)[1]
    return miclic.outputs.SUMMARY.get(quantity, ("",))[0]


def residual_table(defn: CalibrationDefinition, fitted: np.ndarray, residuals: np.ndarray) -> pd.DataFrame:
    """One row per target: observed, fitted (NaN: missing), scale and the scaled residual (missing
    ones show the missing residual the objective counted)."""
    rows = [{"target": t.name, "variant": t.variant, "quantity": t.quantity, "unit": unit_of(t.quantity),
             "observed": t.observed, "fitted": float(fitted[k]), "scale": t.scale,
             "scaled_residual": float(residuals[k])} for k, t in enumerate(defn.targets)]
    return pd.DataFrame(rows, columns=RESIDUAL_COLUMNS)


def _g(x, digits: int = 4) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else ""
    return f"{x:.{digits}g}"


def residuals_markdown(table: pd.DataFrame) -> str:
    lines = ["| target | variant | quantity [unit] | observed | fitted | scale | scaled residual |",
             "|---|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        lines.append(f"| {r['target']} | {r['variant']} | {r['quantity']} [{r['unit']}] | {_g(r['observed'])} | "
                     f"{_g(r['fitted'])} | {_g(r['scale'])} | {r['scaled_residual']:+.2f} |")
    return "\n".join(lines)


def parameters_markdown(table: pd.DataFrame) -> str:
    """Fitted values with their box and Gauss-Newton standard errors."""
    lines = ["| parameter | fitted | std. error | std. error x sqrt(objective / dof) | box | at a bound |",
             "|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        lines.append(f"| `{r['parameter']}` | {_g(r['value'])} | {_g(r['std_error'], 2)} | "
                     f"{_g(r['std_error_rescaled'], 2)} | [{_g(r['low'])}, {_g(r['high'])}] | {_g(r['at_bound'])} |")
    return "\n".join(lines)


def correlation_markdown(corr: pd.DataFrame) -> str:
    keys = list(corr.columns)
    short = [k.split(".")[-1] if k.count(".") else k for k in keys]
    lines = ["| | " + " | ".join(short) + " |", "|---|" + "---|" * len(keys)]
    for k, s in zip(keys, short):
        lines.append(f"| {s} | " + " | ".join("-" if not np.isfinite(v) else f"{v:+.2f}" for v in corr.loc[k]) + " |")
    return "\n".join(lines)


def restarts_markdown(restarts: pd.DataFrame) -> str:
    keys = [c for c in restarts.columns if c.startswith("value:")]
    lines = ["| restart | generations | best distance | stopped by | " + " | ".join(f"`{k[6:]}`" for k in keys) + " |",
             "|---|---|---|---|" + "---|" * len(keys)]
    for _, r in restarts.iterrows():
        lines.append(f"| {r['restart']} | {r['generations']} | {r['distance']:.3f} | {r['stop'] or 'running'} | "
                     + " | ".join(_g(r[k]) for k in keys) + " |")
    return "\n".join(lines)
