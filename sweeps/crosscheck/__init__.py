"""Cross-check of the TMM solver against the Kane and Exudyn references, quantity by quantity.

    cases = crosscheck.default_cases()                 # chains N = 10, 100; paper_2019 1-4, baseline 1
    runs = crosscheck.run_cases(cases)                 # every solver on every case
    table = crosscheck.compare(runs)                   # one row per case, quantity and reference
    crosscheck.write_table(table, "results/crosscheck")  # crosscheck.csv + crosscheck.md

Modules: `cases` (what is compared), `runs` (running the solvers), `tolerances` (each from a
measured agreement), `compare` (the rows), `report` (Markdown, docs/CROSSCHECK.md), `timing`
(the paper's Fig. 3 and Fig. 4), `sweep` (`miclic sweep --crosscheck K`). This package imports
the solvers; the solvers never import it.
"""

from .cases import Case, baseline_case, case_by_name, chain_case, default_cases, flight_case, paper_case, quick_cases
from .compare import (TABLE_COLUMNS, compare, compare_chain, compare_flight, compare_flight_histories,
                      compare_flight_summaries, event_times, max_history_difference)
from .report import crosscheck_markdown, headline, to_markdown, write_table
from .runs import CaseRuns, SolverRun, blas_threads, run_cases, run_exudyn, run_kane, run_tmm
from .sweep import crosscheck_sweep, pick_points
from .timing import LABELS, TIMING_NS, fitted_slopes, plot_phi, plot_timing, timing
from .tolerances import (CHAIN_ENERGY, CHAIN_TOLERANCES_RAD, FLIGHT_TOLERANCES, HISTORY_TOLERANCES, RESIDUAL_BOUNDS,
                         Tolerance, tolerance_table)

__all__ = [name for name in dir() if not name.startswith("_")]
