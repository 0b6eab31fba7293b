"""The classical RK4 scheme's coefficients, shared by the rocket and the chain."""

import taichi as ti


@ti.func
def func_rk4_coeffs(s):
    """[w, fk, fa] of RK4 stage s (0-3): the stage's weight w in the sum of derivatives, and the
    next state as y0 + (fk h) k_s + fa (h / 6) sum(w k): the next stage's (fa = 0) or, after the
    last stage, the step's end (fk = 0). Callers form fk * h and fa * (h / 6.0), h in s, scalar or
    lane vector alike."""
    w = 1.0
    if s == 1 or s == 2:
        w = 2.0
    fk = 0.5
    fa = 0.0
    if s == 2:
        fk = 1.0
    elif s == 3:
        fk = 0.0
        fa = 1.0
    return ti.Vector([w, fk, fa])
