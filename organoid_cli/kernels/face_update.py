"""Local updates of the face batches after a topology change (Numba only; the layout is
kernels.faces.FaceBatches, the callers kernels.dynamics and kernels.rosettes).

A T1 start, a rosette's resolution or revert, and a force trial change the faces of four
cells and of the junctions at two vertices j, k, nothing else.  :func:`refresh_faces`
updates those faces in place, on the dead lanes of the batches: a face whose ring or
owners changed leaves its rows; if its ring size changed (or it disappeared: the
lateral face of a junction that collapses into a rosette) its lane turns dead, and it
takes a dead lane of the group of its new size.  Only when a group has no dead lane
left (or lacks, or a row has no room) are the batches rebuilt from scratch, with fresh
slack (``faces.build_face_batches``), and counted (``FaceBatches.meta[META_REBUILDS]``).
The faces, owners and ring orders are then those of a full rebuild, in another order
of lanes and of the slots within each row: the energy and gradient agree with a rebuild
to rounding (tests/kernels/test_face_update.py).  Everything is deterministic, so a run
is the same bit for bit however it is chunked and in every process.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .faces import KIND_DEAD, MAX_SLACK, META_REBUILDS, NONE, SLACK_STEP, NO_ROW, U0, U1, build_face_batches, build_faces


@njit(cache=True, inline="always")
def _polygon(rings, n_sides, c, alias, aliased, off, out):
    """Ring of cell c into ``out`` as :func:`faces.build_faces` writes it (rows + ``off``,
    through ``alias`` when ``aliased``, consecutive repeats dropped); returns its size."""
    q = 0
    last = NO_ROW
    for i in range(n_sides[c]):
        r = rings[c, i]
        v = np.uint64(alias[r] if aliased else r) + off
        if v != last:
            out[q] = v
            q += 1
            last = v
    if q > 1 and last == out[0]:
        q -= 1
    return q


@njit(cache=True, inline="always")
def face_ring(fid, n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, out):
    """Ring of the face with stable id ``fid`` (faces.FaceBatches) into ``out``, as
    :func:`faces.build_faces` writes it; returns its size (0: the face is absent, the
    lateral face of a junction collapsed in a rosette)."""
    nc = n_sides.shape[0]
    nv = np.uint64(n_verts)
    if fid < nc:
        return _polygon(rings, n_sides, fid, alias, True, U0, out)
    if fid < 2 * nc:
        return _polygon(rings, n_sides, fid - nc, alias, collapse_basal, nv, out)
    e = fid - 2 * nc
    if in_rosette[e] != 0 and collapse_basal:
        return 0
    j = np.uint64(alias[junctions[e, 0]])
    k = np.uint64(alias[junctions[e, 1]])
    out[0] = j
    q = 1
    if k != j:
        out[q] = k
        q += 1
    if collapse_basal:
        out[q] = k + nv
        out[q + 1] = j + nv
    else:  # the basal layer is not aliased: a collapsed junction's face is the triangle (a_j, b_k, b_j)
        out[q] = np.uint64(junctions[e, 1]) + nv
        out[q + 1] = np.uint64(junctions[e, 0]) + nv
    return q + 2


@njit(cache=True, inline="always")
def _owners(fid, nc, junctions):
    """(kind, plus, minus) of the face with stable id ``fid``: an apical face has its normal
    out of the lumen (into the cell), a basal one out of the cell, a lateral one outward
    of its junction's left cell (as faces.build_face_batches)."""
    if fid < nc:
        return 0, np.uint64(nc), np.uint64(fid)
    if fid < 2 * nc:
        return 1, np.uint64(fid - nc), np.uint64(nc)
    e = fid - 2 * nc
    return 2, np.uint64(junctions[e, 2]), np.uint64(junctions[e, 3])


@njit(cache=True, inline="always")
def _group_of_lane(g_face0, g_nface, bf):
    g = U0
    while bf >= g_face0[g] + g_nface[g]:
        g += U1
    return g


@njit(cache=True, inline="always")
def _row_remove(row_ptr, row_cnt, row_slots, r, s):
    """Take slot s out of row r (the order of the others kept); False if it is not there."""
    p0 = row_ptr[r]
    cnt = row_cnt[r]
    x = U0
    while x < cnt and row_slots[p0 + x] != s:
        x += U1
    if x == cnt:
        return False
    while x + U1 < cnt:
        row_slots[p0 + x] = row_slots[p0 + x + U1]
        x += U1
    row_cnt[r] = cnt - U1
    return True


@njit(cache=True)
def update_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, cells, j, k, fb):
    """Local update of the batches after a topology change around vertices j and k that
    touched the four ``cells`` (a T1 start, a rosette's resolution or revert, a force
    trial): the apical and basal polygons of those cells and the lateral faces of every
    junction at j or k (an O(E) scan).  Two phases, so that no row is ever fuller than
    before and after: every changed face leaves its rows, and its lane turns dead if its
    ring size changed; then each takes its lane again or a dead lane of its new group,
    and joins the rows of its ring (at their ends).  Returns False when a group has no
    dead lane or a row no room (the batches are then inconsistent: rebuild them)."""
    nc = n_sides.shape[0]
    nc_u = np.uint64(nc)
    g_size = fb.g_size
    g_face0 = fb.g_face0
    g_nface = fb.g_nface
    g_slot0 = fb.g_slot0
    g_of_size = fb.g_of_size
    g_ndead = fb.g_ndead
    g_dead = fb.g_dead
    g_apend = fb.g_apend
    slot_row = fb.slot_row
    row_ptr = fb.row_ptr
    row_cnt = fb.row_cnt
    row_slots = fb.row_slots
    face_kind = fb.face_kind
    face_plus = fb.face_plus
    face_minus = fb.face_minus
    face_at = fb.face_at
    lane_face = fb.lane_face
    fgam = fb.fgam
    tmp = fb.ring_tmp
    todo = fb.todo
    todo_m = fb.todo_m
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
    for i in range(n):  # phase 1: the changed faces out of their rows (and lanes)
        fid = todo[i]
        m = np.uint64(face_ring(fid, n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, tmp))
        bf = face_at[fid]
        if bf != NONE:
            g = _group_of_lane(g_face0, g_nface, bf)
            nf = g_nface[g]
            s0 = g_slot0[g]
            lane = bf - g_face0[g]
            mg = g_size[g]
            kind, plus, minus = _owners(fid, nc, junctions)
            if m == mg and plus == face_plus[bf] and minus == face_minus[bf]:
                same = True
                for kk in range(m):
                    if slot_row[s0 + kk * nf + lane] != tmp[kk]:
                        same = False
                        break
                if same:
                    continue
            for kk in range(mg):
                s = s0 + kk * nf + lane
                if not _row_remove(row_ptr, row_cnt, row_slots, slot_row[s], s):
                    return False
            if m != mg:  # it leaves the group (or the batches): its lane turns dead, rows kept
                face_kind[bf] = KIND_DEAD
                face_plus[bf] = nc_u
                face_minus[bf] = nc_u
                fgam[bf] = 0.0
                lane_face[bf] = -1
                face_at[fid] = NONE
                g_dead[g_face0[g] + g_ndead[g]] = lane
                g_ndead[g] += U1
        if m > U0:
            todo[put] = fid
            todo_m[put] = m
            put += 1
    for i in range(put):  # phase 2: the changed faces into their lanes and rows
        fid = todo[i]
        m = todo_m[i]
        face_ring(fid, n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, tmp)
        bf = face_at[fid]
        if bf != NONE:  # the same ring size: its own lane again
            g = _group_of_lane(g_face0, g_nface, bf)
            lane = bf - g_face0[g]
        else:
            g = g_of_size[m]
            if g == NONE or g_ndead[g] == U0:  # more slack for this size at the rebuild
                fb.size_slack[m] = min(fb.size_slack[m] + np.uint64(SLACK_STEP), np.uint64(MAX_SLACK))
                return False
            nd = g_ndead[g] - U1
            g_ndead[g] = nd
            lane = g_dead[g_face0[g] + nd]
            bf = g_face0[g] + lane
            fgam[bf] = 0.0  # set_line_tensions hands it its junction's tension
        nf = g_nface[g]
        base = g_slot0[g] + lane
        for kk in range(m):
            s = base + kk * nf
            r = tmp[kk]
            slot_row[s] = r
            cnt = row_cnt[r]
            if row_ptr[r] + cnt == row_ptr[r + U1]:
                return False
            row_slots[row_ptr[r] + cnt] = s
            row_cnt[r] = cnt + U1
        kind, plus, minus = _owners(fid, nc, junctions)
        face_kind[bf] = kind
        face_plus[bf] = plus
        face_minus[bf] = minus
        lane_face[bf] = fid
        face_at[fid] = bf
        if kind == 0 and lane + U1 > g_apend[g]:
            g_apend[g] = lane + U1
    return True


@njit(cache=True)
def refresh_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, cells, j, k,
                  fptr, fidx, fown, fb):
    """:func:`update_faces`, or, when the slack ran out, a full rebuild (the face list
    ``fptr``, ``fidx``, ``fown`` by faces.build_faces, then faces.build_face_batches),
    counted in ``fb.meta[META_REBUILDS]``.  Call after every topology change around the
    vertices j, k of the four ``cells``.  The plain face list is not kept up to date by
    the local update: rebuild it (faces.build_faces) before it is read."""
    if not update_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, cells, j, k, fb):
        n_faces = build_faces(n_verts, rings, n_sides, junctions, junctions.shape[0], alias, in_rosette,
                              fptr, fidx, fown, collapse_basal)
        build_face_batches(n_sides.shape[0], n_faces, fptr, fidx, fown, in_rosette, collapse_basal, fb)
        fb.meta[META_REBUILDS] += 1
