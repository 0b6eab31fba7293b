"""`miclic calibrate FILE.toml`: fit uncertain scenario parameters to observed numbers with CMA-ES.

Every generation of every restart is one batched kernel launch; the state is saved after each
generation so `--resume` continues an interrupted run. A thin wrapper over `sweeps.calibrate`;
the file format is in docs/CALIBRATION.md.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from miclic.errors import ScenarioError


from .argtypes import positive_int
from .outdir import check_writable


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = (
        "examples:\n"
        "  miclic calibrate calibrate_paper_2019            # into ./results/calibrate/paper_2019\n"
        "  miclic calibrate my_trials.toml --out runs/fit   # your own measurements\n"
        "  miclic calibrate calibrate_paper_2019 --resume   # continue an interrupted calibration\n"
        "  miclic calibrate calibrate_paper_2019 --max-flights 20000 --resume   # give it more flights\n"
        "  miclic calibrate calibrate_paper_2019 --dry-run  # validate, print the plan, fly nothing\n"
        "see docs/CALIBRATION.md for the file format and the shipped studies")
    parser.add_argument("calibration", help="calibration TOML file, or a shipped name (calibrate_paper_2019)")
    parser.add_argument("-o", "--out", type=Path, default=None,
                        help="output folder (default: ./results/calibrate/<name>); never a folder of tracked files")
    parser.add_argument("--resume", action="store_true", help="continue the calibration saved in --out (state.pkl)")
    parser.add_argument("--overwrite", action="store_true", help="delete a previous calibration's files in --out first")
    parser.add_argument("--max-flights", type=positive_int, default=None, metavar="N",
                        help="flight budget of the optimiser (default: the file's optimiser.max_flights)")
    parser.add_argument("--write-docs", type=Path, nargs="?", const=Path("docs"), default=None, metavar="DOCS",
                        help="also copy the figures and tables to DOCS/figures/calibrate_<name>_* (default DOCS: docs)")
    parser.add_argument("--dry-run", action="store_true", help="validate the file, print its size, fly nothing")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    from sweeps import calibrate as C

    defn = C.load_calibration(args.calibration)
    if args.resume and args.overwrite:
        raise ScenarioError("--resume and --overwrite are invalid together: continue the saved calibration "
                            "(--resume) or start again (--overwrite)")
    budget = args.max_flights or defn.optimiser.max_flights
    per_gen = defn.popsize * defn.optimiser.restarts * len(defn.variants)
    out = check_writable(args.out or C.default_out(defn))  # before any flight
    print(f"calibration '{defn.name}': {len(defn.parameters)} parameters, {len(defn.targets)} targets in "
          f"{len(defn.variants)} variants; CMA-ES {defn.optimiser.restarts} restarts x population {defn.popsize} "
          f"= {per_gen} flights per generation, budget {budget} flights -> {out}")
    if args.dry_run:
        for p in defn.parameters:
            print(f"  {p.key}: [{p.low:g}, {p.high:g}]{' log' if p.log else ''}, start {p.start:g}")
        print("valid; nothing flown (--dry-run)")
        return 0

    if args.resume and not (out / "state.pkl").exists():
        print(f"--resume: no saved calibration in {out}; starting a new one")
    bar = None
    if not args.no_progress and not args.quiet:
        from tqdm import tqdm
        bar = tqdm(total=budget, unit="flight", desc="calibrate", dynamic_ncols=True, file=sys.stderr)

    def progress(state, gen):
        if bar is None:
            return
        bar.n = min(state.flights, budget)
        bar.set_postfix_str(f"gen {state.generation}, best distance {(state.best.best_f / len(defn.targets)) ** 0.5:.4g},"
                            f" {gen['flights'] / gen['wall_s']:.1f} flights/s", refresh=False)
        bar.refresh()

    t0 = time.perf_counter()
    command = _command_line(args)
    try:
        res = C.calibrate(defn, out, max_flights=args.max_flights, resume=args.resume, overwrite=args.overwrite,
                          progress=progress, command=command)
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()
            bar = None
        print(f"miclic calibrate: interrupted; the last finished generation is saved in {out / 'state.pkl'}; "
              "run the same command with --resume to continue", file=sys.stderr)
        return 130
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    t = res.timings
    w, k = t["optimiser_wall_s"], t["optimiser_kernel_s"]
    print(f"stopped: {res.state.stop} ({res.state.generation} generations, {res.state.flights} flights)")
    print(f"objective {res.objective:.5g}, normalised distance {res.distance:.4g} over {len(defn.targets)} targets")
    for _, r in res.gauss_newton.table.iterrows():
        print(f"  {r['parameter']} = {r['value']:.5g} +- {r['std_error']:.2g}{'  (at a bound)' if r['at_bound'] else ''}")
    if w > 0:
        print(f"optimiser: {w:.1f} s wall, {k:.1f} s in the kernel ({res.state.flights / w:.1f} flights/s; "
              f"{100 * (w - k) / w:.1f} % outside the kernel); whole command {wall:.1f} s")
    print(f"results: {out} (fitted.toml, summary.md, residuals.csv, convergence.png, profiles.png, calibration.json)")
    if args.write_docs is not None:
        written = C.write_docs(res, args.write_docs)
        print(f"docs: {', '.join(str(p) for p in written)}")
    return 0


def _command_line(args: argparse.Namespace) -> str:
    """The command as it would be typed again (recorded with the results)."""
    parts = ["miclic", "calibrate", str(args.calibration)]
    if args.out is not None:
        parts += ["--out", str(args.out)]
    if args.max_flights is not None:
        parts += ["--max-flights", str(args.max_flights)]
    parts += [flag for flag, on in (("--resume", args.resume), ("--overwrite", args.overwrite)) if on]
    if args.write_docs is not None:
        parts += ["--write-docs", str(args.write_docs)]
    return " ".join(shlex.quote(p) for p in parts)
