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
#: a row index no ring holds (the 'previous vertex' before a ring's first)
NO_ROW = np.uint64(0xFFFFFFFFFFFFFFFF)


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
    nv = np.uint64(n_verts)
    q = U0
    fptr[0] = U0
    for layer in range(2):
        off = nv if layer == 1 else U0
        aliased = layer == 0 or collapse_basal
        f0 = layer * n_cells
        for c in range(n_cells):
            start = q
            last = NO_ROW
            for i in range(n_sides[c]):
                r = rings[c, i]
                v = np.uint64(alias[r] if aliased else r) + off
                if v != last:
                    fidx[q] = v
                    q += U1
                    last = v
            if q - start > U1 and last == fidx[start]:  # consecutive repeats dropped, the ring closed
                q -= U1
            fptr[f0 + c + 1] = q
            fown[f0 + c, 0] = c
            fown[f0 + c, 1] = c
    f = 2 * n_cells
    for e in range(n_junctions):
        if in_rosette[e] != 0 and collapse_basal:
            continue
        j = np.uint64(alias[junctions[e, 0]])
        k = np.uint64(alias[junctions[e, 1]])
        fidx[q] = j
        q += U1
        if k != j:
            fidx[q] = k
            q += U1
        if collapse_basal:
            fidx[q] = k + nv
            fidx[q + U1] = j + nv
        else:  # the basal layer is not aliased: a collapsed junction's face is the triangle (a_j, b_k, b_j)
            fidx[q] = np.uint64(junctions[e, 1]) + nv
            fidx[q + U1] = np.uint64(junctions[e, 0]) + nv
        q += np.uint64(2)
        fptr[f + 1] = q
        fown[f, 0] = junctions[e, 2]
        fown[f, 1] = junctions[e, 3]
        f += 1
    return f


class FaceBatches(NamedTuple):
    """Scratch of the energy kernel: the face list regrouped by ring size (one record).

    Faces with the same number of vertices m form a *group*; group g has ``g_nface[g]``
    *lanes*, numbered from ``g_face0[g]`` in *batch order*, and their ring vertices live
    in ``g_nface[g] * m`` consecutive *slots* from ``g_slot0[g]``: vertex k of the face in
    lane l is slot ``g_slot0 + k g_nface + l``.  The inner loops of the kernel run over
    the lanes of a group, so every access is unit-stride and every array is written at
    one offset per iteration: LLVM vectorises them (positions gathered once, computed
    on contiguous arrays, the gradient scattered once).  Sized by
    :func:`new_face_batches`, filled from the face list by :func:`build_face_batches`,
    kept up to date after a topology change by ``kernels.face_update.refresh_faces``.

    Some lanes are *dead* (face kind KIND_DEAD): the slack that lets a face move to
    another group without regrouping the rest.  A dead lane is computed like any other,
    with no test in the loops, and adds exact zeros: no tension (hgam 0), no cell on
    either side (pcoef 0), no lumen share, no line tension, and its slots are in no row;
    its slots hold valid rows (those of the group's lane 0 at a rebuild, or of the face
    that left the lane).  A rebuild gives the group of ring size m ``size_slack[m]`` of
    them at its end (DEAD_LANES at first; SLACK_STEP more, up to MAX_SLACK, for a size
    whose group ran out, so that the slack follows what a run's topology changes need
    and a run without them has none); a face that leaves a group turns its lane dead, a face
    that enters one takes a dead lane (``g_dead``, a stack per group).  Faces have stable ids: the apical polygon of
    cell c is c, its basal polygon Nc + c, the lateral face of junction e is 2 Nc + e
    (absent while e is collapsed in a rosette); ``face_at`` and ``lane_face`` map ids and
    lanes.  Each row r of ``pos`` lists its ``row_cnt[r]`` slots from ``row_ptr[r]`` in
    ``row_slots``, with room up to ``row_ptr[r + 1]``.
    """

    meta: np.ndarray        # (6,) int64: number of groups, of slots, of lanes; META_LINE: line tensions on (1) or off;
                            # META_CENTRE: the face centre, CENTRE_VERTEX_MEAN or CENTRE_PERIMETER;
                            # META_REBUILDS: full rebuilds since the time loop last collected them
    g_size: np.ndarray      # (MAX_RING + 1,) uint64: ring size m of group g
    g_face0: np.ndarray     # first lane (batch order) of group g
    g_nface: np.ndarray     # number of lanes of group g (live and dead): the slot stride
    g_slot0: np.ndarray     # first slot of group g
    g_of_size: np.ndarray   # group of ring size m (NONE: no group)
    g_fill: np.ndarray      # per ring size m: faces, then lanes handed out (build scratch)
    slot_row: np.ndarray    # (slots,) uint64: row of ``pos`` of each slot
    row_ptr: np.ndarray     # (2V + 1,) uint64: the room of row r is row_slots[row_ptr[r]:row_ptr[r+1]]
    row_slots: np.ndarray   # (row room,) uint64: the first row_cnt[r] entries of its room are row r's slots
    face_kind: np.ndarray   # (lanes,) int64: 0 apical, 1 basal, 2 lateral, KIND_DEAD
    face_plus: np.ndarray   # (lanes,) uint64: cell whose volume gains the face volume (Nc: none)
    face_minus: np.ndarray  # (lanes,) uint64: cell whose volume loses it (Nc: none)
    face_at: np.ndarray     # (2Nc + E,) uint64: lane of the face with stable id f (NONE: absent)
    xs: np.ndarray          # (slots,) gathered positions
    ys: np.ndarray
    zs: np.ndarray
    ax: np.ndarray          # (slots,) gradient of the face on the slot's vertex
    ay: np.ndarray
    az: np.ndarray
    cx: np.ndarray          # (lanes,) centre c (vertex mean, or perimeter-weighted: meta[META_CENTRE])
    cy: np.ndarray
    cz: np.ndarray
    sx: np.ndarray          # (lanes,) S = sum_k p_k x p_{k+1}
    sy: np.ndarray
    sz: np.ndarray
    area2: np.ndarray       # (lanes,) twice the face area, sum_k |m_k|
    pcoef: np.ndarray       # (lanes,) P/6: dw/dV_f / 6
    hgam: np.ndarray        # (lanes,) gamma/2: half the face tension
    fgam: np.ndarray        # (lanes,) line tension gamma_i of a lateral face's junction (OU scheme; else 0)
    eline: np.ndarray       # (lanes,) gamma_i (l_a + l_b) of a lateral face (when meta[META_LINE] = 1)
    perim: np.ndarray       # (lanes,) perimeter L of the face (with the perimeter-weighted centre; else unused)
    pres: np.ndarray        # (Nc + 1,) 2 K_cell (V_c - V0_c); entry Nc (no cell) is 0
    lumen_grad: np.ndarray  # (2V, 3) gradient of the lumen volume, dV_lumen/dr (apical rows; basal rows 0)
    row_cnt: np.ndarray     # (2V,) uint64: slots of row r
    lane_face: np.ndarray   # (lanes,) int64: stable id of the face in each lane (-1: dead)
    g_ndead: np.ndarray     # (MAX_RING + 1,) uint64: dead lanes of group g
    g_dead: np.ndarray      # (lanes,) uint64: the dead lanes of group g, a stack in g_dead[g_face0[g]:][:g_ndead[g]]
    g_apend: np.ndarray     # (MAX_RING + 1,) uint64: every apical face of group g is in a lane below g_face0 + this
    ring_tmp: np.ndarray    # (MAX_RING + 2,) uint64: scratch ring of the local update
    todo: np.ndarray        # (64,) int64: scratch list of the faces a local update touches (stable ids)
    todo_m: np.ndarray      # (64,) uint64: their new ring sizes (scratch)
    size_slack: np.ndarray  # (MAX_RING + 1,) uint64: dead lanes a rebuild gives the group of ring size m


#: index of the line-tension flag in ``FaceBatches.meta``
META_LINE = 3
#: index of the face-centre choice in ``FaceBatches.meta`` (model.face_centre; MODEL.md "Mesh")
META_CENTRE = 4
#: index of the count of full rebuilds (slack run out) in ``FaceBatches.meta``; the time loop
#: moves it into its counters (params.C_FACE_REBUILDS)
META_REBUILDS = 5
#: the fan centre of every face: the vertex mean c = (1/n) sum_i p_i (the default) ...
CENTRE_VERTEX_MEAN = 0
#: ... or the perimeter-weighted centre c = sum_i l_i (p_i + p_{i+1}) / (2 L), the centroid
#: of the polygon's boundary (l_i = |p_{i+1} - p_i|, L = sum_i l_i)
CENTRE_PERIMETER = 1
#: spec names of the centres (model.face_centre)
CENTRE_CODES = {"vertex_mean": CENTRE_VERTEX_MEAN, "perimeter": CENTRE_PERIMETER}

#: largest face ring the batches take (a cell has at most tissue.MAX_SIDES = 16 sides)
MAX_RING = 16
#: face kind of a dead lane (FaceBatches)
KIND_DEAD = 3
#: no lane / no group
NONE = np.uint64(0xFFFFFFFFFFFFFFFF)
#: dead lanes at the end of every group at the first build (FaceBatches.size_slack) ...
DEAD_LANES = 0
#: ... SLACK_STEP more for a ring size whose group ran out of them, at most MAX_SLACK: a dead
#: slot costs about as much per step as a live one (~70 instructions), a rebuild about as
#: much as 6,000 of them, and these values minimise the sum on the bench shell with T1s
#: (docs/performance.md "Topology changes")
SLACK_STEP = 2
MAX_SLACK = 8
#: room of a row at a full rebuild: max(its slots, ROW_BASE) + ROW_SLACK (a 3-fold vertex has
#: 6 slots, the 4-fold vertex of a rosette 8, or 9 on the apical row with t1.collapse: apical)
ROW_BASE = 6
ROW_SLACK = 3


def new_face_batches(n_faces: int, n_slots: int, n_cells: int, n_rows: int) -> FaceBatches:
    """Zeroed :class:`FaceBatches` for ``n_faces`` = 2 Nc + E stable face ids with at most
    ``n_slots`` ring vertices (8 E) on ``n_rows`` = 2V vertex rows, with room for the
    dead lanes and the row room of :func:`build_face_batches`."""
    lanes = n_faces + MAX_SLACK * (MAX_RING + 1)
    slots = n_slots + MAX_SLACK * (MAX_RING + 1) * MAX_RING
    room = n_slots + (ROW_BASE + ROW_SLACK) * n_rows
    groups = [np.zeros(MAX_RING + 1, dtype=np.uint64) for _ in range(6)]
    slots_u = [np.zeros(slots, dtype=np.uint64), np.zeros(n_rows + 1, dtype=np.uint64),
               np.zeros(room, dtype=np.uint64)]
    faces_i = [np.zeros(lanes, dtype=np.int64)] + [np.zeros(lanes, dtype=np.uint64) for _ in range(2)]
    slots_f = [np.zeros(slots) for _ in range(6)]
    faces_f = [np.zeros(lanes) for _ in range(12)]
    return FaceBatches(np.zeros(6, dtype=np.int64), *groups, *slots_u, *faces_i,
                       np.full(n_faces, NONE, dtype=np.uint64), *slots_f, *faces_f,
                       np.zeros(n_cells + 1), np.zeros((n_rows, 3)), np.zeros(n_rows, dtype=np.uint64),
                       np.full(lanes, -1, dtype=np.int64), np.zeros(MAX_RING + 1, dtype=np.uint64),
                       np.zeros(lanes, dtype=np.uint64), np.zeros(MAX_RING + 1, dtype=np.uint64),
                       np.zeros(MAX_RING + 2, dtype=np.uint64), np.zeros(64, dtype=np.int64),
                       np.zeros(64, dtype=np.uint64), np.full(MAX_RING + 1, DEAD_LANES, dtype=np.uint64))


@njit(cache=True)
def build_face_batches(n_cells, n_faces, fptr, fidx, fown, in_rosette, collapse_basal, fb):
    """Regroup the face list (``fptr``, ``fidx``, ``fown``; :func:`build_faces`, made with
    the same ``in_rosette`` and ``collapse_basal``) into ``fb``: the full rebuild.

    Groups in increasing ring size, one per ring size present; within a group the faces
    keep their face-list order (so the apical faces come first), then ``size_slack[m]``
    dead lanes (copies of lane 0's rows, :class:`FaceBatches`); each row's slots are in
    increasing order, in a room of max(slots, ROW_BASE) + ROW_SLACK.  The live lanes,
    their slots and the rows' order of slots are those of a layout without dead lanes,
    so the sums of the kernel are the same to the bit.  Call after every
    :func:`build_faces`.  No allocation.  One pass over the faces fills the slots and
    counts each row's slots.
    """
    nc = np.uint64(n_cells)
    nfaces = np.uint64(n_faces)
    g_size = fb.g_size
    g_face0 = fb.g_face0
    g_nface = fb.g_nface
    g_slot0 = fb.g_slot0
    g_of_size = fb.g_of_size
    lane = fb.g_fill  # per ring size m: faces counted, then lanes handed out
    slot_row = fb.slot_row
    face_at = fb.face_at
    lane_face = fb.lane_face
    face_kind = fb.face_kind
    face_plus = fb.face_plus
    face_minus = fb.face_minus
    ptr = fb.row_ptr
    cnt_r = fb.row_cnt
    row_slots = fb.row_slots
    for m in range(MAX_RING + 1):
        lane[m] = U0
        g_of_size[m] = NONE
    for f in range(nfaces):
        lane[fptr[f + U1] - fptr[f]] += U1
    ng = 0
    face0 = U0
    slot0 = U0
    for m in range(MAX_RING + 1):
        cnt = lane[m]
        lane[m] = U0
        if cnt == U0:
            continue
        dead = fb.size_slack[m]
        g_size[ng] = m
        g_face0[ng] = face0
        g_nface[ng] = cnt + dead
        g_slot0[ng] = slot0
        g_of_size[m] = ng
        fb.g_ndead[ng] = dead
        fb.g_apend[ng] = U0
        for d in range(dead):  # the stack hands out the lowest dead lane first
            fb.g_dead[face0 + d] = cnt + dead - U1 - d
        face0 += cnt + dead
        slot0 += (cnt + dead) * np.uint64(m)
        ng += 1
    fb.meta[0] = ng
    fb.meta[1] = slot0
    fb.meta[2] = face0
    n_rows = cnt_r.shape[0]
    for r in range(n_rows):
        cnt_r[r] = U0
    for fid in range(face_at.shape[0]):
        face_at[fid] = NONE
    e = 0
    for f in range(nfaces):
        s0 = fptr[f]
        m = fptr[f + U1] - s0
        g = g_of_size[m]
        ln = lane[m]
        lane[m] = ln + U1
        nf = g_nface[g]
        bf = g_face0[g] + ln
        base = g_slot0[g] + ln
        for k in range(m):
            row = fidx[s0 + k]
            slot_row[base + k * nf] = row
            cnt_r[row] += U1
        o = fown[f, U0]
        if f < nc:  # apical: normal out of the lumen, into the cell
            face_kind[bf] = 0
            face_plus[bf] = nc
            face_minus[bf] = o
            fid = np.int64(f)
            fb.g_apend[g] = ln + U1
        elif f < nc + nc:  # basal: normal out of the cell
            face_kind[bf] = 1
            face_plus[bf] = o
            face_minus[bf] = nc
            fid = np.int64(f)
        else:  # lateral quad, outward of fown[f, 0]; the lateral faces in junction order, rosettes left out
            face_kind[bf] = 2
            face_plus[bf] = o
            face_minus[bf] = fown[f, U1]
            while collapse_basal and in_rosette[e] != 0:
                e += 1
            fid = np.int64(2 * n_cells + e)
            e += 1
        lane_face[bf] = fid
        face_at[fid] = bf
    for g in range(ng):  # the dead lanes: copies of lane 0's rows, no owner, no tension
        m = g_size[g]
        nf = g_nface[g]
        for ln in range(nf - fb.g_ndead[g], nf):
            bf = g_face0[g] + ln
            for k in range(m):
                slot_row[g_slot0[g] + k * nf + ln] = slot_row[g_slot0[g] + k * nf]
            face_kind[bf] = KIND_DEAD
            face_plus[bf] = nc
            face_minus[bf] = nc
            lane_face[bf] = -1
            fb.fgam[bf] = 0.0
    # rows -> slots, a counting sort for the gradient reduction: the room of each row from
    # its count, then every live slot in increasing order (the dead lanes are in no row)
    run = U0
    for r in range(n_rows):
        ptr[r] = run
        run += max(cnt_r[r], np.uint64(ROW_BASE)) + np.uint64(ROW_SLACK)
        cnt_r[r] = U0
    ptr[n_rows] = run
    for g in range(ng):
        nf = g_nface[g]
        for k in range(g_size[g]):
            base = g_slot0[g] + k * nf
            for ln in range(nf - fb.g_ndead[g]):
                s = base + ln
                r = slot_row[s]
                row_slots[ptr[r] + cnt_r[r]] = s
                cnt_r[r] += U1


@njit(cache=True)
def set_line_tensions(fb, n_cells, gamma, in_rosette):
    """Hand the line tension gamma_i of every junction to its lateral face in the batches
    (``fb.fgam``, through ``fb.face_at``) and switch the line-tension term of the energy
    kernel on (``fb.meta[META_LINE]``; MODEL.md "OU line-tension scheme"); a collapsed
    junction has no edge and no term, a dead lane none either.  Call after every change
    of the batches and every change of ``gamma``.  O(E)."""
    for b in range(np.uint64(fb.meta[2])):
        fb.fgam[b] = 0.0
    for e in range(gamma.shape[0]):
        if in_rosette[e] != 0:
            continue
        b = fb.face_at[2 * n_cells + e]
        if b != NONE:
            fb.fgam[b] = gamma[e]
    fb.meta[META_LINE] = 1
