"""What Khalil (2019) reports (docs/MODEL.md section 9), as data. No simulation here.

Every value is read from the paper's text; its figures are not in the project's copy, so the
reproduction compares with what the text states about them.
"""

from __future__ import annotations

CASES = (1, 2, 3, 4)
CASE_NAMES = {1: "neutral", 2: "dual thrust", 3: "progressive", 4: "regressive"}

#: Segments deployed at burnout (t = 2 s), per case.
SEGMENTS_AT_BURNOUT = {1: 98, 2: 96, 3: 93, 4: 103}
#: Time the whole line (150 segments) is out, s, per case.
FULL_DEPLOYMENT_TIME_S = {1: 3.39, 2: 3.47, 3: 3.55, 4: 3.24}
#: Rocket vertical ("normal") velocity at full deployment, m/s, per case.
VY_AT_FULL_DEPLOYMENT_MPS = {1: -1.89, 2: -1.95, 3: -3.86, 4: 0.31}
#: Case 2: tension at the rocket base jumps "from approximately 5 kN to 15 kN" at t = 0.75 s.
CASE2_JUMP_TIME_S = 0.75
CASE2_TENSION_BEFORE_N = 5e3
CASE2_TENSION_AFTER_N = 15e3
#: Case 4: tension "almost stable with approximately 7 kN average" in the powered phase.
CASE4_MEAN_POWERED_TENSION_N = 7e3
#: The paper's verdict: the regressive motor performs best.
BEST_CASE = 4
#: Initial thrust per case, N (Table 1): "as the initial motor thrust increases, the rocket flight
#: will be more stable" (smaller angle of attack just after launch).
INITIAL_THRUST_N = {1: 10e3, 2: 8e3, 3: 8e3, 4: 12e3}
#: Total impulse (N s) and burn time (s) of every case (Table 1).
TOTAL_IMPULSE_NS = 20e3
BURN_TIME_S = 2.0
#: Propellant burned if Table 1's printed burn rates are integrated over 0-2 s, kg (the rocket
#: carries 15 kg; docs/MODEL.md uses mdot = F / c_eff instead, which burns exactly 15 kg in every case).
PRINTED_RATE_BURNED_KG = {1: 15.0, 2: 15.0, 3: 13.5, 4: 16.5}

#: Full-deployment ranking criterion the paper uses ("hence case 4 outperforms"): the line is out
#: earliest, with most segments at burnout and the rocket still climbing (largest vy) then.
CRITERION = ("earliest full deployment (most segments out at burnout, rocket still climbing at full "
             "deployment)")


def targets() -> dict[str, float]:
    """The paper's scalar numbers by metric name (the names `metrics.metrics` returns)."""
    out: dict[str, float] = {}
    for k in CASES:
        out[f"segments_at_burnout_c{k}"] = float(SEGMENTS_AT_BURNOUT[k])
        out[f"full_deployment_time_s_c{k}"] = FULL_DEPLOYMENT_TIME_S[k]
        out[f"vy_at_full_deployment_mps_c{k}"] = VY_AT_FULL_DEPLOYMENT_MPS[k]
    out["case2_tension_before_N"] = CASE2_TENSION_BEFORE_N
    out["case2_tension_after_N"] = CASE2_TENSION_AFTER_N
    out["case4_mean_powered_tension_N"] = CASE4_MEAN_POWERED_TENSION_N
    return out
