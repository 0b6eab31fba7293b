"""The lane study's files, written into its output directory:

    lane/probability.csv       one row: n_runs, cleared, P, P_low, P_high, confidence, the
                               failures per reason (n_not_ok, n_not_fully_out, n_off_lane,
                               n_short), max_offset_m, min_far_m
    lane/probability.md        P and its interval, the criterion and its source, the failures,
                               the inputs' distributions, the sampling, the convergence table
    lane/convergence.csv       P and its interval over the first n runs, n = 25, 50, 100, ... all
    lane/topview.parquet       the explosive section's points at the end of the first
                               lane.topview_runs runs, flown again (sweeps.lane_probability.topview)
    figures/lane_convergence.png, figures/lane_topview.png

Everything but the top view's flights comes from the stored results table, so it can be
rewritten without flying (`miclic sweep --from-table`: the top view is redrawn from
lane/topview.parquet where it exists).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from miclic import ScenarioError

from ..definition import SweepDefinition
from ..design import inputs_table
from ..envelope import markdown_table
from ..storage import results_with_definition
from .analysis import REASONS, LaneProbability, describe_far, lane_probability, outcomes
from .figures import plot_convergence, plot_topview

TOPVIEW = "topview.parquet"
#: Largest difference between a re-flown lay-down offset and the table's before the report warns, m.
REFLY_TOL_M = 1e-6

REASON_MEANING = {
    "not ok": "the run did not land (status other than 'ok')",
    "not fully out": "the explosive section never lay fully out (no lay-down)",
    "off lane": "largest sideways offset laydown_offset_max_abs_m over the lane limit",
    "short": "far end laydown_far_m short of the target",
}


def write_lane_probability(results: pd.DataFrame | str | Path, out_dir: str | Path,
                           defn: SweepDefinition | None = None, *, fly: bool = True,
                           arch: str | None = None) -> tuple[LaneProbability, dict[str, Path]]:
    """The lane probability of a study's results (a table with its definition, or a stored
    results.parquet / sweep directory) and the files above in out_dir. fly: fly the first
    lane.topview_runs runs again for the top view (else redraw it from lane/topview.parquet, if
    there is one). Returns the result and the paths written."""
    df, defn = results_with_definition(results, defn, "write_lane_probability")
    if defn.lane is None:
        raise ScenarioError(f"sweep '{defn.name}' has no [lane] table: it is not a lane-probability study")
    spec = defn.lane
    df = df.sort_values("sim_id").reset_index(drop=True) if "sim_id" in df.columns else df
    result = lane_probability(df, spec)
    out_dir = Path(out_dir)
    ldir, fdir = out_dir / "lane", out_dir / "figures"
    ldir.mkdir(parents=True, exist_ok=True)
    paths = {"probability.csv": ldir / "probability.csv", "convergence.csv": ldir / "convergence.csv",
             "probability.md": ldir / "probability.md"}
    result.table().to_csv(paths["probability.csv"], index=False)
    result.convergence.to_csv(paths["convergence.csv"], index=False)
    paths["lane_convergence.png"] = fdir / "lane_convergence.png"
    iv = result.interval
    fig = plot_convergence(result.convergence, spec.confidence, path=paths["lane_convergence.png"],
                           title=f"sweep '{defn.name}': P = {iv.p:.3f} [{iv.low:.3f}, {iv.high:.3f}] over {iv.n} runs")
    plt.close(fig)

    stored = [ldir / TOPVIEW]
    if not isinstance(results, pd.DataFrame):  # --from-table into another folder: the study's own top view
        src = Path(results)
        stored.append((src if src.is_dir() else src.parent) / "lane" / TOPVIEW)
    lines, refly = _topview_lines(defn, stored, spec.topview_runs, fly, arch)
    if lines is not None:
        paths[TOPVIEW] = ldir / TOPVIEW
        ids = df["sim_id"] if "sim_id" in df.columns else pd.Series(df.index)
        outcome = pd.Series(outcomes(df, spec).to_numpy(), index=ids.to_numpy())
        shown = lines["sim_id"].nunique()
        paths["lane_topview.png"] = fdir / "lane_topview.png"
        fig = plot_topview(lines, outcome, spec.max_offset_m, spec.min_far_m, path=paths["lane_topview.png"],
                           title=f"sweep '{defn.name}': the first {shown} of {iv.n} lay-downs {defn.laydown_state()}, seen from above")
        plt.close(fig)
        refly = refly or _refly_check(df, lines)
    paths["probability.md"].write_text(markdown(result, defn, lines, refly), encoding="utf-8")
    return result, paths


def _topview_lines(defn, paths: list[Path], n: int, fly: bool, arch) -> tuple[pd.DataFrame | None, str]:
    """The top view's lines: flown again into paths[0] (fly), else read from the first of paths there is."""
    if n == 0:
        return None, "no top view (lane.topview_runs = 0)"
    if fly:
        from .topview import fly_topview
        lines = fly_topview(defn, min(n, defn.n_runs), arch=arch)
        lines.to_parquet(paths[0], index=False)
        return lines, ""
    for path in paths:
        if path.is_file():
            lines = pd.read_parquet(path)
            if path != paths[0]:
                lines.to_parquet(paths[0], index=False)
            return lines, ""
    return None, f"no top view: {paths[-1]} is not there (the study's own run writes it)"


def _refly_check(df: pd.DataFrame, lines: pd.DataFrame) -> str:
    """Whether the runs flown again for the top view are the table's (the same lay-down offset)."""
    again = lines.groupby("sim_id")["laydown_offset_max_abs_m"].first()
    table = df.set_index("sim_id")["laydown_offset_max_abs_m"].reindex(again.index)
    both = again.notna() & table.notna()
    same_nan = bool((again.isna() == table.isna()).all())
    diff = float(np.max(np.abs(again[both] - table[both]))) if both.any() else 0.0
    if same_nan and diff <= REFLY_TOL_M:
        return (f"The {len(again)} runs flown again for the top view give the table's lay-down offsets "
                f"(largest difference {diff:.2g} m).")
    return (f"WARNING: the runs flown again for the top view differ from the table (largest offset difference "
            f"{diff:.3g} m{'' if same_nan else ', and a lay-down missing in one of them'}): the top view may not "
            "show the table's runs")


def markdown(result: LaneProbability, defn: SweepDefinition, lines: pd.DataFrame | None, refly: str) -> str:
    """The report page."""
    iv, spec = result.interval, result.spec
    conf = f"{spec.confidence:.0%}"
    lines_md = [f"# The chance of a clear lane: sweep '{defn.name}'", "",
                f"**P = {iv.p:.4f}, {conf} Wilson interval [{iv.low:.4f}, {iv.high:.4f}]**: {iv.k} of {iv.n} runs "
                "cleared the lane.", "",
                f"A run clears the lane when it landed (status 'ok'), its explosive section lay fully out, its largest "
                f"sideways offset is at most {spec.max_offset_m:g} m and its {describe_far(spec)} "
                "(`sweeps.lane.lane_cleared`).", "", f"Source of the criterion: {spec.source}", "",
                "## Failures", "", "Each failed run is counted once, under the first reason it fails, in this order.", ""]
    fails = pd.DataFrame([{"reason": r, "runs": result.counts[r], "share": result.counts[r] / iv.n,
                           "meaning": REASON_MEANING[r]} for r in REASONS])
    lines_md += [markdown_table(fails, digits=3), ""]
    lines_md += ["## Inputs", "", f"Base scenario '{defn.base}'" + (
        ", with " + ", ".join(f"`{k}` = {v!r}" for k, v in defn.fixed) if defn.fixed else "") + ".", "",
        markdown_table(inputs_table(defn)), ""]
    lines_md += ["## Sampling and the interval", "", sampling_note(defn), ""]
    lines_md += ["## Convergence", "", markdown_table(result.convergence, digits=4), "",
                 "![convergence](../figures/lane_convergence.png)", ""]
    lines_md += ["## Top view", ""]
    if lines is None:
        lines_md += [refly, ""]
    else:
        lines_md += [f"The first {lines['sim_id'].nunique()} runs, flown again with their line shapes "
                     "(`sweeps.lane_probability.topview`): the explosive section at the run's end. " + refly, "",
                     "![top view](../figures/lane_topview.png)", ""]
    return "\n".join(lines_md)


def sampling_note(defn: SweepDefinition) -> str:
    """Why the iid Wilson interval holds for the study's Latin hypercube."""
    n = defn.n_runs
    factor = n / (n - 1) if n > 1 else math.inf
    return (f"The {n} points are a Latin hypercube (`scipy.stats.qmc.LatinHypercube`, seed {defn.seed}, through "
            "`sweeps.design`): each input's range is cut into n strata of equal probability with one point in "
            "each, mapped through the input's quantile function. The interval is the Wilson score interval of "
            "independent trials. For a Latin hypercube of n points the variance of a sample mean of any "
            "square-integrable output, the cleared fraction included, is at most sigma^2 / (n - 1), n / (n - 1) "
            f"= {factor:.4f} times that of n independent runs (Owen 1997, SIAM J. Numer. Anal. 34(5); Owen, "
            "Monte Carlo theory, methods and examples, Proposition 10.4), and less where the output is near "
            "additive in the inputs; a bounded output's mean is asymptotically normal (Owen 1992, Loh 1996). "
            "So the interval is at worst too narrow by the factor sqrt(n / (n - 1)) on its width "
            f"({math.sqrt(factor):.4f} here), and wider than it needs to be where the output is near additive. The convergence "
            "rows for fewer runs use the first n' runs in sim_id order: a Latin hypercube's rows are exchangeable, "
            "so the same bound gives their variance at most (1 + (n' - 1) / (n - 1)^2) <= n / (n - 1) times "
            "that of n' independent runs.")
