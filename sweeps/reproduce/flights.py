"""The four paper_2019 flights (Table 1 thrust cases) with the TMM solver, in one batch."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
import pandas as pd

import miclic

from . import paper


@dataclass
class Flights:
    """summaries: {case: summary dict}; histories: {case: history DataFrame};
    snapshots: {case: {"burnout" | "full_deployment": (n+1, 4) array of x, y (m), vx, vy (m/s)}};
    wall_s: kernel wall time, s."""

    summaries: dict[int, dict]
    histories: dict[int, pd.DataFrame]
    snapshots: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)
    wall_s: float = 0.0


def paper_scenario(case: int, overrides: Mapping | None = None) -> miclic.Scenario:
    """paper_2019 with thrust case `case` and dotted-key overrides."""
    return miclic.load_scenario("paper_2019", {**(overrides or {}), "thrust.case": case})


def run_flights(cases=paper.CASES, overrides: Mapping | None = None, arch: str | None = None) -> Flights:
    """Fly the paper cases in one TMM batch, with histories and line snapshots."""
    import tmm_taichi

    cases = list(cases)
    res = tmm_taichi.simulate_batch([paper_scenario(k, overrides) for k in cases], history=True, arch=arch)
    rows = res.summary.to_dict(orient="records")
    return Flights(summaries={k: rows[i] for i, k in enumerate(cases)},
                   histories={k: res.histories[i] for i, k in enumerate(cases)},
                   snapshots={k: res.snapshots.get(i, {}) for i, k in enumerate(cases)}, wall_s=res.wall_s)
