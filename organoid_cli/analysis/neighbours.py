"""Topology of the cell network: adjacency, topological distances, pair correlations,
polygon classes and topological charge (MODEL.md "Observables (analysis)", Methods
"Topological pair correlations").

Rings in the public CSR layout (``cell_ptr``, ``cell_verts``; cell c is
``cell_verts[cell_ptr[c]:cell_ptr[c+1]]``, counter-clockwise seen from outside).  Two
cells are neighbours when they share a junction, i.e. the edge (j, k) of consecutive
ring vertices of one appears as (k, j) in the other.
"""
from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph

#: sum_c (6 - n_c) on any closed shell of 3-fold vertices (Euler: V - E + F = 2)
CLOSED_SHELL_CHARGE = 12


def cell_adjacency(cell_ptr, cell_verts) -> sparse.csr_matrix:
    """Cell graph: (Nc, Nc) symmetric CSR matrix, entry 1 (int32) for cells sharing a junction.

    A directed ring edge j -> k of cell A matched by the edge k -> j of cell B makes A and
    B neighbours.  Edges without a reverse (the rim of an open patch) add nothing, so
    hand-made open patches work too.  No diagonal.
    """
    cell_ptr = np.asarray(cell_ptr, dtype=np.int64)
    cell_verts = np.asarray(cell_verts, dtype=np.int64)
    n_cells = cell_ptr.size - 1
    n_sides = np.diff(cell_ptr)
    owner = np.repeat(np.arange(n_cells, dtype=np.int64), n_sides)
    nxt = np.arange(1, cell_verts.size + 1, dtype=np.int64)
    nxt[cell_ptr[1:] - 1] = cell_ptr[:-1]
    j, k = cell_verts, cell_verts[nxt]
    nv = int(cell_verts.max()) + 1 if cell_verts.size else 1
    keys = j * nv + k
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    rev = k * nv + j
    pos = np.minimum(np.searchsorted(sorted_keys, rev), max(keys.size - 1, 0))
    hit = sorted_keys[pos] == rev
    rows = owner[hit]
    cols = owner[order[pos[hit]]]
    keep = rows != cols
    adj = sparse.csr_matrix((np.ones(int(keep.sum()), dtype=np.int32), (rows[keep], cols[keep])),
                            shape=(n_cells, n_cells))
    adj.sum_duplicates()
    adj.data[:] = 1  # two cells sharing two junctions are still one neighbour pair
    return adj


def topological_distances(adj) -> np.ndarray:
    """All-pairs shortest-path lengths in the unweighted cell graph -> (Nc, Nc) int64.

    d = 0 on the diagonal, 1 for nearest neighbours, 2 for next-nearest, ...; -1 for
    cells in different connected components.  (scipy.sparse.csgraph.shortest_path,
    unweighted, undirected.)
    """
    d = csgraph.shortest_path(sparse.csr_matrix(adj), directed=False, unweighted=True)
    d[~np.isfinite(d)] = -1
    return d.astype(np.int64)


def pair_correlation(dist, n_sides, gamma: int, d_max: int, include_self: bool = False) -> np.ndarray:
    """Topological pair correlation g_gamma(d), d = 0..d_max (Methods, Eq. pairwisecorrelation):

        g_gamma(d) = (1/n_gamma) sum_{i: n_i = gamma} N_gamma,i(d)

    N_gamma,i(d) = number of *other* gamma-sided cells j != i at topological distance d
    from cell i (so g(0) = 0 and sum_d g(d) = n_gamma - 1 on a connected shell when
    d_max reaches the diameter).  ``include_self=True`` also counts i itself at d = 0,
    which only adds 1 to g(0).  Pairs at d > d_max or in different components are not
    counted.  Zeros when n_gamma = 0.  The paper's <...> (mean over runs) is left to the
    caller.  Returns float64 (d_max + 1,).
    """
    dist = np.asarray(dist)
    n_sides = np.asarray(n_sides)
    out = np.zeros(int(d_max) + 1, dtype=np.float64)
    idx = np.flatnonzero(n_sides == gamma)
    if idx.size == 0:
        return out
    sub = dist[np.ix_(idx, idx)]
    if not include_self:
        sub = sub[~np.eye(idx.size, dtype=bool)]
    sub = sub[(sub >= 0) & (sub <= d_max)]
    out += np.bincount(sub.astype(np.int64), minlength=out.size)
    return out / idx.size


def topological_charge(n_sides) -> int:
    """sum_c (6 - n_c) = 3 n3 + 2 n4 + n5 - n7 - 2 n8 - ...; 12 on a closed shell whose
    vertices are all 3-fold (Euler's formula with 3V = 2E = sum_c n_c)."""
    return int(np.sum(6 - np.asarray(n_sides, dtype=np.int64)))
