"""Thrust curves: piecewise-linear tables of (time s, thrust N), the paper's four cases, RASP .eng.

A curve is a list of points with non-decreasing times. Between consecutive points the thrust is
linear; two points at the same time make a jump (the curve is right-continuous: at the jump time
the later value holds, as in the paper's "8 kN for t < 0.75, 16 kN for 0.75 <= t"). Before the
first point and after the last one the thrust is zero. Every distinct time is a breakpoint that
the solvers keep as a step boundary.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from .errors import ScenarioError, check

#: The paper's Table 1, total impulse 20 kN s in 2 s, as (time s, thrust N) points.
PAPER_CASES: dict[int, tuple[str, tuple[tuple[float, float], ...]]] = {
    1: ("neutral", ((0.0, 10e3), (2.0, 10e3))),
    2: ("dual thrust", ((0.0, 8e3), (0.75, 8e3), (0.75, 16e3), (1.25, 16e3), (1.25, 8e3), (2.0, 8e3))),
    3: ("progressive", ((0.0, 8e3), (2.0, 12e3))),
    4: ("regressive", ((0.0, 12e3), (2.0, 8e3))),
}
CASE_NAMES = {name: num for num, (name, _) in PAPER_CASES.items()}
CASE_ALIASES = {"dual": 2, "dual_thrust": 2, "neutral": 1, "progressive": 3, "regressive": 4}


def paper_case_number(case: int | str) -> int:
    """The paper case number (1-4) for a number, a numeric string or a name like 'regressive'."""
    if isinstance(case, str):
        key = case.strip().lower()
        if key.isdigit():
            case = int(key)
        elif key in CASE_NAMES:
            return CASE_NAMES[key]
        elif key in CASE_ALIASES:
            return CASE_ALIASES[key]
        else:
            allowed = ", ".join([*map(str, PAPER_CASES), *CASE_NAMES, *CASE_ALIASES])
            raise ScenarioError(f"thrust.case = {case!r} is invalid: must be one of {allowed}")
    if isinstance(case, bool) or not isinstance(case, int) or case not in PAPER_CASES:
        raise ScenarioError(f"thrust.case = {case!r} is invalid: must be one of 1, 2, 3, 4")
    return case


@dataclasses.dataclass(frozen=True)
class ThrustCurve:
    """Thrust against time: `times_s` (s, non-decreasing) and `thrust_N` (N, >= 0)."""

    times_s: tuple[float, ...]
    thrust_N: tuple[float, ...]
    name: str = "table"
    scale: float = 1.0  # the factor already applied to thrust_N (`thrust.scale`), recorded for re-scaling

    def __post_init__(self):
        times = tuple(float(t) for t in self.times_s)
        forces = tuple(float(f) for f in self.thrust_N)
        object.__setattr__(self, "times_s", times)
        object.__setattr__(self, "thrust_N", forces)
        check(len(times) >= 2, "thrust.table", list(zip(times, forces)), "at least two (t, F) points")
        check(len(times) == len(forces), "thrust.table", (len(times), len(forces)), "equal numbers of times and thrusts")
        for k, (t, f) in enumerate(zip(times, forces)):
            check(math.isfinite(t) and t >= 0.0, f"thrust.table[{k}].t", t, "a finite time >= 0 s")
            check(math.isfinite(f) and f >= 0.0, f"thrust.table[{k}].F", f, "a finite thrust >= 0 N")
        for k in range(1, len(times)):
            check(times[k] >= times[k - 1], f"thrust.table[{k}].t", times[k],
                  f"non-decreasing (the previous point is at t = {times[k - 1]} s)")
            if k >= 2:
                check(not (times[k] == times[k - 1] == times[k - 2]), f"thrust.table[{k}].t", times[k],
                      "used by at most two points (a jump)")
        check(self.total_impulse_Ns > 0.0, "thrust.table", list(zip(times, forces)), "a curve with positive total impulse")

    # -- constructors -------------------------------------------------------------------------
    @classmethod
    def table(cls, points, name: str = "table") -> ThrustCurve:
        """From (time s, thrust N) pairs."""
        try:
            pts = [(float(t), float(f)) for t, f in points]
        except (TypeError, ValueError) as exc:
            raise ScenarioError(f"thrust.table = {points!r} is invalid: must be a list of [time_s, thrust_N] pairs ({exc})") from None
        if not pts:
            raise ScenarioError("thrust.table = [] is invalid: must be at least two (t, F) points")
        return cls(tuple(t for t, _ in pts), tuple(f for _, f in pts), name)

    @classmethod
    def paper_case(cls, case: int | str) -> ThrustCurve:
        """One of the paper's four Table 1 profiles, by number (1-4) or name."""
        num = paper_case_number(case)
        name, pts = PAPER_CASES[num]
        return cls.table(pts, name=f"case {num} ({name})")

    @classmethod
    def from_eng(cls, path: str | Path) -> ThrustCurve:
        """Parse a RASP .eng file: ';' comments, a header line, then 'time thrust' pairs.

        A leading (0, 0) point is added when the file does not start at t = 0, as RASP readers do.
        """
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8", errors="replace")
        except OSError as exc:
            raise ScenarioError(f"thrust.eng = '{path}' is invalid: the file cannot be read ({exc.strerror})") from None
        lines = [ln.split(";", 1)[0].strip() for ln in text.splitlines()]
        lines = [ln for ln in lines if ln]
        if not lines:
            raise ScenarioError(f"thrust.eng = '{path}' is invalid: must hold a RASP header line and thrust points; the file is empty")
        header, *rows = lines
        if len(header.split()) < 7:
            raise ScenarioError(f"thrust.eng = '{path}' is invalid: the header line {header!r} must have 7 fields "
                                "(name diameter_mm length_mm delays propellant_kg total_kg maker)")
        pts = []
        for k, row in enumerate(rows, start=2):
            parts = row.split()
            try:
                t, f = float(parts[0]), float(parts[1])
            except (IndexError, ValueError):
                raise ScenarioError(f"thrust.eng = '{path}' is invalid: data line {k} {row!r} must be 'time_s thrust_N'") from None
            pts.append((t, f))
        if not pts:
            raise ScenarioError(f"thrust.eng = '{path}' is invalid: must hold at least one thrust point after the header")
        if pts[0][0] > 0.0:
            pts.insert(0, (0.0, 0.0))
        return cls.table(pts, name=header.split()[0])

    def scaled(self, factor: float) -> ThrustCurve:
        """The same curve with every thrust multiplied by factor / self.scale, so that `scale` is
        the factor from the unscaled table (a motor performing 5 % above its table: 1.05). The
        propellant mass is the scenario's, so c_eff scales with the thrust."""
        if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not (0.1 <= factor <= 10.0):
            raise ScenarioError(f"thrust.scale = {factor!r} is invalid: must be a finite number >= 0.1 and <= 10 (1: the table as given)")
        k = float(factor) / self.scale
        return dataclasses.replace(self, thrust_N=tuple(f * k for f in self.thrust_N), scale=float(factor))

    # -- derived quantities -------------------------------------------------------------------
    @property
    def total_impulse_Ns(self) -> float:
        """Total impulse, N s (trapezoidal: exact for the piecewise-linear curve)."""
        t, f = np.asarray(self.times_s), np.asarray(self.thrust_N)
        return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))

    @property
    def burnout_time_s(self) -> float:
        """Last time the thrust is positive, s: the end of the last piece with thrust > 0."""
        t, f = self.times_s, self.thrust_N
        for k in range(len(t) - 1, 0, -1):
            if t[k] > t[k - 1] and (f[k] > 0.0 or f[k - 1] > 0.0):
                return t[k]
        return t[0]

    @property
    def breakpoints_s(self) -> tuple[float, ...]:
        """Distinct point times, s: every one is a step boundary in the solvers."""
        return tuple(sorted(set(self.times_s)))

    def thrust_at(self, t: float) -> float:
        """Thrust at time t, N (right-continuous at jumps, zero outside the table)."""
        times, forces = self.times_s, self.thrust_N
        if t < times[0] or t > times[-1]:
            return 0.0
        k = int(np.searchsorted(np.asarray(times), t, side="right")) - 1  # largest k with t_k <= t
        if k >= len(times) - 1:
            return forces[-1]
        t0, t1 = times[k], times[k + 1]  # t1 > t0 here: equal times would put k at the later one
        return forces[k] + (forces[k + 1] - forces[k]) * (t - t0) / (t1 - t0)

    def impulse_at(self, t: float) -> float:
        """Impulse delivered up to time t, N s."""
        times, forces = np.asarray(self.times_s), np.asarray(self.thrust_N)
        if t <= times[0]:
            return 0.0
        total = 0.0
        for k in range(len(times) - 1):
            t0, t1 = times[k], times[k + 1]
            if t1 <= t0:
                continue
            if t >= t1:
                total += 0.5 * (forces[k] + forces[k + 1]) * (t1 - t0)
            else:
                f_t = forces[k] + (forces[k + 1] - forces[k]) * (t - t0) / (t1 - t0)
                total += 0.5 * (forces[k] + f_t) * (t - t0)
                break
        return float(total)

    def describe(self) -> str:
        return f"{self.name}: {self.total_impulse_Ns:.0f} N s, burnout {self.burnout_time_s:g} s"
