"""Seconds per envelope figure of a finished grid sweep, drawn one after another in this process
(issue 21: the default sweep's tables and 12 figures should take at most 5 s).

    python benchmarks/bench_figures.py runs/default/results.parquet [--reps 2]

Prints the load time, then each figure's time (the best of --reps draws), then their sum; the
sweep itself draws them side by side, in its own process and one spawned worker per further core
(sweeps.report.draw_figures), so its wall time is about this sum over the cores plus a worker's
start-up (about 1 s of imports). Say which processor gave the
numbers (`grep -o 'avx512f\\|avx2' /proc/cpuinfo`).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from sweeps.envelope import best_designs  # noqa: E402
from sweeps.report import draw_figures, envelope_spec_from_metadata, figure_jobs  # noqa: E402
from sweeps.storage import read_results  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", help="a grid sweep's results.parquet")
    parser.add_argument("--reps", type=int, default=2, help="draws of each figure; the best is printed")
    args = parser.parse_args()
    t0 = time.perf_counter()
    df, meta = read_results(Path(args.results))
    spec = envelope_spec_from_metadata(meta)
    best = best_designs(df, spec)
    print(f"load and best designs: {time.perf_counter() - t0:.2f} s")
    with tempfile.TemporaryDirectory() as tmp:
        jobs = figure_jobs(spec, Path(tmp))
        total = 0.0
        for job in jobs:
            times = []
            for _ in range(args.reps):
                t = time.perf_counter()
                draw_figures([job], df, spec, best, workers=1)
                times.append(time.perf_counter() - t)
            total += min(times)
            print(f"{job[1] or job[0]:<28s} {min(times):.2f} s")
    print(f"sum over {len(jobs)} figures: {total:.2f} s")


if __name__ == "__main__":
    main()
