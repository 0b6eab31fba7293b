"""Designs: the table of sweep points (full grid or seeded Latin hypercube), batches, and the
Scenario of each point.

`points(defn)` returns a DataFrame indexed by `sim_id` (0..n-1, in design order) with one
column per axis, named by its dotted key, holding the value shown in the results (numbers, or
the thrust profile name). The grid varies the last axis fastest. The Latin hypercube splits
each axis into `samples` equal strata and takes one point per stratum, in a random order per
axis (numpy's PCG64 seeded by `design.seed`, so the same file gives the same points): a
continuous axis (`linspace`/`range` of a real-valued field) is sampled uniformly inside its
stratum, an axis of levels (`values`, thrust profiles, integer fields) takes the level the
stratum falls on, so every level appears as evenly as the sample count allows.
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple

import numpy as np
import pandas as pd

from miclic import Scenario, ScenarioError
from miclic.loader import apply_overrides

from .definition import SweepDefinition


class Batch(NamedTuple):
    """Batch `index` holds the sim_ids start .. stop-1."""

    index: int
    start: int
    stop: int

    @property
    def size(self) -> int:
        return self.stop - self.start


def points(defn: SweepDefinition) -> pd.DataFrame:
    """Every point of the sweep, indexed by sim_id, one column per axis."""
    if defn.design == "grid":
        rows = list(itertools.product(*(a.values for a in defn.axes)))
        df = pd.DataFrame(rows, columns=list(defn.columns))
    elif defn.design == "lhs":
        df = pd.DataFrame(latin_hypercube(defn))
    else:  # pragma: no cover (the definition checks the kind)
        raise ScenarioError(f"design.kind = {defn.design!r} is invalid: must be 'grid' or 'lhs'")
    df.index = pd.RangeIndex(len(df), name="sim_id")
    return df


def latin_hypercube(defn: SweepDefinition) -> dict[str, list]:
    """Column -> values of a seeded Latin hypercube of `defn.samples` points."""
    n = int(defn.samples)
    rng = np.random.default_rng(defn.seed)
    out: dict[str, list] = {}
    for axis in defn.axes:
        strata = rng.permutation(n)
        u = (strata + rng.random(n)) / n  # one point in each of the n strata, in [0, 1)
        if axis.interval is not None:
            lo, hi = axis.interval
            out[axis.key] = [float(f"{lo + (hi - lo) * x:.12g}") for x in u]
        else:
            levels = axis.values
            idx = np.minimum((u * len(levels)).astype(int), len(levels) - 1)
            out[axis.key] = [levels[i] for i in idx]
    return out


def batches(n_runs: int, batch_size: int) -> list[Batch]:
    """Consecutive sim_id ranges of at most batch_size runs."""
    return [Batch(k, start, min(start + batch_size, n_runs))
            for k, start in enumerate(range(0, n_runs, batch_size))]


def build_scenarios(defn: SweepDefinition, table: pd.DataFrame, base: Scenario | None = None) -> list[Scenario]:
    """The Scenario of each row of a points table (through `miclic.loader.set_value`).

    Rows that share their first axis values share the partly built scenario (a grid builds each
    prefix once), so building a batch costs far less than one override per axis per row.
    An invalid combination raises ScenarioError naming its sim_id and values.
    """
    base = defn.base_scenario() if base is None else base
    cache: dict[tuple, Scenario] = {(): base}
    axes = defn.axes
    out = []
    for sim_id, row in zip(table.index, table.itertuples(index=False, name=None)):
        key: tuple = ()
        scenario = base
        try:
            for axis, value in zip(axes, row):
                key = key + (_hashable(value),)
                cached = cache.get(key)
                if cached is None:
                    cached = cache[key] = axis.apply(scenario, value, defn.base_dir)
                scenario = cached
        except ScenarioError:
            # a check across tables may fail half-way (axis by axis) yet hold for the whole point
            scenario = _build_at_once(defn, base, row, sim_id)
        out.append(scenario)
        if len(cache) > 100_000:  # a hypercube never shares prefixes: keep memory flat
            cache = {(): base}
    return out


def _build_at_once(defn: SweepDefinition, base: Scenario, row: tuple, sim_id) -> Scenario:
    """The point from the base in one apply_overrides call (which applies a table's keys together
    and checks across tables once, so key order never matters)."""
    items = {a.key: v for a, v in zip(defn.axes, row) if not a.is_thrust}
    try:
        scenario = apply_overrides(base, items, defn.base_dir)
    except ScenarioError as exc:
        shown = ", ".join(f"{a.key}={v!r}" for a, v in zip(defn.axes, row))
        raise ScenarioError(f"sweep point sim_id={sim_id} ({shown}) is invalid: {exc}") from None
    for axis, value in zip(defn.axes, row):
        if axis.is_thrust:
            scenario = axis.apply(scenario, value)
    return scenario


def validate_points(defn: SweepDefinition, table: pd.DataFrame | None = None, chunk: int = 20_000) -> int:
    """Build every point's scenario once, before any run, so a bad combination fails early."""
    table = points(defn) if table is None else table
    base = defn.base_scenario()
    for start in range(0, len(table), chunk):
        build_scenarios(defn, table.iloc[start:start + chunk], base)
    return len(table)


def sample_points(table: pd.DataFrame, k: int, seed: int = 0) -> pd.DataFrame:
    """k points spread over the axes: a random one from each of k equal slices of the design order."""
    n = len(table)
    if not 1 <= k <= n:
        raise ScenarioError(f"--crosscheck = {k!r} is invalid: must be between 1 and the {n} runs of the sweep")
    rng = np.random.default_rng(seed)
    edges = np.linspace(0, n, k + 1)
    picks = [int(math.floor(lo + rng.random() * (hi - lo))) for lo, hi in zip(edges[:-1], edges[1:])]
    return table.iloc[sorted(set(min(p, n - 1) for p in picks))]


def _hashable(v):
    return tuple(_hashable(x) for x in v) if isinstance(v, (list, tuple)) else v
