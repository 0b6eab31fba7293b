"""tmm_taichi: the Riccati transfer-matrix MICLIC solver, one Taichi kernel per batch."""

from .driver import BatchResult, SimResult, simulate, simulate_batch
from .runtime import compile_seconds, current_arch, init

__all__ = ["BatchResult", "SimResult", "compile_seconds", "current_arch", "init", "simulate", "simulate_batch"]
