"""Compiled rosettes (MODEL.md "T1 transitions"): a T1 collapses the junction's two vertex
pairs into one 4-fold vertex for ``rosette_time``, then the pair is split -- in the new
topology (``t1.resolution: split``) or the way the forces open it (``forces``,
``forces_fastest``: :func:`rosette_decision`; ``forces_passive``: only the rosettes a
passive T1 began).  Numba only; called by the time loop
(kernels.dynamics.run_steps)."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from . import face_update as ku
from . import mechanics as mk
from . import t1 as kt
from .params import C_N_ROSETTES, F_ALPHA, F_BETA, F_K_CELL, F_K_LUMEN, F_V_LUMEN, ROSETTE_ACTIVE


@njit(cache=True)
def t1_refusal(junctions, n_junctions, n_sides, cell_ros, in_rosette, e):
    """Why junction e may not flip now (a kernels.t1 status code; T1_OK when it may):
    T1_IN_ROSETTE when e or one of L, R, C, D is in a rosette, T1_FORBIDDEN_SIDES when L
    or R has 3 sides."""
    left = junctions[e, 2]
    right = junctions[e, 3]
    if in_rosette[e] != 0 or cell_ros[left] != 0 or cell_ros[right] != 0:
        return kt.T1_IN_ROSETTE
    c = kt.third_cell(junctions, n_junctions, junctions[e, 0], left, right)
    d = kt.third_cell(junctions, n_junctions, junctions[e, 1], left, right)
    if c < 0 or d < 0:
        return kt.T1_BAD_TOPOLOGY
    if cell_ros[c] != 0 or cell_ros[d] != 0:
        return kt.T1_IN_ROSETTE
    if n_sides[left] <= 3 or n_sides[right] <= 3:
        return kt.T1_FORBIDDEN_SIDES
    return kt.T1_OK


@njit(cache=True)
def start_rosette(pos, n_verts, rings, n_sides, junctions, n_junctions, alias, in_rosette, cell_ros,
                  ros_e, ros_cells, ros_t, counts, e, t_end, kind=ROSETTE_ACTIVE, collapse_basal=True):
    """T1 on junction e and collapse of its pairs into a rosette; returns a T1 status code.
    ``in_rosette[e]`` becomes ``kind``: params.ROSETTE_ACTIVE or ROSETTE_PASSIVE (which
    T1 began it; ``t1.resolution: forces_passive`` ends only the passive ones by the forces).
    Without ``collapse_basal`` (``t1.collapse: apical``) only the apical pair moves to its
    midpoint; the basal vertices stay where they are (faces.build_faces then keeps them
    apart)."""
    refusal = t1_refusal(junctions, n_junctions, n_sides, cell_ros, in_rosette, e)
    if refusal != kt.T1_OK:
        return refusal
    j = junctions[e, 0]
    k = junctions[e, 1]
    r = counts[C_N_ROSETTES]
    cells = ros_cells[r]
    status = kt.t1_swap(rings, n_sides, junctions, n_junctions, e, cells)
    if status != kt.T1_OK:
        return status
    for layer in range(2 if collapse_basal else 1):
        a = j + layer * n_verts
        b = k + layer * n_verts
        for d in range(3):
            m = 0.5 * (pos[a, d] + pos[b, d])
            pos[a, d] = m
            pos[b, d] = m
    alias[k] = j
    in_rosette[e] = kind
    for q in range(4):
        cell_ros[cells[q]] += 1
    ros_e[r] = e
    ros_t[r] = t_end
    counts[C_N_ROSETTES] = r + 1
    return kt.T1_OK


@njit(cache=True)
def resolve_rosette(pos, n_verts, rings, n_sides, junctions, alias, in_rosette, cell_ros,
                    ros_e, ros_cells, ros_t, counts, r, split, work, prev_len, fresh=0.0, collapse_basal=True):
    """Split rosette r (table row) and remove it from the table (last row moves to r).

    The fresh junction's previous length becomes ``fresh``: 0 (it cannot flip in this
    step) or EXEMPT (the hysteresis rule: no passive T1 until it has once been >= dl).
    Without ``collapse_basal`` only the apical pair is split (the basal one never merged)."""
    e = ros_e[r]
    j = junctions[e, 0]
    k = junctions[e, 1]
    if alias[k] != j:  # the row stores (min, max); the collapsed partner is the aliased one
        j, k = k, j
    alias[k] = k
    in_rosette[e] = 0
    left = ros_cells[r, 0]
    right = ros_cells[r, 1]
    # j stays with L (it is the vertex L kept in the swap): place j on L's side
    if kt.ring_position(rings, n_sides, left, j) < 0:
        j, k = k, j
    kt.split_pair(pos, n_verts, rings, n_sides, j, k, left, right, split, work, 2 if collapse_basal else 1)
    for q in range(4):
        cell_ros[ros_cells[r, q]] -= 1
    prev_len[e] = fresh  # no "last step" for a fresh junction: it cannot flip in this step
    last = counts[C_N_ROSETTES] - 1
    if r != last:
        ros_e[r] = ros_e[last]
        ros_t[r] = ros_t[last]
        for q in range(4):
            ros_cells[r, q] = ros_cells[last, q]
    counts[C_N_ROSETTES] = last


class RosetteTrial(NamedTuple):
    """Scratch of the force-decided rosette resolution (``t1.resolution: forces``): copies
    of the topology arrays and of the four vertex rows of the pair, restored after the
    trials."""

    rings: np.ndarray      # (Nc, MAX_SIDES) int32
    n_sides: np.ndarray    # (Nc,) int32
    junctions: np.ndarray  # (E, 4) int32
    pos: np.ndarray        # (4, 3) a_j, a_k, b_j, b_k
    cells: np.ndarray      # (4,) int32: (L, R, C, D) of the reverse swap


def new_rosette_trial(rings: np.ndarray, n_sides: np.ndarray, junctions: np.ndarray) -> RosetteTrial:
    return RosetteTrial(rings.copy(), n_sides.copy(), junctions.copy(), np.zeros((4, 3)),
                        np.zeros(4, dtype=np.int32))


@njit(cache=True)
def opening_rate(pos, n_verts, j, k, grad, layers=2):
    """dw/ds of a freshly split junction (j, k): both pairs at their midpoints plus and
    minus (s/2) u with u = (p_j - p_k)/|p_j - p_k| per layer, so dw/ds = sum over the
    layers of (grad_j - grad_k) . u / 2 [Gamma_l V_cell^(1/3)].  Negative: the forces open
    the junction.  ``layers`` = 1: the apical pair only (``t1.collapse: apical``, where
    the basal pair was never merged)."""
    rate = 0.0
    for layer in range(layers):
        a = j + layer * n_verts
        b = k + layer * n_verts
        ux = pos[a, 0] - pos[b, 0]
        uy = pos[a, 1] - pos[b, 1]
        uz = pos[a, 2] - pos[b, 2]
        un = np.sqrt(ux * ux + uy * uy + uz * uz)
        if un > 0.0:
            rate += 0.5 * ((grad[a, 0] - grad[b, 0]) * ux + (grad[a, 1] - grad[b, 1]) * uy
                           + (grad[a, 2] - grad[b, 2]) * uz) / un
    return rate


@njit(cache=True, inline="always")
def _trial_opening(pos, n_verts, rings, n_sides, junctions, alias, in_rosette, v0_cell, j, k, left, right,
                   cells, split, work, fptr, fidx, fown, batches, grad, cell_vol, terms, fpar, layers):
    """Split the un-aliased pair (j, k) with L = ``left`` keeping j (``layers`` 2: both
    pairs; 1: the apical pair only), update the faces of the four ``cells`` and of the
    junctions at j and k (face_update.refresh_faces), and return the opening rate of the
    split junction (:func:`opening_rate`)."""
    ku.refresh_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, layers == 2, cells, j, k,
                     fptr, fidx, fown, batches)
    if kt.ring_position(rings, n_sides, left, j) < 0:
        j, k = k, j
    kt.split_pair(pos, n_verts, rings, n_sides, j, k, left, right, split, work, layers)
    mk.energy_gradient(pos, n_sides.shape[0], fpar[F_ALPHA], fpar[F_BETA], fpar[F_K_CELL], v0_cell,
                       fpar[F_K_LUMEN], fpar[F_V_LUMEN], grad, cell_vol, terms, batches)
    return opening_rate(pos, n_verts, j, k, grad, layers)


@njit(cache=True)
def _pair_rows(pos, n_verts, j, k, saved, restore):
    """Copy the rows a_j, a_k, b_j, b_k of ``pos`` into ``saved`` (4, 3), or back when ``restore``."""
    for q in range(4):
        row = (j if q % 2 == 0 else k) + (q // 2) * n_verts
        for d in range(3):
            if restore:
                pos[row, d] = saved[q, d]
            else:
                saved[q, d] = pos[row, d]


@njit(cache=True)
def _copy_topology(rings, n_sides, junctions, rings_to, n_sides_to, junctions_to):
    """Copy rings, n_sides and junctions into arrays of the same shapes, element by element
    (a slice assignment ``a[:] = b`` would compile Numba's shape-mismatch error message,
    about 20 s of cold compile)."""
    for c in range(rings.shape[0]):
        n_sides_to[c] = n_sides[c]
        for i in range(rings.shape[1]):
            rings_to[c, i] = rings[c, i]
    for e in range(junctions.shape[0]):
        for q in range(junctions.shape[1]):
            junctions_to[e, q] = junctions[e, q]


#: decisions of :func:`rosette_decision`
DECIDE_SPLIT, DECIDE_REVERT, DECIDE_HOLD = 0, 1, 2


@njit(cache=True, inline="always")
def rosette_decision(pos, n_verts, rings, n_sides, junctions, alias, in_rosette, v0_cell, ros_e, ros_cells, r,
                     split, work, fptr, fidx, fown, batches, grad, cell_vol, terms, fpar, trial, fastest=False,
                     layers=2):
    """How the forces would end rosette r: DECIDE_SPLIT (the new junction opens),
    DECIDE_REVERT (it does not, the old one does), DECIDE_HOLD (both are closed).

    Each way is tried on the arrays and undone: the pair split by ``split`` in the new
    topology (as resolve_rosette does) and, after the reverse swap, in the old one, and
    the opening rate dw/ds of each is taken (:func:`opening_rate`, exact gradient).  The
    new way wins whenever it opens -- what the split rule keeps too, since a fresh
    junction that opens is never flipped back -- the old way when only it opens (the
    split rule would split, see it close and flip it back passively), and the rosette
    is held when neither opens (the split rule would flip back and forth: the storm).
    With ``fastest`` the way that opens faster (the more negative rate) wins instead.
    With ``layers`` = 1 (``t1.collapse: apical``: a four-fold apical vertex over a basal
    network that was only reconnected) only the apical pair is split and weighed, in
    either topology.  Everything is restored (topology, positions,
    alias, rosette flag, and the face batches, by local updates: face_update.refresh_faces);
    the plain face list is left to be rebuilt by the caller.
    """
    e = ros_e[r]
    j = junctions[e, 0]
    k = junctions[e, 1]
    if alias[k] != j:
        j, k = k, j
    _copy_topology(rings, n_sides, junctions, trial.rings, trial.n_sides, trial.junctions)
    _pair_rows(pos, n_verts, j, k, trial.pos, False)
    alias[k] = k
    kind = in_rosette[e]
    in_rosette[e] = 0
    rate_new = _trial_opening(pos, n_verts, rings, n_sides, junctions, alias, in_rosette, v0_cell, j, k,
                              ros_cells[r, 0], ros_cells[r, 1], ros_cells[r], split, work, fptr, fidx, fown,
                              batches, grad, cell_vol, terms, fpar, layers)
    _pair_rows(pos, n_verts, j, k, trial.pos, True)
    rate_old = np.inf
    if kt.t1_swap(rings, n_sides, junctions, junctions.shape[0], e, trial.cells) == kt.T1_OK:
        rate_old = _trial_opening(pos, n_verts, rings, n_sides, junctions, alias, in_rosette, v0_cell, j, k,
                                  trial.cells[0], trial.cells[1], trial.cells, split, work, fptr, fidx, fown,
                                  batches, grad, cell_vol, terms, fpar, layers)
    _copy_topology(trial.rings, trial.n_sides, trial.junctions, rings, n_sides, junctions)
    _pair_rows(pos, n_verts, j, k, trial.pos, True)
    alias[k] = j
    in_rosette[e] = kind
    ku.refresh_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, layers == 2, ros_cells[r], j, k,
                     fptr, fidx, fown, batches)
    if rate_new < 0.0 and (not fastest or rate_new <= rate_old):
        return DECIDE_SPLIT
    if rate_old < 0.0:
        return DECIDE_REVERT
    return DECIDE_HOLD


@njit(cache=True)
def revert_rosette(rings, n_sides, junctions, ros_e, ros_cells, r, cells):
    """Undo the swap of rosette r (still collapsed): the old junction comes back, and the
    cells that lose a side in this reverse swap become the rosette's (L, R) so that
    resolve_rosette splits it between them.  Returns the T1 status of the reverse swap."""
    status = kt.t1_swap(rings, n_sides, junctions, junctions.shape[0], ros_e[r], cells)
    if status == kt.T1_OK:
        for q in range(4):
            ros_cells[r, q] = cells[q]
    return status


@njit(cache=True)
def resolve_all(pos, n_verts, rings, n_sides, junctions, alias, in_rosette, cell_ros,
                ros_e, ros_cells, ros_t, counts, split, work, prev_len, collapse_basal=True):
    """Resolve every open rosette now (end of a run)."""
    while counts[C_N_ROSETTES] > 0:
        resolve_rosette(pos, n_verts, rings, n_sides, junctions, alias, in_rosette, cell_ros,
                        ros_e, ros_cells, ros_t, counts, counts[C_N_ROSETTES] - 1, split, work, prev_len, 0.0,
                        collapse_basal)
