"""`miclic run SCENARIO`: one simulation (or the four paper cases in one batch) with the TMM solver.

Writes summary.json and summary.csv (docs/MODEL.md section 11 keys), history.csv (one row per sample,
a `run` column naming the run) and the first-look figures as PNG, and prints the summary.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import pandas as pd

from miclic.errors import ScenarioError
from miclic.loader import load_scenario, parse_assignments
from miclic.outputs import SUMMARY
from miclic.thrust import PAPER_CASES

log = logging.getLogger(__name__)


def add_arguments(p):
    p.add_argument("scenario", help="shipped scenario name (paper_2019, validation_chain) or a TOML file")
    p.add_argument("--case", default=None,
                   help="paper thrust case: 1-4 or a name (neutral, dual, progressive, regressive), or 'all' "
                        "to run the four in one batch and overlay them")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value by dotted key, e.g. launch.elevation_deg=40 or "
                        "line.sections[0].linear_mass=6.5 (repeatable)")
    p.add_argument("--out", default="out/run", help="output directory (default: out/run)")
    p.add_argument("--arch", default="cpu", choices=["cpu", "cuda"], help="Taichi backend (default cpu)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")


def build_runs(scenario: str, case: str | None, overrides: list[str]):
    """[(label, Scenario)] for the command line's scenario, case and overrides."""
    sets = parse_assignments(overrides)
    if case is None:
        sc = load_scenario(scenario, sets)
        return [(sc.name, sc)]
    cases = list(PAPER_CASES) if str(case).lower() == "all" else [case]
    runs = []
    for c in cases:
        sc = load_scenario(scenario, {**sets, "thrust.case": c})
        if sc.kind != "miclic":
            raise ScenarioError(f"--case = {case!r} is invalid: scenario {sc.name!r} has no rocket (kind {sc.kind!r})")
        runs.append((sc.thrust.name, sc))
    return runs


def format_summary(table: pd.DataFrame) -> str:
    """The summary as a small aligned text table: one row per key (with its unit), one column per run."""
    rows = []
    for key in table.index:
        unit = SUMMARY.get(key, ("", ""))[0]
        cells = [_fmt(v) for v in table.loc[key]]
        rows.append([f"{key}" + (f" [{unit}]" if unit and unit != "1" else ""), *cells])
    header = ["quantity", *map(str, table.columns)]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = lambda r: "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths)))
    return "\n".join([line(header), line(["-" * w for w in widths]), *map(line, rows)])


def _fmt(v) -> str:
    if v is None or v is pd.NA:
        return "-"
    if isinstance(v, float):
        if math.isnan(v):
            return "-"
        return f"{v:.6g}"
    return str(v)


def _jsonable(v):
    if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)):
        return None
    if hasattr(v, "item"):
        return v.item()
    return v


def main(args) -> int:
    runs = build_runs(args.scenario, args.case, args.overrides)
    import tmm_taichi  # the solver loads only when a run is asked for

    labels = [label for label, _ in runs]
    log.info("running %d simulation(s) on %s", len(runs), args.arch)
    res = tmm_taichi.simulate_batch([sc for _, sc in runs], history=True, arch=args.arch)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    summary = res.summary.copy()
    summary.insert(0, "run", labels)
    records = [{k: _jsonable(v) for k, v in row.items()} for row in summary.to_dict(orient="records")]
    units = {k: u for k, (u, _) in SUMMARY.items()}
    payload = records[0] if len(records) == 1 else records
    (out / "summary.json").write_text(json.dumps({"units": units, "summary": payload}, indent=2) + "\n")
    summary.to_csv(out / "summary.csv", index=False)
    hist = pd.concat([h.assign(run=labels[i]) for i, h in sorted(res.histories.items())], ignore_index=True)
    hist = hist[["run", *[c for c in hist.columns if c != "run"]]]
    hist.to_csv(out / "history.csv", index=False)

    figures = []
    if not args.no_plots:
        from miclic import plots

        histories = {labels[i]: h for i, h in sorted(res.histories.items())}
        if runs[0][1].kind == "pinned_chain":
            figures = plots.chain_figures(histories, out)
        else:
            snaps = {labels[i]: s for i, s in res.snapshots.items()}
            figures = plots.flight_figures(histories, snaps, out)

    table = summary.set_index("run").T
    print(format_summary(table))
    print(f"\nkernel time {res.wall_s:.2f} s on {res.arch}; wrote {out}/summary.json, summary.csv, history.csv"
          + (f" and {len(figures)} figures" if figures else ""))
    return 0
