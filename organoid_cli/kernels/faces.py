"""Compiled face list and its regrouping by ring size, the data layout of the energy kernel
(Numba only; the energy and gradient passes are kernels.mechanics).

Layout (structure of arrays, see ``organoid_cli.model.tissue``):

* ``pos``       (2V, 3) float64: apical vertices in rows 0..V-1, their basal partners in
  rows V..2V-1 (basal j = row V + j).
* ``rings``     (Nc, MAX_SIDES) int32: apical vertex indices of each cell, counter-clockwise
  seen from outside; ``n_sides`` (Nc,) int32 says how many entries are used.
* ``junctions`` (E, 4) int32: (j, k, left, right); cell ``left`` has j -> k in its ring,
  cell ``right`` has k -> j.  Its lateral quad (a_j, a_k, b_k, b_j) is oriented outward
  of ``left``.
* the **face list** derived from them by :func:`build_faces`: faces 0..Nc-1 are the apical
  polygons, Nc..2Nc-1 the basal polygons, 2Nc..2Nc+E-1 the lateral quads; ``fptr``
  (F+1,) and ``fidx`` (8E,) hold each face's rows of ``pos`` in order (apical and basal
  polygons counter-clockwise seen from outside), ``fown`` (F, 2) the owning cell(s);
  all three uint64.

Data layout of the step (:class:`FaceBatches`): the face list is regrouped by ring size
(lateral quads, pentagons, hexagons, ...); each group's ring vertices are gathered once
into contiguous slot arrays, two passes run over the lanes of each group -- geometry
(centre, S, volumes), then, with the pressures 2 K (V - V0) known, areas and gradient
-- and each vertex row sums its slots.  Every inner loop is unit-stride and writes
each array at one offset, so LLVM vectorises it (kernels/__init__.py raises its limit
on run-time alias checks for that).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

# Face-list indices are unsigned (uint64): Numba then emits no negative-index
# wrap-around on the hot gathers (about 20 % of the step at Nc = 300).
U0 = np.uint64(0)
U1 = np.uint64(1)


@njit(cache=True)
def _emit_ring(rings, n_sides, c, alias, off, fidx, q, aliased=True):
    """Write cell c's ring (aliased unless not ``aliased``, consecutive repeats dropped) at
    fidx[q:]; returns new q."""
    start = q
    for i in range(n_sides[c]):
        v = (alias[rings[c, i]] if aliased else rings[c, i]) + off
        if q > start and fidx[q - 1] == v:
            continue
        fidx[q] = v
        q += 1
    if q - start > 1 and fidx[q - 1] == fidx[start]:
        q -= 1
    return q


@njit(cache=True)
def build_faces(n_verts, rings, n_sides, junctions, n_junctions, alias, in_rosette, fptr, fidx, fown,
                collapse_basal=True):
    """Fill the face list from rings and junctions; returns the number of faces F.

    ``fptr`` (>= 2Nc+E+1,), ``fidx`` (>= 8E,), ``fown`` (>= 2Nc+E, 2).  Rosettes
    (MODEL.md "T1 transitions"): while junction e = (j, k) is collapsed
    (``in_rosette[e]`` != 0, ``alias[k] == j``) its lateral quad is left out and every
    ring refers to the merged vertex j, so the four cells meet at one true 4-fold vertex
    and the energy stays a smooth function of its position (no degenerate triangles).
    F = 2 Nc + E - (number of rosettes).  Called at start and after every topology change.
    Without ``collapse_basal`` (``t1.collapse: apical``) only the apical layer is
    aliased: basal rings keep b_k, and the collapsed junction's lateral face is the
    triangle (a_j, b_k, b_j); then F = 2 Nc + E.
    """
    n_cells = n_sides.shape[0]
    q = 0
    fptr[0] = 0
    for c in range(n_cells):
        q = _emit_ring(rings, n_sides, c, alias, 0, fidx, q)
        fptr[c + 1] = q
        fown[c, 0] = c
        fown[c, 1] = c  # second owner: lateral faces only
    for c in range(n_cells):
        q = _emit_ring(rings, n_sides, c, alias, n_verts, fidx, q, collapse_basal)
        fptr[n_cells + c + 1] = q
        fown[n_cells + c, 0] = c
        fown[n_cells + c, 1] = c
    f = 2 * n_cells
    for e in range(n_junctions):
        if in_rosette[e] != 0 and collapse_basal:
            continue
        j = alias[junctions[e, 0]]
        k = alias[junctions[e, 1]]
        fidx[q] = j
        q += 1
        if k != j:
            fidx[q] = k
            q += 1
        if collapse_basal:
            fidx[q] = k + n_verts
            fidx[q + 1] = j + n_verts
        else:  # the basal layer is not aliased: a collapsed junction's face is the triangle (a_j, b_k, b_j)
            fidx[q] = junctions[e, 1] + n_verts
            fidx[q + 1] = junctions[e, 0] + n_verts
        q += 2
        fptr[f + 1] = q
        fown[f, 0] = junctions[e, 2]
        fown[f, 1] = junctions[e, 3]
        f += 1
    return f


class FaceBatches(NamedTuple):
    """Scratch of the energy kernel: the face list regrouped by ring size (one record).

    Faces with the same number of vertices m form a *group*; group g holds ``g_nface[g]``
    faces, numbered from ``g_face0[g]`` in *batch order*, and their ring vertices live in
    ``g_nface[g] * m`` consecutive *slots* from ``g_slot0[g]``: vertex k of the face in
    lane l is slot ``g_slot0 + k g_nface + l``.  The inner loops of the kernel run over
    the lanes of a group, so every access is unit-stride and every array is written at
    one offset per iteration: LLVM vectorises them (positions gathered once, computed
    on contiguous arrays, the gradient scattered once).  Sized by
    :func:`new_face_batches`, filled from the face list by :func:`build_face_batches`.
    """

    meta: np.ndarray        # (5,) int64: number of groups, of slots, of faces; META_LINE: line tensions on (1) or off;
                            # META_CENTRE: the face centre, CENTRE_VERTEX_MEAN or CENTRE_PERIMETER
    g_size: np.ndarray      # (MAX_RING + 1,) uint64: ring size m of group g
    g_face0: np.ndarray     # first face (batch order) of group g
    g_nface: np.ndarray     # number of faces of group g
    g_slot0: np.ndarray     # first slot of group g
    g_of_size: np.ndarray   # group of ring size m (build scratch)
    g_fill: np.ndarray      # lanes handed out per group (build scratch)
    slot_row: np.ndarray    # (slots,) uint64: row of ``pos`` of each slot
    row_ptr: np.ndarray     # (2V + 1,) uint64: the slots of row r are row_slots[row_ptr[r]:row_ptr[r+1]]
    row_slots: np.ndarray   # (slots,) uint64
    face_kind: np.ndarray   # (faces,) int64: 0 apical, 1 basal, 2 lateral
    face_plus: np.ndarray   # (faces,) uint64: cell whose volume gains the face volume (Nc: none)
    face_minus: np.ndarray  # (faces,) uint64: cell whose volume loses it (Nc: none)
    face_batch: np.ndarray  # (faces,) uint64: batch position of face f of the face list
    xs: np.ndarray          # (slots,) gathered positions
    ys: np.ndarray
    zs: np.ndarray
    ax: np.ndarray          # (slots,) gradient of the face on the slot's vertex
    ay: np.ndarray
    az: np.ndarray
    cx: np.ndarray          # (faces,) centre c (vertex mean, or perimeter-weighted: meta[META_CENTRE])
    cy: np.ndarray
    cz: np.ndarray
    sx: np.ndarray          # (faces,) S = sum_k p_k x p_{k+1}
    sy: np.ndarray
    sz: np.ndarray
    area2: np.ndarray       # (faces,) twice the face area, sum_k |m_k|
    pcoef: np.ndarray       # (faces,) P/6: dw/dV_f / 6
    hgam: np.ndarray        # (faces,) gamma/2: half the face tension
    fgam: np.ndarray        # (faces,) line tension gamma_i of a lateral face's junction (OU scheme; else 0)
    eline: np.ndarray       # (faces,) gamma_i (l_a + l_b) of a lateral face (when meta[META_LINE] = 1)
    perim: np.ndarray       # (faces,) perimeter L of the face (with the perimeter-weighted centre; else unused)
    pres: np.ndarray        # (Nc + 1,) 2 K_cell (V_c - V0_c); entry Nc (no cell) is 0
    lumen_grad: np.ndarray  # (2V, 3) gradient of the lumen volume, dV_lumen/dr (apical rows; basal rows 0)


#: index of the line-tension flag in ``FaceBatches.meta``
META_LINE = 3
#: index of the face-centre choice in ``FaceBatches.meta`` (model.face_centre; MODEL.md "Mesh")
META_CENTRE = 4
#: the fan centre of every face: the vertex mean c = (1/n) sum_i p_i (the default) ...
CENTRE_VERTEX_MEAN = 0
#: ... or the perimeter-weighted centre c = sum_i l_i (p_i + p_{i+1}) / (2 L), the centroid
#: of the polygon's boundary (l_i = |p_{i+1} - p_i|, L = sum_i l_i)
CENTRE_PERIMETER = 1
#: spec names of the centres (model.face_centre)
CENTRE_CODES = {"vertex_mean": CENTRE_VERTEX_MEAN, "perimeter": CENTRE_PERIMETER}

#: largest face ring the batches take (a cell has at most tissue.MAX_SIDES = 16 sides)
MAX_RING = 16


def new_face_batches(n_faces: int, n_slots: int, n_cells: int, n_rows: int) -> FaceBatches:
    """Zeroed :class:`FaceBatches` for at most ``n_faces`` faces with ``n_slots`` ring vertices
    on ``n_rows`` = 2V vertex rows."""
    groups = [np.zeros(MAX_RING + 1, dtype=np.uint64) for _ in range(6)]
    slots_u = [np.zeros(n_slots, dtype=np.uint64), np.zeros(n_rows + 1, dtype=np.uint64),
               np.zeros(n_slots, dtype=np.uint64)]
    faces_i = [np.zeros(n_faces, dtype=np.int64)] + [np.zeros(n_faces, dtype=np.uint64) for _ in range(3)]
    slots_f = [np.zeros(n_slots) for _ in range(6)]
    faces_f = [np.zeros(n_faces) for _ in range(12)]
    return FaceBatches(np.zeros(5, dtype=np.int64), *groups, *slots_u, *faces_i, *slots_f, *faces_f,
                       np.zeros(n_cells + 1), np.zeros((n_rows, 3)))


@njit(cache=True)
def build_face_batches(n_cells, n_faces, fptr, fidx, fown, fb):
    """Regroup the face list (``fptr``, ``fidx``, ``fown``; :func:`build_faces`) into ``fb``.

    Groups in increasing ring size; within a group the faces keep their face-list order.
    Call after every :func:`build_faces`.  No allocation.
    """
    nc = np.uint64(n_cells)
    count = fb.g_fill
    for m in range(MAX_RING + 1):
        count[m] = U0
    for f in range(np.uint64(n_faces)):
        count[fptr[f + U1] - fptr[f]] += U1
    ng = 0
    face0 = U0
    slot0 = U0
    for m in range(MAX_RING + 1):
        if count[m] == U0:
            continue
        fb.g_size[ng] = m
        fb.g_face0[ng] = face0
        fb.g_nface[ng] = count[m]
        fb.g_slot0[ng] = slot0
        fb.g_of_size[m] = ng
        face0 += count[m]
        slot0 += count[m] * np.uint64(m)
        ng += 1
    fb.meta[0] = ng
    fb.meta[1] = slot0
    fb.meta[2] = n_faces
    for g in range(ng):
        count[g] = U0
    for f in range(np.uint64(n_faces)):
        s0 = fptr[f]
        m = fptr[f + U1] - s0
        g = fb.g_of_size[m]
        lane = count[g]
        count[g] += U1
        nf = fb.g_nface[g]
        bf = fb.g_face0[g] + lane
        fb.face_batch[f] = bf
        base = fb.g_slot0[g] + lane
        for k in range(m):
            fb.slot_row[base + k * nf] = fidx[s0 + k]
        o = fown[f, U0]
        if f < nc:  # apical: normal out of the lumen, into the cell
            fb.face_kind[bf] = 0
            fb.face_plus[bf] = nc
            fb.face_minus[bf] = o
        elif f < nc + nc:  # basal: normal out of the cell
            fb.face_kind[bf] = 1
            fb.face_plus[bf] = o
            fb.face_minus[bf] = nc
        else:  # lateral quad, outward of fown[f, 0]
            fb.face_kind[bf] = 2
            fb.face_plus[bf] = o
            fb.face_minus[bf] = fown[f, U1]
    # rows -> slots (counting sort), for the gradient reduction
    ptr = fb.row_ptr
    n_rows = ptr.shape[0] - 1
    for r in range(n_rows + 1):
        ptr[r] = U0
    n_slots = np.uint64(slot0)
    for s in range(n_slots):
        ptr[fb.slot_row[s] + U1] += U1
    for r in range(n_rows):
        ptr[r + 1] += ptr[r]
    for s in range(n_slots):
        r = fb.slot_row[s]
        fb.row_slots[ptr[r]] = s
        ptr[r] += U1
    for r in range(n_rows, 0, -1):
        ptr[r] = ptr[r - 1]
    ptr[0] = U0


@njit(cache=True)
def set_line_tensions(fb, n_cells, gamma, in_rosette):
    """Hand the line tension gamma_i of every junction to its lateral face in the batches
    (``fb.fgam``, batch order) and switch the line-tension term of the energy kernel on
    (``fb.meta[META_LINE]``; MODEL.md "OU line-tension scheme").  The face list holds
    the quads of the junctions not in a rosette, in junction order, after the 2 Nc
    polygons (:func:`build_faces`); a collapsed junction has no edge and no term.  Call
    after every :func:`build_face_batches` and every change of ``gamma``.  O(E)."""
    for b in range(np.uint64(fb.meta[2])):
        fb.fgam[b] = 0.0
    f = np.uint64(2 * n_cells)
    for e in range(gamma.shape[0]):
        if in_rosette[e] != 0:
            continue
        fb.fgam[fb.face_batch[f]] = gamma[e]
        f += U1
    fb.meta[META_LINE] = 1
