"""How the paper's numbers move with the inputs it does not give, and which values come closest.

Three sets, each one batched TMM call (`tmm_taichi.simulate_batch`) over all paper cases:

    oat = sensitivity.run_set(sensitivity.oat_variants(PARAMETERS))       # one at a time
    lhs = sensitivity.run_set(sensitivity.lhs_variants(PARAMETERS, 32, seed=1))
    fine = sensitivity.run_set(sensitivity.lhs_variants(PARAMETERS, 16, seed=2, around=best_row, shrink=0.2))

Each result row is one variant: its parameter values, the metrics of `metrics.metrics` and the
normalised distance to the paper (`distance`): the root mean square over the paper's 15 scalar
numbers of (ours - paper) / scale, with the scales in SCALES (a number that is missing, e.g. the
line never fully out, counts MISSING_TERM scales).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

import miclic
from miclic.loader import get_value

from ..design import unit_latin_hypercube
from . import metrics as M
from . import paper

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Parameter:
    """An input the paper does not give: dotted scenario key, label with unit, search box
    [low, high] and the values tried one at a time."""

    key: str
    label: str
    low: float
    high: float
    oat_values: tuple[float, ...]


PARAMETERS: tuple[Parameter, ...] = (
    Parameter("pullout.beta", "pick-up factor beta [1]", 0.10, 0.60, (0.15, 0.35, 0.45)),
    Parameter("line.sections[0].diameter", "explosive line diameter [m]", 0.04, 0.15, (0.04, 0.10, 0.15)),
    Parameter("line.cn", "line cross-flow drag C_n [1]", 0.6, 2.0, (0.6, 2.0)),
    Parameter("line.ct", "line skin friction C_t [1]", 0.0, 0.15, (0.0, 0.06, 0.12)),
    Parameter("rocket_aero.cd0", "rocket zero-lift drag C_D0 [1]", 0.2, 1.0, (0.2, 1.0)),
    Parameter("rocket_aero.cla", "rocket lift slope C_La [1/rad]", 0.0, 6.0, (0.0, 6.0)),
    Parameter("rocket_aero.cma", "rocket moment slope C_ma [1/rad]", 0.0, 15.0, (0.0, 15.0)),
)
#: A small set for the quick run.
QUICK_PARAMETERS: tuple[Parameter, ...] = (
    Parameter("pullout.beta", "pick-up factor beta [1]", 0.10, 0.60, (0.40,)),
    Parameter("line.ct", "line skin friction C_t [1]", 0.0, 0.15, (0.10,)),
)

#: Scale of each kind of number in the distance: an error of one scale counts 1.
SCALES = {"segments_at_burnout": 2.0, "full_deployment_time_s": 0.05, "vy_at_full_deployment_mps": 0.5,
          "tension_N": 1e3}
MISSING_TERM = 10.0
#: Groups of the paper's numbers, for the per-group distances.
GROUPS = {"segments": "segments_at_burnout", "deployment_time": "full_deployment_time_s",
          "vy": "vy_at_full_deployment_mps", "tension": "tension"}


def _scale(name: str) -> float:
    if "tension" in name:
        return SCALES["tension_N"]
    return SCALES[name.rsplit("_c", 1)[0]]


def distance_terms(m: Mapping[str, float]) -> dict[str, float]:
    """(ours - paper) / scale for each of the paper's scalar numbers (MISSING_TERM if ours is NaN)."""
    out = {}
    for name, p in paper.targets().items():
        o = m.get(name, math.nan)
        out[name] = MISSING_TERM if o is None or math.isnan(o) else (o - p) / _scale(name)
    return out


def distance(m: Mapping[str, float], group: str | None = None) -> float:
    """RMS of the distance terms, over all numbers or one GROUPS group."""
    terms = distance_terms(m)
    if group is not None:
        terms = {k: v for k, v in terms.items() if GROUPS[group] in k}
    return float(np.sqrt(np.mean(np.square(list(terms.values())))))


# -- variants -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Variant:
    """A set of overrides applied to every case (`values`), plus per-case extras (`per_case`)."""

    name: str
    values: dict[str, float] = field(default_factory=dict)
    per_case: dict[int, dict] = field(default_factory=dict)


def baseline_value(key: str, scenario: miclic.Scenario | None = None) -> float:
    """The shipped paper_2019 value (or `scenario`'s) of a dotted key such as 'line.sections[0].diameter'."""
    return float(get_value(scenario or miclic.load_scenario("paper_2019"), key))


def oat_variants(params: Sequence[Parameter], printed_burn: bool = True) -> list[Variant]:
    """The baseline, each parameter's oat_values one at a time, and (printed_burn) the propellant
    burned as Table 1's printed rates integrate (13.5 kg in case 3, 16.5 kg in case 4)."""
    out = [Variant("baseline")]
    for p in params:
        for v in p.oat_values:
            out.append(Variant(f"{p.key}={v:g}", {p.key: float(v)}))
    if printed_burn:
        per = {k: {"rocket.propellant_mass": kg} for k, kg in paper.PRINTED_RATE_BURNED_KG.items() if kg != 15.0}
        out.append(Variant("burned mass as Table 1's rates", per_case=per))
    return out


def lhs_variants(params: Sequence[Parameter], n: int, seed: int, around: Mapping[str, float] | None = None,
                 shrink: float = 0.2, prefix: str = "lhs") -> list[Variant]:
    """n Latin-hypercube points (the sweeps' one hypercube, `sweeps.design`) in the parameters'
    boxes; with `around`, in boxes of +-shrink x (high - low) about those values, clipped to the
    full box."""
    unit = unit_latin_hypercube(n, len(params), seed)
    out = []
    cols = {}
    for j, p in enumerate(params):
        lo, hi = p.low, p.high
        if around is not None:
            half = shrink * (p.high - p.low)
            lo, hi = max(p.low, around[p.key] - half), min(p.high, around[p.key] + half)
        cols[p.key] = lo + unit[:, j] * (hi - lo)
    for i in range(n):
        out.append(Variant(f"{prefix}{i}", {k: float(round(v[i], 5)) for k, v in cols.items()}))
    return out


# -- running --------------------------------------------------------------------------------------
def run_set(variants: Sequence[Variant], cases=paper.CASES, t_max: float = 6.0, arch: str | None = None) -> pd.DataFrame:
    """Fly every variant on every case in one batch; one row per variant (its values, metrics and
    distances). Histories are kept only for cases 2 and 4 (the tension numbers)."""
    import tmm_taichi

    base = {k: miclic.load_scenario("paper_2019", {"thrust.case": k, "integration.t_max": t_max}) for k in cases}
    scenarios, index, hist_idx = [], [], []
    for vi, var in enumerate(variants):
        for k in cases:
            scenarios.append(miclic.apply_overrides(base[k], {**var.values, **var.per_case.get(k, {})}))
            if k in (2, 4):
                hist_idx.append(len(index))
            index.append((vi, k))
    log.info("sensitivity: %d variants x %d cases = %d runs", len(variants), len(cases), len(scenarios))
    res = tmm_taichi.simulate_batch(scenarios, history=hist_idx, arch=arch)
    rows = res.summary.to_dict(orient="records")
    out = []
    for vi, var in enumerate(variants):
        summ = {k: rows[j] for j, (v, k) in enumerate(index) if v == vi}
        hists = {k: res.histories[j] for j, (v, k) in enumerate(index) if v == vi and j in res.histories}
        m = M.metrics(summ, hists)
        row = {"variant": var.name, **{f"value:{k}": v for k, v in var.values.items()}, **m,
               "n_diverged": sum(s["status"] == "diverged" for s in summ.values()), "distance": distance(m)}
        for g in GROUPS:
            row[f"distance_{g}"] = distance(m, g)
        out.append(row)
    df = pd.DataFrame(out)
    df.attrs["wall_s"] = res.wall_s
    df.attrs["runs"] = len(scenarios)
    return df


def full_values(row: Mapping, params: Sequence[Parameter]) -> dict[str, float]:
    """Every parameter's value in a result row (the baseline where the row does not set it)."""
    return {p.key: (row[f"value:{p.key}"] if f"value:{p.key}" in row and not _isnan(row[f"value:{p.key}"])
                    else baseline_value(p.key)) for p in params}


def _isnan(x) -> bool:
    return isinstance(x, float) and math.isnan(x)


@dataclass
class Sensitivity:
    """oat: one-at-a-time rows (first the baseline); search: LHS + refinement rows; params; runs; wall_s."""

    params: tuple[Parameter, ...]
    oat: pd.DataFrame
    search: pd.DataFrame
    runs: int
    wall_s: float
    seed: int

    @property
    def baseline(self) -> pd.Series:
        return self.oat.iloc[0]

    @property
    def best(self) -> pd.Series:
        """The evaluated variant (any set) with the smallest distance to the paper."""
        both = pd.concat([self.oat, self.search], ignore_index=True)
        return both.loc[both["distance"].idxmin()]

    def best_by_group(self, group: str) -> pd.Series:
        both = pd.concat([self.oat, self.search], ignore_index=True)
        return both.loc[both[f"distance_{group}"].idxmin()]


def run_sensitivity(params: Sequence[Parameter] = PARAMETERS, n_lhs: int = 32, n_refine: int = 16, seed: int = 1,
                    t_max: float = 6.0, shrink: float = 0.2, arch: str | None = None, progress=None) -> Sensitivity:
    """OAT set, then a seeded LHS over the boxes, then an LHS refinement about the best point so far."""
    params = tuple(params)
    oat = run_set(oat_variants(params), t_max=t_max, arch=arch)
    runs, wall = oat.attrs["runs"], oat.attrs["wall_s"]
    if progress:
        progress(f"one-at-a-time set: {runs} runs")
    parts = []
    if n_lhs:
        lhs = run_set(lhs_variants(params, n_lhs, seed), t_max=t_max, arch=arch)
        runs, wall = runs + lhs.attrs["runs"], wall + lhs.attrs["wall_s"]
        parts.append(lhs)
        if progress:
            progress(f"Latin hypercube: {lhs.attrs['runs']} runs")
    if n_refine:
        pool = pd.concat([oat, *parts], ignore_index=True)
        centre = full_values(pool.loc[pool["distance"].idxmin()], params)
        fine = run_set(lhs_variants(params, n_refine, seed + 1, around=centre, shrink=shrink, prefix="refine"),
                       t_max=t_max, arch=arch)
        runs, wall = runs + fine.attrs["runs"], wall + fine.attrs["wall_s"]
        parts.append(fine)
        if progress:
            progress(f"refinement: {fine.attrs['runs']} runs")
    search = pd.concat(parts, ignore_index=True) if parts else oat.iloc[0:0]
    return Sensitivity(params, oat, search, runs, wall, seed)
