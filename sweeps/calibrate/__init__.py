"""`miclic calibrate`: fit uncertain scenario parameters to observed numbers with CMA-ES.

    defn = load_calibration("calibrate_paper_2019")
    res = calibrate(defn, "results/calibrate/paper_2019")      # fitted.toml, residuals, figures, ...

Modules: definition (the file and its checks), objective (one batch per set of points, scaled
residuals), optimiser (CMA-ES restarts in lockstep, resumable), uncertainty (Gauss-Newton standard
errors and correlations, profiles), fitted_toml, report (tables), figures, pipeline (outputs).
"""

from .definition import CalibrationDefinition, load_calibration, calibration_from_dict
from .pipeline import Result, calibrate, default_out, write_docs

__all__ = ["CalibrationDefinition", "Result", "calibrate", "calibration_from_dict", "default_out",
           "load_calibration", "write_docs"]
