"""Self-overlap and non-physical-cell detection (organoid_cli.analysis.overlap).

The triangle-triangle predicate is checked on hand-made triangles (crossing, disjoint,
touching at a point or along an edge, coplanar) and against an independent reference
written here: two triangles in general position intersect iff an edge of one pierces
the other (orientation determinants; in the plane: an edge pair crosses or a corner lies
inside).  Whole shapes: perfect and simulated shells are clean; a patch pushed through
the opposite wall, two shells pressed into each other, swapped apical/basal sides,
inverted, twisted and flattened cells are caught; touching shells are not.
"""
from __future__ import annotations

import numpy as np
import pytest

import organoid_cli
from organoid_cli.analysis import overlap as ov
from organoid_cli.kernels import overlap as ko
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.model.tissue import Tissue

EPS = 1e-9  # absolute tolerance of the hand-made predicate tests (unit-sized triangles)


def crosses(p, q, eps=EPS):
    p = np.asarray(p, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    return bool(ko.tri_tri_array(p, q, eps))


def crosses_any_order(p, q, eps=EPS):
    """The predicate on all corner orders and both argument orders: must all agree."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    perms = [[0, 1, 2], [1, 2, 0], [2, 0, 1], [0, 2, 1]]
    out = {crosses(p[i], q[j], eps) for i in perms for j in perms} | {crosses(q[j], p[i], eps) for i in perms
                                                                      for j in perms}
    assert len(out) == 1, "predicate depends on corner or argument order"
    return out.pop()


# --------------------------------------------------------------------------------------
# independent reference predicates (general position only)
# --------------------------------------------------------------------------------------


def _orient(a, b, c, d):
    return np.einsum("...i,...i->...", np.cross(b - a, c - a), d - a)


def _segment_pierces(s0, s1, t0, t1, t2):
    o0, o1 = _orient(t0, t1, t2, s0), _orient(t0, t1, t2, s1)
    e0, e1, e2 = _orient(s0, s1, t0, t1), _orient(s0, s1, t1, t2), _orient(s0, s1, t2, t0)
    return (o0 * o1 < 0) & (((e0 > 0) & (e1 > 0) & (e2 > 0)) | ((e0 < 0) & (e1 < 0) & (e2 < 0)))


def reference_crosses(P, Q):
    """P, Q (..., 3, 3): some edge of one triangle pierces the other."""
    hit = np.zeros(P.shape[:-2], dtype=bool)
    for i in range(3):
        j = (i + 1) % 3
        hit |= _segment_pierces(P[..., i, :], P[..., j, :], Q[..., 0, :], Q[..., 1, :], Q[..., 2, :])
        hit |= _segment_pierces(Q[..., i, :], Q[..., j, :], P[..., 0, :], P[..., 1, :], P[..., 2, :])
    return hit


def _orient2(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def reference_overlap_2d(p, q):
    """Two triangles in the plane (3, 2) overlap: two edges cross or a corner lies inside."""
    def inside(x, t):
        s = [_orient2(t[i], t[(i + 1) % 3], x) for i in range(3)]
        return all(v > 0 for v in s) or all(v < 0 for v in s)

    for i in range(3):
        a, b = p[i], p[(i + 1) % 3]
        for k in range(3):
            c, d = q[k], q[(k + 1) % 3]
            if _orient2(a, b, c) * _orient2(a, b, d) < 0 and _orient2(c, d, a) * _orient2(c, d, b) < 0:
                return True
    return any(inside(x, q) for x in p) or any(inside(x, p) for x in q)


# --------------------------------------------------------------------------------------
# the triangle-triangle predicate on hand-made triangles
# --------------------------------------------------------------------------------------

P = [(0.0, 0.0, 0.0), (2.0, 0.0, 0.0), (0.0, 2.0, 0.0)]  # in z = 0, legs along x and y


def test_crossing_triangles():
    # vertical triangle in x = 0.5 piercing P's interior
    assert crosses_any_order(P, [(0.5, 0.5, -1.0), (0.5, 0.5, 1.0), (0.5, -1.0, 0.0)])
    # crossing through P's edge region, one corner below, two above
    assert crosses_any_order(P, [(0.3, 0.3, -0.5), (1.5, 1.5, 0.5), (-1.0, 0.3, 0.5)])


def test_disjoint_triangles():
    # parallel plane above
    assert not crosses_any_order(P, [(0.0, 0.0, 1.0), (2.0, 0.0, 1.0), (0.0, 2.0, 1.0)])
    # Q crosses P's plane, but beside P: the segments on the common line do not overlap
    assert not crosses_any_order(P, [(3.0, 0.5, -1.0), (3.0, 0.5, 1.0), (3.0, -1.0, 0.0)])
    # P's plane cuts Q and Q's plane cuts P, yet the triangles miss each other
    assert not crosses_any_order(P, [(1.5, 1.5, -1.0), (1.5, 1.5, 1.0), (3.0, 3.0, 0.0)])


def test_touching_at_a_point_is_not_crossing():
    # a corner of Q on P's interior, Q above
    assert not crosses_any_order(P, [(0.5, 0.5, 0.0), (1.0, 0.5, 1.0), (0.5, 1.0, 1.0)])
    # shared corner, Q above or in a different plane through it
    assert not crosses_any_order(P, [(0.0, 0.0, 0.0), (-1.0, 0.0, 1.0), (0.0, -1.0, 1.0)])
    # a corner of P lies inside Q (Q vertical in x = 2)
    assert not crosses_any_order(P, [(2.0, -1.0, -1.0), (2.0, 1.0, -1.0), (2.0, 0.0, 1.0)])
    # a corner shared, Q's edge from it in P's plane but outside P
    assert not crosses_any_order(P, [(2.0, 0.0, 0.0), (3.0, 1.0, 0.0), (2.5, 0.5, 1.0)])
    # edges crossing at one point: Q in x = 1, y <= 0, its vertical edge through P's edge
    assert not crosses_any_order(P, [(1.0, 0.0, -1.0), (1.0, 0.0, 1.0), (1.0, -1.0, 0.0)])


def test_touching_along_an_edge_is_not_crossing():
    # an edge of Q lies in P (inside it), Q above
    assert not crosses_any_order(P, [(0.2, 0.2, 0.0), (1.0, 0.2, 0.0), (0.5, 0.5, 1.0)])
    # Q (vertical, in the plane x + y = 2 of P's hypotenuse) contains part of that edge
    assert not crosses_any_order(P, [(1.5, 0.5, -1.0), (0.5, 1.5, -1.0), (1.0, 1.0, 1.0)])
    # shared edge, folded at 90 degrees
    assert not crosses_any_order(P, [(2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (1.0, 1.0, 1.0)])


def test_penetration_tolerance():
    """A corner poking through P by less than eps touches; by more it crosses."""
    for depth, expected in ((0.1 * EPS, False), (0.9 * EPS, False), (10 * EPS, True), (1e-3, True)):
        q = [(0.5, 0.5, -depth), (1.0, 0.5, 1.0), (0.5, 1.0, 1.0)]
        assert crosses_any_order(P, q) is expected, depth


def test_coplanar_triangles():
    shifted = np.asarray(P) + (0.3, 0.3, 0.0)
    assert crosses_any_order(P, shifted)  # overlapping
    assert crosses_any_order(P, shifted + (0.0, 0.0, 0.5 * EPS))  # within eps of the plane: coplanar
    assert crosses_any_order(P, [(0.2, 0.2, 0.0), (0.6, 0.2, 0.0), (0.2, 0.6, 0.0)])  # inside P
    assert not crosses_any_order(P, np.asarray(P) + (3.0, 0.0, 0.0))  # disjoint
    assert not crosses_any_order(P, [(2.0, 0.0, 0.0), (2.0, 2.0, 0.0), (0.0, 2.0, 0.0)])  # share the hypotenuse
    assert not crosses_any_order(P, [(2.0, 0.0, 0.0), (3.0, 0.0, 0.0), (2.0, 1.0, 0.0)])  # share a corner
    assert not crosses_any_order(P, [(0.5, 0.0, 0.0), (1.5, 0.0, 0.0), (1.0, -1.0, 0.0)])  # edge on edge
    # overlapping by less than eps (edge-on-edge pushed in by eps / 10) touches
    assert not crosses_any_order(P, [(0.5, 0.1 * EPS, 0.0), (1.5, 0.1 * EPS, 0.0), (1.0, -1.0, 0.0)])
    assert crosses_any_order(P, [(0.5, 1e-3, 0.0), (1.5, 1e-3, 0.0), (1.0, -1.0, 0.0)])


def test_degenerate_triangle_never_crosses():
    needle = [(0.5, 0.5, -1.0), (0.5, 0.5, 1.0), (0.5, 0.5 + 0.1 * EPS, 0.0)]  # thinner than eps
    assert not crosses(P, needle) and not crosses(needle, P)


def test_random_pairs_match_reference():
    rng = np.random.default_rng(7)
    n = 4000
    p = rng.uniform(0.0, 1.0, (n, 3, 3))
    q = rng.uniform(0.0, 1.0, (n, 3, 3)) + rng.uniform(-0.4, 0.4, (n, 1, 3))
    ref = reference_crosses(p, q)
    mine = np.array([crosses(p[i], q[i], 1e-12) for i in range(n)])
    assert 0.05 * n < ref.sum() < 0.95 * n  # both outcomes well represented
    assert np.array_equal(mine, ref)


def test_random_coplanar_pairs_match_reference():
    rng = np.random.default_rng(11)
    hits = 0
    for _ in range(1500):
        p2 = rng.uniform(0.0, 1.0, (3, 2))
        q2 = rng.uniform(0.0, 1.0, (3, 2)) + rng.uniform(-0.6, 0.6, 2)
        # embed in a random plane
        basis, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        origin = rng.uniform(-3, 3, 3)
        p3 = origin + p2 @ basis[:2]
        q3 = origin + q2 @ basis[:2]
        expected = reference_overlap_2d(p2, q2)
        hits += expected
        assert crosses(p3, q3, 1e-12) is expected
    assert 100 < hits < 1400


# --------------------------------------------------------------------------------------
# shapes
# --------------------------------------------------------------------------------------


def _shell(n_cells, v_lumen=None):
    v = rescaled_lumen_volume(n_cells) if v_lumen is None else v_lumen
    return organoid_cli.spherical_shell(n_cells, v_lumen=v)


def _rings(cell_ptr, cell_verts):
    return [cell_verts[cell_ptr[c]: cell_ptr[c + 1]] for c in range(len(cell_ptr) - 1)]


def _assert_clean(result):
    assert result["self_overlap"] is False and result["n_intersecting_pairs"] == 0
    assert result["overlap_cells"].size == 0
    assert result["nonphysical"] is False and result["n_nonphysical_cells"] == 0
    assert result["nonphysical_cells"].size == 0 and result["nonphysical_reason"].size == 0


@pytest.mark.parametrize("n_cells,v_lumen", [(32, None), (32, 100.0), (100, None), (100, 100.0), (300, 100.0)])
def test_perfect_shell_is_clean(n_cells, v_lumen):
    shape = _shell(n_cells, v_lumen)
    res = ov.check_shape(*shape)
    _assert_clean(res)
    _assert_clean(ov.check_shape(*shape, adjacent=False))
    assert np.all(ov.nonphysical_cells(*shape) == 0)


def test_check_shape_returns_plain_numbers_and_arrays():
    res = ov.check_shape(*_shell(32))
    assert set(res) == {"self_overlap", "n_intersecting_pairs", "max_crossing_depth", "overlap_cells", "nonphysical",
                        "n_nonphysical_cells", "nonphysical_cells", "nonphysical_reason", "eps"}
    for key in ("self_overlap", "nonphysical"):
        assert type(res[key]) is bool
    for key in ("n_intersecting_pairs", "n_nonphysical_cells"):
        assert type(res[key]) is int
    for key in ("overlap_cells", "nonphysical_cells", "nonphysical_reason"):
        assert isinstance(res[key], np.ndarray) and res[key].dtype == np.int64 and res[key].ndim == 1
    assert type(res["eps"]) is float and 0 < res["eps"] < 1e-5
    assert type(res["max_crossing_depth"]) is float and res["max_crossing_depth"] == 0.0


@pytest.fixture(scope="module")
def simulated_shape():
    """Nc = 100, rescaled lumen, demo tensions, with active T1s (fresh short junctions)."""
    from organoid_cli.simulate import simulate
    from organoid_cli.model.spec import spec_from_dict

    spec = spec_from_dict({
        "model": {"n_cells": 100, "alpha": 0.7, "beta": 0.5, "lumen_rescaling": True, "v_lumen": None},
        "protocol": {"t_pre": 0.5, "t_max": 1.0},
        "activity": {"profile": "constant", "k_t1": 20.0},
        "output": {"trace_dt": 0.5, "snapshot_dt": None},
    })
    r = simulate(spec)
    assert r.status == "finished"
    return r.apical, r.basal, r.cell_ptr, r.cell_verts


def test_simulated_shape_is_clean(simulated_shape):
    _assert_clean(ov.check_shape(*simulated_shape))
    # and it really is a relaxed, non-planar shape, not the initial shell
    shell = _shell(100)
    assert not np.allclose(simulated_shape[0][: shell[0].shape[0]], shell[0])


def _pushed_patch(n_cells, shift_factor=1.0, seed=None, noise=0.0):
    """Shell with cell 'top' and its neighbours translated along the top direction by
    -shift_factor * (R_in + R_out): through the lumen into the opposite wall."""
    a, b, ptr, verts = _shell(n_cells, 100.0)
    rings = _rings(ptr, verts)
    centres = np.array([a[r].mean(axis=0) for r in rings])
    top = int(np.argmax(centres[:, 2]))
    patch = sorted(c for c in range(n_cells) if set(rings[c].tolist()) & set(rings[top].tolist()))
    moved = np.unique(np.concatenate([rings[c] for c in patch]))
    axis = centres[top] / np.linalg.norm(centres[top])
    shift = shift_factor * (np.linalg.norm(a[0]) + np.linalg.norm(b[0])) * axis
    a, b = a.copy(), b.copy()
    a[moved] -= shift
    b[moved] -= shift
    if noise:
        rng = np.random.default_rng(seed)
        a += noise * rng.standard_normal(a.shape)
        b += noise * rng.standard_normal(b.shape)
    return (a, b, ptr, verts), patch, centres


@pytest.mark.parametrize("n_cells", [100, 300])
def test_patch_pushed_through_the_opposite_wall_is_caught(n_cells):
    shape, patch, centres = _pushed_patch(n_cells)
    res = ov.check_shape(*shape)
    assert res["self_overlap"] and res["n_intersecting_pairs"] > 50
    assert set(patch) <= set(res["overlap_cells"].tolist())
    # the pushed cells cross the cells of the opposite wall, far from the patch
    inter = ov.find_self_intersections(*shape)
    z = centres[:, 2]  # before the push; the patch is at the top
    pushed_rows = np.isin(inter.cells, patch).any(axis=1)
    partners = np.setdiff1d(inter.cells[pushed_rows], patch)
    assert np.any(z[partners] < 0), "the patch should meet the opposite (lower) wall"
    # the result does not depend on where the shape sits or how it is turned
    rot, _ = np.linalg.qr(np.random.default_rng(3).standard_normal((3, 3)))
    moved = (shape[0] @ rot.T + 5.0, shape[1] @ rot.T + 5.0, shape[2], shape[3])
    res2 = ov.check_shape(*moved)
    assert res2["n_intersecting_pairs"] == res["n_intersecting_pairs"]
    assert np.array_equal(res2["overlap_cells"], res["overlap_cells"])


def _all_pairs_reference(shape, adjacent):
    """Every triangle pair of the soup by brute force with the reference predicate."""
    s = ov.triangle_soup(*shape)
    tri = s.pts[s.tris]
    ia, ib = np.triu_indices(tri.shape[0], 1)
    shared = sum((s.tris[ia, x] == s.tris[ib, y]).astype(int) for x in range(3) for y in range(3))
    hit = reference_crosses(tri[ia], tri[ib]) & ((shared == 0) | ((shared == 1) & adjacent))
    return set(zip(ia[hit].tolist(), ib[hit].tolist()))


@pytest.mark.parametrize("adjacent", [True, False])
def test_grid_search_finds_exactly_the_crossing_pairs(adjacent):
    """Pushed Nc = 32 shell with every vertex jittered (general position): the grid +
    predicate finds the same pairs as an all-pairs search with the reference predicate."""
    shape, _, _ = _pushed_patch(32, shift_factor=0.8, seed=5, noise=0.03)
    found = ov.find_self_intersections(*shape, eps=1e-10, adjacent=adjacent)
    ref = _all_pairs_reference(shape, adjacent)
    assert len(ref) > 50
    assert set(map(tuple, found.tri_pairs.tolist())) == ref
    assert len(found.tri_pairs) == len(ref)  # each pair once
    # the default tolerance only drops pairs, never adds one
    default = ov.find_self_intersections(*shape, adjacent=adjacent)
    assert set(map(tuple, default.tri_pairs.tolist())) <= ref
    assert len(default.tri_pairs) >= len(ref) - 2
    # bookkeeping: faces and owner cells of each pair
    s = ov.triangle_soup(*shape)
    assert np.array_equal(found.face_pairs, s.tri_face[found.tri_pairs])
    assert np.array_equal(found.cells[:, :2], s.fown[found.face_pairs[:, 0]])
    assert np.array_equal(found.cells[:, 2:], s.fown[found.face_pairs[:, 1]])


def _rotation(u, w):
    """Rotation matrix taking unit vector u to unit vector w (not antiparallel)."""
    v = np.cross(u, w)
    c = float(np.dot(u, w))
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


def _two_shells(gap):
    """Shell A and a copy B whose basal vertex 0 sits at ``gap`` outside the barycentre
    of a basal fan triangle of A's cell 0 (gap < 0: pressed in), B outside A.  B is a
    sphere-inscribed shell touching that plane only with vertex 0."""
    a, b, ptr, verts = _shell(32, 100.0)
    nv = a.shape[0]
    ring = verts[ptr[0]: ptr[1]]
    m = b[ring].mean(axis=0)
    q0, q1 = b[ring[0]], b[ring[1]]
    x = (m + q0 + q1) / 3.0
    normal = np.cross(q0 - m, q1 - m)
    normal /= np.linalg.norm(normal)
    rot = _rotation(b[0] / np.linalg.norm(b[0]), -normal)
    a2, b2 = a @ rot.T, b @ rot.T
    shift = x + gap * normal - b2[0]
    a2, b2 = a2 + shift, b2 + shift
    cells_b = [c + 32 for c in range(32) if 0 in verts[ptr[c]: ptr[c + 1]]]
    return (np.vstack([a, a2]), np.vstack([b, b2]), np.r_[ptr, ptr[1:] + ptr[-1]], np.r_[verts, verts + nv]), cells_b


def test_touching_shells_are_not_flagged_pressed_shells_are():
    shape, cells_b = _two_shells(0.0)
    res = ov.check_shape(*shape)
    _assert_clean(res)  # touching at a point
    eps = res["eps"]
    _assert_clean(ov.check_shape(*_two_shells(1e-3)[0]))  # a gap
    _assert_clean(ov.check_shape(*_two_shells(-0.5 * eps)[0]))  # pressed in by less than eps
    for depth in (10 * eps, 1e-3):
        res = ov.check_shape(*_two_shells(-depth)[0])
        assert res["self_overlap"]
        assert res["overlap_cells"].tolist() == sorted([0] + cells_b)
        assert not res["nonphysical"]


@pytest.mark.parametrize("depth", [1e-5, 1e-3, 1e-2, 5e-2])
def test_crossing_depth_is_how_far_the_shell_is_pressed_in(depth):
    """A vertex of shell B pressed ``depth`` through a face of shell A: the deepest
    crossing pair is that deep (to rounding), in units of the mean edge length."""
    shape, _ = _two_shells(-depth)
    s = ov.triangle_soup(*shape)
    res = ov.check_shape(*shape)
    assert res["max_crossing_depth"] * s.mean_edge == pytest.approx(depth, rel=1e-9)
    depths = ov.crossing_depths(s, ov.soup_intersections(s, ov.EPS_REL, True))
    assert depths.shape == (res["n_intersecting_pairs"],) and np.all(depths >= 0)


@pytest.fixture(scope="module")
def shell100():
    a, b, ptr, verts = _shell(100, 100.0)
    t = Tissue.from_csr(a, b, ptr, verts)
    return a, b, ptr, verts, t.junctions


def _neighbours(junctions, c):
    j = junctions
    return set(j[j[:, 2] == c, 3].tolist()) | set(j[j[:, 3] == c, 2].tolist())


@pytest.mark.parametrize("how", ["swap", "apical_outward"])
def test_swapped_apical_and_basal_sides_are_non_physical(shell100, how):
    a, b, ptr, verts, junctions = shell100
    c = 7
    ring = verts[ptr[c]: ptr[c + 1]]
    a2, b2 = a.copy(), b.copy()
    if how == "swap":
        a2[ring], b2[ring] = b[ring], a[ring]
    else:  # apical pushed outward past basal
        a2[ring] = b[ring] + 0.3 * (b[ring] - a[ring])
    flags = ov.nonphysical_cells(a2, b2, ptr, verts)
    assert flags[c] & ov.APICAL_BASAL_SWAPPED and flags[c] & ov.NEGATIVE_VOLUME
    assert "apical_basal_swapped" in ov.reason_names(flags[c])
    # the neighbours now have two corners of their apical face outside their basal face:
    # apical and basal faces cross
    nbrs = sorted(_neighbours(junctions, c))
    assert len(nbrs) == len(ring)
    assert all(flags[n] & ov.APICAL_BASAL_CROSSING for n in nbrs)
    res = ov.check_shape(a2, b2, ptr, verts)
    assert res["nonphysical"] and c in res["nonphysical_cells"]
    assert res["nonphysical_reason"][res["nonphysical_cells"].tolist().index(c)] == flags[c]
    assert set(nbrs) <= set(res["overlap_cells"].tolist())
    # far cells stay sound
    assert np.count_nonzero(flags) == 1 + len(nbrs)


def test_inverted_lateral_face_is_flagged(shell100):
    """A junction's lateral face pushed through its left cell's centre: that cell is
    flagged lateral_inverted, the only flags are on cells whose rings hold the two moved
    vertices (a cell at an end of the junction may invert a lateral face of its own:
    whether it does depends on the shell's geometry, which differs in the last digits
    between CPUs -- on the AMD machine of 2026-12-21 one end cell is flagged too), and the
    shape self-overlaps."""
    a, b, ptr, verts, junctions = shell100
    c = 7
    j, k, left, right = junctions[np.flatnonzero(junctions[:, 2] == c)[0]]
    ring = verts[ptr[left]: ptr[left + 1]]
    centre = 0.5 * (a[ring].mean(axis=0) + b[ring].mean(axis=0))
    face = 0.25 * (a[j] + a[k] + b[j] + b[k])
    a2, b2 = a.copy(), b.copy()
    d = 1.5 * (centre - face)  # move the junction's lateral face through the cell's centre
    a2[[j, k]] += d
    b2[[j, k]] += d
    flags = ov.nonphysical_cells(a2, b2, ptr, verts)
    assert flags[left] == ov.LATERAL_INVERTED
    assert ov.reason_names(flags[left]) == ["lateral_inverted"]
    touching = {cell for cell in range(len(ptr) - 1) if {j, k} & set(verts[ptr[cell]: ptr[cell + 1]].tolist())}
    assert set(np.flatnonzero(flags).tolist()) <= touching
    assert all(ov.reason_names(flags[cell]) == ["lateral_inverted"] for cell in np.flatnonzero(flags))
    assert ov.check_shape(a2, b2, ptr, verts)["self_overlap"]


def test_twisted_lateral_face_is_flagged(shell100):
    a, b, ptr, verts, junctions = shell100
    j, k, left, right = junctions[10]
    b2 = b.copy()
    b2[[j, k]] = b[[k, j]]  # basal edge reversed against the apical one: a bow-tie quad
    flags = ov.nonphysical_cells(a, b2, ptr, verts)
    assert flags[left] & ov.LATERAL_TWISTED and flags[right] & ov.LATERAL_TWISTED
    assert np.count_nonzero(flags & ov.LATERAL_TWISTED) == 2


def test_collapsed_edge_is_not_twisted(shell100):
    # an apical edge shrunk to a point (within the tolerance eps * mean edge) has no
    # direction: its quad is a triangle, sound, whichever way rounding leaves the edge;
    # just above the tolerance the reversed edge is a bow-tie again
    a, b, ptr, verts, junctions = shell100
    j, k, left, right = junctions[10]
    mid = 0.5 * (a[j] + a[k])
    mean_edge = ov.triangle_soup(a, b, ptr, verts).mean_edge
    for offset, twisted in ((0.4e-6, False), (3.0e-6, True)):
        a2 = a.copy()
        a2[j] = mid + offset * mean_edge * (a[k] - a[j]) / np.linalg.norm(a[k] - a[j])  # j past k: reversed
        a2[k] = mid
        flags = ov.nonphysical_cells(a2, b, ptr, verts)
        assert bool(flags[left] & ov.LATERAL_TWISTED) == twisted
        assert bool(flags[right] & ov.LATERAL_TWISTED) == twisted


def test_flattened_cell_has_tiny_volume(shell100):
    a, b, ptr, verts, _ = shell100
    c = 7
    ring = verts[ptr[c]: ptr[c + 1]]
    b2 = b.copy()
    b2[ring] = a[ring] + 0.05 * (b[ring] - a[ring])  # basal face pulled down to 5 % of the height
    flags = ov.nonphysical_cells(a, b2, ptr, verts)
    assert flags[c] == ov.TINY_VOLUME
    assert np.count_nonzero(flags) == 1
    assert not ov.nonphysical_cells(a, b2, ptr, verts, min_volume=0.01)[c]
    assert not ov.check_shape(a, b2, ptr, verts)["self_overlap"]
