"""Seconds of a process's first kernel launch (Taichi's front end, the offline-cached compile and
one `baseline` flight), with the front-end memos of tmm_taichi/frontend.py and without, in fresh
processes, alternating (this machine's speed drifts).

    python benchmarks/bench_first_launch.py [--reps 3] [--spatial]

Prints one line per process and the medians. Run it twice if the offline cache was cold: the
first process then compiles the kernel from scratch. Say which processor gave the numbers
(`grep -o 'avx512f\\|avx2' /proc/cpuinfo`).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys

CHILD = r"""
import json, sys, time
import tmm_taichi.frontend as fe
fe.ENABLED = sys.argv[1] == "1"
from miclic.loader import load_scenario
import tmm_taichi
tmm_taichi.init(arch="cpu")
sc = load_scenario("baseline", {"environment.crosswind": 2.0} if sys.argv[2] == "1" else None)
t = time.perf_counter()
r = tmm_taichi.simulate_batch([sc], history=False)
print(json.dumps({"memos": fe.ENABLED, "first_launch_s": time.perf_counter() - t,
                  "range_m": float(r.summary.range_m.iloc[0]), **fe.memo_sizes()}))
"""


def first_launch(memos: bool, spatial: bool) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, str(int(memos)), str(int(spatial))], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--reps", type=int, default=3, help="processes of each kind")
    parser.add_argument("--spatial", action="store_true", help="the spatial kernel (a cross-wind) instead of the planar")
    args = parser.parse_args()
    first_launch(True, args.spatial)  # fills the offline cache if it was cold
    times: dict[bool, list[float]] = {False: [], True: []}
    ranges = set()
    for _ in range(args.reps):
        for memos in (False, True):
            r = first_launch(memos, args.spatial)
            times[memos].append(r["first_launch_s"])
            ranges.add(r["range_m"])
            print(json.dumps(r))
    off, on = statistics.median(times[False]), statistics.median(times[True])
    print(json.dumps({"median_without_s": round(off, 3), "median_with_s": round(on, 3), "ratio": round(on / off, 3),
                      "same_range": len(ranges) == 1}))


if __name__ == "__main__":
    main()
