"""How many simulations one thread runs side by side, and the small vector helpers for them.

On the CPU a thread runs a group of LANES = 4 simulations in lockstep: every per-segment value is
a 4-vector of float64 (one AVX2 register), so each instruction of the three passes over the chain
serves four simulations. On a GPU LANES = 1 (a thread per simulation, Taichi's usual mapping).

Taichi 1.7 compiles these vectors to LLVM vector code only with `real_matrix_scalarize=False`
(runtime.init sets it when lanes > 1), and then has no unary operations on vectors (negation,
abs, sqrt: "Not supported" or an LLVM assertion at compile time) and no working reductions
(`v.sum()`, `v.max()` of an int vector returned 0). Hence `x * -1.0` for -x, func_vabs, and the
static loops over lanes below. Never test `mask[q] != 0` on an element of a comparison result
(`mask = nv > i`): it made element writes of lane 0 vanish; compare the operands (`i < nv[q]`).
docs/TMM.md lists what was found.
"""

import taichi as ti

LANES = 4  # set by kernel.make_kernel before the kernel is compiled (one value per process)


@ti.func
def func_lanes(arr: ti.template(), g, col):
    """The vector [arr[b, col] for the simulations b of group g]."""
    return ti.Vector([arr[g * LANES + q, col] for q in ti.static(range(LANES))])


@ti.func
def func_col(arr: ti.template(), row, col):
    """Column `col` of per-segment row `row` of seg or scr: the vector of the group's lanes."""
    return ti.Vector([arr[row][col * LANES + q] for q in ti.static(range(LANES))])


@ti.func
def func_set(arr: ti.template(), row, col, v):
    """Store the lane vector v as column `col` of row `row`."""
    for q in ti.static(range(LANES)):
        arr[row][col * LANES + q] = v[q]


@ti.func
def func_vfill(x):
    return ti.Vector([x for _ in ti.static(range(LANES))])


@ti.func
def func_vabs(x):
    """|x| lane by lane (exact: the larger of x and -x)."""
    return ti.max(x, x * -1.0)


@ti.func
def func_max_lane(v):
    """The largest lane of v (int or float)."""
    r = v[0]
    for q in ti.static(range(1, LANES)):
        r = ti.max(r, v[q])
    return r


@ti.func
def func_min_lane(v):
    r = v[0]
    for q in ti.static(range(1, LANES)):
        r = ti.min(r, v[q])
    return r
