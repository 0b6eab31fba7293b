"""Cross-check of the TMM solver against the Kane and Exudyn references, quantity by quantity.

    cases = crosscheck.default_cases()                 # what docs/CROSSCHECK.md quotes
    runs = crosscheck.run_cases(cases)                 # every solver on every case
    table = crosscheck.compare(runs)                   # one row per case, quantity and reference
    crosscheck.write_table(table, "results/crosscheck")  # crosscheck.csv + crosscheck.md

Modules: `cases` (what is compared), `runs` (running the solvers), `tolerances` (each from a
measured agreement, per tolerance set), `compare` (the rows), `ensemble` (runs to rest as
distributions), `report` (Markdown, docs/CROSSCHECK.md), `parallel`
(the cases on worker processes or a Dask cluster), `timing`
(the paper's Fig. 3 and Fig. 4), `sweep` (`miclic sweep --crosscheck K`). This package imports
the solvers; the solvers never import it.
"""

from . import parallel
from .cases import (INPUT_CASES, LANDED_CASES, REST_ENSEMBLE, V3_CASES, V4_CASES, VARIANTS, Case, Ensemble, Variant, baseline_case,
                    case_by_name, chain_case, default_cases, flight_case, paper_case, quick_cases, uniform_ensemble)
from .compare import (TABLE_COLUMNS, compare, compare_chain, compare_flight, compare_flight_histories,
                      compare_flight_summaries, event_times, max_history_difference)
from .ensemble import (ENSEMBLE_ALPHA, ENSEMBLE_QUANTITIES, PAIRED_QUANTITIES, WRONG_MODEL, compare_ensemble_summaries,
                       ensemble_evidence, ensemble_statistics)
from .report import crosscheck_markdown, headline, to_markdown, write_table
from .runs import (CaseRuns, SolverRun, blas_threads, ensemble_exudyn_run, run_cases, run_ensemble_exudyn,
                   run_ensemble_member, run_ensemble_tmm, run_exudyn, run_kane, run_tmm)
from .sweep import crosscheck_sweep, pick_points
from .timing import LABELS, TIMING_NS, fitted_slopes, plot_phi, plot_timing, timing
from .tolerances import (CHAIN_ENERGY, CHAIN_TOLERANCES_RAD, FLIGHT_TOLERANCES, HISTORY_TOLERANCES, MEASURED_ON,
                         RESIDUAL_BOUNDS, SET_OVERRIDES, Tolerance, tolerance_set, tolerance_table)

__all__ = [name for name in dir() if not name.startswith("_")]
