"""The cross-check table as Markdown and CSV, its headline, and docs/CROSSCHECK.md."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .tolerances import CHAIN_NOTE, tolerance_table
from .timing import fitted_slopes


def _fmt(x) -> str:
    if isinstance(x, (bool, np.bool_)):
        return "pass" if x else "**FAIL**"
    if isinstance(x, (float, np.floating)):
        if math.isnan(x):
            return ""
        return f"{x:.6g}"
    return str(x)


def to_markdown(table: pd.DataFrame) -> str:
    """Markdown table of the cross-check."""
    cols = list(table.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in table.iterrows():
        lines.append("| " + " | ".join(_fmt(row[c]) for c in cols) + " |")
    return "\n".join(lines)


def write_table(table: pd.DataFrame, out_dir: str | Path) -> dict[str, Path]:
    """crosscheck.csv and crosscheck.md in out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / "crosscheck.csv", "md": out / "crosscheck.md"}
    table.to_csv(paths["csv"], index=False)
    paths["md"].write_text(to_markdown(table) + "\n", encoding="utf-8")
    return paths


def _quantity_key(q: str) -> str:
    """The quantity's name without the row's detail ("history x (max over ...)" -> "history x")."""
    return q.split(" (")[0]


def crosscheck_markdown(table: pd.DataFrame, runs=None, timing_df: pd.DataFrame | None = None,
                        figures: dict[str, str] | None = None, command: str = "miclic crosscheck",
                        step_study: pd.DataFrame | None = None) -> str:
    """The whole docs/CROSSCHECK.md page."""
    from reference_exudyn import exudyn_version

    n_fail = int((~table.passed).sum())
    lines = ["# Cross-check: Riccati-TMM against the Kane and Exudyn references", "",
             f"Regenerate with `{command}`. Exudyn {exudyn_version()}. {len(table)} rows, {n_fail} failed. "
             "The command exits with status 1 if any row fails.", "",
             "Every tolerance is the largest difference measured between TMM (RK4, dt = 1e-3 s) and Exudyn "
             "(generalized-alpha, dt = 5e-4 s) over paper_2019 cases 1-4 and baseline case 1 (model version 3, "
             "runs to the impact), times a margin of at most 5 (`sweeps/crosscheck/tolerances.py`). "
             f"{CHAIN_NOTE}. A row where one solver has a number and the other NaN fails; both NaN passes. "
             "Histories are compared at their common 0.01 s samples, dropping the samples where the two solvers "
             "have deployed a different number of segments and those within one step of a thrust breakpoint, the "
             "full deployment or a rope break (events whose times the solvers place less than a step apart). Runs "
             "to rest are never compared point by point (docs/MODEL.md section 5). The tail's history is compared while "
             "the line pays out only: once the rope has caught it, the rope's end whips and is dragged back near the "
             "box, and its path is not converged in the step (TMM alone, dt = 1e-3 s against 2.5e-4 s, differs by "
             "1.6 m in x and 2.0 m in y on paper_2019 case 1). The same part of the line sets `laydown_near_m`, whose "
             "tolerance is therefore wide (docs/MODEL_NOTES.md).", "",
             ]
    pick = table[table.case.str.startswith("paper") & (table.quantity == "energy_pickup_J")]
    if len(pick):
        lines += [f"The paper_2019 cases use its beta = 0.25, below the loss-free 1/2: that pick-up creates energy, "
                  f"{pick.tmm.min() / 1e3:+.0f} to {pick.tmm.max() / 1e3:+.0f} kJ per flight by the TMM ledger "
                  "(`energy_pickup_J`); the comparison is of the model as it stands, not of a physical pick-up "
                  "(baseline, beta = 0.5, is).", ""]
    lines += ["## Tolerances", "", "| quantity | measure | measured | tolerance |", "|---|---|---|---|"]
    lines += [f"| {q} | {k} | {m} | {t} |" for q, k, m, t in tolerance_table()]
    lines.append("")
    if step_study is not None:
        lines += ["## Is the reference converged in its step?", "",
                  "Exudyn at its cross-check step against half that step, same case: the reference's own error, "
                  "which bounds how closely any solver can be shown to agree with it.", "",
                  to_markdown(step_study), ""]
    if runs:
        lines += ["## Cases", "", "| case | description | TMM dt (s) | reference | reference dt (s) | reference wall time (s) |",
                  "|---|---|---|---|---|---|"]
        for cr in runs:
            for ref in cr.case.references:
                if ref in cr.runs:
                    r = cr.runs[ref]
                    lines.append(f"| {cr.case.name} | {cr.case.description} | {cr.runs['tmm'].dt:g} | {ref} | "
                                 f"{r.dt:g} | {r.wall_time_s:.1f} |")
        lines.append("")
    lines += ["## Headline", "", headline(table), "", "## Largest difference per quantity", "",
              "| reference | quantity | cases | largest difference (measure) | all pass |", "|---|---|---|---|---|"]
    keys = table.quantity.map(_quantity_key)
    for (ref, q), g in table.groupby([table.reference, keys], sort=False):
        worst = f"{g.kind.iloc[0]} {_fmt(g.measure.max())}".strip()
        lines.append(f"| {ref} | {q} | {g.case.nunique()} | {worst} | {'yes' if g.passed.all() else '**no**'} |")
    lines += ["", "## Table", "", to_markdown(table), ""]
    if timing_df is not None:
        slopes = fitted_slopes(timing_df)
        lines += ["## Cost per step against N (paper Fig. 3)", "",
                  "Validation chain, dt = 1e-3 s for every solver, wall time per step (fastest of 3 runs of "
                  "200 steps, time loop only); TMM without its kernel compile, on the CPU; Kane with OpenBLAS on one "
                  "thread. Fitted log-log slopes (N >= 100): " + ", ".join(f"{s} {v:.2f}" for s, v in slopes.items())
                  + ".", ""]
        piv = timing_df.pivot(index="n_segments", columns="solver", values="s_per_step")
        lines += ["| N | " + " | ".join(f"{c} (s/step)" for c in piv.columns) + " |",
                  "|---|" + "---|" * len(piv.columns)]
        for n, row in piv.iterrows():
            lines.append(f"| {n} | " + " | ".join(f"{v:.3g}" for v in row) + " |")
        lines.append("")
    for title, rel in (figures or {}).items():
        lines += [f"![{title}]({rel})", ""]
    return "\n".join(lines)


def headline(table: pd.DataFrame) -> str:
    """One sentence for the README: how closely TMM matches the references, and whether all rows pass."""
    parts = []
    chain = table[table.case.str.startswith("chain") & table.quantity.str.startswith("phi")]
    refs = [f"{name} to {chain[chain.reference == ref].abs_diff.max():.1e} rad"
            for ref, name in (("kane", "Kane"), ("exudyn", "Exudyn")) if (chain.reference == ref).any()]
    if refs:
        parts.append("on the validation chain TMM matches " + " and ".join(refs))
    flights = table[~table.case.str.startswith("chain")]
    if len(flights):
        q = flights.quantity.map(_quantity_key)
        worst = {k: flights.measure[q == k].max()
                 for k in ("range_m", "flight_time_s", "peak_tension_N", "laydown_far_m", "energy_ground_J")}
        parts.append(f"on {flights.case.nunique()} full flight(s) TMM matches Exudyn to {worst['range_m']:.1e} in range, "
                     f"{worst['flight_time_s']:.1e} in flight time, {worst['peak_tension_N']:.1e} in peak tension "
                     f"(relative), {worst['laydown_far_m']:.2g} m in the lay-down's far end and "
                     f"{worst['energy_ground_J']:.1e} of the motor's work in the ground's ledger term")
    n_fail = int((~table.passed).sum())
    verdict = "all rows pass" if n_fail == 0 else f"{n_fail} row(s) FAIL"
    text = "; ".join(parts) + f" ({verdict})."
    return text[0].upper() + text[1:] if parts else verdict
