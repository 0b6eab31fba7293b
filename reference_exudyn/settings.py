"""Solver settings of the Exudyn reference (documented in docs/REFERENCES.md)."""

from __future__ import annotations

from dataclasses import dataclass

import exudyn as exu


@dataclass(frozen=True)
class ExudynSettings:
    """Generalized-alpha settings.

    dt: fixed step, s (None: 1e-4 s for the pinned chain, 5e-4 s for kind miclic).
    spectral_radius: rho_inf of generalized-alpha (< 1 for index-3 constraints).
    retry_radii: spectral radii tried, in order, if a chunk fails at `spectral_radius`;
    on a Newton failure Exudyn also retries the step at a smaller step size (adaptive step).
    newton_rel_tol, newton_abs_tol: Newton tolerances (relative to the residual scale, absolute).
    modified_newton: keep the Jacobian while Newton converges fast (Exudyn's modified Newton).
    """

    dt: float | None = None
    spectral_radius: float = 0.9
    retry_radii: tuple[float, ...] = (0.8,)
    newton_rel_tol: float = 1e-10
    newton_abs_tol: float = 1e-10
    max_newton_iterations: int = 25
    modified_newton: bool = True

    def step(self, kind: str) -> float:
        if self.dt is not None:
            return self.dt
        return 1e-4 if kind == "pinned_chain" else 5e-4


def simulation_settings(s: ExudynSettings, rho: float) -> exu.SimulationSettings:
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.verboseMode = 0
    ti.generalizedAlpha.spectralRadius = rho
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.relativeTolerance = s.newton_rel_tol
    ti.newton.absoluteTolerance = s.newton_abs_tol
    ti.newton.useModifiedNewton = s.modified_newton
    ti.newton.maxIterations = s.max_newton_iterations
    ti.adaptiveStep = True
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.show.computationTime = False
    ss.show.statistics = False
    ss.show.globalTimers = False
    ss.solution.file.write = False
    ss.solution.sensors.active = False
    return ss
