"""Is a sweep's mixed batch dearer per unit of work than the benchmark's repeated paper case 1?

Runs 256 copies of paper_2019 case 1, then 256 random points of the default sweep's axes
(profile, elevation 20-60 deg, explosive linear mass 5-9 kg/m), then case 1 again, in one
process, and prints ns per segment-stage per core for each (the repeat brackets machine drift).

    python benchmarks/bench_mix.py [--n 256]
"""

import argparse
import json

import numpy as np

import miclic
import tmm_taichi
from tmm_taichi.runtime import cpu_threads


def main(n: int = 256) -> None:
    tmm_taichi.init("cpu")
    base = miclic.load_scenario("paper_2019")
    rng = np.random.default_rng(1)
    mix = [miclic.load_scenario("paper_2019", {
        "thrust.case": int(rng.integers(1, 5)), "launch.elevation_deg": float(rng.integers(20, 61)),
        "line.sections[0].linear_mass": float(rng.choice(np.arange(5.0, 9.01, 0.25)))}) for _ in range(n)]
    tmm_taichi.simulate_batch([base])  # compile
    for name, scs in (("paper case 1", [base] * n), ("sweep mix", mix), ("paper case 1", [base] * n)):
        r = tmm_taichi.simulate_batch(scs)
        print(json.dumps({"batch": name, "n": n, "wall_s": round(r.wall_s, 3), "sims_per_s": round(n / r.wall_s, 2),
                          "ns_per_segment_stage": round(r.wall_s * cpu_threads() / r.segment_stages * 1e9, 1)}))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=256, help="simulations per batch (default 256)")
    main(parser.parse_args().n)
