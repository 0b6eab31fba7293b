"""Fixed-step RK4 of the Kane chain from a `miclic.Scenario` of kind "pinned_chain"."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

import miclic
from miclic.errors import ScenarioError
from miclic.outputs import SUMMARY_KEYS, phi_column

from .equations import ChainModel, KaneChain


@dataclass
class KaneResult:
    """summary: dict with miclic.SUMMARY_KEYS; history: DataFrame `t` (s) and `phi_<k>` (rad);
    wall_time_s: integration wall time (s); n_steps: RK4 steps taken."""

    summary: dict
    history: pd.DataFrame
    wall_time_s: float
    n_steps: int


def chain_model(scenario: miclic.Scenario) -> ChainModel:
    """The chain's rod masses (kg), length (m) and gravity (m/s^2) from the scenario."""
    if scenario.kind != "pinned_chain":
        raise ScenarioError(f"kind = {scenario.kind!r} is invalid for reference_kane: must be 'pinned_chain'")
    lam, _ = scenario.line.segment_properties()
    ls = scenario.line.segment_length
    return ChainModel(np.asarray(lam, float) * ls, ls, scenario.environment.gravity)


def simulate(scenario: miclic.Scenario, history: bool = True, n_steps: int | None = None) -> KaneResult:
    """Integrate the validation chain (all rods along +x, at rest) with RK4 at `integration.dt`.

    n_steps (optional) overrides round(t_max / dt), for timing runs. The energy drift
    max |E - E0| / (total weight x total length) is checked at every step.
    """
    model = chain_model(scenario)
    eq = KaneChain(model)
    dt = scenario.integration.dt
    steps = int(round(scenario.integration.t_max / dt)) if n_steps is None else int(n_steps)
    every = scenario.outputs.history_every
    ks = scenario.outputs.phi_segments
    n = model.n
    phi = np.zeros(n)
    om = np.zeros(n)
    e0 = eq.energy(phi, om)
    scale = model.gravity * float(model.masses.sum()) * model.length * n
    drift = 0.0
    rows = []

    def sample(k, phi):
        rows.append([k * dt, *(phi[s - 1] for s in ks)])

    if history:
        sample(0, phi)
    status = "t_max"
    t0 = time.perf_counter()
    for k in range(1, steps + 1):
        a1 = eq.accelerations(phi, om)
        p2, o2 = phi + 0.5 * dt * om, om + 0.5 * dt * a1
        a2 = eq.accelerations(p2, o2)
        p3, o3 = phi + 0.5 * dt * o2, om + 0.5 * dt * a2
        a3 = eq.accelerations(p3, o3)
        p4, o4 = phi + dt * o3, om + dt * a3
        a4 = eq.accelerations(p4, o4)
        phi = phi + dt / 6.0 * (om + 2 * o2 + 2 * o3 + o4)
        om = om + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(om))):
            status = "diverged"
            break
        if scale > 0:
            drift = max(drift, abs(eq.energy(phi, om) - e0) / scale)
        if history and k % every == 0:
            sample(k, phi)
    wall = time.perf_counter() - t0
    summary = {key: math.nan for key in SUMMARY_KEYS}
    summary.update(status=status, segments_deployed=n, energy_drift_rel=float(drift), end_time_s=k * dt if steps else 0.0)
    hist = pd.DataFrame(rows, columns=["t", *(phi_column(s) for s in ks)])
    return KaneResult(summary, hist, wall, k if steps else 0)
