"""The paper's reported numbers from our flights: metric extraction and the comparison table.

    m = metrics.metrics(summaries, histories)   # {case: summary dict}, {case: history DataFrame}
    table = metrics.numbers_table(m)            # quantity, case, unit, paper, ours, difference
    metrics.to_markdown(table)

Definitions (chosen here where the paper is not precise):
- tension before / after the case 2 jump: the history sample just before t = 0.75 s and the first
  one at or after it (the force at the base is an algebraic function of the accelerations, so it
  jumps with the thrust);
- mean powered tension: time average (trapezoid) of the base force over the samples with thrust > 0;
- angle of attack "just after launch": time average of |alpha| over 0 < t <= 0.5 s;
- best case by the paper's criterion: the earliest full deployment (see `paper.CRITERION`).
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import pandas as pd

from . import paper

EARLY_AOA_WINDOW_S = 0.5


def _f(x) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return math.nan
    return v


def _time_mean(t: np.ndarray, y: np.ndarray) -> float:
    if len(t) < 2:
        return float(y.mean()) if len(y) else math.nan
    return float(np.trapezoid(y, t) / (t[-1] - t[0]))


def tension_jump(history: pd.DataFrame, t_jump: float = paper.CASE2_JUMP_TIME_S) -> tuple[float, float, float]:
    """(before, after, peak) base force, N: last sample before t_jump, first at or after it, and the
    largest sample in [t_jump, t_jump + 0.5 s)."""
    t = history["t"].to_numpy()
    f = history["tension_N"].to_numpy()
    eps = 1e-9
    before = f[t < t_jump - eps]
    after = f[t >= t_jump - eps]
    window = f[(t >= t_jump - eps) & (t < t_jump + 0.5 - eps)]
    return (float(before[-1]) if len(before) else math.nan, float(after[0]) if len(after) else math.nan,
            float(window.max()) if len(window) else math.nan)


def mean_powered_tension(history: pd.DataFrame) -> float:
    """Time average of the base force over the samples with thrust > 0, N."""
    d = history[history["thrust_N"] > 0]
    return _time_mean(d["t"].to_numpy(), d["tension_N"].to_numpy())


def coast_tension(history: pd.DataFrame, t_full: float) -> float:
    """Time average of the base force between burnout (thrust 0) and full deployment, N."""
    d = history[(history["thrust_N"] <= 0) & (history["t"] > 0) & (history["t"] <= t_full + 1e-9)]
    return _time_mean(d["t"].to_numpy(), d["tension_N"].to_numpy()) if len(d) else math.nan


def early_aoa(history: pd.DataFrame, window: float = EARLY_AOA_WINDOW_S) -> float:
    """Time average of |angle of attack| over 0 < t <= window, deg."""
    d = history[(history["t"] > 0) & (history["t"] <= window + 1e-9)]
    return _time_mean(d["t"].to_numpy(), np.abs(d["aoa_deg"].to_numpy()))


def metrics(summaries: Mapping[int, Mapping], histories: Mapping[int, pd.DataFrame] | None = None) -> dict:
    """Flat {metric: value} for the paper cases present: `<summary key>_c<k>` per case, the case 2
    tension jump, the case 4 mean powered tension (these two need the histories), and the best case
    by range and by the paper's criterion (NaN if a case is missing or did not finish)."""
    histories = histories or {}
    m: dict[str, float] = {}
    for k, s in summaries.items():
        for key in ("segments_at_burnout", "full_deployment_time_s", "vy_at_full_deployment_mps", "range_m",
                    "flight_time_s", "peak_tension_N", "max_abs_aoa_powered_deg", "peak_tail_acceleration_mps2"):
            m[f"{key}_c{k}"] = _f(s.get(key))
        if k in histories:
            m[f"early_aoa_deg_c{k}"] = early_aoa(histories[k])
            m[f"mean_powered_tension_N_c{k}"] = mean_powered_tension(histories[k])
            m[f"coast_tension_N_c{k}"] = coast_tension(histories[k], m[f"full_deployment_time_s_c{k}"])
    if 2 in histories:
        m["case2_tension_before_N"], m["case2_tension_after_N"], m["case2_tension_peak_N"] = tension_jump(histories[2])
    if 4 in histories:
        m["case4_mean_powered_tension_N"] = mean_powered_tension(histories[4])
    m["best_case_by_range"] = _best(m, "range_m", max)
    m["best_case_by_criterion"] = _best(m, "full_deployment_time_s", min)
    return m


def _best(m: dict, key: str, pick) -> float:
    vals = {k: m.get(f"{key}_c{k}", math.nan) for k in paper.CASES}
    if any(math.isnan(v) for v in vals.values()):
        return math.nan
    return float(pick(vals, key=vals.get))


def ranking(m: dict, key: str, descending: bool) -> list[int]:
    """Cases ordered best first by metric `key` (cases without a value are left out)."""
    vals = [(m[f"{key}_c{k}"], k) for k in paper.CASES if not math.isnan(m.get(f"{key}_c{k}", math.nan))]
    return [k for _, k in sorted(vals, reverse=descending)]


#: Rows of the numbers table: (metric prefix or name, quantity text, unit, per case?, relative
#: difference meaningful? (not where the paper's value is near zero)).
TABLE_ROWS = (
    ("segments_at_burnout", "segments deployed at burnout (t = 2 s)", "1", True, True),
    ("full_deployment_time_s", "full-deployment time (150 segments out)", "s", True, True),
    ("vy_at_full_deployment_mps", "rocket vertical velocity at full deployment", "m/s", True, False),
    ("case2_tension_before_N", "case 2: base tension just before t = 0.75 s", "N", False, True),
    ("case2_tension_after_N", "case 2: base tension just after t = 0.75 s", "N", False, True),
    ("case4_mean_powered_tension_N", "case 4: mean base tension, powered phase", "N", False, True),
)

TABLE_COLUMNS = ["quantity", "case", "unit", "paper", "ours", "difference", "relative_difference"]


def numbers_table(m: dict) -> pd.DataFrame:
    """One row per reported number: paper value, ours, ours - paper and (ours - paper) / |paper|
    (NaN for the vertical velocities, whose paper values are near zero), then the best-case rows (difference 0 if the same case, else 1)."""
    targets = paper.targets()
    rows = []
    for key, text, unit, per_case, relative in TABLE_ROWS:
        for k in (paper.CASES if per_case else [None]):
            name = f"{key}_c{k}" if per_case else key
            case = k if per_case else int(key[4])
            p, o = targets[name], m.get(name, math.nan)
            d = o - p
            rows.append(dict(quantity=text, case=case, unit=unit, paper=p, ours=o, difference=d,
                             relative_difference=d / abs(p) if p and relative else math.nan))
    for key, text in (("best_case_by_criterion", f"best case by the paper's criterion: {paper.CRITERION}"),
                      ("best_case_by_range", "best case by range (x of the rocket at ground impact)")):
        o = m.get(key, math.nan)
        rows.append(dict(quantity=text, case=None, unit="case", paper=float(paper.BEST_CASE), ours=o,
                         difference=math.nan if math.isnan(o) else float(o != paper.BEST_CASE),
                         relative_difference=math.nan))
    return pd.DataFrame(rows, columns=TABLE_COLUMNS)


def _fmt(x, unit: str = "", signed: bool = False) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if unit in ("1", "case"):
        return f"{x:+.0f}" if signed else f"{x:.0f}"
    if unit == "N":
        return f"{x / 1e3:+.2f} k" if signed else f"{x / 1e3:.2f} k"
    return f"{x:+.2f}" if signed else f"{x:.2f}"


def to_markdown(table: pd.DataFrame) -> str:
    """The numbers table in markdown; tensions in kN ('k' after the number), units in the header."""
    lines = ["| quantity | case | unit | paper | ours | ours - paper | (ours - paper) / abs(paper) |",
             "|---|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        unit = r["unit"]
        case = "-" if r["case"] is None or (isinstance(r["case"], float) and math.isnan(r["case"])) else int(r["case"])
        if unit == "case":
            diff = "-" if math.isnan(r["difference"]) else ("same" if r["difference"] == 0 else "**differs**")
            rel = ""
        else:
            diff = _fmt(r["difference"], unit, signed=True)
            rel = "-" if math.isnan(r["relative_difference"]) else f"{100 * r['relative_difference']:+.0f} %"
        shown_unit = "kN" if unit == "N" else unit
        lines.append(f"| {r['quantity']} | {case} | {shown_unit} | {_fmt(r['paper'], unit).removesuffix(' k')} | "
                     f"{_fmt(r['ours'], unit).removesuffix(' k')} | {diff.removesuffix(' k')} | {rel} |")
    return "\n".join(lines)


def tail_acceleration_jump(history: pd.DataFrame, after: float = 0.3) -> tuple[float, float]:
    """(largest change of |tail acceleration| between two history samples after t = `after` while the
    line is still coming out, m/s^2; the time of the later sample, s): the 'sharp changes' of Fig. 10."""
    n_max = history["segments_deployed"].max()
    d = history[(history["t"] > after) & (history["segments_deployed"] < n_max)]
    a = np.hypot(d["tail_ax"].to_numpy(), d["tail_ay"].to_numpy())
    if len(a) < 2:
        return math.nan, math.nan
    j = int(np.argmax(np.abs(np.diff(a))))
    return float(abs(a[j + 1] - a[j])), float(d["t"].to_numpy()[j + 1])


def powered_tension_spread(history: pd.DataFrame, after: float = 0.3) -> tuple[float, float]:
    """(min, max) base force over the powered samples after t = `after`, N."""
    d = history[(history["thrust_N"] > 0) & (history["t"] > after)]
    return float(d["tension_N"].min()), float(d["tension_N"].max())


def along_path_acceleration(history: pd.DataFrame, t: float) -> tuple[float, float]:
    """(rocket acceleration along its velocity, m/s^2, from the two samples before t; rocket mass then, kg)."""
    d = history[history["t"] < t - 1e-9].iloc[-2:]
    v = d[["vx", "vy"]].to_numpy()
    dt = float(d["t"].iloc[1] - d["t"].iloc[0])
    u = v[1] / np.linalg.norm(v[1])
    return float((v[1] - v[0]) @ u / dt), float(d["mass_kg"].iloc[1])


def powered_impulse(history: pd.DataFrame, column: str) -> float:
    """Time integral (trapezoid) of a column over the samples with thrust > 0 (N s for a force)."""
    d = history[history["thrust_N"] > 0]
    return float(np.trapezoid(d[column].to_numpy(), d["t"].to_numpy()))
