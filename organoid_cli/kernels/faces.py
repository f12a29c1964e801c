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
(lateral quads, pentagons, hexagons, ...), with spare lanes in every group so that a
topology change updates the few faces it touches in place (:func:`refresh_faces`) and
rebuilds everything only when a group or a row runs out of room; each group's ring vertices are gathered once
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


@njit(cache=True, inline="always")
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
    F = 2 Nc + E - (number of rosettes).  The face list of the analyses (overlap, midplane); the energy kernel reads the batches.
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

    Faces with the same number of vertices m form a *group*; group g has room for
    ``g_nface[g]`` faces (its *lanes*), numbered from ``g_face0[g]`` in *batch order*, of
    which the first ``g_nlive[g]`` hold faces and the rest are spare (the slack that lets
    a face change ring size without regrouping the others; a spare lane has face kind
    KIND_EMPTY, no owner, zero area and no slot in any row).  The ring vertices of the
    group live in ``g_nface[g] * m`` consecutive *slots* from ``g_slot0[g]``: vertex k of
    the face in lane l is slot ``g_slot0 + k g_nface + l``.  The inner loops of the kernel
    run over the live lanes of a group, so every access is unit-stride and every array is
    written at one offset per iteration: LLVM vectorises them (positions gathered once,
    computed on contiguous arrays, the gradient scattered once).  Sized by
    :func:`new_face_batches`, filled by :func:`build_face_batches`, kept up to date after
    a topology change by :func:`refresh_faces`.

    Faces have stable ids: apical polygon of cell c is c, its basal polygon Nc + c, the
    lateral face of junction e is 2 Nc + e (absent while e is collapsed in a rosette).
    """

    meta: np.ndarray        # (6,) int64: number of groups, of slots, of lanes; META_LINE: line tensions on (1) or off;
                            # META_CENTRE: the face centre, CENTRE_VERTEX_MEAN or CENTRE_PERIMETER;
                            # META_REBUILDS: full rebuilds since the time loop last collected them
    g_size: np.ndarray      # (MAX_RING + 1,) uint64: ring size m of group g
    g_face0: np.ndarray     # first lane (batch order) of group g
    g_nface: np.ndarray     # lanes of group g (live and spare): the slot stride
    g_slot0: np.ndarray     # first slot of group g
    g_of_size: np.ndarray   # group of ring size m (NONE: no group)
    g_fill: np.ndarray      # build scratch
    slot_row: np.ndarray    # (slots,) uint64: row of ``pos`` of each slot (0 for a spare lane's slots)
    row_ptr: np.ndarray     # (2V + 1,) uint64: room for the slots of row r is row_slots[row_ptr[r]:row_ptr[r+1]]
    row_slots: np.ndarray   # (row room,) uint64: the first row_cnt[r] entries from row_ptr[r] are row r's slots
    face_kind: np.ndarray   # (lanes,) int64: 0 apical, 1 basal, 2 lateral, KIND_EMPTY spare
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
    area2: np.ndarray       # (lanes,) twice the face area, sum_k |m_k| (0 on a spare lane)
    pcoef: np.ndarray       # (lanes,) P/6: dw/dV_f / 6
    hgam: np.ndarray        # (lanes,) gamma/2: half the face tension
    fgam: np.ndarray        # (lanes,) line tension gamma_i of a lateral face's junction (OU scheme; else 0)
    eline: np.ndarray       # (lanes,) gamma_i (l_a + l_b) of a lateral face (when meta[META_LINE] = 1)
    perim: np.ndarray       # (lanes,) perimeter L of the face (with the perimeter-weighted centre; else unused)
    pres: np.ndarray        # (Nc + 1,) 2 K_cell (V_c - V0_c); entry Nc (no cell) is 0
    lumen_grad: np.ndarray  # (2V, 3) gradient of the lumen volume, dV_lumen/dr (apical rows; basal rows 0)
    g_nlive: np.ndarray     # (MAX_RING + 1,) uint64: live lanes of group g (the first ones)
    row_cnt: np.ndarray     # (2V,) uint64: slots of row r
    lane_face: np.ndarray   # (lanes,) int64: stable id of the face in each lane (-1: spare)
    ring_tmp: np.ndarray    # (MAX_RING + 2,) uint64: scratch ring of the local update
    todo: np.ndarray        # (64,) int64: scratch list of the faces a local update touches
    list_ptr: np.ndarray    # (2Nc + E + 1,) uint64: scratch face list of the full rebuild (build_faces)
    list_idx: np.ndarray    # (8E,) uint64
    list_own: np.ndarray    # (2Nc + E, 2) uint64
    g_apfirst: np.ndarray   # (MAX_RING + 1,) uint64: 1 while group g has its apical faces in its first lanes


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
#: face kind of a spare lane
KIND_EMPTY = 3
#: no lane / no group
NONE = np.uint64(0xFFFFFFFFFFFFFFFF)
#: spare lanes of a group at a full rebuild: SLACK_MIN + (live lanes) // SLACK_DIV; a group is
#: also made, with SLACK_MIN spare lanes, for an absent ring size next to one present
SLACK_MIN = 8
SLACK_DIV = 8
#: room of a row at a full rebuild: max(its slots + ROW_SLACK, ROW_MIN) (a 3-fold vertex has
#: 6 slots, the 4-fold vertex of a rosette 8, or 9 on the apical row with t1.collapse: apical)
ROW_SLACK = 2
ROW_MIN = 10


def new_face_batches(n_faces: int, n_slots: int, n_cells: int, n_rows: int) -> FaceBatches:
    """Zeroed :class:`FaceBatches` for ``n_faces`` = 2 Nc + E stable face ids with at most
    ``n_slots`` ring vertices in all (8 E) on ``n_rows`` = 2V vertex rows, with room for
    the slack of :func:`build_face_batches`."""
    lanes = n_faces + n_faces // SLACK_DIV + SLACK_MIN * (MAX_RING + 1)
    slots = n_slots + n_slots // SLACK_DIV + SLACK_MIN * (MAX_RING + 1) * (MAX_RING + 2) // 2
    room = n_slots + (ROW_SLACK + ROW_MIN) * n_rows
    groups = [np.zeros(MAX_RING + 1, dtype=np.uint64) for _ in range(6)]
    slots_u = [np.zeros(slots, dtype=np.uint64), np.zeros(n_rows + 1, dtype=np.uint64),
               np.zeros(room, dtype=np.uint64)]
    faces_i = [np.zeros(lanes, dtype=np.int64)] + [np.zeros(lanes, dtype=np.uint64) for _ in range(2)]
    slots_f = [np.zeros(slots) for _ in range(6)]
    faces_f = [np.zeros(lanes) for _ in range(12)]
    return FaceBatches(np.zeros(6, dtype=np.int64), *groups, *slots_u, *faces_i,
                       np.full(n_faces, NONE, dtype=np.uint64), *slots_f, *faces_f,
                       np.zeros(n_cells + 1), np.zeros((n_rows, 3)), np.zeros(MAX_RING + 1, dtype=np.uint64),
                       np.zeros(n_rows, dtype=np.uint64), np.full(lanes, -1, dtype=np.int64),
                       np.zeros(MAX_RING + 2, dtype=np.uint64), np.zeros(64, dtype=np.int64),
                       np.zeros(n_faces + 1, dtype=np.uint64), np.zeros(n_slots, dtype=np.uint64),
                       np.zeros((n_faces, 2), dtype=np.uint64), np.zeros(MAX_RING + 1, dtype=np.uint64))


@njit(cache=True, inline="always")
def face_ring(fid, n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, out):
    """Ring of the face with stable id ``fid`` (:class:`FaceBatches`) into ``out``, as
    :func:`build_faces` writes it; returns its size (0: the face is absent, a junction
    collapsed in a rosette)."""
    nc = n_sides.shape[0]
    if fid < nc:
        return _emit_ring(rings, n_sides, fid, alias, 0, out, 0)
    if fid < 2 * nc:
        return _emit_ring(rings, n_sides, fid - nc, alias, n_verts, out, 0, collapse_basal)
    e = fid - 2 * nc
    if in_rosette[e] != 0 and collapse_basal:
        return 0
    j = alias[junctions[e, 0]]
    k = alias[junctions[e, 1]]
    out[0] = j
    q = 1
    if k != j:
        out[q] = k
        q += 1
    if collapse_basal:
        out[q] = k + n_verts
        out[q + 1] = j + n_verts
    else:
        out[q] = junctions[e, 1] + n_verts
        out[q + 1] = junctions[e, 0] + n_verts
    return q + 2


@njit(cache=True, inline="always")
def _owners(fid, nc, junctions):
    """(kind, plus, minus) of the face with stable id ``fid``: apical faces have their normal
    out of the lumen (into the cell), basal ones out of the cell, a lateral quad outward of
    its junction's left cell."""
    if fid < nc:
        return 0, np.uint64(nc), np.uint64(fid)
    if fid < 2 * nc:
        return 1, np.uint64(fid - nc), np.uint64(nc)
    e = fid - 2 * nc
    return 2, np.uint64(junctions[e, 2]), np.uint64(junctions[e, 3])


@njit(cache=True)
def build_face_batches(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, fb):
    """Fill ``fb`` from the rings and junctions (through the face list of :func:`build_faces`,
    into ``fb.list_ptr``, ``list_idx``, ``list_own``), with slack; returns the number of faces.

    Groups in increasing ring size, each with SLACK_MIN + live // SLACK_DIV spare lanes
    (and a group of SLACK_MIN spare lanes for an absent size next to a present one);
    within a group the faces in face-list order (apical, basal, lateral); each row lists
    its slots in increasing order, with room for ROW_SLACK more (at least ROW_MIN).  No
    allocation.
    """
    nc = n_sides.shape[0]
    n_e = junctions.shape[0]
    lptr = fb.list_ptr
    lidx = fb.list_idx
    lown = fb.list_own
    n_faces = build_faces(n_verts, rings, n_sides, junctions, n_e, alias, in_rosette, lptr, lidx, lown,
                          collapse_basal)
    count = fb.g_fill
    g_of_size = fb.g_of_size
    g_size = fb.g_size
    g_face0 = fb.g_face0
    g_nface = fb.g_nface
    g_nlive = fb.g_nlive
    g_slot0 = fb.g_slot0
    slot_row = fb.slot_row
    face_kind = fb.face_kind
    face_plus = fb.face_plus
    face_minus = fb.face_minus
    face_at = fb.face_at
    lane_face = fb.lane_face
    area2 = fb.area2
    eline = fb.eline
    fgam = fb.fgam
    for m in range(MAX_RING + 1):
        count[m] = U0
        g_of_size[m] = NONE
    for f in range(n_faces):
        count[lptr[f + 1] - lptr[f]] += U1
    ng = 0
    face0 = U0
    slot0 = U0
    for m in range(1, MAX_RING + 1):
        live = count[m]
        near = (m >= 3 and (count[m - 1] > U0 or (m < MAX_RING and count[m + 1] > U0)))
        if live == U0 and not near:
            continue
        cap = live + np.uint64(SLACK_MIN) + live // np.uint64(SLACK_DIV)
        g_size[ng] = m
        g_face0[ng] = face0
        g_nface[ng] = cap
        g_nlive[ng] = U0
        fb.g_apfirst[ng] = U1  # faces in face-list order: the apical ones first
        g_slot0[ng] = slot0
        g_of_size[m] = ng
        face0 += cap
        slot0 += cap * np.uint64(m)
        ng += 1
    fb.meta[0] = ng
    fb.meta[1] = slot0
    fb.meta[2] = face0
    nc_u = np.uint64(nc)
    for s in range(slot0):
        slot_row[s] = U0
    for b in range(face0):
        face_kind[b] = KIND_EMPTY
        face_plus[b] = nc_u
        face_minus[b] = nc_u
        area2[b] = 0.0
        eline[b] = 0.0
        fgam[b] = 0.0
        lane_face[b] = -1
    for fid in range(face_at.shape[0]):
        face_at[fid] = NONE
    e = 0
    for f in range(n_faces):
        if f < 2 * nc:
            fid = f
        else:  # the lateral faces in junction order, the collapsed junctions left out (build_faces)
            while collapse_basal and in_rosette[e] != 0:
                e += 1
            fid = 2 * nc + e
            e += 1
        q0 = lptr[f]
        m = lptr[f + 1] - q0
        g = g_of_size[m]
        lane = g_nlive[g]
        g_nlive[g] = lane + U1
        nf = g_nface[g]
        base = g_slot0[g] + lane
        for k in range(m):
            slot_row[base + k * nf] = lidx[q0 + k]
        b = g_face0[g] + lane
        o = lown[f, 0]
        if f < nc:
            face_kind[b] = 0
            face_plus[b] = nc_u
            face_minus[b] = o
        elif f < 2 * nc:
            face_kind[b] = 1
            face_plus[b] = o
            face_minus[b] = nc_u
        else:
            face_kind[b] = 2
            face_plus[b] = o
            face_minus[b] = lown[f, 1]
        lane_face[b] = fid
        face_at[fid] = b
    # rows -> slots, each row's room from its slot count
    cnt = fb.row_cnt
    ptr = fb.row_ptr
    row_slots = fb.row_slots
    n_rows = cnt.shape[0]
    for r in range(n_rows):
        cnt[r] = U0
    for g in range(ng):
        nf = g_nface[g]
        for k in range(g_size[g]):
            base = g_slot0[g] + k * nf
            for i in range(g_nlive[g]):
                cnt[slot_row[base + i]] += U1
    ptr[0] = U0
    for r in range(n_rows):
        ptr[r + 1] = ptr[r] + max(cnt[r] + np.uint64(ROW_SLACK), np.uint64(ROW_MIN))
        cnt[r] = U0
    for g in range(ng):
        nf = g_nface[g]
        for k in range(g_size[g]):
            base = g_slot0[g] + k * nf
            for i in range(g_nlive[g]):
                s = base + i
                r = slot_row[s]
                row_slots[ptr[r] + cnt[r]] = s
                cnt[r] += U1
    return n_faces


@njit(cache=True)
def live_faces(fb):
    """Number of faces in the batches (live lanes)."""
    n = U0
    for g in range(fb.meta[0]):
        n += fb.g_nlive[g]
    return n


@njit(cache=True)
def update_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, cells, j, k, fb):
    """Local update of the batches after a topology change around vertices j and k that
    touched the four ``cells`` (a T1 start, a rosette's resolution or revert, a force
    trial): the apical and basal polygons of those cells and the lateral faces of every
    junction at j or k (an O(E) scan, no square roots).  A face whose ring or owners
    changed leaves its lane (its slots leave their rows, the group's last live face moves
    into the lane, the last lane becomes spare) and then, once every changed face is out,
    takes the next spare lane of the group of its new ring size, so that a group or a row
    is never fuller than before and after.  Returns False when a group has no spare lane
    or a row no room (the batches are then inconsistent: rebuild them).  One function,
    every array taken out of ``fb`` once (each call of a function taking the record
    costs a reference count per array)."""
    nc = n_sides.shape[0]
    nc_u = np.uint64(nc)
    g_size = fb.g_size
    g_face0 = fb.g_face0
    g_nface = fb.g_nface
    g_nlive = fb.g_nlive
    g_slot0 = fb.g_slot0
    g_of_size = fb.g_of_size
    slot_row = fb.slot_row
    row_ptr = fb.row_ptr
    row_cnt = fb.row_cnt
    row_slots = fb.row_slots
    face_kind = fb.face_kind
    face_plus = fb.face_plus
    face_minus = fb.face_minus
    face_at = fb.face_at
    lane_face = fb.lane_face
    area2 = fb.area2
    eline = fb.eline
    fgam = fb.fgam
    g_apfirst = fb.g_apfirst
    tmp = fb.ring_tmp
    todo = fb.todo
    n = 0
    for q in range(cells.shape[0]):
        c = np.int64(cells[q])
        todo[n] = c
        todo[n + 1] = nc + c
        n += 2
    for e in range(junctions.shape[0]):
        a = junctions[e, 0]
        b = junctions[e, 1]
        if a == j or a == k or b == j or b == k:
            if n == todo.shape[0]:
                return False
            todo[n] = 2 * nc + e
            n += 1
    put = 0
    for i in range(n):  # phase 1: changed faces out
        fid = todo[i]
        m = face_ring(fid, n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, tmp)
        bf = face_at[fid]
        if bf != NONE:
            g = 0
            while bf >= g_face0[g] + g_nface[g]:
                g += 1
            kind, plus, minus = _owners(fid, nc, junctions)
            nf = g_nface[g]
            s0 = g_slot0[g]
            f0 = g_face0[g]
            lane = bf - f0
            if m == g_size[g] and plus == face_plus[bf] and minus == face_minus[bf]:
                same = True
                for kk in range(m):
                    if slot_row[s0 + np.uint64(kk) * nf + lane] != tmp[kk]:
                        same = False
                        break
                if same:
                    continue
            mg = g_size[g]
            last = g_nlive[g] - U1
            for kk in range(mg):  # its slots leave their rows (order kept)
                s = s0 + kk * nf + lane
                r = slot_row[s]
                p0 = row_ptr[r]
                cnt = row_cnt[r]
                x = U0
                while row_slots[p0 + x] != s:
                    x += U1
                while x + U1 < cnt:
                    row_slots[p0 + x] = row_slots[p0 + x + U1]
                    x += U1
                row_cnt[r] = cnt - U1
            bl = f0 + last
            if lane != last and (face_kind[bl] == 0) != (face_kind[bf] == 0):
                g_apfirst[g] = U0  # an apical face moves behind a basal or lateral one, or the reverse
            if lane != last:  # the group's last live face moves into the lane
                for kk in range(mg):
                    s_new = s0 + kk * nf + lane
                    s_old = s0 + kk * nf + last
                    r = slot_row[s_old]
                    slot_row[s_new] = r
                    p0 = row_ptr[r]
                    x = U0
                    while row_slots[p0 + x] != s_old:
                        x += U1
                    row_slots[p0 + x] = s_new
                face_kind[bf] = face_kind[bl]
                face_plus[bf] = face_plus[bl]
                face_minus[bf] = face_minus[bl]
                fgam[bf] = fgam[bl]
                moved = lane_face[bl]
                lane_face[bf] = moved
                face_at[moved] = bf
            for kk in range(mg):
                slot_row[s0 + kk * nf + last] = U0
            face_kind[bl] = KIND_EMPTY
            face_plus[bl] = nc_u
            face_minus[bl] = nc_u
            area2[bl] = 0.0
            eline[bl] = 0.0
            fgam[bl] = 0.0
            lane_face[bl] = -1
            g_nlive[g] = last
            face_at[fid] = NONE
        if m > 0:
            todo[put] = fid
            put += 1
    for i in range(put):  # phase 2: changed faces in
        fid = todo[i]
        if face_at[fid] != NONE:  # listed twice, already in
            continue
        m = face_ring(fid, n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, tmp)
        g = g_of_size[m]
        if g == NONE or g_nlive[g] == g_nface[g]:
            return False
        lane = g_nlive[g]
        nf = g_nface[g]
        base = g_slot0[g] + lane
        for kk in range(m):
            r = tmp[kk]
            if row_cnt[r] == row_ptr[r + U1] - row_ptr[r]:
                return False
        for kk in range(m):
            s = base + np.uint64(kk) * nf
            r = tmp[kk]
            slot_row[s] = r
            row_slots[row_ptr[r] + row_cnt[r]] = s
            row_cnt[r] += U1
        g_nlive[g] = lane + U1
        bf = g_face0[g] + lane
        kind, plus, minus = _owners(fid, nc, junctions)
        if kind == 0 and lane > U0 and face_kind[bf - U1] != 0:
            g_apfirst[g] = U0
        face_kind[bf] = kind
        face_plus[bf] = plus
        face_minus[bf] = minus
        fgam[bf] = 0.0
        lane_face[bf] = fid
        face_at[fid] = bf
    return True


@njit(cache=True)
def refresh_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, cells, j, k, fb):
    """:func:`update_faces`, or, when the slack ran out, a full :func:`build_face_batches`
    (counted in ``fb.meta[META_REBUILDS]``).  Call after every topology change."""
    if not update_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, cells, j, k, fb):
        build_face_batches(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, fb)
        fb.meta[META_REBUILDS] += 1


@njit(cache=True)
def set_line_tensions(fb, n_cells, gamma, in_rosette):
    """Hand the line tension gamma_i of every junction to its lateral face in the batches
    (``fb.fgam``, by ``fb.face_at``) and switch the line-tension term of the energy kernel
    on (``fb.meta[META_LINE]``; MODEL.md "OU line-tension scheme"); a collapsed junction
    has no edge and no term.  Call after every change of the batches and of ``gamma``.  O(E)."""
    for b in range(np.uint64(fb.meta[2])):
        fb.fgam[b] = 0.0
    for e in range(gamma.shape[0]):
        if in_rosette[e] != 0:
            continue
        b = fb.face_at[2 * n_cells + e]
        if b != NONE:
            fb.fgam[b] = gamma[e]
    fb.meta[META_LINE] = 1
