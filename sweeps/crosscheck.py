"""Cross-check of the TMM solver against the Kane and Exudyn references, quantity by quantity.

    cases = crosscheck.default_cases()                 # chain N = 10, 100; paper_2019 cases 1-4
    runs = crosscheck.run_cases(cases)                 # every solver on every case
    table = crosscheck.compare(runs)                   # one row per case, quantity and reference
    crosscheck.write_table(table, "results/crosscheck")  # crosscheck.csv + crosscheck.md

Each row holds both solvers' values, the absolute and relative difference, the tolerance and
pass/fail, and the wall time of both solvers on that case. `timing(...)` measures wall time per
step against N for the paper's Fig. 3 and `plot_timing` / `plot_phi` draw Fig. 3 and Fig. 4.
This module imports the solvers; the solvers never import it.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

import miclic

log = logging.getLogger(__name__)

#: TMM vs Kane on the chain (same model, same RK4 step): max over time of |phi_k - phi_k'|, rad.
TOL_CHAIN_KANE_RAD = 1e-8
#: TMM vs Exudyn on the chain (generalized-alpha at a small step), rad.
TOL_CHAIN_EXUDYN_RAD = 1e-5
#: Energy drift bound, max |E - E0| / (total weight x length), per solver (RK4 at 1e-3 s gives ~1e-9).
TOL_ENERGY = {"tmm": 1e-8, "kane": 1e-8, "exudyn": 1e-6}


@dataclass(frozen=True)
class Tolerance:
    """Pass if |a - b| <= max(abs, rel * |b|) (b: the reference value)."""

    abs: float = 0.0
    rel: float = 0.0

    def passes(self, a: float, b: float) -> bool:
        if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
            return True
        d = abs(a - b)
        return bool(d <= max(self.abs, self.rel * abs(b)))

    def text(self) -> str:
        parts = []
        if self.rel:
            parts.append(f"rel {self.rel:.3g}")
        if self.abs:
            parts.append(f"abs {self.abs:g}")
        return " or ".join(parts)


#: paper_2019 quantities and tolerances (issue 3; the last two are this module's choice).
PAPER_TOLERANCES: dict[str, Tolerance] = {
    "range_m": Tolerance(rel=5e-3),
    "flight_time_s": Tolerance(rel=5e-3),
    "peak_tension_N": Tolerance(rel=2e-2),
    "segments_at_burnout": Tolerance(abs=1.0),
    "full_deployment_time_s": Tolerance(rel=5e-3),
    "max_abs_aoa_powered_deg": Tolerance(abs=0.1, rel=2e-2),
}
UNITS = {"range_m": "m", "flight_time_s": "s", "peak_tension_N": "N", "segments_at_burnout": "1",
         "full_deployment_time_s": "s", "max_abs_aoa_powered_deg": "deg", "energy_drift_rel": "1"}

TABLE_COLUMNS = ["case", "quantity", "unit", "tmm", "reference", "reference_value", "abs_diff", "rel_diff",
                 "tolerance", "passed", "tmm_time_s", "reference_time_s"]


# -- cases ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """A scenario and the references it is checked against ('kane', 'exudyn')."""

    name: str
    scenario: miclic.Scenario
    references: tuple[str, ...]
    description: str = ""

    @property
    def is_chain(self) -> bool:
        return self.scenario.kind == "pinned_chain"


def chain_case(n: int) -> Case:
    """Validation chain of N rods; phi_1 and phi_50 (phi_N if N < 50) are compared."""
    ks = [1, 50] if n >= 50 else [1, n]
    sc = miclic.load_scenario("validation_chain", {"outputs.phi_segments": [1], "line.sections[0].length": float(n)})
    sc = miclic.apply_overrides(sc, {"outputs.phi_segments": ks})
    return Case(f"chain_{n}", sc, ("kane", "exudyn"), f"validation chain, N = {n}, 2 s")


def paper_case(k: int, short: bool = False) -> Case:
    """paper_2019 thrust case k; short=True uses a 20 m + 10 m line (30 segments) for fast tests."""
    over = {"thrust.case": k}
    desc = f"paper_2019 case {k}"
    name = f"paper_case{k}"
    if short:
        over.update({"outputs.phi_segments": [1, 30], "line.sections[0].length": 20.0, "line.sections[1].length": 10.0})
        desc += ", line shortened to 20 m + 10 m"
        name += "_short"
    return Case(name, miclic.load_scenario("paper_2019", over), ("exudyn",), desc)


def default_cases() -> list[Case]:
    """The issue's cases: chain N = 10 and 100, paper_2019 cases 1-4."""
    return [chain_case(10), chain_case(100), *(paper_case(k) for k in (1, 2, 3, 4))]


def quick_cases() -> list[Case]:
    """Fast subset: chain N = 10 and the shortened paper case 1."""
    return [chain_case(10), paper_case(1, short=True)]


def case_by_name(name: str) -> Case:
    """'chain_<N>', 'paper_case<k>' or 'paper_case<k>_short'."""
    try:
        if name.startswith("chain_"):
            return chain_case(int(name[6:]))
        if name.startswith("paper_case"):
            rest = name[10:]
            short = rest.endswith("_short")
            return paper_case(int(rest.removesuffix("_short")), short=short)
    except ValueError:
        pass
    raise miclic.ScenarioError(f"case = {name!r} is invalid: must be chain_<N>, paper_case<1-4> or paper_case<1-4>_short")


# -- running the solvers --------------------------------------------------------------------------
@dataclass
class SolverRun:
    """One solver on one case: summary dict, history DataFrame, wall time (s), step (s)."""

    solver: str
    summary: dict
    history: pd.DataFrame | None
    wall_time_s: float
    dt: float


@dataclass
class CaseRuns:
    case: Case
    runs: dict[str, SolverRun] = field(default_factory=dict)


def run_tmm(sc: miclic.Scenario, history: bool = True, arch: str | None = None) -> SolverRun:
    import tmm_taichi

    t0 = time.perf_counter()
    res = tmm_taichi.simulate(sc, history=history, arch=arch)
    return SolverRun("tmm", dict(res.summary), res.history, time.perf_counter() - t0, sc.integration.dt)


def run_kane(sc: miclic.Scenario, history: bool = True) -> SolverRun:
    """Kane with numpy's OpenBLAS on one thread (several threads are slower on a busy machine)."""
    import reference_kane

    with blas_threads(1):
        res = reference_kane.simulate(sc, history=history)
    return SolverRun("kane", res.summary, res.history, res.wall_time_s, sc.integration.dt)


def run_exudyn(sc: miclic.Scenario, history: bool = True, dt: float | None = None) -> SolverRun:
    import reference_exudyn

    res = reference_exudyn.simulate(sc, history=history, dt=dt)
    return SolverRun("exudyn", res.summary, res.history, res.wall_time_s, res.dt)


def run_cases(cases, exudyn_dt_chain: float | None = None, exudyn_dt_paper: float | None = None,
              arch: str | None = None, progress=None) -> list[CaseRuns]:
    """Run TMM and each case's references. exudyn_dt_*: Exudyn step, s (None: its default)."""
    out = []
    for case in cases:
        cr = CaseRuns(case)
        log.info("case %s: tmm", case.name)
        cr.runs["tmm"] = run_tmm(case.scenario, arch=arch)
        tmm_warm = run_tmm(case.scenario, history=False, arch=arch)  # without the kernel compile
        cr.runs["tmm"].wall_time_s = tmm_warm.wall_time_s
        if "kane" in case.references:
            log.info("case %s: kane", case.name)
            cr.runs["kane"] = run_kane(case.scenario)
        if "exudyn" in case.references:
            log.info("case %s: exudyn", case.name)
            cr.runs["exudyn"] = run_exudyn(case.scenario, dt=exudyn_dt_chain if case.is_chain else exudyn_dt_paper)
        if progress is not None:
            progress(case.name)
        out.append(cr)
    return out


# -- comparison -----------------------------------------------------------------------------------
def max_history_difference(a: pd.DataFrame, b: pd.DataFrame, column: str) -> tuple[float, int]:
    """max over common sample times of |a[column] - b[column]| and the number of common samples."""
    ka = np.round(a["t"].to_numpy() * 1e6).astype(np.int64)  # microsecond keys
    kb = np.round(b["t"].to_numpy() * 1e6).astype(np.int64)
    common, ia, ib = np.intersect1d(ka, kb, return_indices=True)
    if len(common) == 0:
        return math.nan, 0
    d = np.abs(a[column].to_numpy()[ia] - b[column].to_numpy()[ib])
    return float(np.nanmax(d)), len(common)


def _num(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _row(case, quantity, unit, a, ref, b, tol_text, passed, ta, tb, abs_diff=None, rel_diff=None):
    a, b = _num(a), _num(b)
    if abs_diff is None:
        abs_diff = abs(a - b)
    if rel_diff is None:
        rel_diff = abs_diff / abs(b) if b not in (0.0,) and not math.isnan(b) else math.nan
    return dict(case=case, quantity=quantity, unit=unit, tmm=a, reference=ref, reference_value=b, abs_diff=abs_diff,
                rel_diff=rel_diff, tolerance=tol_text, passed=bool(passed), tmm_time_s=ta, reference_time_s=tb)


def _reference_runs(cr: CaseRuns):
    """(name, run) of each of the case's references that was run, in the case's order."""
    return [(ref, cr.runs[ref]) for ref in cr.case.references if ref in cr.runs]


def compare_chain(cr: CaseRuns) -> list[dict]:
    case, tmm = cr.case, cr.runs["tmm"]
    rows = []
    for ref, r in _reference_runs(cr):
        tol = TOL_CHAIN_KANE_RAD if ref == "kane" else TOL_CHAIN_EXUDYN_RAD
        for k in case.scenario.outputs.phi_segments:
            col = f"phi_{k}"
            d, n = max_history_difference(tmm.history, r.history, col)
            scale = float(np.nanmax(np.abs(r.history[col].to_numpy())))
            ok = n > 1 and d <= tol
            rows.append(_row(case.name, f"{col} at t_end (diff: max over t)", "rad", tmm.history[col].iloc[-1], ref,
                             r.history[col].iloc[-1], f"abs {tol:g} (max over {n} samples)", ok, tmm.wall_time_s,
                             r.wall_time_s, abs_diff=d, rel_diff=d / scale if scale else math.nan))
        ea, eb = _num(tmm.summary["energy_drift_rel"]), _num(r.summary["energy_drift_rel"])
        ok = ea <= TOL_ENERGY["tmm"] and eb <= TOL_ENERGY[ref]
        rows.append(_row(case.name, "energy_drift_rel", "1", ea, ref, eb,
                         f"tmm <= {TOL_ENERGY['tmm']:g}, {ref} <= {TOL_ENERGY[ref]:g}", ok, tmm.wall_time_s, r.wall_time_s))
    return rows


def compare_paper(cr: CaseRuns) -> list[dict]:
    case, tmm = cr.case, cr.runs["tmm"]
    rows = []
    for ref, r in _reference_runs(cr):
        for q, tol in PAPER_TOLERANCES.items():
            a, b = _num(tmm.summary.get(q)), _num(r.summary.get(q))
            rows.append(_row(case.name, q, UNITS[q], a, ref, b, tol.text(), tol.passes(a, b), tmm.wall_time_s,
                             r.wall_time_s))
        st_a, st_b = tmm.summary.get("status"), r.summary.get("status")
        rows.append(_row(case.name, f"status ({st_a} / {st_b})", "", math.nan, ref, math.nan, "equal", st_a == st_b,
                         tmm.wall_time_s, r.wall_time_s, abs_diff=math.nan, rel_diff=math.nan))
    return rows


def compare(runs: list[CaseRuns]) -> pd.DataFrame:
    """The cross-check table: one row per case, quantity and reference solver."""
    rows = []
    for cr in runs:
        rows += compare_chain(cr) if cr.case.is_chain else compare_paper(cr)
    return pd.DataFrame(rows, columns=TABLE_COLUMNS)


# -- tables ---------------------------------------------------------------------------------------
def _fmt(x) -> str:
    if isinstance(x, (bool, np.bool_)):
        return "pass" if x else "**FAIL**"
    if isinstance(x, (float, np.floating)):
        if math.isnan(x):
            return ""
        return f"{x:.6g}"
    return str(x)


def to_markdown(table: pd.DataFrame) -> str:
    """Markdown table of the cross-check."""
    cols = list(table.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in table.iterrows():
        lines.append("| " + " | ".join(_fmt(row[c]) for c in cols) + " |")
    return "\n".join(lines)


def write_table(table: pd.DataFrame, out_dir: str | Path) -> dict[str, Path]:
    """crosscheck.csv and crosscheck.md in out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / "crosscheck.csv", "md": out / "crosscheck.md"}
    table.to_csv(paths["csv"], index=False)
    paths["md"].write_text(to_markdown(table) + "\n", encoding="utf-8")
    return paths


# -- timing (paper Fig. 3) ------------------------------------------------------------------------
TIMING_NS = (10, 25, 50, 100, 150, 200)


def _timing_scenario(n: int, t_max: float) -> miclic.Scenario:
    sc = chain_case(n).scenario
    return miclic.apply_overrides(sc, {"integration.t_max": t_max, "outputs.history_every": 1000})


class blas_threads:
    """Best-effort: run numpy's OpenBLAS with n threads inside the block (ctypes; no-op if not found).

    The dense Kane solve otherwise uses every core and, on a shared machine, slows down by an order
    of magnitude when they are busy; one thread makes its timing comparable with the others'.
    """

    def __init__(self, n: int):
        self.n, self.old, self.lib = n, None, None
        try:
            import ctypes
            paths = sorted({ln.split()[-1] for ln in open("/proc/self/maps") if "openblas" in ln.lower() and ".so" in ln})
            for p in paths:
                lib = ctypes.CDLL(p)
                for prefix in ("scipy_openblas_", "openblas_"):
                    for suffix in ("64_", ""):
                        if hasattr(lib, f"{prefix}set_num_threads{suffix}"):
                            self.lib = (getattr(lib, f"{prefix}set_num_threads{suffix}"),
                                        getattr(lib, f"{prefix}get_num_threads{suffix}"))
                            return
        except OSError:
            pass

    def __enter__(self):
        if self.lib is not None:
            self.old = self.lib[1]()
            self.lib[0](self.n)
        else:
            log.info("OpenBLAS not found: timing with numpy's default threads")
        return self

    def __exit__(self, *exc):
        if self.lib is not None and self.old is not None:
            self.lib[0](self.old)


def _time_once(solver: str, sc: miclic.Scenario, batch: int, arch: str | None) -> tuple[float, int]:
    """(wall time s, simulations) of one timed run."""
    if solver == "tmm":
        import tmm_taichi
        t0 = time.perf_counter()
        tmm_taichi.simulate(sc, history=False, arch=arch)
        return time.perf_counter() - t0, 1
    if solver == "tmm_batch":
        import tmm_taichi
        t0 = time.perf_counter()
        tmm_taichi.simulate_batch([sc] * batch, history=False, arch=arch)
        return time.perf_counter() - t0, batch
    if solver == "kane":
        import reference_kane
        with blas_threads(1):
            return reference_kane.simulate(sc, history=False).wall_time_s, 1
    if solver == "exudyn":
        import reference_exudyn
        res = reference_exudyn.simulate(sc, history=False, dt=sc.integration.dt)
        return res.wall_time_s - res.build_time_s, 1  # the time loop, like Kane's
    raise ValueError(f"unknown solver {solver!r}")


def timing(ns=TIMING_NS, t_max: float = 0.2, batch: int = 64, solvers=("tmm", "tmm_batch", "kane", "exudyn"),
           arch: str | None = None, repeats: int = 3, progress=None) -> pd.DataFrame:
    """Wall time per step (s) against N on the validation chain, all solvers at dt = 1e-3 s.

    tmm: one simulation; tmm_batch: a batch of `batch` identical chains, time per simulation;
    kane (numpy's OpenBLAS on one thread), exudyn: one simulation. TMM gets a warm-up run first
    (its kernel compile is excluded).
    Each point is the fastest of `repeats` runs (the least disturbed by other load).
    Rows: solver, n_segments, steps, wall_s, s_per_step.
    """
    rows = []
    for n in ns:
        sc = _timing_scenario(n, t_max)
        steps = int(round(t_max / sc.integration.dt))
        for solver in solvers:
            if solver.startswith("tmm"):
                _time_once(solver, sc, batch, arch)  # compile / warm-up
            best = min((_time_once(solver, sc, batch, arch) for _ in range(max(1, repeats))), key=lambda x: x[0])
            wall, per = best
            rows.append(dict(solver=solver, n_segments=n, steps=steps, wall_s=wall, s_per_step=wall / per / steps))
            log.info("timing %s N=%d: %.3g s/step", solver, n, wall / per / steps)
            if progress is not None:
                progress(f"{solver} N={n}")
    return pd.DataFrame(rows)


def fitted_slopes(df: pd.DataFrame, n_min: int = 100) -> dict[str, float]:
    """Slope of log(s_per_step) against log(N) per solver, fitted over N >= n_min."""
    out = {}
    for solver, g in df.groupby("solver", sort=False):
        g = g[g.n_segments >= n_min]
        if len(g) >= 2:
            out[solver] = float(np.polyfit(np.log(g.n_segments), np.log(g.s_per_step), 1)[0])
    return out


LABELS = {"tmm": "Riccati-TMM (Taichi), 1 run", "tmm_batch": "Riccati-TMM, per run in a batch",
          "kane": "Kane (dense, numpy)", "exudyn": "Exudyn (redundant, gen.-alpha)"}


def plot_timing(df: pd.DataFrame, *, ax=None, path=None, n_min: int = 100):
    """Log-log wall time per step against N with fitted slopes (paper Fig. 3). Returns the Figure."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = ax.figure if ax is not None else plt.figure(figsize=(6.4, 4.4))
    ax = ax or fig.add_subplot(111)
    slopes = fitted_slopes(df, n_min)
    for solver, g in df.groupby("solver", sort=False):
        label = f"{LABELS.get(solver, solver)}: slope {slopes.get(solver, math.nan):.2f}"
        ax.loglog(g.n_segments, g.s_per_step, "o-", label=label)
    ax.set_xlabel("number of segments N")
    ax.set_ylabel("wall time per step (s)")
    ax.set_title(f"Validation chain: cost per step (slopes fitted for N >= {n_min})", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
    return fig


def plot_phi(histories: dict[str, pd.DataFrame], ks=(1, 50), *, path=None):
    """phi_k(t) of every solver, one panel per k (paper Fig. 4). histories: solver -> DataFrame."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(ks), 1, figsize=(6.4, 2.6 * len(ks)), sharex=True, squeeze=False)
    styles = {"tmm": ("-", 2.5), "kane": ("--", 1.5), "exudyn": (":", 1.5)}
    for ax, k in zip(axes[:, 0], ks):
        for solver, h in histories.items():
            ls, lw = styles.get(solver, ("-", 1.0))
            ax.plot(h["t"], h[f"phi_{k}"], ls, lw=lw, label=solver)
        ax.set_ylabel(f"phi_{k} (rad)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    axes[0, 0].set_title("Validation chain N = 100: absolute angles of segments " + " and ".join(map(str, ks)), fontsize=10)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
    return fig


# -- docs/CROSSCHECK.md ---------------------------------------------------------------------------
def crosscheck_markdown(table: pd.DataFrame, runs: list[CaseRuns] | None = None, timing_df: pd.DataFrame | None = None,
                        figures: dict[str, str] | None = None, command: str = "miclic crosscheck") -> str:
    """The whole docs/CROSSCHECK.md page."""
    from reference_exudyn import exudyn_version

    n_fail = int((~table.passed).sum())
    lines = ["# Cross-check: Riccati-TMM against the Kane and Exudyn references", "",
             f"Regenerate with `{command}`. Exudyn {exudyn_version()}. "
             f"{len(table)} rows, {n_fail} failed.", "",
             "Tolerances (issue 3): TMM vs Kane 1e-8 rad and TMM vs Exudyn 1e-5 rad on the chain (max over the "
             "0.01 s history samples of the absolute angle difference); on `paper_2019`, range and flight time "
             "within 0.5 %, peak tension within 2 %, segments at burnout within 1. Chosen here: full deployment time "
             "within 0.5 %, max |AoA| while powered within 2 % or 0.1 deg, energy drift per solver as listed. "
             "A row passes if |tmm - reference| <= max(abs, rel x |reference|).", ""]
    if runs:
        lines += ["| case | description | TMM dt (s) | reference | reference dt (s) | reference wall time (s) |",
                  "|---|---|---|---|---|---|"]
        for cr in runs:
            for ref in cr.case.references:
                if ref in cr.runs:
                    r = cr.runs[ref]
                    lines.append(f"| {cr.case.name} | {cr.case.description} | {cr.runs['tmm'].dt:g} | {ref} | "
                                 f"{r.dt:g} | {r.wall_time_s:.1f} |")
        lines.append("")
    lines += ["## Headline", "", headline(table), "", "## Largest difference per quantity", "",
              "| reference | quantity | cases | max abs diff | max rel diff | all pass |", "|---|---|---|---|---|---|"]
    for (ref, q), g in table.groupby(["reference", "quantity_key"] if "quantity_key" in table else
                                     ["reference", table.quantity.str.split(" ").str[0]], sort=False):
        lines.append(f"| {ref} | {q} | {g.case.nunique()} | {_fmt(g.abs_diff.max())} | {_fmt(g.rel_diff.max())} | "
                     f"{'yes' if g.passed.all() else '**no**'} |")
    lines += ["", "## Table", "", to_markdown(table), ""]
    if timing_df is not None:
        slopes = fitted_slopes(timing_df)
        lines += ["## Cost per step against N (paper Fig. 3)", "",
                  "Validation chain, dt = 1e-3 s for every solver, wall time per step (fastest of 3 runs of "
                  "200 steps, time loop only); TMM without its kernel compile, on the CPU; Kane with OpenBLAS on one "
                  "thread. Below N of about 100 every solver's cost is mostly its fixed per-step overhead (Python "
                  "calls, kernel launch), so the slopes are fitted for N >= 100, where the O(N^3) of the dense Kane "
                  "solve shows. Fitted log-log slopes: "
                  + ", ".join(f"{s} {v:.2f}" for s, v in slopes.items()) + ".", ""]
        piv = timing_df.pivot(index="n_segments", columns="solver", values="s_per_step")
        lines += ["| N | " + " | ".join(f"{c} (s/step)" for c in piv.columns) + " |",
                  "|---|" + "---|" * len(piv.columns)]
        for n, row in piv.iterrows():
            lines.append(f"| {n} | " + " | ".join(f"{v:.3g}" for v in row) + " |")
        lines.append("")
    for title, rel in (figures or {}).items():
        lines += [f"![{title}]({rel})", ""]
    return "\n".join(lines)


def headline(table: pd.DataFrame) -> str:
    """One sentence for the README: how closely TMM matches the references, and whether all rows pass."""
    parts = []
    q = table.quantity.str.split(" ").str[0]
    chain = table[table.case.str.startswith("chain") & q.str.startswith("phi")]
    refs = [f"{name} to {chain[chain.reference == ref].abs_diff.max():.1e} rad"
            for ref, name in (("kane", "Kane"), ("exudyn", "Exudyn")) if (chain.reference == ref).any()]
    if refs:
        parts.append("on the validation chain TMM matches " + " and ".join(refs))
    paper = table[table.case.str.startswith("paper") & q.isin(list(PAPER_TOLERANCES))]
    if len(paper):
        pq = paper.quantity.str.split(" ").str[0]
        worst = {k: paper[pq == k].rel_diff.max() for k in ("range_m", "flight_time_s", "peak_tension_N")}
        nseg = paper[pq == "segments_at_burnout"].abs_diff.max()
        parts.append(f"on {paper.case.nunique()} paper_2019 case(s) TMM matches Exudyn to "
                     f"{worst['range_m']:.1e} in range, {worst['flight_time_s']:.1e} in flight time, "
                     f"{worst['peak_tension_N']:.1e} in peak tension (relative) and {nseg:.0f} in segments at burnout")
    n_fail = int((~table.passed).sum())
    verdict = "all rows pass" if n_fail == 0 else f"{n_fail} row(s) FAIL"
    text = "; ".join(parts) + f" ({verdict})."
    return text[0].upper() + text[1:] if parts else verdict


# -- sweeps: `miclic sweep --crosscheck K` ---------------------------------------------------------
def crosscheck_sweep(defn, table: pd.DataFrame, k: int, out_dir=None) -> int:
    """Run the Exudyn reference on k sweep points spread over the table and compare with TMM.

    Writes crosscheck_sweep.csv/.md in out_dir; returns 1 if any row fails, else 0.
    """
    from .design import build_scenarios, sample_points

    sub = sample_points(table, k)
    cols = list(defn.columns)
    scenarios = build_scenarios(defn, sub[cols])
    rows = []
    for (sim_id, trow), sc in zip(sub.iterrows(), scenarios):
        log.info("sweep cross-check: sim %s with Exudyn", sim_id)
        ex = run_exudyn(sc, history=False)
        name = f"sim {sim_id} (" + ", ".join(f"{c}={trow[c]}" for c in cols) + ")"
        for q, tol in PAPER_TOLERANCES.items():
            a, b = _num(trow.get(q)), _num(ex.summary.get(q))
            rows.append(_row(name, q, UNITS[q], a, "exudyn", b, tol.text(), tol.passes(a, b), math.nan, ex.wall_time_s))
    out = pd.DataFrame(rows, columns=TABLE_COLUMNS)
    if out_dir is not None:
        d = Path(out_dir)
        d.mkdir(parents=True, exist_ok=True)
        out.to_csv(d / "crosscheck_sweep.csv", index=False)
        (d / "crosscheck_sweep.md").write_text(to_markdown(out) + "\n", encoding="utf-8")
    print(to_markdown(out))
    return 0 if bool(out.passed.all()) else 1
