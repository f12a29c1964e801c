"""Tests of organoid_cli.model.division: cell division as a topology change (MODEL.md "Growth
and division", "Mesh"; issue 14).

Shells: spherical_shell(100) at the rescaled lumen volume v(100) = 8.534, alpha = beta =
1.2, K_cell = K_lumen = 100, dt = 1e-4.  "Relaxed" = that shell after 1000 steps with
passive T1s on and k_T1 = 0, rosettes resolved (module fixture; polygon classes 5-7).
"Varied" = the relaxed shell after 30 random divisions and 1000 more steps (classes
4-8: 6, 31, 63, 29, 1 cells), for cells of 4..8 sides.  Rosettes are opened by hand with
kernels.rosettes.start_rosette on an Integrator's arrays, as in tests/model/test_t1.py.

Measured here (2 busy cores): the whole file in 4-16 s, much of it the module
fixtures (Thomson points of the shell, relaxation); one division of a 150-cell tissue
about 0.35 ms.  Gradient against central differences (h = 1e-6) on freshly divided
tissues: worst |fd - g| / max|g| 1.5e-8 to 3.5e-8 per term (cell volume 3e-10 to
7e-10); asserted 1e-6, as tests/model/test_energy.py.  Volume of the daughters minus the
mother's: over every cell of the relaxed shell |dV| up to 2.0e-3 (median 4.8e-4,
relative to the mother at most 2.1e-3), the other cells up to 4.2e-4, the lumen up to
1.9e-4; over the 50 divisions in a row up to 2.2e-3 (mean 3.9e-4).  It is the fan
centres (see the volume test): on a shell of planar faces it is 0 to 1e-14.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from organoid_cli import Tissue, check_invariants
from organoid_cli.model.division import (
    DIVISION_IN_ROSETTE, DIVISION_OK, DIVISION_REASONS, DIVISION_TOO_MANY_SIDES, DivisionMap,
    divide_cell, division_refusal, opposite_sides,
)
from organoid_cli.model.dynamics import Integrator, Mechanics, T1Rule
from organoid_cli.model.energy import tissue_energy
from organoid_cli.model.initial import spherical_shell
from organoid_cli.kernels import rosettes as kr
from organoid_cli.kernels import t1 as kt
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.model.rearrange import junction_lengths
from organoid_cli.model.tissue import MAX_SIDES, build_junctions, cell_volumes
from conftest import TERM_PARAMS

NC = 100
V_LUMEN = rescaled_lumen_volume(NC)
ALPHA = BETA = 1.2
K_CELL = K_LUMEN = 100.0
DT = 1e-4
MECH = Mechanics(ALPHA, BETA, K_CELL, K_LUMEN, v_lumen=V_LUMEN)
FD_H = 1e-6
FD_TOL = 1e-6  # |fd - g| <= FD_TOL max|g| per term, as tests/model/test_energy.py


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------


def _clone(t: Tissue) -> Tissue:
    return Tissue(t.pos.copy(), t.rings.copy(), t.n_sides.copy(), t.junctions.copy(), t.v0_cell.copy(),
                  t.alias.copy(), t.in_rosette.copy())


def _arrays(t: Tissue):
    return [t.pos, t.rings, t.n_sides, t.junctions, t.v0_cell, t.alias, t.in_rosette]


def _same(a: Tissue, b: Tissue) -> bool:
    return all(x.shape == y.shape and x.dtype == y.dtype and np.array_equal(x, y)
               for x, y in zip(_arrays(a), _arrays(b)))


def _integrator(tissue, passive=True):
    rule = T1Rule(passive=passive, dl=0.15, split_length=5e-4, profile="constant", k0=0.0, t_max=1.0)
    return Integrator(tissue, MECH, rule, dt=DT, seed=0, t0=0.0)


def _relax(tissue, steps):
    integ = _integrator(tissue)
    assert integ.advance(steps) == (0, steps)
    integ.resolve_rosettes()
    check_invariants(tissue)
    return tissue


def _ring(t, c):
    return t.rings[c, : t.n_sides[c]]


def _check_division(old: Tissue, new: Tissue, dmap: DivisionMap, c: int, i: int, j: int) -> None:
    """Everything a division promises, checked against the old tissue."""
    nv, nc, ne = old.n_verts, old.n_cells, old.n_junctions
    n = int(old.n_sides[c])
    ring = _ring(old, c)
    check_invariants(new)
    assert (new.n_verts, new.n_cells, new.n_junctions) == (nv + 2, nc + 1, ne + 3)
    assert int(np.sum(6 - new.n_sides.astype(np.int64))) == int(np.sum(6 - old.n_sides.astype(np.int64)))
    assert np.array_equal(new.junctions, build_junctions(new.rings, new.n_sides))  # the sorted rebuild
    for arr, dtype in ((new.rings, np.int32), (new.n_sides, np.int32), (new.junctions, np.int32),
                       (new.alias, np.int32), (new.in_rosette, np.int8), (new.v0_cell, np.float64)):
        assert arr.dtype == dtype
    assert new.rings.shape == (nc + 1, old.rings.shape[1])
    p, q = nv, nv + 1
    a, b = c, nc
    assert dmap.new_vertices.tolist() == [p, q] and dmap.daughters.tolist() == [a, b]
    # daughters
    na, nb = int(new.n_sides[a]), int(new.n_sides[b])
    assert na + nb == n + 4 and na >= 3 and nb >= 3
    assert (na, nb) == (n - (j - i) + 2, j - i + 2)
    for d in (a, b):
        assert {p, q} <= set(_ring(new, d).tolist())
    # every vertex of the mother goes to exactly one daughter, except the new ones (both)
    assert sorted(set(_ring(new, a).tolist()) | set(_ring(new, b).tolist())) == sorted(ring.tolist() + [p, q])
    # positions: old rows unchanged, new rows at the midpoints, exactly
    assert np.array_equal(new.pos[:nv], old.pos[:nv])
    assert np.array_equal(new.pos[nv + 2: 2 * nv + 2], old.pos[nv:])
    assert np.array_equal(new.pos[dmap.row_map], old.pos)
    for s, v in ((i, p), (j, q)):
        x, y = int(ring[s]), int(ring[(s + 1) % n])
        assert np.array_equal(new.pos[v], 0.5 * (old.pos[x] + old.pos[y]))
        assert np.array_equal(new.pos[v + nv + 2], 0.5 * (old.pos[x + nv] + old.pos[y + nv]))
    # neighbours across the cut sides gain the new vertex between the side's ends
    for s, v, d in ((i, p, dmap.neighbours[0]), (j, q, dmap.neighbours[1])):
        x, y = int(ring[s]), int(ring[(s + 1) % n])
        rd = _ring(new, d).tolist()
        k = rd.index(v)
        assert rd[k - 1] == y and rd[(k + 1) % len(rd)] == x
    gains = np.bincount(dmap.neighbours, minlength=nc + 1)
    others = np.setdiff1d(np.arange(nc), [c])
    assert np.array_equal(new.n_sides[others], old.n_sides[others] + gains[others])
    untouched = np.setdiff1d(others, dmap.neighbours)
    assert np.array_equal(new.rings[untouched], old.rings[untouched])
    # V0
    assert new.v0_cell[a] == 1.0 and new.v0_cell[b] == 1.0
    assert np.array_equal(new.v0_cell[others], old.v0_cell[others])
    # alias and rosettes carried
    assert np.array_equal(new.alias, np.concatenate([old.alias, [p, q]]))
    # junction map: same vertex pair, cells the same up to c -> B for B's sides
    kept = np.flatnonzero(dmap.junction_map >= 0)
    assert sorted(dmap.junction_map[dmap.junction_map < 0].tolist()) == [-1, -1]
    assert set(np.flatnonzero(dmap.junction_map < 0).tolist()) == set(dmap.cut.tolist())
    assert np.unique(dmap.junction_map[kept]).size == kept.size == ne - 2
    mapped = new.junctions[dmap.junction_map[kept]]
    assert np.array_equal(mapped[:, :2], old.junctions[kept, :2])
    old_cells = old.junctions[kept, 2:]
    assert np.all((mapped[:, 2:] == old_cells) | ((old_cells == c) & (mapped[:, 2:] == b)))
    assert np.array_equal(new.in_rosette[dmap.junction_map[kept]], old.in_rosette[kept])
    # cut junctions, halves and the new junction
    for s, v, d, (h0, h1) in ((i, p, dmap.neighbours[0], dmap.halves[0]),
                              (j, q, dmap.neighbours[1], dmap.halves[1])):
        x, y = int(ring[s]), int(ring[(s + 1) % n])
        assert set(old.junctions[dmap.cut[0 if s == i else 1], :2].tolist()) == {x, y}
        assert new.junctions[h0, :2].tolist() == [x, v] and new.junctions[h1, :2].tolist() == [y, v]
        assert set(new.junctions[h0, 2:].tolist()) == {a if s == i else b, d}
        assert set(new.junctions[h1, 2:].tolist()) == {b if s == i else a, d}
    assert new.junctions[dmap.new_junction].tolist() == [p, q, a, b]
    fresh = np.concatenate([dmap.halves.ravel(), [dmap.new_junction]])
    assert np.all(new.in_rosette[fresh] == 0)
    assert np.array_equal(np.sort(np.concatenate([dmap.junction_map[kept], fresh])), np.arange(ne + 3))


def _fd_check(geom, tis, rows, n_random, seed, terms=tuple(TERM_PARAMS)):
    """Per term, central differences of the term's energy on every coordinate of ``rows``
    plus ``n_random`` random coordinates; returns the worst |fd - g| / max|g|.

    A coordinate whose difference at h = FD_H misses the tolerance is differenced again
    at h/10, and that one must meet it: near a kink of the fan (a triangle close to
    zero area) the energy's third derivative is so large that the O(h^2) error of the
    difference at 1e-6 exceeds 1e-6 max|g| although the gradient is exact (seen on the
    AMD machine of 2026-12-21, an 8-sided mother: 3.2e-7 at h = 1e-6, 1.7e-11 at 1e-7),
    while a wrong gradient misses at every h."""
    worst = 0.0
    coords = {3 * int(r) + d for r in rows for d in range(3)}
    coords.update(np.random.default_rng(seed).choice(tis.pos.size, n_random, replace=False).tolist())
    coords = np.array(sorted(coords))
    for term in terms:
        a, b, kc, kl = TERM_PARAMS[term]
        _, t_terms, g = tissue_energy(tis, a, b, kc, kl, V_LUMEN)
        if term != "lateral":
            g = g - tissue_energy(tis, *TERM_PARAMS["lateral"], V_LUMEN)[2]
        assert t_terms[term] > 0.0
        fd = geom.central_differences(tis, lambda t: tissue_energy(t, a, b, kc, kl, V_LUMEN)[1][term], coords, FD_H)
        scale = np.abs(g).max()
        assert scale > 1e-3
        err = np.abs(fd - g.ravel()[coords])
        again = err > FD_TOL * scale
        if np.any(again):
            fine = geom.central_differences(tis, lambda t: tissue_energy(t, a, b, kc, kl, V_LUMEN)[1][term],
                                            coords[again], FD_H / 10)
            err[again] = np.abs(fine - g.ravel()[coords[again]])
        assert err.max() <= FD_TOL * scale, (term, err.max(), scale, coords[np.argmax(err)])
        worst = max(worst, err.max() / scale)
    return worst


def _open_rosette(integ, e):
    """start_rosette on junction e with the integrator's rosette table (face list rebuilt)."""
    tis = integ.tissue
    code = kr.start_rosette(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.n_junctions,
                            tis.alias, tis.in_rosette, integ.cell_ros, integ.ros_e, integ.ros_cells,
                            integ.ros_t, integ.counts, int(e), integ.t + integ.rule.rosette_time)
    tis.topology_changed()
    return int(code)


def _neighbours(t, c):
    rows = (t.junctions[:, 2] == c) | (t.junctions[:, 3] == c)
    return set(t.junctions[rows, 2:].ravel().tolist()) - {c}


@pytest.fixture(scope="module")
def relaxed():
    tis = Tissue.from_csr(*spherical_shell(NC, v_lumen=V_LUMEN))
    return _relax(tis, 1000)


@pytest.fixture(scope="module")
def varied(relaxed):
    tis = _clone(relaxed)
    rng = np.random.default_rng(7)
    for _ in range(30):
        c = int(rng.integers(tis.n_cells))
        out = divide_cell(tis, c, *opposite_sides(tis.n_sides[c], rng.random(2)))
        tis = out[0]
    tis = _relax(tis, 1000)
    assert set(range(4, 9)) <= set(tis.n_sides.tolist())
    return tis


# --------------------------------------------------------------------------------------
# opposite_sides
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", range(3, 10))
def test_opposite_sides_are_opposite(n):
    """The pair is sorted, holds the first side floor(u0 n), and the other side lies
    n/2 (even n) or floor(n/2) / ceil(n/2) (odd n, u1 < 1/2 / >= 1/2) further along the
    ring; u0 just below 1 still gives side n - 1."""
    rng = np.random.default_rng(n)
    for u in [*rng.random((500, 2)), (0.0, 0.0), (np.nextafter(1.0, 0.0), np.nextafter(1.0, 0.0))]:
        i, j = opposite_sides(n, u)
        assert 0 <= i < j < n
        first = min(int(u[0] * n), n - 1)
        assert first in (i, j)
        other = j if first == i else i
        offset = (other - first) % n
        if n % 2 == 0:
            assert offset == n // 2
        else:
            assert offset == (n // 2 if u[1] < 0.5 else n // 2 + 1)
    assert opposite_sides(n, (np.nextafter(1.0, 0.0), 0.0))[1] == n - 1


def test_opposite_sides_distribution():
    """Over 20,000 seeded draws per n = 3..9: the first side is uniform and so is the
    unordered pair (n/2 pairs for even n, n for odd n) -- chi-square statistics below
    their 0.999 quantile; for odd n the two nearest-to-opposite sides are taken 50/50
    (binomial, within 4 sigma)."""
    draws = 20_000
    rng = np.random.default_rng(2024)
    for n in range(3, 10):
        u = rng.random((draws, 2))
        pairs = np.array([opposite_sides(n, x) for x in u])
        first = np.minimum((u[:, 0] * n).astype(int), n - 1)
        counts = np.bincount(first, minlength=n)
        chi2 = float(np.sum((counts - draws / n) ** 2 / (draws / n)))
        assert chi2 < stats.chi2.ppf(0.999, n - 1), (n, chi2)
        keys, pair_counts = np.unique(pairs[:, 0] * n + pairs[:, 1], return_counts=True)
        n_pairs = n // 2 if n % 2 == 0 else n
        assert keys.size == n_pairs
        chi2 = float(np.sum((pair_counts - draws / n_pairs) ** 2 / (draws / n_pairs)))
        assert chi2 < stats.chi2.ppf(0.999, n_pairs - 1), (n, chi2)
        if n % 2:
            other = np.where(pairs[:, 0] == first, pairs[:, 1], pairs[:, 0])
            floor_taken = int(np.sum((other - first) % n == n // 2))
            assert abs(floor_taken - draws / 2) <= 4 * math.sqrt(draws / 4), (n, floor_taken)


def test_opposite_sides_rejects_bad_input():
    with pytest.raises(ValueError):
        opposite_sides(2, (0.1, 0.1))
    with pytest.raises(ValueError):
        opposite_sides(6, (1.0, 0.1))
    with pytest.raises(ValueError):
        opposite_sides(6, (0.1, -0.1))


# --------------------------------------------------------------------------------------
# divide_cell: topology, positions, maps
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", range(4, 9))
def test_division_of_cells_with_4_to_8_sides_every_opposite_pair(varied, n):
    """A cell of n sides of the varied shell, divided along every pair opposite_sides can
    return (every first side, both choices for odd n): all of _check_division, and the
    input tissue is left exactly as it was."""
    c = int(np.flatnonzero(varied.n_sides == n)[0])
    before = _clone(varied)
    pairs = {opposite_sides(n, ((s + 0.5) / n, coin)) for s in range(n) for coin in (0.25, 0.75)}
    assert len(pairs) == (n // 2 if n % 2 == 0 else n)
    for i, j in sorted(pairs):
        assert division_refusal(varied, c, i, j) == DIVISION_OK
        new, dmap = divide_cell(varied, c, i, j)
        _check_division(varied, new, dmap, c, i, j)
        assert _same(varied, before)


def test_division_of_any_pair_of_sides(varied):
    """divide_cell takes any two distinct sides, not only opposite ones: adjacent sides
    (a triangle daughter), the pair (0, n - 1) that wraps around v_0, and every other
    pair of a hexagon."""
    c = int(np.flatnonzero(varied.n_sides == 6)[0])
    for i in range(6):
        for j in range(i + 1, 6):
            new, dmap = divide_cell(varied, c, i, j)
            _check_division(varied, new, dmap, c, i, j)
    for bad in ((2, 2), (3, 1), (-1, 2), (0, 6)):
        with pytest.raises(ValueError):
            divide_cell(varied, c, *bad)
    with pytest.raises(ValueError):
        divide_cell(varied, varied.n_cells, 0, 1)


def test_fifty_divisions_in_a_row(relaxed, geom):
    """50 divisions of random cells (growing mothers: V0 = 2) along random opposite sides,
    each on the tissue the last one returned: every division passes _check_division
    (check_invariants included), the volume identity sum V_c + V_lumen = V(basal) holds to
    1e-12, the counts end at Nc + 50, V + 100, E + 150, and the cell volumes change only
    through the fan centres of the faces that gained a vertex (bounds from the measured
    values, see the volume test)."""
    tis = _clone(relaxed)
    rng = np.random.default_rng(11)
    nv0, nc0, ne0 = tis.n_verts, tis.n_cells, tis.n_junctions
    worst_identity = 0.0
    dv = []
    for _ in range(50):
        c = int(rng.integers(tis.n_cells))
        i, j = opposite_sides(tis.n_sides[c], rng.random(2))
        tis.v0_cell[c] = 2.0
        vols, _ = cell_volumes(tis)
        out = divide_cell(tis, c, i, j)
        assert not isinstance(out, int), DIVISION_REASONS[out]
        new, dmap = out
        _check_division(tis, new, dmap, c, i, j)
        new_vols, _ = cell_volumes(new)
        dv.append(new_vols[c] + new_vols[-1] - vols[c])
        worst_identity = max(worst_identity, geom.volume_identity_error(new))
        tis = new
    assert (tis.n_cells, tis.n_verts, tis.n_junctions) == (nc0 + 50, nv0 + 100, ne0 + 150)
    assert worst_identity <= 1e-12, worst_identity
    dv = np.abs(dv)
    assert dv.max() < 5e-3 and dv.max() > 1e-4, dv.max()
    assert np.bincount(tis.n_sides).nonzero()[0].size >= 5  # at least five polygon classes


def test_integrator_runs_on_a_divided_tissue(relaxed):
    """The new arrays are a tissue the time loop accepts: 10 divisions, then 500 steps of
    the Integrator (passive T1s on) without a stability stop, invariants after."""
    tis = _clone(relaxed)
    rng = np.random.default_rng(5)
    for _ in range(10):
        c = int(rng.integers(tis.n_cells))
        tis = divide_cell(tis, c, *opposite_sides(tis.n_sides[c], rng.random(2)))[0]
    _relax(tis, 500)


# --------------------------------------------------------------------------------------
# energy and gradient right after a division
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [5, 6, 7, 8])
def test_gradient_exact_right_after_division(relaxed, varied, n, geom):
    """Per energy term (isolated as in tests/model/test_energy.py), central differences
    (h = 1e-6) against the exact gradient on the freshly divided tissue: every coordinate
    of the four new vertex rows and of the divided cell's (both daughters') apical and
    basal vertices and of the two neighbours that gained a side, plus 60 random
    coordinates; |fd - g| <= 1e-6 max|g|.  The mother (V0 = 2) is a cell of n sides of
    the relaxed shell (5-7) or of the varied one (8)."""
    base = relaxed if n in set(relaxed.n_sides.tolist()) else varied
    c = int(np.flatnonzero(base.n_sides == n)[0])
    tis = _clone(base)
    tis.v0_cell[c] = 2.0
    i, j = opposite_sides(n, (0.3, 0.6))
    new, dmap = divide_cell(tis, c, i, j)
    nv = new.n_verts
    verts = set()
    for cell in [*dmap.daughters, *dmap.neighbours]:
        verts.update(_ring(new, cell).tolist())
    rows = sorted(verts) + [v + nv for v in verts]
    worst = _fd_check(geom, new, rows, 60, seed=n)
    assert worst <= FD_TOL


def test_energy_jump_at_division_is_the_new_face_and_the_fan_centres(relaxed):
    """Right after a division with V0 = 2 -> 1 + 1 the energy changes by: the new lateral
    face (area > 0), the cell-volume term of the daughters (V0 = 1 each against about
    half the mother's volume), and small fan-centre changes of the faces that gained a
    vertex.  Checked: the lateral term rises by the new quad's fan area (to the
    fan-centre part, < 2 % of it), and the apical and basal terms change by less than
    1e-3 relative."""
    c = int(np.flatnonzero(relaxed.n_sides == 6)[0])
    tis = _clone(relaxed)
    tis.v0_cell[c] = 2.0
    new, dmap = divide_cell(tis, c, *opposite_sides(6, (0.1, 0.1)))
    _, t_old, _ = tissue_energy(tis, ALPHA, BETA, K_CELL, K_LUMEN, V_LUMEN)
    _, t_new, _ = tissue_energy(new, ALPHA, BETA, K_CELL, K_LUMEN, V_LUMEN)
    p, q = dmap.new_vertices
    nv = new.n_verts
    quad = new.pos[[p, q, q + nv, p + nv]]
    m = quad.mean(axis=0)
    area = 0.5 * sum(np.linalg.norm(np.cross(quad[k] - m, quad[(k + 1) % 4] - m)) for k in range(4))
    assert area > 0.1
    assert abs(t_new["lateral"] - t_old["lateral"] - area) <= 0.02 * area
    for term in ("apical", "basal"):
        assert abs(t_new[term] - t_old[term]) <= 1e-3 * t_old[term]


# --------------------------------------------------------------------------------------
# volumes
# --------------------------------------------------------------------------------------


def test_daughter_volumes_and_volume_identity(relaxed, geom):
    """V_A + V_B - V_mother over every cell of the relaxed shell (first side 0.37 n, coin
    0.6): not zero, because the faces are fans around their vertex means (MODEL.md
    "Mesh") and those move: the mother's apical and basal polygons become the daughters'
    polygons with their own means, each cut lateral quad becomes two quads with their own
    means, and on a non-planar face a different fan is a different surface.  The same
    moving means change the neighbours' volumes and the lumen.  Measured: |dV| up to
    2.0e-3 (median 4.8e-4) of mother volumes 0.985-0.988, the other cells up to 4.2e-4,
    the lumen up to 1.9e-4; asserted: max < 5e-3 and > 1e-4 (a real effect, not
    rounding), median < 1e-3, others and lumen < 5e-3.  The identity sum V_c + V_lumen =
    V(basal) (independent divergence-theorem helper) holds to 1e-12 after every division.
    The planar control is the next test."""
    vols, lumen = cell_volumes(relaxed)
    dv, d_other, d_lumen = [], [], []
    for c in range(relaxed.n_cells):
        i, j = opposite_sides(relaxed.n_sides[c], (0.37, 0.6))
        new, dmap = divide_cell(relaxed, c, i, j)
        new_vols, new_lumen = cell_volumes(new)
        dv.append(new_vols[c] + new_vols[-1] - vols[c])
        others = np.setdiff1d(np.arange(relaxed.n_cells), [c])
        d_other.append(np.abs(new_vols[others] - vols[others]).max())
        d_lumen.append(new_lumen - lumen)
        assert geom.volume_identity_error(new) <= 1e-12
    dv = np.abs(dv)
    assert 1e-4 < dv.max() < 5e-3, dv.max()
    assert np.median(dv) < 1e-3
    assert max(d_other) < 5e-3 and max(np.abs(d_lumen)) < 5e-3


def _cube_shell(s_in=0.7, s_out=1.3):
    """Cube of half-size 1: 6 square cells, apical = s_in * corners, basal = s_out *
    corners; every face planar.  Rings oriented counter-clockwise seen from outside."""
    corners = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])
    rings = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            face = np.flatnonzero(corners[:, axis] == sign)
            centre = corners[face].mean(axis=0)
            u, w = [d for d in range(3) if d != axis]
            ang = np.arctan2(corners[face, w] - centre[w], corners[face, u] - centre[u])
            ring = face[np.argsort(ang)]
            normal = np.cross(corners[ring[1]] - corners[ring[0]], corners[ring[2]] - corners[ring[1]])
            rings.append(ring if normal @ centre > 0 else ring[::-1])
    ptr = np.arange(7) * 4
    return Tissue.from_csr(s_in * corners, s_out * corners, ptr, np.concatenate(rings))


def test_planar_faces_conserve_volumes_exactly():
    """Control for the test above: on the cube shell every face is planar, so the fan of
    a face covers the same plane region whatever its centre.  Dividing a square cell
    along opposite sides then conserves every volume: V_A + V_B = V_mother and the other
    cells and the lumen unchanged, to 1e-14; the apical and basal areas are unchanged and
    the lateral term rises by exactly the new face, a trapezoid with parallel sides
    2 s_in, 2 s_out and height s_out - s_in (area 1.2)."""
    tis = _cube_shell()
    check_invariants(tis)
    vols, lumen = cell_volumes(tis)
    _, t_old, _ = tissue_energy(tis, 1.0, 1.0, 0.0, 0.0)
    for c in range(6):
        for first in range(4):
            i, j = opposite_sides(4, ((first + 0.5) / 4, 0.5))
            new, dmap = divide_cell(tis, c, i, j)
            _check_division(tis, new, dmap, c, i, j)
            new_vols, new_lumen = cell_volumes(new)
            assert abs(new_vols[c] + new_vols[-1] - vols[c]) <= 1e-14
            assert np.abs(new_vols[np.setdiff1d(np.arange(6), [c])] - np.delete(vols, c)).max() <= 1e-14
            assert abs(new_lumen - lumen) <= 1e-14
            _, t_new, _ = tissue_energy(new, 1.0, 1.0, 0.0, 0.0)
            assert t_new["apical"] == pytest.approx(t_old["apical"], rel=1e-13)
            assert t_new["basal"] == pytest.approx(t_old["basal"], rel=1e-13)
            assert t_new["lateral"] - t_old["lateral"] == pytest.approx(0.5 * (1.4 + 2.6) * 0.6, rel=1e-12)


# --------------------------------------------------------------------------------------
# refusals and open rosettes elsewhere
# --------------------------------------------------------------------------------------


def _with_rosette(relaxed):
    """The relaxed shell with one rosette open on its shortest junction that can flip;
    returns (tissue, rosette junction, its four cells)."""
    tis = _clone(relaxed)
    integ = _integrator(tis)
    for e in np.argsort(junction_lengths(tis)):
        if _open_rosette(integ, e) == kt.T1_OK:
            break
    assert integ.n_rosettes == 1
    check_invariants(tis)
    return tis, int(e), set(integ.ros_cells[0].tolist())


def test_division_touching_a_rosette_is_refused_and_changes_nothing(relaxed):
    """With a rosette open: each of its four cells, and each neighbour of them, is
    refused with DIVISION_IN_ROSETTE for every opposite pair, and divide_cell returns
    that code and leaves the tissue exactly as it was."""
    tis, e, four = _with_rosette(relaxed)
    assert DIVISION_REASONS[DIVISION_IN_ROSETTE] == "the cell or one of its neighbours is in a rosette"
    before = _clone(tis)
    near = set(four)
    for c in four:
        near |= _neighbours(tis, c)
    assert len(near) > len(four)
    for c in sorted(near):
        n = int(tis.n_sides[c])
        for s in range(n):
            i, j = opposite_sides(n, ((s + 0.5) / n, 0.2))
            assert division_refusal(tis, c, i, j) == DIVISION_IN_ROSETTE
            assert divide_cell(tis, c, i, j) == DIVISION_IN_ROSETTE
    assert _same(tis, before)
    # every cell farther away may divide
    far = [c for c in range(tis.n_cells) if c not in near]
    assert far and all(division_refusal(tis, c, 0, 2) == DIVISION_OK for c in far)


def test_division_next_to_an_open_rosette_elsewhere_keeps_it(relaxed, geom):
    """A cell two cells away from an open rosette divides: the rosette survives (its
    junction, mapped by the DivisionMap, still has the same vertex pair and in_rosette = 1;
    alias carried and the partner still on its representative), the face list leaves its
    quad out (F = 2 Nc + E - 1), the invariants hold with it open, the volume identity on
    the aliased rings to 1e-12, and the gradient is exact (central differences as above,
    the merged vertex and the hidden partner rows included: partner rows have gradient
    and finite difference exactly 0)."""
    tis, e, four = _with_rosette(relaxed)
    near = set(four)
    for c in four:
        near |= _neighbours(tis, c)
    ring_of_near = set()
    for c in near:
        ring_of_near |= _neighbours(tis, c)
    c = min(set(range(tis.n_cells)) - near, key=lambda x: (x not in ring_of_near, x))
    assert c in ring_of_near  # next to the rosette's neighbourhood, as close as allowed
    n = int(tis.n_sides[c])
    i, j = opposite_sides(n, (0.5, 0.5))
    new, dmap = divide_cell(tis, c, i, j)
    _check_division(tis, new, dmap, c, i, j)
    e_new = int(dmap.junction_map[e])
    assert e_new >= 0 and new.in_rosette[e_new] == 1 and int(new.in_rosette.sum()) == 1
    jr, kr_ = (int(x) for x in new.junctions[e_new, :2])
    assert [jr, kr_] == tis.junctions[e, :2].tolist()
    if new.alias[kr_] != jr:
        jr, kr_ = kr_, jr
    assert new.alias[kr_] == jr and int(np.sum(new.alias != np.arange(new.n_verts))) == 1
    nv = new.n_verts
    assert np.array_equal(new.pos[kr_], new.pos[jr]) and np.array_equal(new.pos[kr_ + nv], new.pos[jr + nv])
    assert new.buffers()["n_faces"] == 2 * new.n_cells + new.n_junctions - 1
    assert geom.volume_identity_error(new) <= 1e-12
    _, _, g = tissue_energy(new, ALPHA, BETA, K_CELL, K_LUMEN, V_LUMEN)
    assert np.all(g[[kr_, kr_ + nv]] == 0.0)
    verts = {jr, kr_}
    for cell in [*dmap.daughters, *dmap.neighbours]:
        verts.update(_ring(new, cell).tolist())
    rows = sorted(verts) + [v + nv for v in verts]
    assert _fd_check(geom, new, rows, 40, seed=9) <= FD_TOL


def test_refused_when_a_cell_would_exceed_the_ring_capacity(relaxed):
    """Grow one cell X to MAX_SIDES sides by dividing its neighbours along a side they
    share with X (each such division gives X one side; divide_cell takes any pair of
    sides).  Then a division of a neighbour that would cut a side of X is refused with
    DIVISION_TOO_MANY_SIDES (tissue unchanged), one that cuts no side of X is allowed, and
    X itself may divide along opposite sides but not along two adjacent ones (a daughter
    would have MAX_SIDES + 1 sides)."""
    tis = _clone(relaxed)
    x = 0
    rng = np.random.default_rng(3)
    while tis.n_sides[x] < MAX_SIDES:
        d = int(rng.choice(sorted(_neighbours(tis, x))))
        ring_d = _ring(tis, d).tolist()
        nd = len(ring_d)
        ring_x = set(_ring(tis, x).tolist())
        s = next(s for s in range(nd) if {ring_d[s], ring_d[(s + 1) % nd]} <= ring_x)  # the side shared with x
        t = (s + nd // 2) % nd
        new, dmap = divide_cell(tis, d, min(s, t), max(s, t))
        assert x in dmap.neighbours.tolist()
        tis = new
    check_invariants(tis)
    assert np.flatnonzero(tis.n_sides == MAX_SIDES).tolist() == [x]
    before = _clone(tis)
    ring_x = set(_ring(tis, x).tolist())
    refused = allowed = 0
    for d in sorted(_neighbours(tis, x)):
        ring_d = _ring(tis, d).tolist()
        nd = len(ring_d)
        shared = [s for s in range(nd) if {ring_d[s], ring_d[(s + 1) % nd]} <= ring_x]
        for s in range(nd):
            t = (s + nd // 2) % nd
            i, j = min(s, t), max(s, t)
            code = division_refusal(tis, d, i, j)
            if i in shared or j in shared:
                assert code == DIVISION_TOO_MANY_SIDES and divide_cell(tis, d, i, j) == DIVISION_TOO_MANY_SIDES
                refused += 1
            else:
                assert code == DIVISION_OK
                allowed += 1
    assert refused > 0 and allowed > 0
    assert _same(tis, before)
    assert division_refusal(tis, x, 0, 1) == DIVISION_TOO_MANY_SIDES
    assert division_refusal(tis, x, 0, MAX_SIDES - 1) == DIVISION_TOO_MANY_SIDES
    i, j = opposite_sides(MAX_SIDES, (0.0, 0.0))
    assert division_refusal(tis, x, i, j) == DIVISION_OK
    new, dmap = divide_cell(tis, x, i, j)
    _check_division(tis, new, dmap, x, i, j)
    assert new.n_sides[x] == new.n_sides[-1] == MAX_SIDES // 2 + 2
