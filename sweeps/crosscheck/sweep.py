"""`miclic sweep --crosscheck K`: Exudyn on K sweep points against their TMM rows.

The points are spread over the design order, and runs whose TMM status is not `ok` (diverged,
t_max) are always among them: a TMM run that wrongly diverges or times out must be compared too.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np
import pandas as pd

from miclic import ScenarioError

from .compare import TABLE_COLUMNS, compare_flight_summaries
from .report import to_markdown
from .runs import run_exudyn

log = logging.getLogger(__name__)


def pick_points(table: pd.DataFrame, k: int, seed: int = 0) -> pd.DataFrame:
    """k rows of the results table: up to half of them (at least one, if any) from the runs whose
    status is not 'ok', the rest one at random from each of equal slices of the design order."""
    n = len(table)
    if not 1 <= k <= n:
        raise ScenarioError(f"--crosscheck = {k!r} is invalid: must be between 1 and the {n} runs of the sweep")
    rng = np.random.default_rng(seed)
    not_ok = np.flatnonzero(table["status"].to_numpy() != "ok")
    n_bad = min(len(not_ok), max(1, k // 2)) if len(not_ok) else 0
    bad = sorted(rng.choice(not_ok, size=n_bad, replace=False).tolist()) if n_bad else []
    rest = np.setdiff1d(np.arange(n), bad).tolist()
    edges = np.linspace(0, len(rest), k - n_bad + 1)
    good = [rest[min(int(math.floor(lo + rng.random() * (hi - lo))), len(rest) - 1)]
            for lo, hi in zip(edges[:-1], edges[1:]) if hi > lo]
    return table.iloc[sorted(set(bad) | set(good))]


def crosscheck_sweep(defn, table: pd.DataFrame, k: int, out_dir=None) -> int:
    """Run the Exudyn reference on k sweep points and compare every summary output with TMM's row.

    Writes crosscheck_sweep.csv/.md in out_dir; returns 1 if any row fails or none was compared
    (points that run to rest are skipped: not comparable point by point), else 0."""
    from ..design import build_scenarios

    sub = pick_points(table, k)
    cols = list(defn.columns)
    scenarios = build_scenarios(defn, sub[cols])
    rows = []
    for (sim_id, trow), sc in zip(sub.iterrows(), scenarios):
        if sc.integration.end == "rest":  # before the reference flies: its result would be thrown away
            log.warning("sim %s runs to rest: not compared point by point (docs/MODEL.md 5)", sim_id)
            continue
        log.info("sweep cross-check: sim %s (TMM status %s) with Exudyn", sim_id, trow["status"])
        ex = run_exudyn(sc, history=False)
        name = f"sim {sim_id} (" + ", ".join(f"{c}={trow[c]}" for c in cols) + ")"
        rows += compare_flight_summaries(name, trow.to_dict(), ex.summary, "exudyn", math.nan, ex.wall_time_s)
    out = pd.DataFrame(rows, columns=TABLE_COLUMNS)
    if out_dir is not None:
        d = Path(out_dir)
        d.mkdir(parents=True, exist_ok=True)
        out.to_csv(d / "crosscheck_sweep.csv", index=False)
        (d / "crosscheck_sweep.md").write_text(to_markdown(out) + "\n", encoding="utf-8")
    if out.empty:  # nothing compared is not a pass
        print("sweep cross-check: no point was compared (every one runs to rest, docs/MODEL.md 5)")
        return 1
    print(to_markdown(out))
    return 0 if bool(out.passed.all()) else 1
