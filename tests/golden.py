"""Golden regression data for the TMM solver: `python tests/golden.py` rewrites tests/data/.

Change it only on purpose (a model or numerics change), with the reason in the commit message.
The physics is checked elsewhere (analytic cases, balance laws, the Exudyn and Kane references);
this file catches unintended changes to results that were already cross-checked.
"""

from pathlib import Path

import miclic
from miclic.outputs import ENERGY_TERMS

DATA = Path(__file__).parent / "data" / "tmm_golden_summary.csv"
KEYS = ["range_m", "flight_time_s", "rocket_rest_x_m", "peak_tension_N", "peak_tension_time_s", "peak_tension_powered_N",
        "segments_at_burnout", "full_deployment_time_s", "vy_at_full_deployment_mps", "max_abs_aoa_powered_deg",
        "peak_tail_acceleration_mps2", "peak_arrest_force_N", "segments_deployed", "laydown_near_m", "laydown_far_m",
        "laydown_straightness", "laydown_max_height_m", *ENERGY_TERMS, "energy_mechanical_change_J",
        "energy_residual_rel", "energy_drift_rel"]


def golden_cases():
    cases = {f"paper_case{c}": miclic.load_scenario("paper_2019", {"thrust.case": c}) for c in (1, 2, 3, 4)}
    cases["baseline"] = miclic.load_scenario("baseline")
    cases["chain_10"] = miclic.load_scenario("validation_chain", {"line.sections[0].length": 10,
                                                                  "outputs.phi_segments": [1]})
    return cases


def compute():
    import tmm_taichi

    cases = golden_cases()
    res = tmm_taichi.simulate_batch(list(cases.values()))
    table = res.summary[["status", *KEYS]].copy()
    table.insert(0, "case", list(cases))
    return table


if __name__ == "__main__":
    DATA.parent.mkdir(exist_ok=True)
    compute().to_csv(DATA, index=False, float_format="%.17g")
    print(f"wrote {DATA}")
