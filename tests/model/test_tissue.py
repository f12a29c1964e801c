"""Tests of organoid_cli.model.tissue (Tissue, check_invariants) and organoid_cli.model.rearrange
(T1 swaps, short-junction resolution).  MODEL.md "Mesh", "T1 transitions".

Shells: spherical_shell(n) with the default v_lumen = 100 for the invariant checks and
the rescaled lumen volume for Nc = 100 T1 tests (shape does not matter there).
"""
from __future__ import annotations

import numpy as np
import pytest

import organoid_cli
from organoid_cli import Tissue, TissueInvariantError, check_invariants
from organoid_cli.kernels import t1 as kt
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.model.tissue import build_junctions, cell_volumes
from organoid_cli.model.rearrange import junction_lengths, resolve_short_junctions, t1

V_LUMEN_100 = rescaled_lumen_volume(100)


def _tissue(n_cells, v_lumen=100.0):
    return Tissue.from_csr(*organoid_cli.spherical_shell(n_cells, v_lumen=v_lumen))


def _rings(tissue):
    return [tissue.rings[c, : tissue.n_sides[c]].tolist() for c in range(tissue.n_cells)]


def _canonical(rings, relabel=None):
    """Set of rings as cyclic sequences (each rotated to start at its smallest vertex),
    optionally after renaming vertices by ``relabel``."""
    out = set()
    for r in rings:
        r = [relabel.get(v, v) for v in r] if relabel else list(r)
        i = r.index(min(r))
        out.add(tuple(r[i:] + r[:i]))
    return out


def _cells_at(tissue, v):
    return {c for c in range(tissue.n_cells) if v in tissue.rings[c, : tissue.n_sides[c]]}


def _state(tissue):
    return (tissue.pos.copy(), tissue.rings.copy(), tissue.n_sides.copy(), tissue.junctions.copy())


def _same_state(tissue, state):
    return all(np.array_equal(x, y) for x, y in zip(_state(tissue), state))


# --------------------------------------------------------------------------------------
# 1. valid shells, CSR round trip
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("n_cells", [12, 32, 100, 300])
def test_shell_passes_invariants_and_csr_round_trips(geom, n_cells):
    a, b, ptr, verts = organoid_cli.spherical_shell(n_cells)
    tissue = Tissue.from_csr(a, b, ptr, verts)
    check_invariants(tissue)
    assert tissue.n_verts == 2 * n_cells - 4
    assert tissue.n_junctions == 3 * n_cells - 6
    assert geom.sides_balance(tissue.n_sides) == 12
    a2, b2, ptr2, verts2 = tissue.to_csr()
    assert np.array_equal(a2, a) and np.array_equal(b2, b)
    assert np.array_equal(ptr2, ptr) and np.array_equal(verts2, verts)
    assert ptr2.dtype == np.int64 and verts2.dtype == np.int64
    # a second trip gives the same tissue arrays
    t2 = Tissue.from_csr(a2, b2, ptr2, verts2)
    for name in ("pos", "rings", "n_sides", "junctions", "v0_cell"):
        assert np.array_equal(getattr(t2, name), getattr(tissue, name)), name
    # every junction row: j < k, j -> k in left, k -> j in right
    for j, k, left, right in tissue.junctions.tolist():
        assert j < k and left != right
        for c, (x, y) in ((left, (j, k)), (right, (k, j))):
            r = tissue.rings[c, : tissue.n_sides[c]].tolist()
            assert r[(r.index(x) + 1) % len(r)] == y


# --------------------------------------------------------------------------------------
# 2. check_invariants catches broken tissues
# --------------------------------------------------------------------------------------


@pytest.fixture
def shell100():
    tissue = _tissue(100)
    check_invariants(tissue)  # positive control: every case below starts valid
    return tissue


def test_catches_repeated_vertex(shell100):
    c = 7
    shell100.rings[c, 2] = shell100.rings[c, 0]
    with pytest.raises(TissueInvariantError, match="repeats a vertex"):
        check_invariants(shell100)


def test_catches_one_flipped_ring(shell100):
    c = 11
    n = shell100.n_sides[c]
    shell100.rings[c, :n] = shell100.rings[c, :n][::-1].copy()
    with pytest.raises(TissueInvariantError, match="occurs in cells"):
        check_invariants(shell100)
    a, b, ptr, verts = shell100.to_csr()
    with pytest.raises(TissueInvariantError):
        Tissue.from_csr(a, b, ptr, verts)


def test_catches_missing_cell(shell100):
    t = shell100
    keep = np.arange(1, t.n_cells)
    rows = [q for q in range(t.n_junctions) if 0 not in t.junctions[q, 2:]]
    junc = t.junctions[rows].copy()
    junc[:, 2:] -= 1
    open_tissue = Tissue(t.pos.copy(), t.rings[keep].copy(), t.n_sides[keep].copy(), junc, t.v0_cell[keep].copy())
    with pytest.raises(TissueInvariantError, match="not closed"):
        check_invariants(open_tissue)
    a, b, ptr, verts = t.to_csr()
    with pytest.raises(TissueInvariantError, match="not closed"):
        Tissue.from_csr(a, b, ptr[1:] - ptr[1], verts[ptr[1]:])


def test_catches_inverted_shell_reversed_rings(shell100):
    a, b, ptr, verts = shell100.to_csr()
    rev = np.concatenate([verts[ptr[c]: ptr[c + 1]][::-1] for c in range(len(ptr) - 1)])
    inverted = Tissue.from_csr(a, b, ptr, rev)  # a consistent surface, oriented inward
    with pytest.raises(TissueInvariantError, match="oriented inward"):
        check_invariants(inverted)
    check_invariants(inverted, check_volumes=False)  # only the orientation is wrong


def test_catches_inverted_shell_edited_in_place_after_a_check(shell100):
    """The same inversion done in place on a tissue that was already checked (so its
    face list is cached): check_invariants validates the arrays it is given, so it must
    not trust the face list derived from their previous contents."""
    t = shell100  # the fixture ran check_invariants: face list built and cached
    for c in range(t.n_cells):
        n = t.n_sides[c]
        t.rings[c, :n] = t.rings[c, :n][::-1].copy()
    t.junctions[:] = build_junctions(t.rings, t.n_sides)
    with pytest.raises(TissueInvariantError, match="oriented inward"):
        check_invariants(t)


def test_catches_inverted_shell_swapped_layers(shell100):
    a, b, ptr, verts = shell100.to_csr()
    swapped = Tissue.from_csr(b, a, ptr, verts)  # apical outside basal: every cell inside out
    with pytest.raises(TissueInvariantError, match="non-positive volume"):
        check_invariants(swapped)


def test_catches_negative_cell_volume(shell100):
    t = shell100
    c = 5
    ring = t.rings[c, : t.n_sides[c]]
    nv = t.n_verts
    # basal vertices of cell c pulled to 0.3 of the apical radius: well inside the lumen
    t.pos[nv + ring] = 0.3 * t.pos[ring]
    t.topology_changed()
    vols, lumen = cell_volumes(t)
    assert vols[c] < 0.0 and lumen > 0.0
    with pytest.raises(TissueInvariantError, match="non-positive volume"):
        check_invariants(t)


def test_catches_junction_table_inconsistent_with_rings(shell100):
    t = shell100
    t.junctions[3, 2], t.junctions[3, 3] = t.junctions[3, 3], t.junctions[3, 2]  # left/right exchanged
    with pytest.raises(TissueInvariantError, match="junction table"):
        check_invariants(t)


def test_catches_junction_table_wrong_vertex(shell100):
    t = shell100
    j, k = t.junctions[0, :2]
    other = next(v for v in range(t.n_verts) if v not in (j, k))
    t.junctions[0, 1] = other
    with pytest.raises(TissueInvariantError, match="junction table"):
        check_invariants(t)


def test_catches_stale_ring_entries_and_nonfinite_positions(shell100):
    t = shell100
    c = int(np.argmin(t.n_sides))
    t.rings[c, t.n_sides[c]] = 0
    with pytest.raises(TissueInvariantError, match="stale"):
        check_invariants(t)
    t.rings[c, t.n_sides[c]] = -1
    check_invariants(t)
    t.pos[3, 1] = np.nan
    with pytest.raises(TissueInvariantError, match="finite"):
        check_invariants(t)


# --------------------------------------------------------------------------------------
# 3. T1 storm without moving vertices
# --------------------------------------------------------------------------------------


def test_t1_storm_keeps_invariants(geom):
    """2000 accepted T1s on random junctions (seed 3) of an Nc = 100 shell, positions
    untouched.  After each swap: L, R lost exactly one side, C, D gained one, no other
    cell changed, the swapped row still joins the same two vertices and now separates
    C and D.  A refused swap changed nothing, and code 1 means L or R had 3 sides.
    Every 100 swaps and at the end: check_invariants(check_volumes=False), E unchanged,
    sum (6 - n) = 12, sum V_c + V_lumen = basal-enclosed volume (1e-10 relative)."""
    tissue = _tissue(100, V_LUMEN_100)
    n_junctions = tissue.n_junctions
    rng = np.random.default_rng(3)
    accepted = attempts = 0
    refused = {}
    while accepted < 2000:
        attempts += 1
        assert attempts < 6000, f"only {accepted} of {attempts} swaps accepted ({refused})"
        e = int(rng.integers(n_junctions))
        j, k, L, R = (int(x) for x in tissue.junctions[e])
        (C,) = _cells_at(tissue, j) - {L, R}
        (D,) = _cells_at(tissue, k) - {L, R}
        before = _state(tissue)
        sides = tissue.n_sides.copy()
        code = t1(tissue, e)
        if code != kt.T1_OK:
            refused[code] = refused.get(code, 0) + 1
            assert _same_state(tissue, before), f"refused swap (code {code}) changed the tissue"
            if code == kt.T1_FORBIDDEN_SIDES:
                assert min(sides[L], sides[R]) == 3
            else:
                assert min(sides[L], sides[R]) > 3
            continue
        accepted += 1
        assert min(sides[L], sides[R]) > 3
        change = tissue.n_sides.astype(int) - sides
        expected = np.zeros_like(change)
        expected[[L, R]] = -1
        expected[[C, D]] = +1
        assert np.array_equal(change, expected), (e, L, R, C, D)
        assert {int(x) for x in tissue.junctions[e, :2]} == {j, k}
        assert {int(x) for x in tissue.junctions[e, 2:]} == {C, D}
        assert np.array_equal(tissue.pos, before[0])
        if accepted % 100 == 0:
            check_invariants(tissue, check_volumes=False)
            assert tissue.n_junctions == n_junctions == tissue.junctions.shape[0]
            assert geom.sides_balance(tissue.n_sides) == 12
            assert geom.volume_identity_error(tissue) <= 1e-10
    check_invariants(tissue, check_volumes=False)
    assert geom.sides_balance(tissue.n_sides) == 12
    assert geom.volume_identity_error(tissue) <= 1e-10
    # the storm really exercised the refusal path and reshaped the side distribution
    assert refused.get(kt.T1_FORBIDDEN_SIDES, 0) > 0
    assert tissue.n_sides.min() == 3 and tissue.n_sides.max() >= 9


def test_t1_refused_when_a_losing_cell_has_three_sides(geom):
    """Nc = 12 (all pentagons): two T1s on junctions of cell 0 leave it a triangle; a T1
    on any of its three junctions then returns T1_FORBIDDEN_SIDES and changes nothing."""
    tissue = _tissue(12, 1.0)
    target = 0
    for _ in range(2):
        e = next(q for q in range(tissue.n_junctions)
                 if target in tissue.junctions[q, 2:] and min(tissue.n_sides[tissue.junctions[q, 2:]]) > 3)
        assert t1(tissue, e) == kt.T1_OK
    assert tissue.n_sides[target] == 3
    check_invariants(tissue, check_volumes=False)
    rows = [q for q in range(tissue.n_junctions) if target in tissue.junctions[q, 2:]]
    assert len(rows) == 3
    for e in rows:
        before = _state(tissue)
        assert t1(tissue, e) == kt.T1_FORBIDDEN_SIDES
        assert t1(tissue, e, separation=0.0005) == kt.T1_FORBIDDEN_SIDES
        assert _same_state(tissue, before)


# --------------------------------------------------------------------------------------
# 4. T1 with a separation; swap back
# --------------------------------------------------------------------------------------


def _face_centroid(points, ring):
    return points[np.asarray(ring)].mean(axis=0)


def test_t1_with_separation_places_new_junction():
    """Nc = 100 shell, the longest junction between two hexagons: after
    t1(e, separation=0.0005) the new junction has apical and basal length 0.0005
    (1e-12 absolute), both pairs are centred on the old midpoints (1e-12), and they are
    perpendicular to the apico-basal axis (basal midpoint - apical midpoint),
    |cos| < 1e-9; j (kept by L) is on L's side: the pair points along the projection
    of (centroid R - centroid L) (cos > 1 - 1e-9), the centroids taken over the new
    rings of L and R at the positions before the split (what ``split_pair`` uses).  Then the swap back of the same row
    gives the original topology: rings as sets of cyclic sequences are the original ones
    once the two vertex labels j and k are exchanged (a T1 done twice is the edge turned
    by 180 degrees, which exchanges the roles of its two ends)."""
    tissue = _tissue(100, V_LUMEN_100)
    nv = tissue.n_verts
    hexes = [q for q in range(tissue.n_junctions) if np.all(tissue.n_sides[tissue.junctions[q, 2:]] == 6)]
    lengths = junction_lengths(tissue)
    e = max(hexes, key=lambda q: lengths[q])
    j, k, L, R = (int(x) for x in tissue.junctions[e])
    rings0 = _rings(tissue)
    mid_a = 0.5 * (tissue.pos[j] + tissue.pos[k])
    mid_b = 0.5 * (tissue.pos[nv + j] + tissue.pos[nv + k])
    pos0 = tissue.pos.copy()
    assert t1(tissue, e, separation=0.0005) == kt.T1_OK
    check_invariants(tissue)
    assert {int(x) for x in tissue.junctions[e, :2]} == {j, k}
    assert L in _cells_at(tissue, j) and R in _cells_at(tissue, k)
    a_j, a_k = tissue.pos[j], tissue.pos[k]
    b_j, b_k = tissue.pos[nv + j], tissue.pos[nv + k]
    assert abs(np.linalg.norm(a_k - a_j) - 0.0005) <= 1e-12
    assert abs(np.linalg.norm(b_k - b_j) - 0.0005) <= 1e-12
    assert np.abs(0.5 * (a_j + a_k) - mid_a).max() <= 1e-12
    assert np.abs(0.5 * (b_j + b_k) - mid_b).max() <= 1e-12
    axis = 0.5 * (b_j + b_k) - 0.5 * (a_j + a_k)
    axis /= np.linalg.norm(axis)
    for d, off in ((a_k - a_j, 0), (b_k - b_j, nv)):
        d = d / np.linalg.norm(d)
        assert abs(d @ axis) < 1e-9
        lr = (_face_centroid(pos0, tissue.rings[R, : tissue.n_sides[R]] + off)
              - _face_centroid(pos0, tissue.rings[L, : tissue.n_sides[L]] + off))
        lr -= (lr @ axis) * axis
        assert d @ lr / np.linalg.norm(lr) > 1.0 - 1e-9
    assert junction_lengths(tissue)[e] == pytest.approx(0.0005, abs=1e-12)
    # swap back
    assert t1(tissue, e) == kt.T1_OK
    check_invariants(tissue, check_volumes=False)
    assert np.array_equal(tissue.n_sides, np.array([len(r) for r in rings0]))
    assert _canonical(_rings(tissue), relabel={j: k, k: j}) == _canonical(rings0)
    assert {int(x) for x in tissue.junctions[e, 2:]} == {L, R}


# --------------------------------------------------------------------------------------
# 5. resolve_short_junctions
# --------------------------------------------------------------------------------------


def test_resolve_short_junctions():
    """Nc = 100 shell (shortest junction 0.088): junction 20 squeezed to l = 1e-4 (both
    pairs moved symmetrically toward their midpoints); resolve_short_junctions(0.05)
    flips at least once, leaves every junction >= 0.05, the tissue valid (with volumes)
    and the flipped junction 2 * 0.05 long."""
    tissue = _tissue(100, V_LUMEN_100)
    nv = tissue.n_verts
    assert junction_lengths(tissue).min() > 0.05
    e = 20
    j, k = (int(x) for x in tissue.junctions[e, :2])
    for off in (0, nv):
        m = 0.5 * (tissue.pos[j + off] + tissue.pos[k + off])
        d = tissue.pos[k + off] - tissue.pos[j + off]
        d /= np.linalg.norm(d)
        tissue.pos[j + off] = m - 0.5e-4 * d
        tissue.pos[k + off] = m + 0.5e-4 * d
    assert junction_lengths(tissue)[e] == pytest.approx(1e-4, rel=1e-6)
    check_invariants(tissue)
    sides0 = tissue.n_sides.copy()
    flips = resolve_short_junctions(tissue, 0.05)
    assert flips >= 1
    lengths = junction_lengths(tissue)
    assert lengths.min() >= 0.05
    assert lengths[e] == pytest.approx(0.1, abs=1e-12)
    assert not np.array_equal(tissue.n_sides, sides0)
    check_invariants(tissue)


def test_resolve_short_junctions_nothing_to_do():
    tissue = _tissue(100, V_LUMEN_100)
    before = _state(tissue)
    assert resolve_short_junctions(tissue, 0.05) == 0
    assert _same_state(tissue, before)
