"""Taichi initialisation: once per process, in one place, never at import."""

from __future__ import annotations

import contextlib
import os
import io
import logging
import time

from miclic.errors import UnavailableError

log = logging.getLogger(__name__)

_state: dict = {"arch": None, "kernels": {}, "compile_s": {}}
ARCHS = ("cpu", "cuda")
CPU_CHUNK = 512  # Taichi's smallest CPU work chunk, in loop iterations (see kernel.make_kernel)
LANE_CHOICES = (1, 2, 4, 8)
LANES_ENV = "MICLIC_LANES"  # overrides the lane count the processor suggests (one of LANE_CHOICES)


def cpu_vector_lanes(flags: str | None = None) -> int:
    """Simulations per CPU thread for this processor: the float64 lanes of its widest vector
    registers. 8 with AVX-512 (avx512f), 4 with AVX2, 2 otherwise (SSE2 or Arm NEON). `flags`:
    the CPU flags text (default: /proc/cpuinfo; elsewhere x86-64 is taken as AVX2 and other
    processors as 2 lanes)."""
    import platform

    if flags is None:
        try:
            with open("/proc/cpuinfo", encoding="utf-8") as f:
                flags = next((line for line in f if line.startswith(("flags", "Features"))), "")
        except OSError:
            return 4 if platform.machine().lower() in ("x86_64", "amd64") else 2
    words = set(flags.split())
    if "avx512f" in words:
        return 8
    if "avx2" in words:
        return 4
    return 2


def default_lanes(arch: str) -> int:
    """The lane count init() takes when none is given: $MICLIC_LANES, else the processor's
    (cpu_vector_lanes), 1 on a GPU (a thread per simulation)."""
    if arch != "cpu":
        return 1
    env = os.environ.get(LANES_ENV, "").strip()
    if env:
        if not env.isdigit() or int(env) not in LANE_CHOICES:
            raise ValueError(f"{LANES_ENV} = {env!r} is invalid: must be one of {', '.join(map(str, LANE_CHOICES))}")
        return int(env)
    return cpu_vector_lanes()


def init(arch: str = "cpu", *, cpu_threads: int | None = None, offline_cache: bool = True,
         lanes: int | None = None, optimize: bool = True) -> str:
    """Initialise Taichi for `arch` ('cpu' or 'cuda') in float64. Idempotent for the same arch.

    lanes: simulations per thread (lanes.py); default from the processor on the CPU (8 with
    AVX-512, 4 with AVX2: default_lanes, $MICLIC_LANES overrides), 1 on a GPU. lanes = 1 on the
    CPU compiles the kernel exactly as for a GPU (scalarised), which is how the tests check the
    GPU's configuration on a machine without one.

    optimize = False skips Taichi's advanced IR optimisations: the kernels compile in a little
    over half the time and run about 1.1x slower, with the same numbers bit for bit
    (tests/test_tmm_lanes.py compares them): for short checks that compile more than they fly.
    Measured on the planar kernel, paper_2019 case 1, four flights on one thread, no offline
    cache (2026-12-21, 2-vCPU AMD EPYC, AVX2, idle): first call 7.1-8.2 s against 12.7-13.0 s,
    a launch 0.188-0.196 s against 0.171-0.177 s.

    Taichi keeps one runtime per process, so asking for another arch after the first call is an
    error rather than a silent re-initialisation (which would drop every compiled kernel).
    """
    import taichi as ti

    from . import frontend

    if arch not in ARCHS:
        raise ValueError(f"arch = {arch!r} is invalid: must be one of {', '.join(ARCHS)}")
    if lanes is not None and lanes not in LANE_CHOICES:
        raise ValueError(f"lanes = {lanes!r} is invalid: must be one of {', '.join(map(str, LANE_CHOICES))}")
    if _state["arch"] == arch:
        if lanes is not None and lanes != _state["lanes"]:
            raise RuntimeError(f"Taichi is already initialised with lanes = {_state['lanes']}; cannot switch to {lanes}")
        return arch
    if lanes is None:
        lanes = default_lanes(arch)
    if _state["arch"] is not None:
        raise RuntimeError(f"Taichi is already initialised for {_state['arch']!r} in this process; cannot switch to {arch!r}")
    kwargs = dict(arch=ti.cpu if arch == "cpu" else ti.cuda, default_fp=ti.f64, default_ip=ti.i32,
                  fast_math=False,  # keeps NaN checks and IEEE results (bit-identical batches)
                  # several lanes: their vectors compile to LLVM vector code (lanes.py)
                  real_matrix_scalarize=lanes == 1,
                  advanced_optimization=optimize,
                  offline_cache=offline_cache)  # log level from TI_LOG_LEVEL (set to warn in __init__)
    if cpu_threads:
        kwargs["cpu_max_num_threads"] = cpu_threads
    frontend.install()  # the first launch's Python front end, 0.6-1.3 s sooner (frontend.py)
    with contextlib.redirect_stdout(io.StringIO()):  # ti.init prints "[Taichi] Starting on arch=..."
        ti.init(**kwargs)
    got = "cuda" if ti.lang.impl.current_cfg().arch == ti.cuda else "cpu"
    if got != arch:
        ti.reset()
        raise UnavailableError(f"arch = {arch!r} is unavailable: Taichi found no CUDA GPU or driver here; use arch = 'cpu'")
    _state["arch"] = arch
    _state["lanes"] = lanes
    _state["threads"] = cpu_threads or os.cpu_count() or 1
    return arch


def current_arch() -> str | None:
    return _state["arch"]


def cpu_threads() -> int:
    """Threads Taichi's CPU backend runs the batch on."""
    return _state.get("threads") or os.cpu_count() or 1


def lanes() -> int:
    """Simulations per thread of the initialised runtime (see init)."""
    return _state.get("lanes") or 1


def get_kernel(spatial: bool = False):
    """The compiled batch kernel of the planar or the spatial model for the initialised arch
    (compiled on its first launch)."""
    if spatial not in _state["kernels"]:
        from .kernel import make_kernel

        cpu = _state["arch"] == "cpu"
        _state["kernels"][spatial] = make_kernel(block_dim=1 if cpu else 64, pad=CPU_CHUNK if cpu else 1,
                                                 n_lanes=lanes(), spatial=spatial)
    return _state["kernels"][spatial]


def note_compile(seconds: float, spatial: bool = False) -> None:
    if spatial not in _state["compile_s"]:
        _state["compile_s"][spatial] = seconds
        log.info("TMM %s kernel compiled and first batch run in %.1f s", "spatial" if spatial else "planar", seconds)


def compile_seconds(spatial: bool | None = None) -> float | None:
    """Wall time of the first launch in this process (compile + first run) of the planar or the
    spatial kernel, s; spatial = None: of whichever ran first."""
    if spatial is None:
        return next(iter(_state["compile_s"].values()), None)
    return _state["compile_s"].get(spatial)


def timer() -> float:
    return time.perf_counter()
