"""Run the whole reproduction and write its figures and page.

    reproduce("docs")                          # docs/REPRODUCTION.md + docs/figures/repro_*.png
    reproduce("out/repro", Settings.quick())   # a reduced run (the test's)

Stages: the four paper flights, the validation chain (timing and angles), the sensitivity sets;
then the figures (PNG), the data behind them (CSV, beside the figures) and REPRODUCTION.md.
"""

from __future__ import annotations

import logging
import platform
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from . import figures as F
from . import flights as FL
from . import metrics as M
from . import paper
from . import report
from . import sensitivity as S
from . import validation as V

log = logging.getLogger(__name__)

FIG_PREFIX = "repro_"


@dataclass(frozen=True)
class Settings:
    """What a reproduction runs. The defaults are the full run (a few minutes on 2 cores)."""

    quick: bool = False
    timing_ns: tuple[int, ...] = (10, 25, 50, 100, 150, 200)
    timing_t_max: float = 0.2        # s simulated per timing run (200 steps of 1e-3 s)
    timing_repeats: int = 3          # fastest of
    timing_solvers: tuple[str, ...] = ("tmm", "tmm_batch", "kane", "exudyn")
    timing_batch: int = 16
    chain_n: int = 100
    chain_t_max: float = 2.0         # s, the paper's Fig. 4 span is not given; 2 s as docs/MODEL.md section 10
    chain_references: tuple[str, ...] = ("kane", "exudyn")
    exudyn_dt: float = 2.5e-4        # s, Exudyn's (implicit) step for Fig. 4
    flight_overrides: dict = field(default_factory=dict)
    params: tuple[S.Parameter, ...] = S.PARAMETERS
    n_lhs: int = 32
    n_refine: int = 16
    refine_shrink: float = 0.2
    sweep_t_max: float = 6.0         # s, sensitivity runs (every flight lands by then)
    seed: int = 1
    arch: str | None = None

    @classmethod
    def quick_settings(cls, **over) -> "Settings":
        """Reduced run for the test: short timing and chain, flights to 4 s, two parameters, 4 LHS points."""
        base = cls(quick=True, timing_ns=(10, 20, 40), timing_t_max=0.02, timing_repeats=1,
                   timing_solvers=("tmm", "kane"), timing_batch=4, chain_t_max=0.3, chain_references=("kane",),
                   flight_overrides={"integration.t_max": 4.0}, params=S.QUICK_PARAMETERS, n_lhs=4, n_refine=0,
                   sweep_t_max=4.0)
        return replace(base, **over)


@dataclass
class Results:
    settings: Settings
    flights: FL.Flights
    metrics: dict
    table: pd.DataFrame
    timing: V.Timing
    chain: V.Chain
    sensitivity: S.Sensitivity
    stage_s: dict[str, float]
    figures: dict[str, str] = field(default_factory=dict)   # title -> path relative to the page
    command: str = "miclic reproduce"
    machine: str = ""


def _stage(stage_s, name, fn, *a, **k):
    t0 = time.perf_counter()
    log.info("reproduce: %s", name)
    out = fn(*a, **k)
    stage_s[name] = time.perf_counter() - t0
    log.info("reproduce: %s done in %.1f s", name, stage_s[name])
    return out


def run(settings: Settings, progress=None) -> Results:
    """Every simulation of the reproduction (no files written)."""
    say = progress or (lambda msg: None)
    st: dict[str, float] = {}
    fl = _stage(st, "flights", FL.run_flights, paper.CASES, settings.flight_overrides, settings.arch)
    say(f"flights: 4 cases in {st['flights']:.1f} s")
    m = M.metrics(fl.summaries, fl.histories)
    table = M.numbers_table(m)
    chain = _stage(st, "validation chain angles", V.chain_angles, settings.chain_n, settings.chain_t_max,
                   settings.chain_references, settings.exudyn_dt, settings.arch)
    say(f"validation chain N = {settings.chain_n}: {', '.join(chain.histories)} in {st['validation chain angles']:.1f} s")
    timing = _stage(st, "timing", V.timing, settings.timing_ns, settings.timing_t_max, settings.timing_repeats,
                    settings.timing_solvers, settings.timing_batch, settings.arch)
    say(f"timing: {len(timing.table)} points in {st['timing']:.1f} s")
    sens = _stage(st, "sensitivity", S.run_sensitivity, settings.params, settings.n_lhs, settings.n_refine,
                  settings.seed, settings.sweep_t_max, settings.refine_shrink, settings.arch, say)
    say(f"sensitivity: {sens.runs} runs in {st['sensitivity']:.1f} s")
    machine = f"{platform.machine()}, {platform.system()}, Python {platform.python_version()}"
    src = source_version()
    if src:
        machine = f"source {src}, " + machine
    return Results(settings, fl, m, table, timing, chain, sens, st, machine=machine)


def source_version() -> str:
    """`git describe --always --dirty` of the checkout this package runs from ('' if not a git checkout)."""
    import subprocess

    try:
        r = subprocess.run(["git", "-C", str(Path(__file__).resolve().parent), "describe", "--always", "--dirty"],
                           capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return ""
    return r.stdout.strip() if r.returncode == 0 else ""


def write_figures(res: Results, fig_dir: Path, rel: str = "figures") -> dict[str, str]:
    """Every figure as fig_dir/repro_*.png; returns {title: relative path} for the page."""
    fl, m = res.flights, res.metrics
    t_full = {k: m.get(f"full_deployment_time_s_c{k}", float("nan")) for k in fl.histories}
    finite = [v for v in t_full.values() if v == v]
    t_line = (max(finite) if finite else 4.0) + 0.2
    made = {
        "fig3_timing": ("Fig. 3: time per step against N", lambda p: F.fig3_timing(res.timing.table, path=p,
                        n_min=res.timing.n_min)),
        "fig4_angles": ("Fig. 4: phi_1 and phi_50, N = 100", lambda p: F.fig4_angles(res.chain.histories, res.chain.ks,
                                                                                     path=p)),
        "fig5_aoa": ("Fig. 5: angle of attack, powered phase", lambda p: F.fig5_aoa(fl.histories, path=p)),
        "fig6_tension": ("Fig. 6: tension at the rocket base", lambda p: F.fig6_tension(fl.histories, t_line, path=p)),
        "fig7_flight_paths": ("Fig. 7: flight paths and the line", lambda p: F.fig7_flight_paths(
            fl.histories, fl.snapshots, t_full, path=p)),
        "fig8_tension_2_4": ("Fig. 8: tension, cases 2 and 4", lambda p: F.fig8_tension_cases(fl.histories, m, path=p)),
        "fig9_velocity": ("Fig. 9: velocity components, cases 2 and 4", lambda p: F.fig9_velocity(
            fl.histories, t_line + 0.5, path=p)),
        "fig10_tail_acceleration": ("Fig. 10: tail-point acceleration, cases 2 and 4",
                                    lambda p: F.fig10_tail_acceleration(fl.histories, path=p)),
        "sensitivity": ("Sensitivity, one parameter at a time", lambda p: F.fig_sensitivity(
            res.sensitivity.oat, res.sensitivity.params, path=p)),
    }
    out = {}
    for name, (title, make) in made.items():
        path = fig_dir / f"{FIG_PREFIX}{name}.png"
        plt.close(make(path))
        out[name] = f"{rel}/{path.name}"
        log.info("wrote %s (%s)", path, title)
    return out


def write_data(res: Results, fig_dir: Path) -> None:
    """The numbers behind the page, as CSV beside the figures."""
    res.table.to_csv(fig_dir / f"{FIG_PREFIX}numbers.csv", index=False)
    res.timing.table.to_csv(fig_dir / f"{FIG_PREFIX}timing.csv", index=False)
    sens = pd.concat([res.sensitivity.oat.assign(set="one_at_a_time"), res.sensitivity.search.assign(set="search")],
                     ignore_index=True)
    sens.to_csv(fig_dir / f"{FIG_PREFIX}sensitivity.csv", index=False)
    pd.DataFrame([{"case": k, **s} for k, s in res.flights.summaries.items()]).to_csv(
        fig_dir / f"{FIG_PREFIX}summary.csv", index=False)


def reproduce(out_dir: str | Path = "docs", settings: Settings | None = None, command: str = "miclic reproduce",
              progress=None) -> Path:
    """Run everything and write out_dir/REPRODUCTION.md and out_dir/figures/repro_*.{png,csv}.
    Returns the page's path."""
    settings = settings or Settings()
    t0 = time.perf_counter()
    res = run(settings, progress)
    res.command = command
    out = Path(out_dir)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    t1 = time.perf_counter()
    res.figures = write_figures(res, fig_dir)
    write_data(res, fig_dir)
    res.stage_s["figures"] = time.perf_counter() - t1
    res.stage_s["total"] = time.perf_counter() - t0
    page = out / "REPRODUCTION.md"
    page.write_text(report.page(res), encoding="utf-8")
    if progress:
        progress(f"wrote {page} and {len(res.figures)} figures in {res.stage_s['total']:.0f} s")
    return page
