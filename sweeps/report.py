"""Envelope outputs of a stored sweep: tables (Markdown + CSV) and figures (PNG), from results.parquet.

    envelope/best_designs.csv|md     best feasible elevation per (profile, linear mass)
    envelope/profile_summary.csv|md  best feasible design per profile
    envelope/<quantity>.csv          the quantity as a (profile, linear mass) x elevation table
    figures/sweep_<quantity>.png     heatmaps per profile with the feasible region
    figures/sweep_best_designs.png   best elevation and its range against linear mass
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd

from .definition import EnvelopeSpec
from .envelope import best_designs, check_columns, markdown_table, profile_summary, profiles, quantity_grid
from .plots import plot_best_designs, plot_quantity_maps
from .storage import read_results

log = logging.getLogger(__name__)


def envelope_spec_from_metadata(meta: dict[str, Any], **overrides) -> EnvelopeSpec:
    """The sweep's own [envelope] settings (stored in the table's metadata), with overrides."""
    stored = dict((meta.get("sweep") or {}).get("envelope") or {})
    if "quantities" in stored:
        stored["quantities"] = tuple(stored["quantities"])
    stored.update({k: v for k, v in overrides.items() if v is not None})
    names = {f.name for f in dataclasses.fields(EnvelopeSpec)}
    return EnvelopeSpec(**{k: v for k, v in stored.items() if k in names})


def write_envelope(results: pd.DataFrame | str | Path, out_dir: str | Path, spec: EnvelopeSpec | None = None,
                   units: dict[str, str] | None = None, **overrides) -> dict[str, Path]:
    """Write the envelope tables and figures of a results table (or a stored results.parquet).

    units: column -> unit for the table headers (a stored table carries its own)."""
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
    figures.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}

    best = best_designs(df, spec)
    summary = profile_summary(best, spec)
    bx = f"best_{spec.x}"
    units = {**units, bx: units.get(spec.x, "deg" if spec.x.endswith("_deg") else "")}
    limits = (f"Feasible: status 'ok', peak tension <= {spec.max_peak_tension_N:g} N, "
              f"max |angle of attack| while powered <= {spec.max_abs_aoa_deg:g} deg; objective: maximum {spec.objective}.")
    for name, table, title in (("best_designs", best, "Best feasible elevation per profile and linear mass"),
                               ("profile_summary", summary, "Best feasible design per profile")):
        table.to_csv(tables / f"{name}.csv", index=False)
        (tables / f"{name}.md").write_text(f"### {title}\n\n{limits}\n\n{markdown_table(table, units=units)}",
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
        fig = plot_quantity_maps(df, q, spec, best=best, path=figures / f"sweep_{q}.png")
        plt.close(fig)
        paths[f"sweep_{q}.png"] = figures / f"sweep_{q}.png"
    fig = plot_best_designs(best, spec, path=figures / "sweep_best_designs.png")
    plt.close(fig)
    paths["sweep_best_designs.png"] = figures / "sweep_best_designs.png"
    log.info("envelope: %d tables and figures in %s", len(paths), out_dir)
    return paths
