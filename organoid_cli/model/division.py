"""Cell division as an exact topology change on a Tissue (MODEL.md "Growth and division").

A cell c with ring (v_0, ..., v_{n-1}) (apical vertex indices, counter-clockwise seen
from outside) is split by the mitotic plane joining the midpoints of two of its sides;
side s is the ring edge (v_s, v_{s+1 mod n}).  For sides i < j:

* a new apical vertex p at the midpoint of the apical edge of side i and q at that of
  side j, their basal partners at the midpoints of the basal edges; p = V and q = V + 1
  (appended after the old vertices, whose apical indices do not change; every basal row
  moves from V + k to V + 2 + k because V grows by 2);
* daughter A keeps index c and the ring (v_0, ..., v_i, p, q, v_{j+1}, ..., v_{n-1}),
  daughter B is appended as cell Nc with the ring (p, v_{i+1}, ..., v_j, q): A has
  n - (j - i) + 2 sides, B has j - i + 2, n_A + n_B = n + 4, both >= 3 for any i != j;
* the new junction (p, q) separates A (p -> q in its ring) from B; the junctions of
  sides i and j are cut in two, and the neighbour across each of them gets the new vertex
  in its ring (one side more);
* both daughters get V0 = 1 (a growing mother has V0 = 2 when it divides); every other
  cell keeps its V0.

Nothing moves: the old vertices keep their positions exactly, and the new ones sit on
straight edges, so every old edge is unchanged as a segment.  The energy still jumps a
little, because the vertex-mean fan centres of the faces that gain a vertex move
(MODEL.md "Mesh"; measured in tests/model/test_division.py).

Division is rare (a few hundred per run), so this is numpy, not a compiled kernel; the
input Tissue is never modified (new arrays are returned).  The run calls it through
``dynamics.Integrator.divide`` when the compiled loop returns for a grown cell.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .tissue import Tissue, TissueInvariantError

#: status codes of :func:`division_refusal` / :func:`divide_cell`
DIVISION_OK = 0
DIVISION_IN_ROSETTE = 1  # the cell or one of its neighbours is in a rosette
DIVISION_TOO_MANY_SIDES = 2  # a neighbour across a cut side (or a daughter) would exceed the ring capacity

DIVISION_REASONS = {
    DIVISION_OK: "ok",
    DIVISION_IN_ROSETTE: "the cell or one of its neighbours is in a rosette",
    DIVISION_TOO_MANY_SIDES: "a cell that would gain a side (or a daughter) is at the ring capacity",
}


class DivisionMap(NamedTuple):
    """How the arrays of a tissue map onto those of its divided copy (:func:`divide_cell`).

    For the per-junction state the integrator keeps (previous lengths, the rosette
    table's junction rows, refractory times): ``new_state[junction_map[e]] = state[e]``
    for every old junction e with ``junction_map[e] >= 0``; the two cut junctions map to
    -1 and their state has to be given to both halves (``halves``) or reset; the new
    junction has no predecessor.  Cell indices do not change (B is appended), so
    per-cell state only needs a row for B.

    junction_map  (E_old,) int64  new row of each old junction; -1 for the two cut ones
    cut           (2,) int64  old rows of the cut junctions: side i's, side j's
    halves        (2, 2) int64  new rows of the halves: halves[0] = ((v_i, p), (p, v_{i+1}))
                  of side i, halves[1] = ((v_j, q), (q, v_{j+1})) of side j -- first the half at
                  the side's first ring vertex; (v_i, p) and (q, v_{j+1}) border A, the other two B
    new_junction  int  new row of the junction (p, q) between the daughters (left A, right B)
    new_vertices  (2,) int64  apical indices (p, q) = (V_old, V_old + 1); basal rows V_new + p, V_new + q
    daughters     (2,) int64  (A, B) = (c, Nc_old)
    neighbours    (2,) int64  the cells across side i and side j (one side more each; the same
                  cell twice if it borders both cut sides)
    row_map       (2 V_old,) int64  new row of ``pos`` of each old row: r for apical rows,
                  r + 2 for basal rows
    """

    junction_map: np.ndarray
    cut: np.ndarray
    halves: np.ndarray
    new_junction: int
    new_vertices: np.ndarray
    daughters: np.ndarray
    neighbours: np.ndarray
    row_map: np.ndarray


def opposite_sides(n: int, u) -> tuple[int, int]:
    """The pair of sides (i, j), 0 <= i < j < n, of an n-sided cell that the mitotic plane joins.

    The first side is uniform over the n sides (``u[0]``).  For even n the side opposite
    side s is s + n/2 (mod n): the plane leaves n/2 - 1 sides on each hand.  For odd n no
    side is exactly opposite; the two nearest to it, s + floor(n/2) and s + ceil(n/2),
    leave (floor(n/2) - 1, ceil(n/2) - 1) and (ceil(n/2) - 1, floor(n/2) - 1) sides on the
    two hands, and each is taken with probability 1/2 (``u[1]``): neither is preferred,
    so given the first side the daughter on either hand gets the extra side with
    probability 1/2 -- the daughters' side numbers (floor(n/2) + 2 and ceil(n/2) + 2) are
    symmetric in distribution.  (With the first side uniform, the unordered pair is then
    uniform over the n pairs at cyclic offset floor(n/2); a rule that always took
    floor(n/2) would give the same unordered distribution but prefer one hand given the
    first side.)  For even n every one of the n/2 opposite pairs has probability 2/n.

    Parameters
    ----------
    n : number of sides, >= 3
    u : two uniform random numbers in [0, 1) (the caller owns the random stream)

    Returns
    -------
    (i, j) sorted, sides as ring positions (side s = edge (v_s, v_{s+1 mod n})).
    """
    n = int(n)
    if n < 3:
        raise ValueError(f"a cell has at least 3 sides (got {n})")
    u0, u1 = float(u[0]), float(u[1])
    if not (0.0 <= u0 < 1.0 and 0.0 <= u1 < 1.0):
        raise ValueError(f"u must be two numbers in [0, 1) (got {u0!r}, {u1!r})")
    first = min(int(u0 * n), n - 1)  # u0 * n can round up to n for u0 just below 1
    offset = n // 2 if (n % 2 == 0 or u1 < 0.5) else n // 2 + 1
    other = (first + offset) % n
    return (first, other) if first < other else (other, first)


def _side_junctions(tissue: Tissue, c: int) -> tuple[np.ndarray, np.ndarray]:
    """(junction row, neighbour cell) of each side of cell c, in ring order (n,) each."""
    n = int(tissue.n_sides[c])
    ring = tissue.rings[c, :n].astype(np.int64)
    nxt = np.roll(ring, -1)
    nv = tissue.n_verts
    junc = tissue.junctions
    mine = np.flatnonzero((junc[:, 2] == c) | (junc[:, 3] == c))
    keys = junc[mine, 0].astype(np.int64) * nv + junc[mine, 1]
    side_keys = np.minimum(ring, nxt) * nv + np.maximum(ring, nxt)
    hit = side_keys[:, None] == keys[None, :]
    if mine.size != n or not np.all(hit.sum(axis=1) == 1):
        raise TissueInvariantError(f"the junction table does not match the ring of cell {c}")
    rows = mine[np.argmax(hit, axis=1)]
    other = np.where(junc[rows, 2] == c, junc[rows, 3], junc[rows, 2]).astype(np.int64)
    return rows, other


def _rosette_vertices(tissue: Tissue) -> np.ndarray:
    """(V,) bool: vertices of an open rosette (an end of a collapsed junction, or aliased)."""
    nv = tissue.n_verts
    flag = np.zeros(nv, dtype=bool)
    flag[tissue.junctions[tissue.in_rosette != 0, :2].ravel()] = True
    moved = np.flatnonzero(tissue.alias != np.arange(nv))
    flag[moved] = True
    flag[tissue.alias[moved]] = True
    return flag


def _check_arguments(tissue: Tissue, c: int, i: int, j: int) -> None:
    if not 0 <= c < tissue.n_cells:
        raise ValueError(f"no cell {c} (the tissue has {tissue.n_cells})")
    n = int(tissue.n_sides[c])
    if not 0 <= i < j < n:
        raise ValueError(f"sides must satisfy 0 <= i < j < n = {n} (got i = {i}, j = {j})")


def division_refusal(tissue: Tissue, c: int, i: int, j: int) -> int:
    """Why cell c may not divide along sides (i, j) now: a DIVISION_* code, DIVISION_OK if it may.

    DIVISION_IN_ROSETTE when c or any cell sharing a junction with it has a vertex of an
    open rosette in its ring (an end of a junction with ``in_rosette`` set, or a vertex
    whose ``alias`` is not itself, or the representative of one); DIVISION_TOO_MANY_SIDES
    when a neighbour across side i or j (twice if it borders both) or a daughter would
    have more sides than the ring capacity (``rings.shape[1]``, MAX_SIDES).  A division
    never leaves a cell with fewer than 3 sides (both daughters have >= 3, and no other
    cell loses a side), so there is no refusal for that.  Raises ValueError for a cell or
    sides that do not exist.
    """
    _check_arguments(tissue, c, i, j)
    rows, nbr = _side_junctions(tissue, c)
    cells = np.concatenate([[c], nbr])
    ring_verts = tissue.rings[cells]
    ring_verts = ring_verts[ring_verts >= 0]
    if np.any(_rosette_vertices(tissue)[ring_verts]) or np.any(tissue.in_rosette[rows] != 0):
        return DIVISION_IN_ROSETTE
    cap = tissue.rings.shape[1]
    n = int(tissue.n_sides[c])
    gains = np.bincount(nbr[[i, j]], minlength=tissue.n_cells)
    if np.any(tissue.n_sides.astype(np.int64) + gains > cap) or max(n - (j - i), j - i) + 2 > cap:
        return DIVISION_TOO_MANY_SIDES
    return DIVISION_OK


def divide_cell(tissue: Tissue, c: int, i: int, j: int):
    """Divide cell c along the plane joining the midpoints of its sides i < j.

    Parameters
    ----------
    tissue : the tissue (not modified)
    c : the dividing cell
    i, j : ring sides, 0 <= i < j < n_sides[c] (usually from :func:`opposite_sides`)

    Returns
    -------
    (Tissue, DivisionMap) -- a new tissue (new arrays, fresh face-list scratch) and the
    index maps (:class:`DivisionMap`) -- or, when the division is refused
    (:func:`division_refusal`), the DIVISION_* status code (an int; reasons in
    DIVISION_REASONS) and nothing is built.

    The new tissue: V + 2 vertices (p = V on side i, q = V + 1 on side j, apical at the
    midpoints 0.5 (a + b) of the apical edges, basal at those of the basal edges), Nc + 1
    cells (A = c, B = Nc; rings in the module docstring, all counter-clockwise), E + 3
    junctions, rebuilt in the sorted form of ``tissue.build_junctions`` (j < k, rows in
    increasing (j, k)); ``alias`` extended with the identity for p and q; ``in_rosette``
    carried by junction identity, so open rosettes elsewhere survive; V0 = 1 for both
    daughters.
    """
    status = division_refusal(tissue, c, i, j)
    if status != DIVISION_OK:
        return status
    nv, nc, ne = tissue.n_verts, tissue.n_cells, tissue.n_junctions
    n = int(tissue.n_sides[c])
    ring = tissue.rings[c, :n].astype(np.int64)
    rows, nbr = _side_junctions(tissue, c)
    vi, vi1 = int(ring[i]), int(ring[(i + 1) % n])
    vj, vj1 = int(ring[j]), int(ring[(j + 1) % n])
    p, q = nv, nv + 1
    a_cell, b_cell = c, nc
    d_i, d_j = int(nbr[i]), int(nbr[j])

    # positions: old apical rows, p, q, old basal rows, basal p, basal q
    pos = tissue.pos
    new_pos = np.empty((2 * (nv + 2), 3))
    new_pos[:nv] = pos[:nv]
    new_pos[nv + 2: 2 * nv + 2] = pos[nv:]
    for row, (x, y) in ((p, (vi, vi1)), (q, (vj, vj1))):
        new_pos[row] = 0.5 * (pos[x] + pos[y])
        new_pos[row + nv + 2] = 0.5 * (pos[x + nv] + pos[y + nv])

    # rings: the daughters, then the two neighbours (v_{s+1} -> v_s becomes v_{s+1} -> new -> v_s)
    cap = tissue.rings.shape[1]
    rings = np.full((nc + 1, cap), -1, dtype=np.int32)
    rings[:nc] = tissue.rings
    n_sides = np.append(tissue.n_sides, 0).astype(np.int32)
    ring_a = np.concatenate([ring[: i + 1], [p, q], ring[j + 1:]])
    ring_b = np.concatenate([[p], ring[i + 1: j + 1], [q]])
    for cell, r in ((a_cell, ring_a), (b_cell, ring_b)):
        rings[cell] = -1
        rings[cell, : r.size] = r
        n_sides[cell] = r.size
    for d, after, new in ((d_i, vi1, p), (d_j, vj1, q)):
        m = int(n_sides[d])
        t = int(np.flatnonzero(rings[d, :m] == after)[0])
        rings[d, : m + 1] = np.insert(rings[d, :m], t + 1, new)
        n_sides[d] = m + 1

    # junctions: B's sides of the mother change owner c -> B, the cut rows are replaced by
    # their halves, the new junction is appended; then sorted by (j, k)
    junc = tissue.junctions.astype(np.int64)
    b_sides = rows[i + 1: j]
    for col in (2, 3):
        col_vals = junc[b_sides, col]
        junc[b_sides, col] = np.where(col_vals == c, b_cell, col_vals)
    keep = np.setdiff1d(np.arange(ne), rows[[i, j]])
    added = np.array([
        (vi, p, a_cell, d_i),     # A has v_i -> p
        (vi1, p, d_i, b_cell),    # d_i has v_{i+1} -> p, B has p -> v_{i+1}
        (vj, q, b_cell, d_j),     # B has v_j -> q
        (vj1, q, d_j, a_cell),    # d_j has v_{j+1} -> q, A has q -> v_{j+1}
        (p, q, a_cell, b_cell),   # A has p -> q
    ], dtype=np.int64)
    table = np.vstack([junc[keep], added])
    order = np.lexsort((table[:, 1], table[:, 0]))
    new_row = np.empty(order.size, dtype=np.int64)
    new_row[order] = np.arange(order.size)
    junctions = table[order].astype(np.int32)
    junction_map = np.full(ne, -1, dtype=np.int64)
    junction_map[keep] = new_row[: keep.size]
    k0 = keep.size
    halves = new_row[k0: k0 + 4].reshape(2, 2)
    new_junction = int(new_row[k0 + 4])

    in_rosette = np.zeros(ne + 3, dtype=np.int8)
    in_rosette[junction_map[keep]] = tissue.in_rosette[keep]
    alias = np.concatenate([tissue.alias, [p, q]]).astype(np.int32)
    v0 = np.append(tissue.v0_cell, 1.0).astype(np.float64)
    v0[a_cell] = 1.0

    row_map = np.arange(2 * nv, dtype=np.int64)
    row_map[nv:] += 2
    out = Tissue(new_pos, rings, n_sides, junctions, v0, alias, in_rosette, tissue.face_centre, tissue.collapse)
    dmap = DivisionMap(junction_map, rows[[i, j]].astype(np.int64), halves, new_junction,
                       np.array([p, q], dtype=np.int64), np.array([a_cell, b_cell], dtype=np.int64),
                       np.array([d_i, d_j], dtype=np.int64), row_map)
    return out, dmap
