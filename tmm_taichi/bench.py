"""Throughput of the TMM kernel on paper_2019 case 1 to impact, or to rest with end = "rest" (the
figures `miclic bench` prints).

Per batch size: simulations per second, ns per segment-stage (one evaluation of one segment in
one RK4 stage, per core: wall time x cores / segment-stages), and the kernel's compile time.
"""

from __future__ import annotations

import json
import platform

import miclic

from . import runtime
from .driver import simulate_batch


def measure_compile(arch: str) -> float:
    """Compile time, s: first launch minus a second launch of a tiny chain (offline cache off)."""
    tiny = miclic.load_scenario("validation_chain", {"line.sections[0].length": 2, "outputs.phi_segments": [1],
                                                     "integration.t_max": 0.01})
    t0 = runtime.timer()
    simulate_batch([tiny], arch=arch)
    first = runtime.timer() - t0
    t0 = runtime.timer()
    simulate_batch([tiny], arch=arch)
    return first - (runtime.timer() - t0)


def bench(batches=(1, 64, 512), arch: str = "cpu", case: int = 1, repeat: int = 1, threads: int | None = None,
          end: str = "impact"):
    """Yield one record per batch size (best of `repeat` launches); threads: CPU threads (all cores)."""
    runtime.init(arch, offline_cache=False, cpu_threads=threads)
    compile_s = measure_compile(arch)
    sc = miclic.load_scenario("paper_2019", {"thrust.case": case, "integration.end": end})
    cores = runtime.cpu_threads() if arch == "cpu" else 1
    for nb in batches:
        best = None
        for _ in range(repeat):
            res = simulate_batch([sc] * nb, arch=arch)
            if best is None or res.wall_s < best.wall_s:
                best = res
        yield {
            "batch": nb,
            "end": end,
            "sims_per_s": round(nb / best.wall_s, 2),
            "ns_per_segment_stage": round(best.wall_s * cores / best.segment_stages * 1e9, 2),
            "compile_s": round(compile_s, 2),
            "arch": arch,
            "wall_s": round(best.wall_s, 4),
            "segment_stages_per_sim": int(best.segment_stages / nb),
            "cores": cores,
            "lanes": runtime.lanes(),  # simulations per thread
            "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        }


def main(batches=(1, 64, 512), arch="cpu", case=1, repeat=1, threads=None, end="impact") -> int:
    for record in bench(batches, arch, case, repeat, threads, end):
        print(json.dumps(record), flush=True)
    return 0
