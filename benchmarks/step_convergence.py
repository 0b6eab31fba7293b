"""How the outputs of eight `baseline` designs converge with the fixed step, and what sets the error
at the default step (issue 21: could a larger step keep the accuracy?).

    python benchmarks/step_convergence.py [--set arrest.model=none ...] [--dts 2e-3,1e-3,5e-4,2.5e-4,1.25e-4]

Flies the four thrust profiles at 45 deg and 7 kg/m and four other designs (25-55 deg, 5-9 kg/m)
at every step of --dts and prints, per step, the largest difference over the designs from the
finest step: range, flight time, peak tension and peak arrest force relative, the lay-down's ends
in m, and the largest ledger residual. `--set` changes the scenario (e.g. `arrest.model=none`
takes the rope away, `ground.damping=0`). `--peaks` also prints each design's peak tension and
its time per step (a peak just before a thrust breakpoint is sampled at the last step start
before it: an error of dT/dt times the step).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

DESIGNS = [(1, 45.0, 7.0), (2, 45.0, 7.0), (3, 45.0, 7.0), (4, 45.0, 7.0),
           (1, 25.0, 5.0), (2, 35.0, 9.0), (3, 55.0, 6.0), (4, 40.0, 8.0)]  # (thrust case, deg, kg/m)
RELATIVE = ("range_m", "flight_time_s", "peak_tension_N", "peak_tension_powered_N", "peak_arrest_force_N")
METRES = ("laydown_far_m", "laydown_near_m")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dts", default="2e-3,1e-3,5e-4,2.5e-4,1.25e-4", help="steps, s, the finest last")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a scenario override")
    parser.add_argument("--peaks", action="store_true", help="print every design's peak tension and its time")
    args = parser.parse_args()
    from miclic.loader import load_scenario, parse_assignments
    import tmm_taichi

    dts = [float(x) for x in args.dts.split(",")]
    extra = parse_assignments(args.set)  # as `miclic run --set` reads them
    tmm_taichi.init(arch="cpu")
    scenarios = [load_scenario("baseline", {"thrust.case": case, "launch.elevation_deg": el,
                                            "line.sections[0].linear_mass": lm, "integration.dt": dt, **extra})
                 for dt in dts for case, el, lm in DESIGNS]
    t = time.perf_counter()
    summary = tmm_taichi.simulate_batch(scenarios, history=False).summary
    n = len(DESIGNS)
    print(json.dumps({"overrides": extra, "flights": len(scenarios), "wall_s": round(time.perf_counter() - t, 2),
                      "statuses": summary["status"].value_counts().to_dict()}))
    finest = summary.iloc[(len(dts) - 1) * n:].reset_index(drop=True)
    for i, dt in enumerate(dts[:-1]):
        rows = summary.iloc[i * n:(i + 1) * n].reset_index(drop=True)
        line = {"dt_s": dt, "against_dt_s": dts[-1]}
        for key in RELATIVE:
            a, b = rows[key].to_numpy(float), finest[key].to_numpy(float)
            ok = np.isfinite(a) & np.isfinite(b)
            line[f"{key}_rel"] = float(f"{np.max(np.abs(a[ok] - b[ok]) / np.abs(b[ok])):.2e}") if ok.any() else None
        for key in METRES:
            line[f"{key}_abs_m"] = float(f"{np.nanmax(np.abs(rows[key] - finest[key])):.2e}")
        line["energy_residual_rel_max"] = float(f"{np.nanmax(np.abs(rows['energy_residual_rel'])):.2e}")
        print(json.dumps(line))
    if args.peaks:
        for j, (case, el, lm) in enumerate(DESIGNS):
            for i, dt in enumerate(dts):
                r = summary.iloc[i * n + j]
                print(json.dumps({"case": case, "elevation_deg": el, "linear_mass_kg_m": lm, "dt_s": dt,
                                  "peak_tension_N": round(float(r.peak_tension_N), 4),
                                  "peak_tension_time_s": round(float(r.peak_tension_time_s), 6)}))


if __name__ == "__main__":
    main()
