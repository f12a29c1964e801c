"""Compiled self-intersection test of an organoid surface (Numba only).

The surface is the *triangle soup* of the simulator's own triangulation (MODEL.md
"Mesh", ``kernels.mechanics``): every face of the face list -- faces 0..Nc-1 apical,
Nc..2Nc-1 basal, 2Nc.. lateral quads -- is a fan of triangles (m_f, p_i, p_{i+1})
around its vertex mean m_f.  Soup points: rows 0..2V-1 are the rows of ``pos``
(apical, then basal), row 2V + f is the centroid m_f of face f, so the fan triangles of
one face share their centroid point, and triangles of faces meeting at a vertex or an
edge share those point ids.  Triangle t = fptr[f] + i is (m_f, p_i, p_{i+1}) of face
f, oriented like the face.

Pairs are found with a uniform grid over the triangles' bounding boxes (counting sort
into grid cells, CSR); each candidate pair is tested once, in the grid cell holding the
low corner of the two boxes' intersection.  Pairs sharing two points (an edge) are never
tested: two distinct planar triangles that share an edge meet only along it unless they
fold flat onto each other.  Pairs sharing one point are tested only when ``adjacent``
is set; the shared point is then a contact like any other (see below).

Triangle-triangle predicate (:func:`tri_tri`), Moller-style (1997) with a tolerance
``eps`` (an absolute length):

* signed distances of each triangle's corners to the other's plane; |d| <= eps counts
  as 0 ("on the plane");
* non-coplanar: the pair crosses only if each triangle has a corner strictly above and
  one strictly below the other's plane (beyond eps), and the two segments in which the
  triangles meet the common line overlap by more than eps.  A triangle that touches the
  other's plane with a corner or an edge and stays on one side does not cross it, and
  two triangles whose segments only meet at an end point (touching at a point: shared
  corner, corner on an edge, crossing edges) do not either;
* coplanar (all corners of one triangle within eps of the other's plane): the triangles
  overlap if their 2D penetration depth -- the smallest overlap of their projections on
  the six in-plane edge normals (separating axis theorem) -- exceeds eps, so triangles
  that share a corner or an edge, or touch along a line, are not flagged, but a face
  folded flat onto another is;
* a triangle thinner than eps (height below eps) is skipped as degenerate.

Indices are nonnegative int64 throughout; outputs are preallocated by the caller
(:func:`find_pairs` allocates its boxes and grid once per call, nothing in its loops).
Cost: the grid cell is one mean box across, so the work is the number of box-overlapping
pairs -- about 30 per triangle on a relaxed Nc = 300 shell, more in thick walls, whose
long lateral triangles have fat axis-aligned boxes (bench/overlap.py).
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def build_soup(pos, n_faces, fptr, fidx, pts, tris, tri_face):
    """Fill the triangle soup of the face list (``kernels.faces.build_faces``).

    ``pts`` (2V + n_faces, 3): rows of ``pos`` then one centroid per face;
    ``tris`` (fptr[n_faces], 3) int64 point ids (centroid, p_i, p_{i+1});
    ``tri_face`` (fptr[n_faces],) int64 face of each triangle.  Returns the triangle count.
    """
    n_pos = pos.shape[0]
    for i in range(n_pos):
        pts[i, 0] = pos[i, 0]
        pts[i, 1] = pos[i, 1]
        pts[i, 2] = pos[i, 2]
    t = 0
    for f in range(n_faces):
        s0 = np.int64(fptr[f])
        n = np.int64(fptr[f + 1]) - s0
        cx = 0.0
        cy = 0.0
        cz = 0.0
        for i in range(n):
            v = np.int64(fidx[s0 + i])
            cx += pos[v, 0]
            cy += pos[v, 1]
            cz += pos[v, 2]
        inv = 1.0 / np.float64(n)
        c = n_pos + f
        pts[c, 0] = cx * inv
        pts[c, 1] = cy * inv
        pts[c, 2] = cz * inv
        for i in range(n):
            tris[t, 0] = c
            tris[t, 1] = np.int64(fidx[s0 + i])
            tris[t, 2] = np.int64(fidx[s0 + i + 1]) if i + 1 < n else np.int64(fidx[s0])
            tri_face[t] = f
            t += 1
    return t


# ---------------------------------------------------------------------------------------
# small vector helpers on 3-tuples (inlined by LLVM; no allocation)
# ---------------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(cache=True, inline="always")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, inline="always")
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True, inline="always")
def _scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


@njit(cache=True, inline="always")
def _norm(a):
    return np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@njit(cache=True, inline="always")
def _snap(d, eps):
    return 0.0 if abs(d) <= eps else d


@njit(cache=True, inline="always")
def _straddles(d0, d1, d2):
    """1 if some distance is > 0 and some < 0 (after snapping)."""
    pos = d0 > 0.0 or d1 > 0.0 or d2 > 0.0
    neg = d0 < 0.0 or d1 < 0.0 or d2 < 0.0
    return pos and neg


@njit(cache=True, inline="always")
def _edge_point_t(pi, pj, di, dj, axis):
    """Parameter along ``axis`` of the point where edge pi-pj crosses the plane (di dj < 0)."""
    s = di / (di - dj)
    return _dot(axis, pi) + s * (_dot(axis, pj) - _dot(axis, pi))


@njit(cache=True)
def _line_interval(p0, p1, p2, d0, d1, d2, axis):
    """(t_min, t_max) along ``axis`` of the segment where the triangle meets the other
    plane; the triangle straddles it (snapped distances of both signs)."""
    lo = np.inf
    hi = -np.inf
    if d0 == 0.0:
        t = _dot(axis, p0)
        lo = min(lo, t)
        hi = max(hi, t)
    if d1 == 0.0:
        t = _dot(axis, p1)
        lo = min(lo, t)
        hi = max(hi, t)
    if d2 == 0.0:
        t = _dot(axis, p2)
        lo = min(lo, t)
        hi = max(hi, t)
    if d0 * d1 < 0.0:
        t = _edge_point_t(p0, p1, d0, d1, axis)
        lo = min(lo, t)
        hi = max(hi, t)
    if d1 * d2 < 0.0:
        t = _edge_point_t(p1, p2, d1, d2, axis)
        lo = min(lo, t)
        hi = max(hi, t)
    if d2 * d0 < 0.0:
        t = _edge_point_t(p2, p0, d2, d0, axis)
        lo = min(lo, t)
        hi = max(hi, t)
    return lo, hi


@njit(cache=True, inline="always")
def _axis_overlap(ax, ay, a0, a1, a2, b0, b1, b2):
    """Overlap of the projections of two 2D triangles on the axis (ax, ay)."""
    pa0 = ax * a0[0] + ay * a0[1]
    pa1 = ax * a1[0] + ay * a1[1]
    pa2 = ax * a2[0] + ay * a2[1]
    pb0 = ax * b0[0] + ay * b0[1]
    pb1 = ax * b1[0] + ay * b1[1]
    pb2 = ax * b2[0] + ay * b2[1]
    return min(max(pa0, pa1, pa2), max(pb0, pb1, pb2)) - max(min(pa0, pa1, pa2), min(pb0, pb1, pb2))


@njit(cache=True, inline="always")
def _edge_depth(depth, e0, e1, a0, a1, a2, b0, b1, b2):
    ex = e1[0] - e0[0]
    ey = e1[1] - e0[1]
    le = np.sqrt(ex * ex + ey * ey)
    if le > 0.0:
        depth = min(depth, _axis_overlap(-ey / le, ex / le, a0, a1, a2, b0, b1, b2))
    return depth


@njit(cache=True)
def _coplanar_overlap(p0, p1, p2, q0, q1, q2, n, eps):
    """True if two (nearly) coplanar triangles overlap with 2D penetration depth > eps.

    Both are projected orthogonally on the plane with unit normal ``n``; the depth is the
    smallest projection overlap over the six in-plane edge normals (SAT).
    """
    # orthonormal in-plane basis (u, w)
    if abs(n[0]) <= abs(n[1]) and abs(n[0]) <= abs(n[2]):
        e = (1.0, 0.0, 0.0)
    elif abs(n[1]) <= abs(n[2]):
        e = (0.0, 1.0, 0.0)
    else:
        e = (0.0, 0.0, 1.0)
    u = _cross(n, e)
    u = _scale(u, 1.0 / _norm(u))
    w = _cross(n, u)
    a0 = (_dot(u, p0), _dot(w, p0))
    a1 = (_dot(u, p1), _dot(w, p1))
    a2 = (_dot(u, p2), _dot(w, p2))
    b0 = (_dot(u, q0), _dot(w, q0))
    b1 = (_dot(u, q1), _dot(w, q1))
    b2 = (_dot(u, q2), _dot(w, q2))
    depth = np.inf
    depth = _edge_depth(depth, a0, a1, a0, a1, a2, b0, b1, b2)
    depth = _edge_depth(depth, a1, a2, a0, a1, a2, b0, b1, b2)
    depth = _edge_depth(depth, a2, a0, a0, a1, a2, b0, b1, b2)
    depth = _edge_depth(depth, b0, b1, a0, a1, a2, b0, b1, b2)
    depth = _edge_depth(depth, b1, b2, a0, a1, a2, b0, b1, b2)
    depth = _edge_depth(depth, b2, b0, a0, a1, a2, b0, b1, b2)
    return depth > eps


@njit(cache=True, inline="always")
def _max_edge(p0, p1, p2):
    return max(_norm(_sub(p1, p0)), _norm(_sub(p2, p1)), _norm(_sub(p0, p2)))


@njit(cache=True, inline="always")
def unit_normal(p0, p1, p2, eps):
    """(unit normal, usable): usable is False for a triangle thinner than eps (its height
    2 area / longest edge = |n| / longest edge is at most eps), treated as degenerate."""
    n = _cross(_sub(p1, p0), _sub(p2, p0))
    ln = _norm(n)
    if ln <= eps * _max_edge(p0, p1, p2) or ln == 0.0:
        return (0.0, 0.0, 0.0), False
    return _scale(n, 1.0 / ln), True


@njit(cache=True, inline="always")
def _plane_distances(normal, origin, x0, x1, x2, eps):
    """Signed distances of three points from the plane (normal, origin), snapped to 0 within eps."""
    return (_snap(_dot(normal, _sub(x0, origin)), eps), _snap(_dot(normal, _sub(x1, origin)), eps),
            _snap(_dot(normal, _sub(x2, origin)), eps))


@njit(cache=True)
def tri_tri_planes(p0, p1, p2, na, q0, q1, q2, nb, eps):
    """:func:`tri_tri` with the unit normals na of P and nb of Q given (both usable)."""
    # Q against the plane of P
    dq0, dq1, dq2 = _plane_distances(na, p0, q0, q1, q2, eps)
    if dq0 == 0.0 and dq1 == 0.0 and dq2 == 0.0:
        return _coplanar_overlap(p0, p1, p2, q0, q1, q2, na, eps)
    if not _straddles(dq0, dq1, dq2):
        return False
    # P against the plane of Q
    dp0, dp1, dp2 = _plane_distances(nb, q0, p0, p1, p2, eps)
    if dp0 == 0.0 and dp1 == 0.0 and dp2 == 0.0:
        return _coplanar_overlap(p0, p1, p2, q0, q1, q2, nb, eps)
    if not _straddles(dp0, dp1, dp2):
        return False
    # both cross the other's plane: compare the two segments on the common line
    line = _cross(na, nb)
    ll = _norm(line)
    if ll == 0.0:
        return False
    line = _scale(line, 1.0 / ll)
    alo, ahi = _line_interval(p0, p1, p2, dp0, dp1, dp2, line)
    blo, bhi = _line_interval(q0, q1, q2, dq0, dq1, dq2, line)
    return min(ahi, bhi) - max(alo, blo) > eps


@njit(cache=True)
def tri_tri(p0, p1, p2, q0, q1, q2, eps):
    """True if triangles P and Q (corners as 3-tuples) cross by more than ``eps``.

    See the module docstring for the exact rule; contacts within eps (touching at a
    point or along a line without crossing) are not intersections, and a triangle
    thinner than eps never intersects.
    """
    na, oka = unit_normal(p0, p1, p2, eps)
    nb, okb = unit_normal(q0, q1, q2, eps)
    if not (oka and okb):
        return False
    return tri_tri_planes(p0, p1, p2, na, q0, q1, q2, nb, eps)


@njit(cache=True, inline="always")
def _pt(pts, i):
    return (pts[i, 0], pts[i, 1], pts[i, 2])


@njit(cache=True)
def tri_tri_ids(pts, tris, ta, tb, eps):
    """:func:`tri_tri` on soup triangles ta and tb."""
    return tri_tri(_pt(pts, tris[ta, 0]), _pt(pts, tris[ta, 1]), _pt(pts, tris[ta, 2]),
                   _pt(pts, tris[tb, 0]), _pt(pts, tris[tb, 1]), _pt(pts, tris[tb, 2]), eps)


@njit(cache=True)
def tri_tri_array(p, q, eps):
    """:func:`tri_tri` on two (3, 3) corner arrays (for tests and one-off use)."""
    return tri_tri((p[0, 0], p[0, 1], p[0, 2]), (p[1, 0], p[1, 1], p[1, 2]), (p[2, 0], p[2, 1], p[2, 2]),
                   (q[0, 0], q[0, 1], q[0, 2]), (q[1, 0], q[1, 1], q[1, 2]), (q[2, 0], q[2, 1], q[2, 2]), eps)


@njit(cache=True, inline="always")
def _shared_points(tris, ta, tb):
    s = 0
    for i in range(3):
        v = tris[ta, i]
        if v == tris[tb, 0] or v == tris[tb, 1] or v == tris[tb, 2]:
            s += 1
    return s


@njit(cache=True, inline="always")
def _cell_coord(x, lo, h, n):
    k = np.int64((x - lo) / h)
    if k < 0:
        k = 0
    if k > n - 1:
        k = n - 1
    return k


@njit(cache=True, inline="always")
def _box_cells(box, t, glo0, glo1, glo2, h, nx, ny, nz):
    """Grid index ranges (inclusive) covered by the bounding box of triangle t."""
    return (_cell_coord(box[t, 0], glo0, h, nx), _cell_coord(box[t, 3], glo0, h, nx),
            _cell_coord(box[t, 1], glo1, h, ny), _cell_coord(box[t, 4], glo1, h, ny),
            _cell_coord(box[t, 2], glo2, h, nz), _cell_coord(box[t, 5], glo2, h, nz))


@njit(cache=True)
def find_pairs(pts, tris, n_tris, eps, adjacent, out_pairs):
    """All pairs of soup triangles that cross by more than ``eps``.

    Writes up to ``out_pairs.shape[0]`` pairs (ta < tb) into ``out_pairs`` (cap, 2) int64
    and returns the total number found (call again with a larger array if it exceeds
    the capacity).  ``adjacent``: also test pairs sharing one point.
    """
    if n_tris < 2:
        return 0
    # bounding boxes, grown by eps so that boxes of triangles within eps overlap
    box = np.empty((n_tris, 6))
    glo0 = np.inf
    glo1 = np.inf
    glo2 = np.inf
    ghi0 = -np.inf
    ghi1 = -np.inf
    ghi2 = -np.inf
    size = 0.0
    for t in range(n_tris):
        for k in range(3):
            a = pts[tris[t, 0], k]
            b = pts[tris[t, 1], k]
            c = pts[tris[t, 2], k]
            box[t, k] = min(a, b, c) - eps
            box[t, 3 + k] = max(a, b, c) + eps
        glo0 = min(glo0, box[t, 0])
        glo1 = min(glo1, box[t, 1])
        glo2 = min(glo2, box[t, 2])
        ghi0 = max(ghi0, box[t, 3])
        ghi1 = max(ghi1, box[t, 4])
        ghi2 = max(ghi2, box[t, 5])
        size += max(box[t, 3] - box[t, 0], box[t, 4] - box[t, 1], box[t, 5] - box[t, 2])
    # unit normals once per triangle; degenerate (thinner than eps) ones take no part
    nrm = np.zeros((n_tris, 3))
    usable = np.zeros(n_tris, dtype=np.uint8)
    for t in range(n_tris):
        n, ok = unit_normal(_pt(pts, tris[t, 0]), _pt(pts, tris[t, 1]), _pt(pts, tris[t, 2]), eps)
        if ok:
            nrm[t, 0] = n[0]
            nrm[t, 1] = n[1]
            nrm[t, 2] = n[2]
            usable[t] = 1
    # grid of cells about one mean triangle across, at most ~4 grid cells per triangle
    h = size / n_tris
    ext0 = ghi0 - glo0
    ext1 = ghi1 - glo1
    ext2 = ghi2 - glo2
    if h <= 0.0:
        h = max(ext0, ext1, ext2, 1.0)
    while True:
        nx = np.int64(ext0 / h) + 1
        ny = np.int64(ext1 / h) + 1
        nz = np.int64(ext2 / h) + 1
        if nx * ny * nz <= 4 * n_tris + 64:
            break
        h *= 1.25
    n_grid = nx * ny * nz
    # counting sort of (grid cell, triangle) entries
    count = np.zeros(n_grid + 1, dtype=np.int64)
    for t in range(n_tris):
        i0, i1, j0, j1, k0, k1 = _box_cells(box, t, glo0, glo1, glo2, h, nx, ny, nz)
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                for k in range(k0, k1 + 1):
                    count[(i * ny + j) * nz + k + 1] += 1
    for g in range(n_grid):
        count[g + 1] += count[g]
    fill = count[:n_grid].copy()
    members = np.empty(count[n_grid], dtype=np.int64)
    for t in range(n_tris):
        i0, i1, j0, j1, k0, k1 = _box_cells(box, t, glo0, glo1, glo2, h, nx, ny, nz)
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                for k in range(k0, k1 + 1):
                    g = (i * ny + j) * nz + k
                    members[fill[g]] = t
                    fill[g] += 1
    cap = out_pairs.shape[0]
    found = 0
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                g = (i * ny + j) * nz + k
                for p in range(count[g], count[g + 1]):
                    ta = members[p]
                    if usable[ta] == 0:
                        continue
                    for q in range(p + 1, count[g + 1]):
                        tb = members[q]
                        if usable[tb] == 0:
                            continue
                        # boxes overlap?
                        if (box[ta, 0] > box[tb, 3] or box[tb, 0] > box[ta, 3]
                                or box[ta, 1] > box[tb, 4] or box[tb, 1] > box[ta, 4]
                                or box[ta, 2] > box[tb, 5] or box[tb, 2] > box[ta, 5]):
                            continue
                        # test each pair once: in the grid cell of the low corner of the overlap
                        if (_cell_coord(max(box[ta, 0], box[tb, 0]), glo0, h, nx) != i
                                or _cell_coord(max(box[ta, 1], box[tb, 1]), glo1, h, ny) != j
                                or _cell_coord(max(box[ta, 2], box[tb, 2]), glo2, h, nz) != k):
                            continue
                        s = _shared_points(tris, ta, tb)
                        if s >= 2 or (s == 1 and not adjacent):
                            continue
                        if tri_tri_planes(_pt(pts, tris[ta, 0]), _pt(pts, tris[ta, 1]), _pt(pts, tris[ta, 2]),
                                          (nrm[ta, 0], nrm[ta, 1], nrm[ta, 2]),
                                          _pt(pts, tris[tb, 0]), _pt(pts, tris[tb, 1]), _pt(pts, tris[tb, 2]),
                                          (nrm[tb, 0], nrm[tb, 1], nrm[tb, 2]), eps):
                            if found < cap:
                                out_pairs[found, 0] = min(ta, tb)
                                out_pairs[found, 1] = max(ta, tb)
                            found += 1
    return found


@njit(cache=True)
def apical_basal_crossing(pts, tris, fptr, n_cells, eps, out):
    """out[c] = 1 if a fan triangle of cell c's apical face (face c) crosses one of its
    basal face (face Nc + c), else 0.  Triangle ids of face f are fptr[f]..fptr[f+1]-1."""
    for c in range(n_cells):
        out[c] = 0
        a0 = np.int64(fptr[c])
        a1 = np.int64(fptr[c + 1])
        b0 = np.int64(fptr[n_cells + c])
        b1 = np.int64(fptr[n_cells + c + 1])
        for ta in range(a0, a1):
            if out[c] != 0:
                break
            for tb in range(b0, b1):
                if tri_tri_ids(pts, tris, ta, tb, eps):
                    out[c] = 1
                    break
