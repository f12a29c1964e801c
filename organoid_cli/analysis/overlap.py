"""Self-overlap and non-physical cells of a final organoid shape (Methods: "steric
repulsion between cells is not implemented and self-overlapping shapes are therefore
possible ... we check each obtained final shape and discard all that self-overlap").

Input: the public CSR layout -- ``apical`` (V, 3) inner vertices, ``basal`` (V, 3) outer
vertices with the same indices, ``cell_ptr`` (Nc+1,), ``cell_verts``: cell c is the ring
``cell_verts[cell_ptr[c]:cell_ptr[c+1]]``, counter-clockwise seen from outside.

Geometry is the simulator's own (MODEL.md "Mesh", kernels/mechanics.py): every face --
apical polygon, basal polygon, lateral quad (a_j, a_k, b_k, b_j) -- is the fan of
triangles (m, p_i, p_{i+1}) around its vertex mean m.  Face numbering as in
``kernels.faces.build_faces``: faces 0..Nc-1 apical (face c of cell c), Nc..2Nc-1
basal, 2Nc..2Nc+E-1 lateral quads (outward of their first owner).

Tolerance.  Two triangles count as intersecting only if they *cross* by more than
``eps * mean edge length`` (default eps = 1e-6; the mean is over the apical, basal and
apico-basal edges of the network): see ``kernels/overlap.py`` for the exact rule.  Why:
faces that meet at a shared vertex or edge, or touch without crossing, must not count,
yet whether a touching pair "crosses" is then decided by rounding.  Measured on strongly
deformed simulated shapes (Nc = 100, alpha + beta <= 0.7: hundreds of crossing pairs,
thin fan triangles next to short junctions), the pairs found with eps = 1e-10 are those
of an independent orientation-determinant test (an edge pierces the other triangle) up
to one pair shallower than that, while at 1e-12 rounding already adds a spurious pair or
two at shared vertices, and dozens at 1e-14.  eps = 1e-6 keeps four or more orders of
margin above that floor and stays far below the smallest
length the simulator makes (a fresh T1 junction is 5e-4 long, the T1 threshold 0.15):
only contacts exact up to rounding, or penetrations shallower than a millionth of an
edge, are treated as touching.  Coplanar faces that overlap over an area (within eps
of one plane) are counted as intersecting.

Limit of a triangle-pair test: two surfaces that cross exactly along a mesh edge of one
of them (within eps) are seen as touching pairs on both sides of that edge.  That needs
a crossing line aligned with an edge to 1e-6 of its length; a real self-overlap crosses
many triangles in general position and is flagged.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..kernels import overlap as ko
from ..model.tissue import Tissue, cell_volumes

#: default relative tolerance (in units of the mean edge length); see the module docstring
EPS_REL = 1e-6
#: default smallest physical cell volume [V_cell]: relaxed cells sit within a few per cent
#: of V0 = 1 (K_cell = 100); a cell below a tenth of it has collapsed
MIN_VOLUME = 0.1

# bit flags of nonphysical_cells / check_shape["nonphysical_reason"]
#: signed cell volume (divergence theorem on the fan triangles, tissue.cell_volumes) <= 0
NEGATIVE_VOLUME = 1
#: 0 < cell volume < min_volume
TINY_VOLUME = 2
#: apical and basal sides swapped: (m_basal - m_apical) . N <= 0 for the apical or the
#: basal face's area vector N (sum of its fan triangles' area vectors, pointing out of the
#: lumen), i.e. the basal centroid lies on the lumen side of the apical face (or the
#: apical centroid outside the basal face)
APICAL_BASAL_SWAPPED = 4
#: a fan triangle of the cell's apical face crosses one of its basal face
APICAL_BASAL_CROSSING = 8
#: a lateral face of the cell faces into it: (m_face - m_cell) . N_out <= 0, with N_out
#: the face's area vector oriented out of this cell and m_cell the cell's centroid (mean
#: of its 2n apical and basal vertices)
LATERAL_INVERTED = 16
#: a lateral face of the cell is twisted: its apical edge a_j -> a_k and basal edge
#: b_j -> b_k point against each other, (a_k - a_j) . (b_k - b_j) <= 0 (a bow-tie quad).
#: Only tested when both edges are longer than the tolerance (eps * mean edge): an edge
#: collapsed to a point has no direction, and its quad is a triangle, not a bow-tie
#: (seen at (1.5, 0.3), k_T1^(0) = 200: an apical edge of 3e-7 under the high apical
#: tension, its basal edge 1.1 long, flagged twisted by the sign of rounding noise)
LATERAL_TWISTED = 32

REASONS = {
    NEGATIVE_VOLUME: "negative_volume",
    TINY_VOLUME: "tiny_volume",
    APICAL_BASAL_SWAPPED: "apical_basal_swapped",
    APICAL_BASAL_CROSSING: "apical_basal_crossing",
    LATERAL_INVERTED: "lateral_inverted",
    LATERAL_TWISTED: "lateral_twisted",
}


class Intersections(NamedTuple):
    """Crossing triangle pairs of a shape (:func:`find_self_intersections`).

    tri_pairs  (n, 2) int64  soup triangle ids, first < second, sorted
    face_pairs (n, 2) int64  their faces (0..Nc-1 apical, Nc..2Nc-1 basal, then lateral)
    cells      (n, 4) int64  owner cells: columns 0-1 of the first triangle, 2-3 of the
                             second (both columns equal for an apical or basal face)
    eps        float         the absolute tolerance used [V_cell^(1/3)]
    """

    tri_pairs: np.ndarray
    face_pairs: np.ndarray
    cells: np.ndarray
    eps: float

    @property
    def involved_cells(self) -> np.ndarray:
        """Sorted unique cells owning a triangle of some crossing pair."""
        return np.unique(self.cells).astype(np.int64)


class TriangleSoup(NamedTuple):
    """Every fan triangle of a shape's faces (apical, basal, lateral) as one array: points
    ``pts`` (vertex rows, then one centre per face), triangles ``tris`` (index triples),
    the face of each triangle, and the mean edge length (the scale of the tolerances)."""

    tissue: Tissue
    n_faces: int
    fptr: np.ndarray
    fown: np.ndarray
    pts: np.ndarray
    tris: np.ndarray
    tri_face: np.ndarray
    mean_edge: float


def triangle_soup(apical, basal, cell_ptr, cell_verts) -> TriangleSoup:
    """The :class:`TriangleSoup` of a shape in the public CSR layout (compiled
    ``kernels.overlap.build_soup`` on the simulator's face list)."""
    tissue = Tissue.from_csr(apical, basal, cell_ptr, cell_verts)
    b = tissue.buffers()
    n_faces = int(b["n_faces"])
    fptr, fidx, fown = b["fptr"], b["fidx"], b["fown"]
    n_tris = int(fptr[n_faces])
    pts = np.empty((tissue.pos.shape[0] + n_faces, 3))
    tris = np.empty((n_tris, 3), dtype=np.int64)
    tri_face = np.empty(n_tris, dtype=np.int64)
    ko.build_soup(tissue.pos, n_faces, fptr, fidx, pts, tris, tri_face)
    a, bb = tissue.apical, tissue.basal
    j, k = tissue.junctions[:, 0], tissue.junctions[:, 1]
    lengths = np.concatenate([np.linalg.norm(a[k] - a[j], axis=1), np.linalg.norm(bb[k] - bb[j], axis=1),
                              np.linalg.norm(bb - a, axis=1)])
    return TriangleSoup(tissue, n_faces, fptr.astype(np.int64), fown.astype(np.int64), pts, tris, tri_face,
                        float(lengths.mean()) if lengths.size else 1.0)


def soup_intersections(s: TriangleSoup, eps: float, adjacent: bool) -> Intersections:
    """Crossing triangle pairs of a soup (:func:`find_self_intersections` on a soup built once)."""
    eps_abs = float(eps) * s.mean_edge
    n_tris = s.tris.shape[0]
    out = np.empty((max(64, n_tris // 8), 2), dtype=np.int64)
    found = ko.find_pairs(s.pts, s.tris, n_tris, eps_abs, adjacent, out)
    if found > out.shape[0]:
        out = np.empty((found, 2), dtype=np.int64)
        found = ko.find_pairs(s.pts, s.tris, n_tris, eps_abs, adjacent, out)
    pairs = out[:found]
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    faces = s.tri_face[pairs]
    cells = np.concatenate([s.fown[faces[:, 0]], s.fown[faces[:, 1]]], axis=1)
    return Intersections(pairs.copy(), faces.reshape(-1, 2), cells.reshape(-1, 4), eps_abs)


def crossing_depths(s: TriangleSoup, inter: Intersections) -> np.ndarray:
    """How deep each crossing pair of :func:`soup_intersections` crosses, in units of the
    mean edge length.

    For triangles P and Q, the penetration of P through the plane of Q is
    min(max_i d_i, -min_i d_i) over the signed distances d_i of P's corners from that
    plane: how far P would have to move along Q's normal to lie on one side.  The depth
    of the pair is the smaller of the two penetrations (P through Q, Q through P): a
    contact crossing by rounding or a light press gives ~0, a pierced shell a sizable
    fraction of an edge.  Coplanar overlapping pairs have depth 0."""
    if inter.tri_pairs.shape[0] == 0:
        return np.zeros(0)
    corners = s.pts[s.tris[inter.tri_pairs]]  # (n, 2, 3 corners, 3)

    def through(p, q):
        normal = np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0])
        length = np.linalg.norm(normal, axis=1, keepdims=True)
        normal = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
        d = np.einsum("nij,nj->ni", p - q[:, :1], normal)
        return np.minimum(d.max(axis=1), -d.min(axis=1))

    depth = np.minimum(through(corners[:, 0], corners[:, 1]), through(corners[:, 1], corners[:, 0]))
    return np.maximum(depth, 0.0) / s.mean_edge


def find_self_intersections(apical, basal, cell_ptr, cell_verts, eps: float = EPS_REL,
                            adjacent: bool = True) -> Intersections:
    """All pairs of fan triangles of the shape that cross each other.

    ``eps``: tolerance relative to the mean edge length (module docstring): contacts and
    penetrations within eps * mean edge are touching, not crossing.  Pairs of triangles
    sharing an edge are never tested (they meet along it); pairs sharing exactly one
    point (fan triangles of one face, faces meeting at a vertex) are tested when
    ``adjacent`` (default) -- meeting at that point is a contact, so only a fold through
    a neighbouring face is flagged -- and skipped otherwise.
    """
    return soup_intersections(triangle_soup(apical, basal, cell_ptr, cell_verts), eps, adjacent)


def _face_vectors(s: TriangleSoup):
    """(centroids (F, 3), area vectors (F, 3)) of the fan faces: N_f = 1/2 sum of
    (p_i - m) x (p_{i+1} - m), oriented like the face."""
    n_pos = s.tissue.pos.shape[0]
    cent = s.pts[n_pos:n_pos + s.n_faces]
    c, p, q = s.pts[s.tris[:, 0]], s.pts[s.tris[:, 1]], s.pts[s.tris[:, 2]]
    tri_n = 0.5 * np.cross(p - c, q - c)
    area_vec = np.zeros((s.n_faces, 3))
    np.add.at(area_vec, s.tri_face, tri_n)
    return cent, area_vec


def nonphysical_flags(s: TriangleSoup, min_volume: float, eps: float) -> np.ndarray:
    """Reason flags per cell (0: physical) of a soup (:func:`nonphysical_cells` on a soup built once)."""
    t = s.tissue
    nc, nv = t.n_cells, t.n_verts
    flags = np.zeros(nc, dtype=np.int64)
    vols, _ = cell_volumes(t)
    flags[vols <= 0.0] |= NEGATIVE_VOLUME
    flags[(vols > 0.0) & (vols < min_volume)] |= TINY_VOLUME
    cent, area_vec = _face_vectors(s)
    m_a, m_b = cent[:nc], cent[nc:2 * nc]
    d = m_b - m_a
    swapped = (np.einsum("ij,ij->i", d, area_vec[:nc]) <= 0.0) | (np.einsum("ij,ij->i", d, area_vec[nc:2 * nc]) <= 0.0)
    flags[swapped] |= APICAL_BASAL_SWAPPED
    cross = np.zeros(nc, dtype=np.int64)
    ko.apical_basal_crossing(s.pts, s.tris, s.fptr, nc, float(eps) * s.mean_edge, cross)
    flags[cross != 0] |= APICAL_BASAL_CROSSING
    # lateral faces: rows 2Nc.. of the face list, in junction order (no rosettes in CSR input)
    lat = np.arange(2 * nc, s.n_faces)
    left, right = s.fown[lat, 0], s.fown[lat, 1]
    m_cell = 0.5 * (m_a + m_b)  # both rings have n vertices: mean of the 2n vertices
    n_out = area_vec[lat]
    bad_left = np.einsum("ij,ij->i", cent[lat] - m_cell[left], n_out) <= 0.0
    bad_right = np.einsum("ij,ij->i", m_cell[right] - cent[lat], n_out) <= 0.0
    np.bitwise_or.at(flags, left[bad_left], LATERAL_INVERTED)
    np.bitwise_or.at(flags, right[bad_right], LATERAL_INVERTED)
    j, k = t.junctions[:, 0], t.junctions[:, 1]
    pos = t.pos
    apical_edge, basal_edge = pos[k] - pos[j], pos[k + nv] - pos[j + nv]
    tol = float(eps) * s.mean_edge
    has_direction = (np.linalg.norm(apical_edge, axis=1) > tol) & (np.linalg.norm(basal_edge, axis=1) > tol)
    twisted = has_direction & (np.einsum("ij,ij->i", apical_edge, basal_edge) <= 0.0)
    np.bitwise_or.at(flags, t.junctions[twisted, 2].astype(np.int64), LATERAL_TWISTED)
    np.bitwise_or.at(flags, t.junctions[twisted, 3].astype(np.int64), LATERAL_TWISTED)
    return flags


def nonphysical_cells(apical, basal, cell_ptr, cell_verts, min_volume: float = MIN_VOLUME,
                      eps: float = EPS_REL) -> np.ndarray:
    """Per-cell bit flags (Nc,) int64 of non-physical shape; 0 for a sound cell.

    Bits (module constants, names in :data:`REASONS`): NEGATIVE_VOLUME (1), TINY_VOLUME
    (2, volume below ``min_volume``), APICAL_BASAL_SWAPPED (4), APICAL_BASAL_CROSSING (8,
    tested with the tolerance ``eps`` of :func:`find_self_intersections`),
    LATERAL_INVERTED (16), LATERAL_TWISTED (32).  All use the fan geometry of the energy.
    """
    return nonphysical_flags(triangle_soup(apical, basal, cell_ptr, cell_verts), min_volume, eps)


def reason_names(flags: int) -> list[str]:
    """Names of the bits set in one flag value, e.g. ['negative_volume', 'apical_basal_swapped']."""
    return [name for bit, name in REASONS.items() if int(flags) & bit]


def check_shape(apical, basal, cell_ptr, cell_verts, eps: float = EPS_REL, min_volume: float = MIN_VOLUME,
                adjacent: bool = True) -> dict:
    """Self-overlap and non-physical-cell check of one shape, as a plain dict.

    Keys (numbers and int64 arrays only, ready for HDF5):

    * ``self_overlap`` (bool): some pair of fan triangles crosses (:func:`find_self_intersections`);
    * ``n_intersecting_pairs`` (int);
    * ``overlap_cells`` (int64 array): sorted cells owning a triangle of a crossing pair;
    * ``nonphysical`` (bool): some cell has a non-physical shape (:func:`nonphysical_cells`);
    * ``n_nonphysical_cells`` (int);
    * ``nonphysical_cells`` (int64 array): those cells, sorted;
    * ``nonphysical_reason`` (int64 array, same length): bit flags per listed cell --
      1 negative volume, 2 tiny volume (< ``min_volume``), 4 apical and basal sides
      swapped, 8 apical and basal faces cross, 16 inverted lateral face, 32 twisted
      lateral face (see :data:`REASONS`);
    * ``max_crossing_depth`` (float): the deepest crossing pair (:func:`crossing_depths`),
      in mean edge lengths; 0 without crossings.  It tells a contact (two parts of the
      surface pressed together by a fraction of a per cent of an edge) from a pierced shell;
    * ``eps`` (float): absolute tolerance used, ``eps`` (relative) x mean edge length.
    """
    s = triangle_soup(apical, basal, cell_ptr, cell_verts)
    inter = soup_intersections(s, eps, adjacent)
    flags = nonphysical_flags(s, min_volume, eps)
    bad = np.flatnonzero(flags).astype(np.int64)
    overlap_cells = inter.involved_cells
    return {
        "self_overlap": bool(inter.tri_pairs.shape[0] > 0),
        "n_intersecting_pairs": int(inter.tri_pairs.shape[0]),
        "max_crossing_depth": float(crossing_depths(s, inter).max(initial=0.0)),
        "overlap_cells": overlap_cells,
        "nonphysical": bool(bad.size > 0),
        "n_nonphysical_cells": int(bad.size),
        "nonphysical_cells": bad,
        "nonphysical_reason": flags[bad].astype(np.int64),
        "eps": float(inter.eps),
    }
