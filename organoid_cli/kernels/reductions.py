"""The gather and the row reductions of the face batches (Numba only): positions copied
into the slots, the volumes pass (gather, geometry, per-cell and lumen volumes), the
per-row sums of the slot gradients and the Euler update."""
from __future__ import annotations

import numpy as np
from numba import literally, njit

from .geometry_pass import FASTMATH, _every_geometry


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _gather(pos, fb):
    """Copy the position of every slot into ``fb.xs``, ``ys``, ``zs``."""
    xs = fb.xs
    ys = fb.ys
    zs = fb.zs
    row = fb.slot_row
    for s in range(np.uint64(fb.meta[1])):
        r = row[s]
        xs[s] = pos[r, 0]
        ys[s] = pos[r, 1]
        zs[s] = pos[r, 2]


@njit(inline="always")
def _volumes(pos, n_cells, fb, cell_vol):
    """(Inlined into its callers: :func:`face_volumes`, :func:`energy_gradient`.)  Pass 1: gather, face centres c and S = sum_k p_k x p_{k+1}, volumes.

    Face volume V_f = c . S / 6 (signed, MODEL.md "Mesh"); ``cell_vol`` (Nc,) receives
    the cell volumes.  Returns the lumen volume (enclosed by the apical faces).
    """
    _gather(pos, fb)
    _every_geometry(fb, False)
    cx = fb.cx
    cy = fb.cy
    cz = fb.cz
    sx = fb.sx
    sy = fb.sy
    sz = fb.sz
    nc = np.uint64(n_cells)
    for c in range(n_cells):
        cell_vol[c] = 0.0
    lumen = 0.0
    for f in range(np.uint64(fb.meta[2])):
        vol = (cx[f] * sx[f] + cy[f] * sy[f] + cz[f] * sz[f]) / 6.0
        p = fb.face_plus[f]
        q = fb.face_minus[f]
        if p < nc:
            cell_vol[p] += vol
        if q < nc:
            cell_vol[q] -= vol
        if fb.face_kind[f] == 0:
            lumen += vol
    return lumen


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def face_volumes(pos, n_cells, fb, cell_vol):
    """Pass 1 of the energy kernel on its own: gather, face centres c and
    S = sum_k p_k x p_{k+1}, volumes V_f = c . S / 6 (signed, MODEL.md "Mesh");
    ``cell_vol`` (Nc,) receives the cell volumes.  Returns the lumen volume (enclosed by
    the apical faces) [V_cell]."""
    return _volumes(pos, n_cells, fb, cell_vol)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def row_sums(grad, fb):
    """(Inlined into :func:`energy_gradient`.)  The gradient of every row of ``pos``,
    grad_r = sum of the slot gradients ``fb.ax``, ``ay``, ``az`` of its slots
    (the ``fb.row_cnt[r]`` entries of ``fb.row_slots`` from ``fb.row_ptr[r]``), into
    ``grad`` (2V, 3): a reduction per row, no scattered read-modify-write.  Returns the
    largest squared row gradient."""
    ax = fb.ax
    ay = fb.ay
    az = fb.az
    ptr = fb.row_ptr
    cnt = fb.row_cnt
    slots = fb.row_slots
    force2 = 0.0
    for r in range(grad.shape[0]):
        gx = 0.0
        gy = 0.0
        gz = 0.0
        q0 = ptr[r]
        for q in range(q0, q0 + cnt[r]):
            s = slots[q]
            gx += ax[s]
            gy += ay[s]
            gz += az[s]
        grad[r, 0] = gx
        grad[r, 1] = gy
        grad[r, 2] = gz
        force2 = max(force2, gx * gx + gy * gy + gz * gz)
    return force2


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def euler_update(pos, grad, dt):
    """(Inlined into the time loop, kernels.dynamics.run_steps.)  The explicit Euler step
    of the overdamped dynamics, r <- r - dt grad w, in place on ``pos`` (2V, 3)."""
    for i in range(pos.shape[0]):
        pos[i, 0] -= dt * grad[i, 0]
        pos[i, 1] -= dt * grad[i, 1]
        pos[i, 2] -= dt * grad[i, 2]
