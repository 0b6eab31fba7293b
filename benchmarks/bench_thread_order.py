"""Does it matter which thread gets which group? (docs/TMM.md, "Each thread gets one contiguous share")

Two measurements, in one process, alternating, printed as JSON lines (seconds of kernel time):

1. 16 groups of a long `baseline` flight (60 deg, 5 kg/m) then 16 of a short one (20 deg, 9 kg/m),
   against the same groups alternating, both packed as given: if each thread took the next
   group as it came free the two would cost the same; Taichi 1.7 gives each thread half.
2. Three batches of the default sweep (sim_ids 0-499, 1000-1499, 2500-2787) packed as given
   against packed by `tmm_taichi.driver.thread_order` (groups dealt out over the threads), with
   the check that their summaries are identical; then what the flights' end times predict for
   dealing, and for threads that take the next group as they come free (`predicted_ratios`).

    python benchmarks/bench_thread_order.py [--reps 2]

Say which processor gave the numbers (`grep -o 'avx512f\\|avx2' /proc/cpuinfo`).
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import pandas as pd

import miclic
import tmm_taichi
import tmm_taichi.driver as driver
from sweeps.definition import load_sweep
from sweeps.design import build_scenarios, points

DEALT = driver.thread_order


def as_given(n: int, n_lanes: int, threads: int) -> np.ndarray:
    return np.arange(n)


def predicted_ratios(ends: list[np.ndarray], lanes: int, threads: int = 2) -> dict[str, float]:
    """What the flights' end times (s) predict, taking a group's cost as its longest flight: the
    kernel time dealt, and with threads taking the next group as they come free, each over the
    time packed as given (the longer of the contiguous shares), summed over the batches."""
    given = dealt = dynamic = 0.0
    for end in ends:
        cost = np.array([end[g:g + lanes].max() for g in range(0, len(end), lanes)])
        share = -(-len(cost) // threads)
        given += max(cost[t * share:(t + 1) * share].sum() for t in range(threads))
        dealt += max(cost[t::threads].sum() for t in range(threads))
        free = np.zeros(threads)
        for c in cost:
            free[np.argmin(free)] += c
        dynamic += free.max()
    return {"dealt_over_given": round(dealt / given, 3), "next_free_over_given": round(dynamic / given, 3)}


def run(scenarios, order) -> tmm_taichi.BatchResult:
    driver.thread_order = order
    try:
        return tmm_taichi.simulate_batch(scenarios)
    finally:
        driver.thread_order = DEALT


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--reps", type=int, default=2, help="alternations (default 2)")
    args = parser.parse_args()
    tmm_taichi.init("cpu")
    lanes = tmm_taichi.runtime.lanes()
    long = miclic.load_scenario("baseline", {"launch.elevation_deg": 60.0, "line.sections[0].linear_mass": 5.0})
    short = miclic.load_scenario("baseline", {"launch.elevation_deg": 20.0, "line.sections[0].linear_mass": 9.0})
    shares = {"long then short": [long] * 16 * lanes + [short] * 16 * lanes,
              "alternating": ([long] * lanes + [short] * lanes) * 16}
    defn = load_sweep("default")
    table = points(defn)
    sweep = [build_scenarios(defn, table.iloc[a:b]) for a, b in ((0, 500), (1000, 1500), (2500, 2788))]
    run([long], as_given)  # compile
    for rep in range(args.reps):
        for name, scs in shares.items():
            print(json.dumps({"rep": rep, "groups": name, "kernel_s": round(run(scs, as_given).wall_s, 3)}), flush=True)
        summaries = {}
        for name, order in (("as given", as_given), ("dealt", DEALT)):
            results = [run(scs, order) for scs in sweep]
            summaries[name] = pd.concat([r.summary for r in results], ignore_index=True)
            print(json.dumps({"rep": rep, "default sweep batches": name,
                              "kernel_s": round(sum(r.wall_s for r in results), 2)}), flush=True)
        pd.testing.assert_frame_equal(summaries["as given"], summaries["dealt"], check_exact=True)
    print(json.dumps({"summaries_identical": True}))
    ends, start = [], 0
    for scs in sweep:
        ends.append(summaries["dealt"]["end_time_s"].to_numpy()[start:start + len(scs)])
        start += len(scs)
    print(json.dumps({"predicted_from_end_times": predicted_ratios(ends, lanes, tmm_taichi.runtime.cpu_threads())}))


if __name__ == "__main__":
    main()
