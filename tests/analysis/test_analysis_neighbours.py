"""Tests of organoid_cli.analysis.neighbours: adjacency, topological distances, pair
correlations g_gamma(d) counted by hand, polygon classes and the topological charge.

Convention under test: g_gamma(d) counts ordered pairs of *distinct* gamma-sided cells
(g(0) = 0); include_self=True adds the cell itself at d = 0.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy import sparse

import organoid_cli
from organoid_cli import Tissue
from organoid_cli.analysis import neighbours
from organoid_cli.model.geometry import polygon_counts
from test_analysis_shape import honeycomb_patch


def test_adjacency_of_a_honeycomb_patch():
    """7 hexagons: the centre touches all 6 rim cells, rim cell k touches the centre and
    rim cells k +- 1; rim edges without a partner add nothing."""
    _, _, ptr, verts = honeycomb_patch(1.0, 1.0)
    adj = neighbours.cell_adjacency(ptr, verts)
    assert adj.shape == (7, 7)
    dense = adj.toarray()
    assert np.array_equal(dense, dense.T) and not dense.diagonal().any()
    assert set(np.flatnonzero(dense[0])) == set(range(1, 7))
    for k in range(6):
        assert set(np.flatnonzero(dense[1 + k])) == {0, 1 + (k + 1) % 6, 1 + (k - 1) % 6}


def test_pair_correlation_on_the_patch_by_hand():
    """Patch distances: centre-rim 1, rim neighbours 1, other rim pairs 2.  Label cells
    {0, 1, 3, 5} as pentagons: ordered distinct pairs at d = 1: (0,1),(0,3),(0,5) and
    reverses = 6; at d = 2: (1,3),(1,5),(3,5) and reverses = 6; so g5 = [0, 6/4, 6/4, 0].
    A single heptagon (cell 2) has no partner: g7 = 0; no octagon: g8 = 0."""
    _, _, ptr, verts = honeycomb_patch(1.0, 1.0)
    dist = neighbours.topological_distances(neighbours.cell_adjacency(ptr, verts))
    assert dist[0, 1:].tolist() == [1] * 6
    assert dist[1].tolist() == [1, 0, 1, 2, 2, 2, 1]
    labels = np.array([5, 5, 7, 5, 6, 5, 6])
    np.testing.assert_array_equal(neighbours.pair_correlation(dist, labels, 5, 3), [0.0, 1.5, 1.5, 0.0])
    np.testing.assert_array_equal(neighbours.pair_correlation(dist, labels, 5, 3, include_self=True),
                                  [1.0, 1.5, 1.5, 0.0])
    np.testing.assert_array_equal(neighbours.pair_correlation(dist, labels, 5, 1), [0.0, 1.5])  # d > d_max cut
    np.testing.assert_array_equal(neighbours.pair_correlation(dist, labels, 7, 3), np.zeros(4))
    np.testing.assert_array_equal(neighbours.pair_correlation(dist, labels, 8, 3), np.zeros(4))
    # hexagons {4, 6}: d(4, 6) = 2 -> two ordered pairs over n6 = 2
    np.testing.assert_array_equal(neighbours.pair_correlation(dist, labels, 6, 3), [0.0, 0.0, 1.0, 0.0])


def test_pair_correlation_of_the_dodecahedron():
    """spherical_shell(12) is the dodecahedron: from every pentagon 5 faces at d = 1,
    5 at d = 2 and the opposite face at d = 3, so g5 = [0, 5, 5, 1, 0]."""
    _, _, ptr, verts = organoid_cli.spherical_shell(12, v_lumen=1.0)
    n_sides = np.diff(ptr)
    assert np.all(n_sides == 5)
    dist = neighbours.topological_distances(neighbours.cell_adjacency(ptr, verts))
    np.testing.assert_array_equal(neighbours.pair_correlation(dist, n_sides, 5, 4), [0.0, 5.0, 5.0, 1.0, 0.0])


def test_distances_on_a_path_and_disconnected_graph():
    """Path 0-1-2-3 plus an isolated cell 4: d(i, j) = |i - j| on the path, -1 to cell 4,
    and unreachable pairs are not counted in g."""
    rows = np.array([0, 1, 2])
    adj = sparse.csr_matrix((np.ones(3), (rows, rows + 1)), shape=(5, 5))
    dist = neighbours.topological_distances(adj + adj.T)
    assert dist.dtype == np.int64
    i, j = np.meshgrid(range(4), range(4), indexing="ij")
    np.testing.assert_array_equal(dist[:4, :4], np.abs(i - j))
    assert (dist[4, :4] == -1).all() and dist[4, 4] == 0
    labels = np.array([5, 6, 6, 5, 5])
    # pentagons {0, 3, 4}: only (0, 3) and (3, 0) are connected, at d = 3
    np.testing.assert_array_equal(neighbours.pair_correlation(dist, labels, 5, 3), [0.0, 0.0, 0.0, 2.0 / 3.0])


@pytest.mark.parametrize("n_cells, v_lumen", [(12, 1.0), (32, 0.092), (72, 5.0), (100, 8.534), (300, 100.0)])
def test_shell_adjacency_and_charge(n_cells, v_lumen):
    """On closed shells: the adjacency is exactly the junction table of Tissue.from_csr
    (independent construction), every cell has as many neighbours as sides, distances are
    symmetric with 1 exactly on the neighbours, and sum_c (6 - n_c) = 12."""
    a, b, ptr, verts = organoid_cli.spherical_shell(n_cells, v_lumen=v_lumen)
    n_sides = np.diff(ptr)
    assert neighbours.topological_charge(n_sides) == 12
    adj = neighbours.cell_adjacency(ptr, verts)
    junctions = Tissue.from_csr(a, b, ptr, verts).junctions
    pairs = {tuple(sorted(p)) for p in junctions[:, 2:].tolist()}
    r, c = adj.nonzero()
    assert {(int(x), int(y)) for x, y in zip(r, c) if x < y} == pairs
    assert len(pairs) == 3 * n_cells - 6
    np.testing.assert_array_equal(np.asarray(adj.sum(axis=1)).ravel(), n_sides)
    dist = neighbours.topological_distances(adj)
    assert np.array_equal(dist, dist.T) and (np.diag(dist) == 0).all() and dist.min() == 0
    np.testing.assert_array_equal(dist == 1, adj.toarray() == 1)


def test_polygon_counts_and_charge_by_hand():
    """n = 3, 4, 5, 6, 7, 12, 13, 16: classes n3..n12 and n13plus = 2; charge =
    3 + 2 + 1 + 0 - 1 - 6 - 7 - 10 = -18 (coefficient 6 - n: 3 for triangles, 2 for
    quadrilaterals)."""
    n_sides = np.array([3, 4, 5, 6, 7, 12, 13, 16])
    counts = polygon_counts(n_sides)
    assert list(counts) == [f"n{n}" for n in range(3, 13)] + ["n13plus"]
    assert counts == {"n3": 1, "n4": 1, "n5": 1, "n6": 1, "n7": 1, "n8": 0, "n9": 0, "n10": 0,
                      "n11": 0, "n12": 1, "n13plus": 2}
    assert neighbours.topological_charge(n_sides) == -18
    assert neighbours.topological_charge([3]) == 3 and neighbours.topological_charge([4]) == 2
