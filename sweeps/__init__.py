"""Design-space sweeps: definitions (TOML), designs (grid, Latin hypercube), batched execution
(in-process or Dask), Parquet storage with resume, envelope tables and figures.

    defn = sweeps.load_sweep("sweep_default")          # or a path; validated before any run
    run = sweeps.run_sweep(defn, "results")            # results/results.parquet, one part per batch
    sweeps.write_envelope("results/results.parquet", "results")

The solvers never import this package; it imports them (tmm_taichi; Dask only when asked for).
"""

from .definition import Axis, EnvelopeSpec, SweepDefinition, load_sweep, shipped_sweeps, sweep_from_dict
from .design import batches, build_scenarios, points, validate_points
from .runner import SweepRun, run_batch, run_sweep, tmm_solver
from .storage import read_results

__all__ = ["Axis", "EnvelopeSpec", "SweepDefinition", "SweepRun", "batches", "build_scenarios", "load_sweep",
           "points", "read_results", "run_batch", "run_sweep", "shipped_sweeps", "sweep_from_dict", "tmm_solver",
           "validate_points", "write_envelope"]


def write_envelope(*args, **kwargs):
    """See sweeps.report.write_envelope (imported lazily: it pulls in matplotlib)."""
    from .report import write_envelope as _write
    return _write(*args, **kwargs)
