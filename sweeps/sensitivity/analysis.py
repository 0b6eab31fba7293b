"""Sensitivity indices of a finished sobol or morris sweep, from its results table (SALib's estimators).

    result = analyze(table, defn)      # table: results.parquet of the sweep, one row per sim_id

Sobol: first-order S1 and total ST indices (S2 when the design has `second_order = true`),
each with a bootstrap confidence interval (`SALib.analyze.sobol`: Saltelli 2010's S1 and
Jansen's ST estimators). Morris: mu, mu* and sigma of the elementary effects, mu* with a
bootstrap interval (`SALib.analyze.morris`, in the unit cube: an effect is the output change
over a step of delta = p / (2 (p - 1)) of an input's quantile range). A `conf` column is the
half-width of the interval at `design.confidence`: the interval is value +- conf.

Runs that did not fly to their end are never dropped from the estimators: the Saltelli and
Morris designs pair rows (a run and the same run with one input changed), so a missing row
would bias every index it enters. A run whose status is 'diverged' or 'error' has no finite
value of any output; an output with a non-finite value in any run (those runs, or a quantity
that stays NaN, e.g. a lay-down when the line never fully deployed) is not analysed, and the
result says which output, how many runs, their statuses and their first sim_ids. An output
that is the same in every run has no variance to apportion and is reported the same way.
Where the model leaves a quantity undefined in a run that flew (peak_arrest_force_N is NaN
when the line never fully deployed: the rope never pulled), `design.nan_as` names the value
that NaN stands for (there 0 N); the result counts the runs it stood in for (`substituted`),
and diverged or failed runs still keep the output out.

An interval wider than MAX_WIDTH (0.1, the full width 2 conf; Morris: of mu* / the largest mu*)
gives a warning with the samples that would bring it under MAX_WIDTH: the intervals shrink
about as 1 / sqrt(N), so N (width / MAX_WIDTH)^2, a power of 2 for Sobol.

The Sobol design is checked too: Saltelli's estimators assume that an input's column in the
base matrix A is independent of its column in B, but few Sobol' points pair dimensions j and
j + D poorly (at N = 64 over 15 inputs, the last input's two columns correlate at r = -0.74).
An index is then off by about |r| times its value, which no bootstrap interval shows, so a
correlation above MAX_WIDTH / 2 gives a warning.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pandas as pd

from miclic import ScenarioError

from ..definition import SENSITIVITY_DESIGNS, SweepDefinition, design_runs
from ..design import points, salib_problem, saltelli_block, unit_sample

MAX_WIDTH = 0.1  # widest acceptable full interval (2 conf) of an index
FAILED = ("diverged", "error")  # statuses whose numbers are not a flight's result
SOBOL_COLUMNS = ("output", "input", "S1", "S1_conf", "ST", "ST_conf")
MORRIS_COLUMNS = ("output", "input", "mu", "mu_star", "mu_star_conf", "sigma", "mu_star_rel")
S2_COLUMNS = ("output", "input", "input_2", "S2", "S2_conf")


@dataclasses.dataclass
class SensitivityResult:
    """The indices of every analysed output and what kept the others out.

    indices: one row per (output, input), columns SOBOL_COLUMNS or MORRIS_COLUMNS.
    second_order: one row per (output, input pair), S2_COLUMNS (Sobol with second_order only).
    refused: output -> why it was not analysed. warnings: intervals wider than MAX_WIDTH.
    statuses: status -> number of runs. substituted: output -> (runs whose NaN was taken as
    design.nan_as's value, that value).
    """

    kind: str
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    samples: int
    n_runs: int
    confidence: float
    resamples: int
    indices: pd.DataFrame
    second_order: pd.DataFrame | None
    refused: dict[str, str]
    warnings: list[str]
    statuses: dict[str, int]
    substituted: dict[str, tuple[int, float]] = dataclasses.field(default_factory=dict)

    @property
    def analysed(self) -> tuple[str, ...]:
        return tuple(o for o in self.outputs if o not in self.refused)

    def table(self, output: str) -> pd.DataFrame:
        """The indices of one output, most important input first (by ST, or by mu*)."""
        df = self.indices[self.indices["output"] == output].drop(columns="output")
        key = "ST" if self.kind == "sobol" else "mu_star"
        return df.sort_values(key, ascending=False, kind="stable").reset_index(drop=True)


def analyze(table: pd.DataFrame, defn: SweepDefinition, outputs: tuple[str, ...] | None = None) -> SensitivityResult:
    """The sensitivity indices of a sobol or morris sweep's results table (see the module doc)."""
    if defn.design not in SENSITIVITY_DESIGNS:
        raise ScenarioError(f"design.kind = {defn.design!r} is invalid for a sensitivity analysis: must be "
                            "'sobol' or 'morris'")
    outputs = tuple(outputs or defn.options.outputs)
    missing = [o for o in outputs if o not in table.columns]
    if missing:
        raise ScenarioError(f"outputs = {missing[0]!r} is invalid: not a column of the results table")
    table = _check_rows(table, defn)
    status = table["status"].astype(str).to_numpy()
    failed = np.isin(status, FAILED)
    problem = salib_problem(defn)
    opts = defn.options
    rows, s2_rows, refused, warnings, substituted = [], [], {}, [], {}
    nan_as = dict(opts.nan_as)
    x_unit = unit_sample(defn) if defn.design == "morris" else None
    for out in outputs:
        y = pd.to_numeric(table[out], errors="coerce").to_numpy(dtype=float)
        if out in nan_as:
            fill = np.isnan(y) & ~failed
            if fill.any():
                y = np.where(fill, nan_as[out], y)
                substituted[out] = (int(fill.sum()), nan_as[out])
        bad = failed | ~np.isfinite(y)
        if bad.any():
            refused[out] = _failure_text(out, bad, status, table["sim_id"].to_numpy())
            continue
        if np.ptp(y) == 0.0:
            refused[out] = f"{out} is {y[0]:.6g} in every run: no variance to apportion"
            continue
        if defn.design == "sobol":
            from SALib.analyze import sobol
            si = sobol.analyze(problem, y, calc_second_order=opts.second_order, num_resamples=opts.resamples,
                               conf_level=opts.confidence, seed=defn.seed)
            for j, name in enumerate(problem["names"]):
                rows.append((out, name, si["S1"][j], si["S1_conf"][j], si["ST"][j], si["ST_conf"][j]))
            if opts.second_order:
                d = problem["num_vars"]
                for i in range(d):
                    for j in range(i + 1, d):
                        s2_rows.append((out, problem["names"][i], problem["names"][j], si["S2"][i, j],
                                        si["S2_conf"][i, j]))
        else:
            from SALib.analyze import morris
            si = morris.analyze(problem, x_unit, y, num_resamples=opts.resamples, conf_level=opts.confidence,
                                num_levels=opts.levels, seed=defn.seed)
            top = float(np.max(si["mu_star"]))
            for j, name in enumerate(problem["names"]):
                rows.append((out, name, si["mu"][j], si["mu_star"][j], si["mu_star_conf"][j], si["sigma"][j],
                             si["mu_star"][j] / top if top > 0 else math.nan))
    columns = SOBOL_COLUMNS if defn.design == "sobol" else MORRIS_COLUMNS
    indices = pd.DataFrame(rows, columns=list(columns))
    s2 = pd.DataFrame(s2_rows, columns=list(S2_COLUMNS)) if opts.second_order and defn.design == "sobol" else None
    for out in outputs:
        if out not in refused:
            warnings += _width_warnings(defn, out, indices[indices["output"] == out],
                                        None if s2 is None else s2[s2["output"] == out])
    if defn.design == "sobol":
        warnings = _design_warnings(defn) + warnings
    counts = {str(k): int(v) for k, v in pd.Series(status).value_counts().items()}
    return SensitivityResult(kind=defn.design, outputs=outputs, inputs=tuple(problem["names"]), samples=int(defn.samples),
                             n_runs=defn.n_runs, confidence=opts.confidence, resamples=opts.resamples, indices=indices,
                             second_order=s2, refused=refused, warnings=warnings, statuses=counts,
                             substituted=substituted)


def _check_rows(table: pd.DataFrame, defn: SweepDefinition) -> pd.DataFrame:
    """The table in sim_id order, checked to hold exactly the design's points (the estimators
    read rows by their position in the design)."""
    n = defn.n_runs
    table = table.sort_values("sim_id", kind="stable").reset_index(drop=True)
    ids = table["sim_id"].to_numpy()
    if len(ids) != n or not np.array_equal(ids, np.arange(n)):
        raise ScenarioError(f"results = {len(ids)} rows is invalid: a {defn.design} analysis needs every run of the "
                            f"design, sim_id 0 to {n - 1} (finish the sweep with --resume)")
    expected = points(defn)
    for col in defn.columns:
        a, b = table[col].to_numpy(), expected[col].to_numpy()
        same = (np.allclose(a.astype(float), b.astype(float), rtol=1e-9, atol=0.0)
                if a.dtype.kind in "fiu" and b.dtype.kind in "fiu" else bool((a == b).all()))
        if not same:
            raise ScenarioError(f"results column {col!r} is invalid: its values are not this design's points "
                                "(another sweep definition, or another SALib/scipy version drew them)")
    return table


def design_correlations(defn: SweepDefinition) -> np.ndarray:
    """Per input, the correlation of its column in the Sobol design's A and B matrices."""
    u, d, step = unit_sample(defn), len(defn.axes), saltelli_block(defn)
    a, b = u[0::step], u[step - 1::step]
    return np.array([np.corrcoef(a[:, j], b[:, j])[0, 1] for j in range(d)])


def _design_warnings(defn: SweepDefinition) -> list[str]:
    r = design_correlations(defn)
    bad = [(abs(x), x, name) for x, name in zip(r, defn.columns) if abs(x) > MAX_WIDTH / 2]
    if not bad:
        return []
    shown = ", ".join(f"{name} (r = {x:+.2f})" for _, x, name in sorted(bad, reverse=True))
    return [f"design: the A and B columns of {shown} are correlated at N = {defn.samples}: their indices can be off "
            f"by about |r| times their value, which the intervals do not show; use a larger N (samples)"]


def _failure_text(out: str, bad: np.ndarray, status: np.ndarray, sim_ids: np.ndarray) -> str:
    by_status = pd.Series(status[bad]).value_counts()
    shown = ", ".join(f"{v} {k}" for k, v in by_status.items())
    first = ", ".join(str(int(i)) for i in sim_ids[bad][:8]) + (", ..." if bad.sum() > 8 else "")
    return (f"{int(bad.sum())} of {len(bad)} runs have no finite {out} ({shown}; sim_id {first}): not analysed, "
            "as the estimators need every run of the design")


def _width_warnings(defn: SweepDefinition, out: str, df: pd.DataFrame, s2: pd.DataFrame | None) -> list[str]:
    """One line per output whose widest interval is wider than MAX_WIDTH, with the samples needed."""
    if defn.design == "sobol":
        cand = [(2 * r.S1_conf, f"S1 of {r.input}", r.S1, r.S1_conf) for r in df.itertuples()]
        cand += [(2 * r.ST_conf, f"ST of {r.input}", r.ST, r.ST_conf) for r in df.itertuples()]
        if s2 is not None:
            cand += [(2 * r.S2_conf, f"S2 of {r.input} x {r.input_2}", r.S2, r.S2_conf) for r in s2.itertuples()]
    else:
        top = float(df["mu_star"].max())
        cand = [(2 * r.mu_star_conf / top, f"mu* / max mu* of {r.input}", r.mu_star / top, r.mu_star_conf / top)
                for r in df.itertuples()]
    cand = [c for c in cand if math.isfinite(c[0])]
    wide = [c for c in cand if c[0] > MAX_WIDTH]
    if not wide:
        return []
    width, what, value, conf = max(wide)
    n = int(defn.samples)
    factor = (width / MAX_WIDTH) ** 2
    if defn.design == "sobol":
        need = 2 ** math.ceil(math.log2(n * factor))
        unit = f"samples = {need} (N; {design_runs('sobol', need, defn.options, defn.axes)} runs)"
    else:
        need = math.ceil(n * factor)
        unit = f"samples = {need} trajectories ({design_runs('morris', need, defn.options, defn.axes)} runs)"
    return [f"{out}: {len(wide)} interval{'s' if len(wide) > 1 else ''} wider than {MAX_WIDTH:g}, the widest "
            f"{what} = {value:.3f} +- {conf:.3f} (width {width:.3f}); intervals shrink about as 1/sqrt(N), so about "
            f"{unit} instead of {n} would bring it under {MAX_WIDTH:g}"]


def describe(result: SensitivityResult) -> dict[str, Any]:
    """JSON-ready summary of a result (design, statuses, refused outputs, warnings)."""
    return {"kind": result.kind, "samples": result.samples, "n_runs": result.n_runs, "inputs": list(result.inputs),
            "outputs": list(result.outputs), "analysed": list(result.analysed), "refused": result.refused,
            "warnings": result.warnings, "statuses": result.statuses,
            "substituted": {o: {"runs": n, "value": v} for o, (n, v) in result.substituted.items()},
            "confidence": result.confidence, "resamples": result.resamples, "max_width": MAX_WIDTH}
