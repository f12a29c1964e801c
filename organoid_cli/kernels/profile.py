"""Timing loops of ``organoid bench --profile`` (organoid_cli.bench.profile_step): each
calls one pass of the time step n times in compiled code, so that a pass of a few
microseconds is timed without Python's call overhead.  No physics of their own: they
call the passes of :mod:`kernels.mechanics` as the step does."""
from __future__ import annotations

from numba import njit

from . import mechanics as mk


@njit(cache=True, fastmath=mk.FASTMATH, error_model="numpy")
def energy_gradient_loop(n, pos, n_cells, alpha, beta, k_cell, v0_cell, k_lumen, v_lumen, grad, cell_vol, terms,
                         fb):
    """n calls of :func:`mechanics.energy_gradient`; returns the sum of the energies."""
    w = 0.0
    for _ in range(n):
        w += mk.energy_gradient(pos, n_cells, alpha, beta, k_cell, v0_cell, k_lumen, v_lumen, grad, cell_vol,
                                terms, fb)
    return w


@njit(cache=True, fastmath=mk.FASTMATH, error_model="numpy")
def face_volumes_loop(n, pos, n_cells, fb, cell_vol):
    """n calls of :func:`mechanics.face_volumes` (pass 1: gather, geometry, volume sums)."""
    v = 0.0
    for _ in range(n):
        v += mk.face_volumes(pos, n_cells, fb, cell_vol)
    return v


@njit(cache=True, fastmath=mk.FASTMATH, error_model="numpy")
def gather_loop(n, pos, fb):
    """n calls of the gather of the positions into the slot arrays."""
    for _ in range(n):
        mk._gather(pos, fb)
    return fb.xs[0]


@njit(cache=True, fastmath=mk.FASTMATH, error_model="numpy")
def row_sums_loop(n, grad, fb):
    """n calls of :func:`mechanics.row_sums` (the per-row reduction of the slot gradients)."""
    f2 = 0.0
    for _ in range(n):
        f2 += mk.row_sums(grad, fb)
    return f2


@njit(cache=True, fastmath=mk.FASTMATH, error_model="numpy")
def euler_update_loop(n, pos, grad, dt):
    """n calls of :func:`mechanics.euler_update` on ``pos``."""
    for _ in range(n):
        mk.euler_update(pos, grad, dt)
    return pos[0, 0]
