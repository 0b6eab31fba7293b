"""`miclic sweep`: run a design-space sweep, write Parquet results, envelope tables and figures
(a grid), the sensitivity indices (a sobol or morris design, docs/SENSITIVITY.md), or the
chance of a clear lane (a Latin hypercube with a [lane] table, docs/SWEEPS.md).

With no arguments it runs miclic/scenarios/sweep_default.toml (the baseline scenario over 4 thrust
profiles x 41 elevations x 17 explosive linear masses = 2788 runs) into ./results/. A thin wrapper
over `sweeps`. The output directory, the Dask scheduler's address and contradictory flags are
checked before anything runs.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

from miclic.errors import ScenarioError

from .argtypes import nonnegative_int, positive_int

log = logging.getLogger("miclic.sweep")

#: Command-line overrides of the sweep file's [envelope] (flag, EnvelopeSpec field, metavar, help).
ENVELOPE_FLAGS = (
    ("--max-powered-tension", "max_peak_tension_powered_N", "N", "peak tension while powered, N (shipped: 15000)"),
    ("--max-arrest-force", "max_peak_arrest_force_N", "N", "peak arresting-rope force, N (shipped: 100000)"),
    ("--max-aoa", "max_abs_aoa_deg", "DEG", "|angle of attack| while powered, deg (shipped: 10)"),
    ("--min-straightness", "min_laydown_straightness", "S", "lay-down straightness, 0-1 (shipped: 0.9)"),
    ("--objective", "objective", "KEY", "summary key the best design optimises (shipped: laydown_far_m)"),
    ("--sense", "sense", "max|min", "maximise or minimise the objective (shipped: max)"),
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = (
        "examples:\n"
        "  miclic sweep                                  # sweep_default.toml into ./results/\n"
        "  miclic sweep my_sweep.toml --out runs/a       # your own sweep file\n"
        "  miclic sweep --resume                         # continue an interrupted sweep\n"
        "  miclic sweep --backend dask --workers 4       # a local Dask cluster\n"
        "  miclic sweep --scheduler tcp://head:8786      # an existing Dask cluster\n"
        "  miclic sweep --from-table results/results.parquet --max-arrest-force 80000   # envelope only\n"
        "  miclic sweep sweep_sensitivity_baseline -o runs/sens   # Sobol indices with intervals\n"
        "  miclic sweep sweep_lane_probability -o runs/lane       # the chance of a clear lane\n"
        "  miclic sweep --dry-run                        # validate and count, run nothing\n"
        "see docs/SWEEPS.md for the sweep file format")
    parser.add_argument("sweep", nargs="?", default="sweep_default",
                        help="sweep TOML file, or a shipped sweep name (default: sweep_default)")
    parser.add_argument("-o", "--out", default=None, type=Path,
                        help="output directory (default: ./results; with --from-table, the table's directory)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="fix a scenario value for every run (dotted key, repeatable), e.g. pullout.beta=0.5")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true", help="keep the batches already written in --out, run the rest")
    again.add_argument("--overwrite", action="store_true", help="delete a previous sweep's results in --out first")
    parser.add_argument("--backend", choices=("local", "dask"), default=None,
                        help="local: in this process (default); dask: a dask.distributed LocalCluster")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="use this running Dask scheduler (implies --backend dask; not with --workers)")
    parser.add_argument("--workers", type=positive_int, default=None,
                        help="LocalCluster worker processes with --backend dask (default: one per core)")
    parser.add_argument("--batch-size", type=positive_int, default=None,
                        help="simulations per kernel launch and per Parquet part (default: the sweep file's run.batch_size)")
    parser.add_argument("--arch", default=None, choices=("cpu", "cuda"),
                        help="Taichi arch (default: the sweep file's run.arch, else cpu)")
    limits = parser.add_argument_group("envelope limits and objective (default: the sweep file's [envelope])")
    for flag, field, metavar, what in ENVELOPE_FLAGS:
        limits.add_argument(flag, dest=field, default=None, metavar=metavar,
                            type=str if metavar == "KEY" or field == "sense" else float, help=what)
    parser.add_argument("--from-table", type=Path, default=None, metavar="RESULTS",
                        help="only (re)write the envelope tables and figures of a stored results.parquet "
                             "(a sobol or morris sweep: its sensitivity tables and figures)")
    parser.add_argument("--no-envelope", action="store_true", help="skip the envelope tables and figures")
    parser.add_argument("--step-check", type=nonnegative_int, default=None, metavar="K",
                        help="after the run, fly K points spread over the design again at a quarter of the step and "
                             "report the largest difference per output (in sweep.json; default 8, 0 to skip)")
    parser.add_argument("--segment-check", type=nonnegative_int, default=None, metavar="K",
                        help="after the run, fly K points spread over the design again at half the segment length "
                             "(and half the step) and report the largest difference per output beside the step "
                             "check's: the sweep's discretisation error (in sweep.json; default 4, 0 to skip)")
    parser.add_argument("--crosscheck", type=int, default=None, metavar="K",
                        help="also run the Exudyn reference on K sweep points and write a per-quantity difference table")
    parser.add_argument("--dry-run", action="store_true", help="validate the sweep, print its size and batches, run nothing")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def check_flags(args: argparse.Namespace) -> None:
    """Contradictory combinations, as one-line errors, before anything is loaded or run."""
    if args.scheduler and args.backend == "local":
        raise ScenarioError(f"--scheduler = {args.scheduler!r} is invalid with --backend local: a scheduler runs "
                            "the batches on its Dask workers; drop one of them")
    if args.scheduler and args.workers is not None:
        raise ScenarioError(f"--workers = {args.workers} is invalid with --scheduler: the cluster's workers are "
                            "started with `dask worker`; --workers sizes a LocalCluster (--backend dask)")
    if args.workers is not None and args.backend != "dask":
        raise ScenarioError(f"--workers = {args.workers} is invalid without --backend dask: the local backend runs "
                            "in this process")
    if args.from_table is not None:
        given = [flag for flag, on in (("--resume", args.resume), ("--overwrite", args.overwrite),
                                       ("--scheduler", args.scheduler), ("--backend", args.backend),
                                       ("--workers", args.workers is not None), ("--set", args.set),
                                       ("--batch-size", args.batch_size is not None),
                                       ("--crosscheck", args.crosscheck is not None), ("--dry-run", args.dry_run),
                                       ("--step-check", args.step_check is not None),
                                       ("--segment-check", args.segment_check is not None),
                                       ("--no-envelope", args.no_envelope)) if on]
        if given:
            raise ScenarioError(f"{given[0]} is invalid with --from-table: --from-table only rewrites the envelope "
                                "of a stored table and runs nothing")
    if args.scheduler:
        from sweeps.backends import check_scheduler_address
        check_scheduler_address(args.scheduler)


def envelope_overrides(args: argparse.Namespace) -> dict:
    return {field: getattr(args, field) for _, field, _, _ in ENVELOPE_FLAGS if getattr(args, field) is not None}


def main(args: argparse.Namespace) -> int:
    check_flags(args)
    import sweeps
    from miclic.loader import parse_assignments

    from .outdir import check_writable

    def write_envelope(*a, **k):  # matplotlib loads only when the envelope is drawn
        from sweeps.report import write_envelope as write
        return write(*a, **k)

    if args.from_table is not None:
        table = args.from_table
        out = check_writable(args.out or (table if table.is_dir() else table.parent))
        from sweeps.storage import read_results_metadata
        stored = read_results_metadata(table).get("sweep") or {}  # what made the table: which report it gets
        if (stored.get("design") or {}).get("kind") in ("sobol", "morris"):
            _write_sensitivity(table, out)
            return 0
        if stored.get("lane"):
            _write_lane(table, out, fly=False)
            return 0
        _envelope_from_table(table, out, stored, args)
        return 0

    args.out = check_writable(args.out or Path("results"))
    defn = sweeps.load_sweep(args.sweep, overrides=parse_assignments(args.set))
    if envelope_overrides(args):
        import dataclasses
        defn = defn.replace(envelope=dataclasses.replace(defn.envelope, **envelope_overrides(args)))
    if args.crosscheck is not None:
        crosscheck = _crosscheck_function()  # fail before the sweep runs, not after
        if not 1 <= args.crosscheck <= defn.n_runs:
            raise ScenarioError(f"--crosscheck = {args.crosscheck} is invalid: must be between 1 and {defn.n_runs}")
    batch = args.batch_size or defn.batch_size
    n_batches = -(-defn.n_runs // batch)
    say = (lambda *a, **k: None) if args.quiet else print
    designs = {"grid": f"{' x '.join(str(len(a.values)) for a in defn.axes)} grid",
               "lhs": f"Latin hypercube, seed {defn.seed}",
               "sobol": f"Sobol design over {len(defn.axes)} inputs, N = {defn.samples}, seed {defn.seed}",
               "morris": f"Morris design over {len(defn.axes)} inputs, {defn.samples} trajectories, seed {defn.seed}"}
    say(f"sweep '{defn.name}' (base {defn.base}): {defn.n_runs} runs ({designs[defn.design]}) in {n_batches} "
        f"batches of up to {batch}")
    if args.dry_run:
        sweeps.validate_points(defn)
        for a in defn.axes:
            if a.is_continuous and defn.design != "grid":
                shown = (f"normal, mean {a.mean:g}, std {a.std:g}" if a.distribution == "normal" else
                         f"{a.distribution} on [{a.interval[0]:g}, {a.interval[1]:g}]")
                print(f"  {a.key} [{a.unit}]: {shown}")
                continue
            shown = ", ".join(map(str, a.values[:6])) + (", ..." if len(a.values) > 6 else "")
            print(f"  {a.key} [{a.unit}]: {len(a.values)} values: {shown}")
        if defn.lane is not None:
            from sweeps.lane_probability.analysis import describe_far
            print(f"  lane: |z| <= {defn.lane.max_offset_m:g} m, {describe_far(defn.lane)}; {defn.lane.confidence:.0%} "
                  f"Wilson interval; top view of {min(defn.lane.topview_runs, defn.n_runs)} runs flown again")
        if defn.fixed:  # the sweep file's [set] and --set: every point flies them
            print("  fixed: " + ", ".join(f"{k} = {v!r}" for k, v in defn.fixed))
        print(f"  lay-down outputs {defn.laydown_state()}")
        print("valid; nothing run (--dry-run)")
        return 0

    backend = "dask" if args.scheduler else (args.backend or "local")
    bar = None
    if not args.no_progress and not args.quiet:
        from tqdm import tqdm
        bar = tqdm(total=defn.n_runs, unit="run", desc="sweep", dynamic_ncols=True, smoothing=0.1,
                   file=sys.stderr)
    t0 = time.perf_counter()
    try:  # run_sweep asks a --scheduler before it validates the points: one that is not there is said at once
        run = sweeps.run_sweep(defn, args.out, backend=backend, scheduler=args.scheduler, n_workers=args.workers,
                               resume=args.resume, overwrite=args.overwrite, batch_size=args.batch_size,
                               arch=args.arch, progress=bar)
    except ImportError as exc:
        print(f"miclic sweep: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()
            bar = None
        from sweeps import storage
        done = len(storage.existing_parts(args.out))
        print(f"miclic sweep: interrupted; {done} of {n_batches} batches are saved in {args.out / 'parts'}; "
              f"run the same command with --resume to continue", file=sys.stderr)
        return 130
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    counts = ", ".join(f"{n} {s}" for s, n in run.status_counts().items())
    skipped = f" ({run.batches_skipped} of {run.n_batches} batches were already done)" if run.batches_skipped else ""
    print(f"{run.n_runs} runs: {counts}{skipped}")
    if run.runs_now:
        print(f"ran {run.runs_now} runs in {wall:.1f} s: {run.runs_now / wall:.1f} runs/s ({backend} backend)")
        if not args.quiet:
            _print_overhead(run, wall, backend)
    print(f"results: {args.out / 'results.parquet'} and {args.out / 'results.csv'} (units: {args.out / 'units.csv'})")
    _own_errors(defn, run, args, say)
    if defn.design in ("sobol", "morris"):
        _write_sensitivity(args.out, args.out, defn)
    elif defn.lane is not None:
        _write_lane(run.table, args.out, defn, arch=args.arch, say=say)
    elif not args.no_envelope and defn.design != "grid":
        say("envelope skipped: its tables and maps need a grid over elevation and linear mass "
            "(this sweep is a Latin hypercube; analyse results.parquet directly)")
    elif not args.no_envelope:
        try:
            from sweeps.storage import units
            t1 = time.perf_counter()
            paths = write_envelope(run.table, args.out, defn.envelope, units=units(defn))
        except ScenarioError as exc:
            print(f"envelope skipped: {exc}")
        else:
            _print_paths(paths)
            say(f"envelope tables and figures: {time.perf_counter() - t1:.1f} s")
            _write_crosswind(run.table, args.out, defn, say)
    if args.crosscheck is not None:
        return int(crosscheck(defn, run, args) or 0)
    return 0


def _envelope_from_table(table: Path, out: Path, stored: dict, args) -> None:
    """--from-table of a grid: its envelope and, with a cross-wind axis, its wind limits and
    figures (with the stored definition; the top view re-flies a few of its points)."""
    import dataclasses

    from sweeps.report import envelope_spec_from_metadata, write_envelope
    from sweeps.storage import definition_from_sweep, read_results

    df, meta = read_results(table)
    paths = write_envelope(df, out, envelope_spec_from_metadata(meta, **envelope_overrides(args)),
                           units=meta.get("units") or {})
    _print_paths(paths)
    if "environment.crosswind" not in df.columns or not stored:
        return
    defn = definition_from_sweep(stored, f"--from-table = '{table}'")
    if envelope_overrides(args):
        defn = defn.replace(envelope=dataclasses.replace(defn.envelope, **envelope_overrides(args)))
    _write_crosswind(df, out, defn, lambda text: None)


def _write_crosswind(table, out: Path, defn, say) -> None:
    """A grid with a cross-wind axis: the wind limit per design and the cross-wind figures."""
    from sweeps.crosswind.report import has_crosswind_axis, write_crosswind

    if not has_crosswind_axis(defn):
        return
    t0 = time.perf_counter()
    paths = write_crosswind(table, out, defn, arch=defn.arch)
    print(f"wind limits: {paths['wind_limit.md']}; figures: "
          + ", ".join(p.name for name, p in paths.items() if name.endswith(".png")))
    say(f"cross-wind tables and figures: {time.perf_counter() - t0:.1f} s")


def _own_errors(defn, run, args, say) -> None:
    """The sweep's own errors, each on K points, into sweep.json and printed: the step
    (sweeps.step_check: dt/4), then the segment length beside it (sweeps.segment_check: l_s/2)."""
    from sweeps import segment_check, step_check

    step = None
    for name, module, k in (("step check", step_check, args.step_check),
                            ("segment check", segment_check, args.segment_check)):
        k = module.DEFAULT_POINTS if k is None else k
        if k == 0:
            continue
        t0 = time.perf_counter()
        try:
            if module is step_check:
                result = step = step_check.step_check(defn, run.table, k, arch=args.arch)
                text = step_check.format_report(result)
            else:
                result = segment_check.segment_check(defn, run.table, k, arch=args.arch)
                text = segment_check.format_report(result, step=step)
        except ScenarioError as exc:  # a point the finer flight cannot make (dt below its bound, say)
            print(f"{name} skipped: {exc}")
            continue
        module.record(args.out, result)
        print(text)
        say(f"{name}: {time.perf_counter() - t0:.1f} s, recorded in {args.out / 'sweep.json'}")


def _print_overhead(run, wall: float, backend: str) -> None:
    """Time in the kernel launches against the sweep's wall time (the overhead is the share of the
    wall time outside them), and the work rate as `miclic bench` reports it (ns per segment-stage
    = wall time x cores / segment-stages)."""
    import math
    if not (run.kernel_s > 0 and math.isfinite(run.kernel_s)):
        return
    outside = wall - run.kernel_s
    line = (f"kernel launches {run.kernel_s:.1f} s of the {wall:.1f} s wall time; overhead {outside:.1f} s = "
            f"{100.0 * outside / wall:.1f} % of the wall time (validation, scenario building, packing, Parquet, "
            "start-up)")
    if backend == "local" and run.segment_stages > 0:
        from tmm_taichi import runtime
        cores = runtime.cpu_threads()
        line += (f"; {wall * cores / run.segment_stages * 1e9:.1f} ns per segment-stage over the wall time "
                 f"({run.kernel_s * cores / run.segment_stages * 1e9:.1f} in the kernel; {cores} cores)")
    print(line)


def _write_lane(results, out: Path, defn=None, *, fly: bool = True, arch=None, say=print) -> None:
    """The chance of a clear lane of a sweep with a [lane] table (docs/SWEEPS.md): from the results
    table, and the top view from its first runs flown again (fly) or redrawn from lane/topview.parquet."""
    from sweeps.lane_probability import write_lane_probability
    t0 = time.perf_counter()
    result, paths = write_lane_probability(results, out, defn, fly=fly, arch=arch)
    iv = result.interval
    fails = ", ".join(f"{n} {r}" for r, n in result.counts.items())
    print(f"lane: P = {iv.p:.4f}, {iv.confidence:.0%} Wilson interval [{iv.low:.4f}, {iv.high:.4f}]: {iv.k} of "
          f"{iv.n} runs cleared the lane (failed: {fails})")
    print(f"lane tables: {paths['probability.md']}, {paths['probability.csv']}, {paths['convergence.csv']}; figures: "
          f"{', '.join(str(p) for k, p in paths.items() if k.endswith('.png'))}")
    say(f"lane report (top view {'flown again' if fly else 'redrawn'}): {time.perf_counter() - t0:.1f} s")


def _write_sensitivity(results: Path, out: Path, defn=None) -> None:
    """The sensitivity tables and figures from the stored results.parquet (docs/SENSITIVITY.md)."""
    from sweeps.sensitivity import write_sensitivity
    result, paths = write_sensitivity(results, out, defn)
    for o, (n, v) in result.substituted.items():
        print(f"sensitivity: {o}: NaN in {n} of {result.n_runs} runs taken as {v:g} (design.nan_as)")
    for o, why in result.refused.items():
        print(f"sensitivity: {o} not analysed: {why}")
    for w in result.warnings:
        print(f"sensitivity: warning: {w}")
    for o in result.analysed:
        top = result.table(o).iloc[0]
        what = f"ST {top['ST']:.3f}" if result.kind == "sobol" else f"mu* {top['mu_star']:.4g}"
        print(f"sensitivity: {o}: most influential {top['input']} ({what})")
    print(f"sensitivity tables: {paths['sensitivity.md']} and {paths['indices.csv']}; figures: "
          f"{', '.join(str(p) for k, p in paths.items() if k.endswith('.png'))}")


def _print_paths(paths: dict) -> None:
    tables = sorted({str(p.parent) for k, p in paths.items() if not k.endswith(".png")})
    figures = sorted({str(p.parent) for k, p in paths.items() if k.endswith(".png")})
    print(f"envelope tables: {', '.join(tables)} (best_designs.md, profile_summary.md, and CSV)")
    print(f"figures: {', '.join(figures)} ({', '.join(sorted(k for k in paths if k.endswith('.png')))})")


def _crosscheck_function():
    """The comparison with the Exudyn reference (sweeps.crosscheck.crosscheck_sweep), imported
    before the sweep runs so that a broken install fails first."""
    from sweeps.crosscheck import crosscheck_sweep

    def run_crosscheck(defn, run, args) -> int:
        # every status is sampled, runs that are not 'ok' always among them: a TMM run that
        # wrongly diverges or times out must be compared too
        return crosscheck_sweep(defn, run.table, k=min(args.crosscheck, len(run.table)), out_dir=args.out)

    return run_crosscheck
