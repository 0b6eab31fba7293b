"""The cross-check table as Markdown and CSV, its headline, and docs/CROSSCHECK.md."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .tolerances import CHAIN_NOTE, MEASURED_ON, SET_OVERRIDES, tolerance_table
from .timing import fitted_slopes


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


def _quantity_key(q: str) -> str:
    """The quantity's name without the row's detail ("history x (max over ...)" -> "history x")."""
    return q.split(" (")[0]


#: Failed rows whose cause is known, with the evidence (printed under "Failed rows" when they fail).
EXPLAINED_FAILURES: dict[tuple[str, str], str] = {
    # (tolerance set, quantity) -> why; empty: the rope break's peak arrest force, read differently
    # by the two solvers, is now the break load in both (docs/MODEL_NOTES.md)
}


def _case_sets(runs) -> dict[str, str]:
    return {cr.case.name: ("chain" if cr.case.is_chain else cr.case.tolerance_set) for cr in (runs or [])}


def _overrides_text(case) -> str:
    if case.is_chain:
        return ""
    parts = [f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in case.overrides]
    if case.scenario.line.n_segments != 150:
        parts.append("line " + " + ".join(f"{sec.length:g} m" for sec in case.scenario.line.sections))
    if case.is_ensemble:
        e = case.ensemble
        parts.append(f"{e.key} over [{min(e.values):.4g}, {max(e.values):.4g}]: {len(e.values)} TMM and "
                     f"{len(e.reference_values)} Exudyn members")
    return "; ".join(parts) or "as shipped"


#: What the cross-check cannot see, said in every CROSSCHECK.md it writes.
SHARED_DISCRETISATION = (
    "**What this cross-check cannot see: the segment error.** TMM and Exudyn fly the same segments (the same "
    "l_s, the same paying-out piece and conversions, the same located events), so they share the line's "
    "discretisation: their agreement shows that each solves the model's discrete equations, not that l_s is "
    "fine enough. That error is measured by `miclic convergence` (solution verification over l_s, l_s/2, l_s/4, "
    "...; docs/TMM.md, \"The accuracy of a result\": at the default l_s = 1 m it is 0.16 % in range and "
    "lay-down and 0.08 % in the arrest peak, 100 to 10000 times the step error), and every sweep states its own "
    "with `--segment-check`.")


#: The tolerance sets other than the full line's, as docs/CROSSCHECK.md titles them (each listed where it differs).
SET_TITLES = {"short_line": "Short line (20 m + 10 m, 30 segments)",
              "slack_whip": "Short line with a slack rope (on top of the short line's set)",
              "thrust_scale": "Short line, the motor 5 % up (on top of the short line's set)",
              "rope_break": "Rope break (full line)",
              "landed": "The landed state (full line, Hunt-Crossley ground, brake)"}


def tolerance_set_sections(names=None) -> list[str]:
    """The markdown lines of the tolerance sets `names` (default: every one of SET_TITLES with overrides)."""
    lines = []
    for name in names or SET_TITLES:
        if SET_OVERRIDES[name]:
            lines += ["", f"### {SET_TITLES[name]}: where it differs", "", MEASURED_ON[name], "",
                      "| quantity | measure | measured | tolerance | why |", "|---|---|---|---|---|"]
            lines += [f"| {q} | {k} | {m} | {t} | {n} |" for q, k, m, t, n in tolerance_table(name)]
    return lines


def crosscheck_markdown(table: pd.DataFrame, runs=None, timing_df: pd.DataFrame | None = None,
                        figures: dict[str, str] | None = None, command: str = "miclic crosscheck",
                        step_study: pd.DataFrame | None = None, date: str | None = None,
                        ensemble_evidence: dict | None = None, run_note: str | None = None) -> str:
    """The whole docs/CROSSCHECK.md page (ensemble_evidence: case name -> ensemble.ensemble_evidence;
    run_note: how the cases were flown, said above the cases' table)."""
    import datetime

    from reference_exudyn import exudyn_version

    from .ensemble import ENSEMBLE_ALPHA, ENSEMBLE_QUANTITIES

    date = date or datetime.date.today().isoformat()
    n_fail = int((~table.passed).sum())
    sets = _case_sets(runs)
    lines = ["# Cross-check: Riccati-TMM against the Kane and Exudyn references", "",
             f"Regenerate with `{command}`. Exudyn {exudyn_version()}. {len(table)} rows, {n_fail} failed. "
             f"Written on {date} from the runs of that command. The command exits with status 1 if any row fails.", "",
             "Each case is a scenario flown by TMM (RK4, dt = 1e-3 s) and by Exudyn (generalized-alpha, dt = 5e-4 s; "
             "the chain 1e-4 s), compared quantity by quantity: every summary output of docs/MODEL.md section 11 "
             "(version 4's cross-range outputs `impact_z_m` and the lay-down offsets included), every ledger term of "
             "section 12, each solver's own ledger residual, the status, and the histories of the tension, the "
             "rocket's x, y, z and the tail's x, y, z. Every tolerance is the largest difference measured on a stated "
             "set of cases times a margin of at most 5 (`sweeps/crosscheck/tolerances.py`); a case is held to the "
             "tolerance set of its kind of flight (full line, short line, rope break), and where a set is looser than "
             "the full line's for a quantity, the reason is given beside it. "
             f"{CHAIN_NOTE}. A row where one solver has a number and the other NaN fails; both NaN passes. "
             "Histories are compared at their common 0.01 s samples, dropping the samples where the two solvers "
             "have deployed a different number of segments and those within one step of a thrust breakpoint, the "
             "full deployment or a rope break (events whose times the solvers place less than a step apart). The "
             "tail's history is compared while the line pays out, and after a rope break: once the rope has caught "
             "the tail, the rope's end whips and is dragged back near the box, and its path is not converged in the "
             "step (TMM alone, dt = 1e-3 s against 2.5e-4 s, differs by 1.6 m in x and 2.0 m in y on paper_2019 "
             "case 1). The same part of the line sets `laydown_near_m` and `laydown_offset_min_m` (the explosive "
             "section's box end), whose tolerances are therefore wide (docs/MODEL_NOTES.md). Runs to rest are never "
             "compared point by point (docs/MODEL.md section 5: the rest phase is chaotic): they are compared as "
             "ensembles, on distributions (below).", "", SHARED_DISCRETISATION, ""]
    pick = table[table.case.str.startswith("paper") & (table.quantity == "energy_pickup_J")]
    if len(pick):
        lines += [f"The paper_2019 cases use its beta = 0.25, below the loss-free 1/2: that pick-up creates energy, "
                  f"{pick.tmm.min() / 1e3:+.0f} to {pick.tmm.max() / 1e3:+.0f} kJ per flight by the TMM ledger "
                  "(`energy_pickup_J`); the comparison is of the model as it stands, not of a physical pick-up "
                  "(baseline, beta = 0.5, is).", ""]
    if runs:
        lines += ["## Cases", ""]
        if run_note:
            lines += [f"{run_note}. A case's wall time is its own: every solver on it, in the worker process(es) "
                      "that flew it (an ensemble's: its launches added up; TMM's kernel compile included in the "
                      "first case each process flies), not the run's elapsed time; the numbers do not depend on "
                      "how many workers flew the cases.", ""]
        lines += ["| case | what it exercises | scenario overrides | tolerance set | TMM dt (s) | reference | "
                  "reference dt (s) | reference wall time (s) | case wall time (s) |", "|---|---|---|---|---|---|---|---|---|"]
        for cr in runs:
            first = True
            for ref in cr.case.references:
                if ref in cr.runs:
                    r = cr.runs[ref]
                    case_wall = getattr(cr, "wall_time_s", math.nan)
                    shown = f"{case_wall:.1f}" if first and not math.isnan(case_wall) else ""
                    first = False
                    lines.append(f"| {cr.case.name} | {cr.case.description} | {_overrides_text(cr.case)} | "
                                 f"{sets[cr.case.name]} | {cr.runs['tmm'].dt:g} | {ref} | {r.dt:g} | "
                                 f"{r.wall_time_s:.1f} | {shown} |")
        lines.append("")
    lines += ["## Tolerances", "", "### Full line (150 segments)", "", MEASURED_ON["full_line"], "",
              "| quantity | measure | measured | tolerance | note |", "|---|---|---|---|---|"]
    lines += [f"| {q} | {k} | {m} | {t} | {n} |" for q, k, m, t, n in tolerance_table("full_line")]
    lines += tolerance_set_sections()
    lines += ["", "### Ensembles of runs to rest", "",
              f"Per quantity ({', '.join(ENSEMBLE_QUANTITIES)}): the means by Welch's t-test, the spreads by the "
              f"Brown-Forsythe test; a row passes with a two-sided p-value of at least {ENSEMBLE_ALPHA:g}, so the four "
              f"tests together fail a correct pair of solvers with a probability of at most {4 * ENSEMBLE_ALPHA:.0%} "
              "(Bonferroni). Why this is sound and what it detects: the section on runs to rest below.", ""]
    if step_study is not None and len(step_study):
        lines += ["## Is the reference converged in its step?", "",
                  "Exudyn at its cross-check step against half that step, same case: the reference's own error, "
                  "which bounds how closely any solver can be shown to agree with it.", "",
                  to_markdown(step_study), ""]
    lines += ["## Headline", "", headline(table, sets or None), ""]
    failed = table[~table.passed]
    if len(failed):
        lines += ["## Failed rows", ""]
        for _, row in failed.iterrows():
            key = (sets.get(row.case, ""), _quantity_key(row.quantity))
            why = EXPLAINED_FAILURES.get(key, "Not explained: a finding to investigate, not a tolerance to widen.")
            lines += [f"- **{row.case}, {row.quantity}**: TMM {_fmt(row.tmm)}, {row.reference} "
                      f"{_fmt(row.reference_value)} ({row.kind} {_fmt(row.measure)} against {row.tolerance}). {why}"]
        lines.append("")
    lines += ["## Largest difference per quantity", "",
              "The measured agreement: per reference, tolerance set and quantity, the largest difference over the "
              "cases (in the tolerance's measure; for ensembles the smallest p-value).", "",
              "| reference | tolerance set | quantity | cases | largest difference (measure) | all pass |",
              "|---|---|---|---|---|---|"]
    keys = table.quantity.map(_quantity_key)
    set_col = table.case.map(lambda c: sets.get(c, ""))
    for (ref, st, q), g in table.groupby([table.reference, set_col, keys], sort=False):
        value = g.measure.min() if g.kind.iloc[0] in ("welch", "brown_forsythe") else g.measure.max()
        worst = f"{g.kind.iloc[0]} {_fmt(value)}".strip()
        lines.append(f"| {ref} | {st} | {q} | {g.case.nunique()} | {worst} | {'yes' if g.passed.all() else '**no**'} |")
    lines += ["", *_ensemble_section(table, runs, ensemble_evidence), "## Table", "", to_markdown(table), ""]
    if timing_df is not None:
        slopes = fitted_slopes(timing_df)
        lines += ["## Cost per step against N (paper Fig. 3)", "",
                  "Validation chain, dt = 1e-3 s for every solver, wall time per step (fastest of 3 runs of "
                  "200 steps, time loop only); TMM without its kernel compile, on the CPU; Kane with OpenBLAS on one "
                  "thread. Fitted log-log slopes (N >= 100): " + ", ".join(f"{s} {v:.2f}" for s, v in slopes.items())
                  + ".", ""]
        piv = timing_df.pivot(index="n_segments", columns="solver", values="s_per_step")
        lines += ["| N | " + " | ".join(f"{c} (s/step)" for c in piv.columns) + " |",
                  "|---|" + "---|" * len(piv.columns)]
        for n, row in piv.iterrows():
            lines.append(f"| {n} | " + " | ".join(f"{v:.3g}" for v in row) + " |")
        lines.append("")
    for title, rel in (figures or {}).items():
        lines += [f"![{title}]({rel})", ""]
    return "\n".join(lines)


def _ensemble_section(table: pd.DataFrame, runs, evidence: dict | None = None) -> list[str]:
    """The runs to rest: the criterion, why it is sound (evidence: case name -> ensemble_evidence's
    table, TMM runs made for the page), and each ensemble's members."""
    from .ensemble import ENSEMBLE_ALPHA, WRONG_MODEL

    ens = [cr for cr in (runs or []) if cr.case.is_ensemble]
    if not ens:
        return []
    wrong = ", ".join(f"{k} = {v:g}" for k, v in WRONG_MODEL.items())
    lines = ["## Runs to rest: compared as ensembles (not converged pointwise)", "",
             "The rest phase is chaotic (docs/MODEL.md 5; the first rows of the evidence table below: launch speeds "
             "1e-6 apart scatter the rest x by metres while the range moves by micrometres). So `rocket_rest_x_m` "
             "and `rest_time_s` are compared as distributions: both solvers fly the same uniform spread of launch "
             "elevations (TMM more members, since it is cheap; the reference every fourth of TMM's), and per "
             "quantity Welch's t-test asks whether the means differ and the Brown-Forsythe test whether the spreads "
             f"do, each row passing with p >= {ENSEMBLE_ALPHA:g}.", "",
             "Why this is sound. (1) The members are as good as independent draws from one distribution: the "
             "elevation moves the flight to the impact smoothly, its range by centimetres over the ensemble, far less "
             "than the rest phase scatters the rest x, so the spread is the chaos, not the inputs; and both solvers "
             "sample the same input distribution. (2) The distribution is converged in the step where single runs "
             "are not: TMM at dt/2 against dt passes the same tests (evidence table, 'step'). (3) It detects a wrong "
             f"model: TMM with {wrong} (the rope giving back less of its energy) against the reference's members "
             "(evidence table, 'wrong model'; the test suite requires it to fail). (4) With p >= "
             f"{ENSEMBLE_ALPHA:g} on each of four tests, a correct pair fails by chance with a probability of at most "
             "1 % (Bonferroni), assuming near-normal samples for Welch's test (the Brown-Forsythe test does not need "
             "it). What it cannot see: a difference of the means smaller than a few standard errors of the "
             "reference's few members; such an ensemble bounds the agreement, it does not measure it finely. The "
             "impact comes before the rest phase, so each member's range_m and flight_time_s are also compared point "
             "by point (short-line tolerances).", ""]
    for cr in ens:
        a, b = cr.runs["tmm"].members, cr.runs.get("exudyn")
        lines += [f"### {cr.case.name}", "", "| solver | members | " + " | ".join(
            f"{q} mean | {q} sd" for q in ("rocket_rest_x_m", "rest_time_s")) + " |", "|---|---|---|---|---|---|"]
        for solver, m in (("tmm", a), ("exudyn", b.members if b is not None else None)):
            if m is None:
                continue
            cells = []
            for q in ("rocket_rest_x_m", "rest_time_s"):
                v = m[q].to_numpy(float)
                cells += [f"{np.nanmean(v):.3f}", f"{np.nanstd(v, ddof=1):.3f}"]
            lines.append(f"| {solver} | {len(m)} | " + " | ".join(cells) + " |")
        ev = (evidence or {}).get(cr.case.name)
        if ev is not None and len(ev):
            lines += ["", "Evidence (TMM runs made for this page):", "",
                      "| check | quantity | n (a) | mean (a) | sd (a) | n (b) | mean (b) | sd (b) | Welch p | "
                      "Brown-Forsythe p |", "|---|---|---|---|---|---|---|---|---|---|"]
            for _, r in ev.iterrows():
                lines.append(f"| {r.check} | {r.quantity} | {r.n_a} | {_fmt(r.mean_a)} | {_fmt(r.sd_a)} | "
                             f"{r.n_b or ''} | {_fmt(r.mean_b)} | {_fmt(r.sd_b)} | {_fmt(r.p_mean)} | {_fmt(r.p_spread)} |")
        if b is not None:
            lines += ["", "Exudyn's members against TMM's at the same elevation (the rest numbers differ from member "
                      "to member by metres in both solvers: that is the chaos, not a disagreement):", "",
                      "| elevation (deg) | range_m tmm | range_m exudyn | rocket_rest_x_m tmm | rocket_rest_x_m exudyn | "
                      "rest_time_s tmm | rest_time_s exudyn |", "|---|---|---|---|---|---|---|"]
            m = b.members.merge(a, on="value", suffixes=("_b", "_a"))
            for _, r in m.iterrows():
                lines.append(f"| {r.value:.4f} | {r.range_m_a:.4f} | {r.range_m_b:.4f} | {r.rocket_rest_x_m_a:.2f} | "
                             f"{r.rocket_rest_x_m_b:.2f} | {r.rest_time_s_a:.2f} | {r.rest_time_s_b:.2f} |")
        lines.append("")
    return lines


def headline(table: pd.DataFrame, sets: dict[str, str] | None = None) -> str:
    """One sentence for the README: how closely TMM matches the references, and whether all rows pass.
    sets: case name -> tolerance set (the numbers quoted are the full line's; None: every flight)."""
    parts = []
    chain = table[table.case.str.startswith("chain") & table.quantity.str.startswith("phi")]
    refs = [f"{name} to {chain[chain.reference == ref].abs_diff.max():.1e} rad"
            for ref, name in (("kane", "Kane"), ("exudyn", "Exudyn")) if (chain.reference == ref).any()]
    if refs:
        parts.append("on the validation chain TMM matches " + " and ".join(refs))
    flights = table[~table.case.str.startswith("chain")]
    others = 0
    if sets:
        full = flights.case.map(lambda c: sets.get(c) == "full_line")
        others = flights.case[~full].nunique()
        flights = flights[full]
    if len(flights):
        q = flights.quantity.map(_quantity_key)
        worst = {k: flights.measure[q == k].max()
                 for k in ("range_m", "flight_time_s", "peak_tension_N", "laydown_far_m", "energy_ground_J", "impact_z_m")}
        text = (f"on {flights.case.nunique()} full{'-line' if sets else ''} flight(s) TMM matches Exudyn to "
                f"{worst['range_m']:.1e} in range, {worst['flight_time_s']:.1e} in flight time, "
                f"{worst['peak_tension_N']:.1e} in peak tension (relative), {worst['laydown_far_m']:.2g} m in the "
                f"lay-down's far end")
        if worst["impact_z_m"] > 0:
            text += f", {worst['impact_z_m']:.1e} m in the impact's sideways offset"
        parts.append(text + f" and {worst['energy_ground_J']:.1e} of the motor's work in the ground's ledger term")
    if others:
        parts.append(f"{others} further case(s) (short lines, the rope break, runs to rest as ensembles) are held to "
                     "their own tolerance sets")
    n_fail = int((~table.passed).sum())
    verdict = "all rows pass" if n_fail == 0 else f"{n_fail} row(s) FAIL"
    text = "; ".join(parts) + f" ({verdict})."
    return text[0].upper() + text[1:] if parts else verdict
