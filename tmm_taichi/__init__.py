"""tmm_taichi: the Riccati transfer-matrix MICLIC solver, one Taichi kernel per batch."""

import os

os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")  # keep Taichi's banner out of CLI output
os.environ.setdefault("TI_LOG_LEVEL", "warn")

from .driver import BatchResult, SimResult, simulate, simulate_batch
from .runtime import compile_seconds, current_arch, init

__all__ = ["BatchResult", "SimResult", "compile_seconds", "current_arch", "init", "simulate", "simulate_batch"]
