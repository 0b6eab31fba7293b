"""Global sensitivity of a sobol or morris sweep (docs/SENSITIVITY.md), from its results table.

    result = sweeps.sensitivity.analyze(table, defn)           # SALib's estimators, with intervals
    result, paths = sweeps.sensitivity.write_sensitivity("results", "results")   # tables + figures

`analysis` computes the indices (and says which outputs it could not analyse and why),
`report` writes the Markdown and CSV tables, `plots` the bar charts. The flights are a normal
sweep (`sweeps.run_sweep`: batches, Parquet parts, resume); this runs after them.
"""

from .analysis import MAX_WIDTH, SensitivityResult, analyze
from .report import definition_from_metadata, write_sensitivity

__all__ = ["MAX_WIDTH", "SensitivityResult", "analyze", "definition_from_metadata", "write_sensitivity"]
