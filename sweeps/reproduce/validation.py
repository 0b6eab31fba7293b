"""The paper's validation chain (section 3.1): cost per step against N (Fig. 3) and the angles of
segments 1 and 50 for N = 100 (Fig. 4), with TMM and the Kane and Exudyn references.

Reuses `sweeps.crosscheck` (its timing loop, solver wrappers and chain scenario). A reference
that cannot be imported is skipped and named in `skipped`, so the reproduction still runs.
"""

from __future__ import annotations

import importlib
import logging
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

import miclic
from sweeps import crosscheck as cc

log = logging.getLogger(__name__)

REFERENCE_MODULES = {"kane": "reference_kane", "exudyn": "reference_exudyn"}


def available(solver: str) -> bool:
    """True if the solver's package imports (TMM always counts as available)."""
    mod = REFERENCE_MODULES.get(solver)
    if mod is None:
        return True
    try:
        importlib.import_module(mod)
        return True
    except ImportError as exc:  # e.g. exudyn not installed
        log.warning("%s not available (%s): skipped", solver, exc)
        return False


@dataclass
class Timing:
    """table: crosscheck.timing rows (solver, n_segments, steps, wall_s, s_per_step);
    slopes: fitted log-log slope per solver (N >= n_min); skipped: solvers not run."""

    table: pd.DataFrame
    slopes: dict[str, float]
    skipped: list[str] = field(default_factory=list)
    t_max: float = 0.0
    repeats: int = 1
    n_min: int = 25  # slopes fitted over N >= n_min


def timing(ns, t_max: float, repeats: int, solvers=("tmm", "tmm_batch", "kane", "exudyn"), batch: int = 16,
           arch: str | None = None, progress=None) -> Timing:
    """Wall time per step against N (paper Fig. 3), fastest of `repeats` runs of t_max seconds."""
    run = [s for s in solvers if available(s)]
    df = cc.timing(ns, t_max=t_max, batch=batch, solvers=tuple(run), arch=arch, repeats=repeats, progress=progress)
    n_min = 25 if sum(n >= 25 for n in ns) >= 2 else min(ns)
    return Timing(df, cc.fitted_slopes(df, n_min=n_min), [s for s in solvers if s not in run], t_max, repeats, n_min)


@dataclass
class Chain:
    """histories: {solver: DataFrame with t, phi_1, phi_50}; wall_s and dt_s per solver;
    max_diff_rad: {(solver, column): max over common samples of |solver - tmm|}."""

    n: int
    t_max: float
    histories: dict[str, pd.DataFrame]
    wall_s: dict[str, float]
    dt_s: dict[str, float]
    max_diff_rad: dict[tuple[str, str], float]
    skipped: list[str] = field(default_factory=list)
    ks: tuple[int, ...] = (1, 50)


def chain_scenario(n: int, t_max: float) -> miclic.Scenario:
    """The validation chain of n rods, run for t_max seconds, phi_1 and phi_50 recorded."""
    sc = cc.chain_case(n).scenario
    return miclic.apply_overrides(sc, {"integration.t_max": t_max})


def chain_angles(n: int = 100, t_max: float = 2.0, references=("kane", "exudyn"), exudyn_dt: float = 2.5e-4,
                 arch: str | None = None) -> Chain:
    """phi_1 and phi_50 (phi_n if n < 50) of the validation chain from TMM and each available reference."""
    sc = chain_scenario(n, t_max)
    ks = tuple(sc.outputs.phi_segments)
    runs = {"tmm": cc.run_tmm(sc, arch=arch)}
    skipped = []
    for ref in references:
        if not available(ref):
            skipped.append(ref)
            continue
        t0 = time.perf_counter()
        log.info("validation chain N=%d: %s", n, ref)
        if ref == "kane":
            with cc.blas_threads(1):  # the dense solve thrashes on a busy machine with more threads
                runs[ref] = cc.run_kane(sc)
        else:
            runs[ref] = cc.run_exudyn(sc, dt=exudyn_dt)
        log.info("  %s took %.1f s", ref, time.perf_counter() - t0)
    diffs = {}
    for name, r in runs.items():
        if name == "tmm":
            continue
        for k in ks:
            d, _, _ = cc.max_history_difference(runs["tmm"].history, r.history, f"phi_{k}")
            diffs[(name, f"phi_{k}")] = d
    return Chain(n, t_max, {k: r.history for k, r in runs.items()}, {k: r.wall_time_s for k, r in runs.items()},
                 {k: r.dt for k, r in runs.items()}, diffs, skipped, ks)

