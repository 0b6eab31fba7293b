"""Envelope outputs of a stored sweep: tables (Markdown + CSV) and figures (PNG), from results.parquet.

    envelope/best_designs.csv|md     best feasible elevation per (profile, linear mass)
    envelope/profile_summary.csv|md  best feasible design per profile
    envelope/<quantity>.csv          the quantity as a (profile, linear mass) x elevation table
    figures/sweep_<quantity>.png     heatmaps per profile, infeasible designs hatched
    figures/sweep_best_designs.png   best elevation and the objective there against linear mass
    figures/sweep_laydown.png        where the explosive section lies against elevation
    figures/sweep_constraints.png    which constraint rules each design out
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path
from typing import Any, Callable, TypeVar

import matplotlib.pyplot as plt
import pandas as pd

from .definition import EnvelopeSpec
from .definition import LIMIT_SOURCES
from .envelope import (CONSTRAINTS, best_designs, check_columns, markdown_table, profile_summary, profiles,
                       quantity_grid)
from .plots import limits_text, plot_best_designs, plot_constraints, plot_laydown, plot_quantity_maps
from .storage import read_results

log = logging.getLogger(__name__)
T = TypeVar("T")


def envelope_spec_from_metadata(meta: dict[str, Any], **overrides) -> EnvelopeSpec:
    """The sweep's own [envelope] settings (stored in the table's metadata), with overrides."""
    stored = dict((meta.get("sweep") or {}).get("envelope") or {})
    if "quantities" in stored:
        stored["quantities"] = tuple(stored["quantities"])
    stored.update({k: v for k, v in overrides.items() if v is not None})
    names = {f.name for f in dataclasses.fields(EnvelopeSpec)}
    return EnvelopeSpec(**{k: v for k, v in stored.items() if k in names})


def limit_sources(spec: EnvelopeSpec) -> dict[str, str]:
    """Each limit's source: LIMIT_SOURCES, with the sweep file's own lane_source for the lane limit."""
    lane = "max_laydown_offset_abs_m"
    return {**LIMIT_SOURCES, **({lane: spec.lane_source} if spec.lane_source else {})}


def write_envelope(results: pd.DataFrame | str | Path, out_dir: str | Path, spec: EnvelopeSpec | None = None,
                   units: dict[str, str] | None = None, figures: bool = True, workers: int | None = None,
                   **overrides) -> dict[str, Path]:
    """Write the envelope tables and figures of a results table (or a stored results.parquet).

    units: column -> unit for the table headers (a stored table carries its own).
    figures: False writes the tables only. workers: processes drawing the figures (draw_figures).
    overrides: EnvelopeSpec fields (limits, objective)."""
    draw = figures
    meta: dict[str, Any] = {}
    if isinstance(results, pd.DataFrame):
        df = results
    else:
        df, meta = read_results(Path(results))
    units = {**(meta.get("units") or {}), **(units or {})}
    if spec is None:
        spec = envelope_spec_from_metadata(meta, **overrides)
    elif overrides:
        spec = dataclasses.replace(spec, **{k: v for k, v in overrides.items() if v is not None})
    check_columns(df, spec)
    out_dir = Path(out_dir)
    tables, figures = out_dir / "envelope", out_dir / "figures"
    tables.mkdir(parents=True, exist_ok=True)
    if draw:
        figures.mkdir(parents=True, exist_ok=True)
    best = best_designs(df, spec)
    if not draw:
        paths = _write_tables(df, spec, best, tables, units)
        log.info("envelope: %d tables in %s", len(paths), out_dir)
        return paths
    jobs = figure_jobs(spec, figures)
    paths = draw_figures(jobs, df, spec, best, workers=workers,
                         meanwhile=lambda: _write_tables(df, spec, best, tables, units))
    paths.update({path.name: path for _, _, path in jobs})
    log.info("envelope: %d tables and figures in %s", len(paths), out_dir)
    return paths


def _write_tables(df: pd.DataFrame, spec: EnvelopeSpec, best: pd.DataFrame, tables: Path,
                  units: dict[str, str]) -> dict[str, Path]:
    """The envelope's tables in `tables`: best designs, profile summary (CSV + Markdown) and a
    CSV per quantity; returns them by file name."""
    paths: dict[str, Path] = {}
    summary = profile_summary(best, spec, df)
    bx = f"best_{spec.x}"
    units = {**units, bx: units.get(spec.x, "deg" if spec.x.endswith("_deg") else "")}
    header = (f"{limits_text(spec)}; status 'ok'. Objective: {spec.sense} {spec.objective}.\n\n"
              "`limited_by`: the constraint whose relaxation alone gives a better objective (the binding one; "
              "'' when the unconstrained optimum is feasible). `at_bound`: the optimum is on the edge of a swept "
              "axis, so it is not an interior optimum: extend that axis.\n\n"
              "Constraints: " + "; ".join(f"`{k}`: {v}" for k, v in CONSTRAINTS.items()) + ".\n\n"
              "Where the limits come from: " + "; ".join(f"`{k}` = {getattr(spec, k):g}: {v}"
                                                          for k, v in limit_sources(spec).items()) + ".")
    for name, table, title in (("best_designs", best, "Best feasible elevation per profile and linear mass"),
                               ("profile_summary", summary, "Best feasible design per profile")):
        table.to_csv(tables / f"{name}.csv", index=False)
        (tables / f"{name}.md").write_text(f"### {title}\n\n{header}\n\n{markdown_table(table, units=units)}",
                                           encoding="utf-8")
        paths[f"{name}.csv"] = tables / f"{name}.csv"
        paths[f"{name}.md"] = tables / f"{name}.md"

    for q in spec.quantities:
        frames = []
        for prof in profiles(df, spec):
            g = quantity_grid(df, q, spec, prof).reset_index()
            g.insert(0, spec.by, prof)
            frames.append(g)
        wide = pd.concat(frames, ignore_index=True)
        wide.columns = [str(c) for c in wide.columns]
        wide.to_csv(tables / f"{q}.csv", index=False)
        paths[f"{q}.csv"] = tables / f"{q}.csv"
    return paths


def figure_jobs(spec: EnvelopeSpec, figures: Path) -> list[tuple[str, str | None, Path]]:
    """The envelope's figures as (kind, quantity or None, PNG path) jobs: a map per quantity,
    then the best designs, the lay-down and the constraints."""
    jobs = [("quantity", q, figures / f"sweep_{q}.png") for q in spec.quantities]
    return jobs + [(kind, None, figures / f"sweep_{kind}.png") for kind in ("best_designs", "laydown", "constraints")]


def _draw_one(job, df: pd.DataFrame, spec: EnvelopeSpec, best: pd.DataFrame) -> Path:
    """One envelope figure: job = (kind, quantity or None, PNG path)."""
    kind, quantity, path = job
    if kind == "quantity":
        fig = plot_quantity_maps(df, quantity, spec, best=best, path=path)
    elif kind == "best_designs":
        fig = plot_best_designs(best, spec, path=path)
    elif kind == "laydown":
        fig = plot_laydown(df, spec, path=path)
    else:
        fig = plot_constraints(df, spec, best=best, path=path)
    plt.close(fig)
    return path


_COUNTER = None  # in a figure worker: the shared next-figure counter, given to it at its start


def _set_counter(counter) -> None:
    global _COUNTER
    _COUNTER = counter


def _draw_claimed(jobs, counter, df: pd.DataFrame, spec: EnvelopeSpec, best: pd.DataFrame) -> list[int]:
    """Draw jobs one at a time, each the next one nobody has claimed (`counter`: a shared int), until
    none is left; the indices drawn."""
    drawn = []
    while True:
        with counter.get_lock():
            k = counter.value
            counter.value += 1
        if k >= len(jobs):
            return drawn
        _draw_one(jobs[k], df, spec, best)
        drawn.append(k)


def _draw_in_worker(jobs, df: pd.DataFrame, spec: EnvelopeSpec, best: pd.DataFrame) -> list[int]:
    return _draw_claimed(jobs, _COUNTER, df, spec, best)


def draw_figures(jobs, df: pd.DataFrame, spec: EnvelopeSpec, best: pd.DataFrame, workers: int | None = None,
                 meanwhile: Callable[[], T] | None = None) -> T | None:
    """Draw the figures side by side on the cores and return what `meanwhile` returns.

    workers: processes drawing, this one included (default: the CPU count, at most one per two
    figures); 1 draws them all here. The others are spawned, not forked (the sweep's process may
    hold a running Taichi runtime), and get the table once each. This process first runs
    `meanwhile` (the tables) while they start; then every process takes the next job nobody has
    taken, in the list's order (the slow figures first), so they all finish at about the same
    time whatever their start-up costs. The figures are the same as drawn here."""
    import os
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool
    from multiprocessing import get_context

    n = workers if workers is not None else min(os.cpu_count() or 1, max(1, len(jobs) // 2))
    if n <= 1 or len(jobs) <= 1:
        return _draw_here(jobs, df, spec, best, meanwhile)
    ctx = get_context("spawn")
    pool = None
    try:
        counter = ctx.Value("i", 0)
        # the counter must be inherited (initargs); the table travels with the call, written to the
        # worker by the pool's feeder thread, so this process goes on to `meanwhile` at once (as
        # initargs it would wait, the pipe full, until the new process has imported and read it: 1 s)
        pool = ProcessPoolExecutor(max_workers=n - 1, mp_context=ctx, initializer=_set_counter, initargs=(counter,))
        futures = [pool.submit(_draw_in_worker, jobs, df, spec, best) for _ in range(n - 1)]
    except (OSError, ImportError) as exc:  # no process or shared memory here (a sandbox, say)
        log.warning("drawing the figures in this process: no worker process started (%s)", exc)
        if pool is not None:
            pool.shutdown(wait=False, cancel_futures=True)
        return _draw_here(jobs, df, spec, best, meanwhile)
    try:
        result = meanwhile() if meanwhile else None
        here = set(_draw_claimed(jobs, counter, df, spec, best))
        try:
            for future in futures:
                future.result()
        except (BrokenProcessPool, OSError) as exc:  # e.g. a __main__ a new process cannot import (stdin)
            log.warning("drawing the figures in this process: the worker processes failed (%s)", exc)
            for k, job in enumerate(jobs):
                if k not in here:
                    _draw_one(job, df, spec, best)
        return result
    finally:
        with counter.get_lock():  # after an error here, the workers stop at their current figure
            counter.value = max(counter.value, len(jobs))
        pool.shutdown(wait=True, cancel_futures=True)


def _draw_here(jobs, df: pd.DataFrame, spec: EnvelopeSpec, best: pd.DataFrame, meanwhile: Callable[[], T] | None):
    """`meanwhile`, then every figure, in this process; what `meanwhile` returns."""
    result = meanwhile() if meanwhile else None
    for job in jobs:
        _draw_one(job, df, spec, best)
    return result
