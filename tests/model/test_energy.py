"""Tests of organoid_cli.model.energy (and kernels.mechanics): energy terms, exact gradient,
fan-triangle areas and volumes (MODEL.md "Mesh", "Energy").

Shells: spherical_shell(12, v_lumen=1.0) (rescaling has no solution below Nc = 22; any
positive v_lumen is fine for an energy test), spherical_shell(100) at the rescaled lumen
volume 8.534, spherical_shell(300, 100).  "Perturbed" = every coordinate moved by an
independent N(0, 0.05^2) draw with seed 1 (conftest.perturbed_shell).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import organoid_cli
from organoid_cli import Tissue, check_invariants, energy_and_gradient
from organoid_cli.model.energy import ENERGY_TERMS
from organoid_cli.model.protocol import rescaled_lumen_volume, shell_radii
from conftest import TERM_PARAMS

V_LUMEN_100 = rescaled_lumen_volume(100)



def _energy(x, nv, ptr, verts, params, v_lumen, face_centre="vertex_mean"):
    alpha, beta, k_cell, k_lumen = params
    w, terms, ga, gb = energy_and_gradient(x[:nv], x[nv:], ptr, verts, alpha, beta,
                                           k_cell, k_lumen, v_lumen, face_centre=face_centre)
    return w, terms, np.vstack([ga, gb])


# --------------------------------------------------------------------------------------
# 1. finite differences, term by term
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("face_centre", ["vertex_mean", "perimeter"])
@pytest.mark.parametrize("n_cells, v_lumen, n_coords", [(12, 1.0, None), (100, V_LUMEN_100, 100)])
@pytest.mark.parametrize("term", list(TERM_PARAMS))
def test_gradient_matches_central_differences_per_term(geom, n_cells, v_lumen, n_coords, term, face_centre):
    """|fd - analytic| <= 1e-6 max|analytic| for the isolated term, h = 1e-6, with either
    fan centre (model.face_centre: the vertex mean, or the perimeter-weighted centre whose
    gradient runs through dc/dp).

    The analytic gradient of a term is (gradient with only that term's parameter on)
    minus (gradient with alpha = beta = K = 0, i.e. the lateral term alone); the finite
    difference is taken of the term's own energy ``terms[term]``.  Nc = 12: all 6V
    coordinates; Nc = 100: 100 random coordinates (seed 2).
    """
    a, b, ptr, verts = geom.perturbed_shell(n_cells, v_lumen)
    nv = a.shape[0]
    x = np.vstack([a, b])
    params = TERM_PARAMS[term]
    _, terms, g = _energy(x, nv, ptr, verts, params, v_lumen, face_centre)
    if term != "lateral":
        g = g - _energy(x, nv, ptr, verts, TERM_PARAMS["lateral"], v_lumen, face_centre)[2]
    assert terms[term] > 0.0
    idx = np.arange(x.size) if n_coords is None else np.random.default_rng(2).choice(x.size, n_coords, replace=False)
    h = 1e-6
    fd = np.empty(idx.size)
    for q, i in enumerate(idx):
        xp = x.copy()
        xm = x.copy()
        xp.flat[i] += h
        xm.flat[i] -= h
        fd[q] = (_energy(xp, nv, ptr, verts, params, v_lumen, face_centre)[1][term]
                 - _energy(xm, nv, ptr, verts, params, v_lumen, face_centre)[1][term]) / (2 * h)
    scale = np.abs(g).max()
    assert scale > 1e-3  # the term really has a gradient here
    err = np.abs(fd - g.ravel()[idx])
    assert err.max() <= 1e-6 * scale, (term, err.max(), scale, idx[np.argmax(err)])


def test_total_energy_is_sum_of_terms_and_gradient_is_sum_of_term_gradients(geom):
    """w = sum of the five terms; grad(all on) = sum of isolated term gradients (1e-12 rel)."""
    a, b, ptr, verts = geom.perturbed_shell(100, V_LUMEN_100)
    nv = a.shape[0]
    x = np.vstack([a, b])
    w, terms, g = _energy(x, nv, ptr, verts, (1.3, 0.8, 100.0, 100.0), V_LUMEN_100)
    assert w == pytest.approx(sum(terms[k] for k in TERM_PARAMS), rel=1e-13)
    g_lat = _energy(x, nv, ptr, verts, TERM_PARAMS["lateral"], V_LUMEN_100)[2]
    g_sum = g_lat.copy()
    for term, params in TERM_PARAMS.items():
        if term != "lateral":
            g_sum += _energy(x, nv, ptr, verts, params, V_LUMEN_100)[2] - g_lat
    assert np.abs(g - g_sum).max() <= 1e-12 * np.abs(g).max()


def test_gradient_matches_central_differences_on_rings_of_every_size():
    """Rings of 3 to 9 sides: sizes 4 to 7 take the fixed-size gradient passes
    (kernels.mechanics._gradient_fixed), 3, 8 and 9 the run-time-size one
    (_gradient_any), which the relaxed shells of the other tests never reach.

    The 100-cell shell (coordinates perturbed by N(0, 0.03^2), seed 4) after random T1s
    (topology.t1, split 0.1, junctions drawn with seed 3) until it has cells of 3, 7, 8
    and 9 sides; the full energy (alpha 1.3, beta 0.8, K_cell = K_lumen = 100): central
    differences, h = 1e-6, on every coordinate of every vertex of those cells (apical
    and basal) match the analytic gradient to 1e-6 of its largest entry.
    """
    from organoid_cli.model.rearrange import t1

    a, b, ptr, verts = organoid_cli.spherical_shell(100, v_lumen=V_LUMEN_100)
    rng = np.random.default_rng(4)
    tissue = Tissue.from_csr(a + 0.03 * rng.standard_normal(a.shape), b + 0.03 * rng.standard_normal(b.shape),
                             ptr, verts)
    pick = np.random.default_rng(3)
    wanted = {3, 7, 8, 9}
    for _ in range(2000):
        if wanted <= set(tissue.n_sides.tolist()):
            break
        t1(tissue, int(pick.integers(tissue.n_junctions)), separation=0.1)
    sizes = set(tissue.n_sides.tolist())
    assert wanted <= sizes, sizes
    check_invariants(tissue, check_volumes=False)
    nv = tissue.n_verts
    _, _, ptr, verts = tissue.to_csr()
    x = tissue.pos.copy()
    params = (1.3, 0.8, 100.0, 100.0)
    _, _, g = _energy(x, nv, ptr, verts, params, V_LUMEN_100)
    cells = np.flatnonzero(np.isin(tissue.n_sides, sorted(wanted)))
    rows = np.unique(np.concatenate([tissue.rings[c, : tissue.n_sides[c]] for c in cells]))
    rows = np.concatenate([rows, rows + nv])
    h = 1e-6
    err = 0.0
    for r in rows:
        for d in range(3):
            xp = x.copy()
            xm = x.copy()
            xp[r, d] += h
            xm[r, d] -= h
            fd = (_energy(xp, nv, ptr, verts, params, V_LUMEN_100)[0]
                  - _energy(xm, nv, ptr, verts, params, V_LUMEN_100)[0]) / (2 * h)
            err = max(err, abs(fd - g[r, d]))
    assert err <= 1e-6 * np.abs(g).max(), (err, np.abs(g).max())


# --------------------------------------------------------------------------------------
# 2. volumes: sum of cells + lumen = basal enclosed volume
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("n_cells, v_lumen, sigma", [(12, 1.0, 0.2), (100, V_LUMEN_100, 0.3), (300, 100.0, 0.5)])
def test_cell_volumes_plus_lumen_equal_basal_enclosed_volume(geom, n_cells, v_lumen, sigma):
    """Strongly perturbed positions (sigma 0.2-0.5, faces far from planar): sum V_c +
    V_lumen equals the basal-enclosed volume computed independently (divergence theorem
    with F = (x - x0) e_x) to 1e-10 relative; the lumen volume and every cell volume
    also match the independent computation (1e-10 relative to the basal volume)."""
    a, b, ptr, verts = geom.perturbed_shell(n_cells, v_lumen, sigma=sigma, seed=7)
    rings = geom.rings_from_csr(ptr, verts)
    _, terms, _, _ = energy_and_gradient(a, b, ptr, verts, 1.0, 1.0, v_lumen=v_lumen)
    v_basal = geom.enclosed_volume(b, rings)
    v_apical = geom.enclosed_volume(a, rings)
    total = terms["cell_volumes"].sum() + terms["v_lumen"]
    assert abs(total - v_basal) <= 1e-10 * abs(v_basal)
    assert abs(terms["v_lumen"] - v_apical) <= 1e-10 * abs(v_basal)
    indep = geom.cell_volumes_independent(a, b, rings)
    assert np.abs(terms["cell_volumes"] - indep).max() <= 1e-10 * abs(v_basal)
    # the check is not vacuous: the perturbation really changed the volumes
    assert np.abs(terms["cell_volumes"] - terms["cell_volumes"].mean()).max() > 0.05


# --------------------------------------------------------------------------------------
# 3. hand-computed polyhedral shells: cube (6 cells) and hexagonal prism (8 cells)
# --------------------------------------------------------------------------------------


def _polyhedron_shell(vertices, faces, s_in, s_out):
    """Shell with apical = s_in * vertices and basal = s_out * vertices (centre at 0);
    each face's ring ordered counter-clockwise seen from outside."""
    vertices = np.asarray(vertices, dtype=np.float64)
    rings = []
    for face in faces:
        q = vertices[face]
        n = q.mean(axis=0)
        n /= np.linalg.norm(n)
        e1 = q[0] - q.mean(axis=0)
        e1 -= (e1 @ n) * n
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        ang = np.arctan2((q - q.mean(axis=0)) @ e2, (q - q.mean(axis=0)) @ e1)
        rings.append(np.asarray(face)[np.argsort(ang)])
    ptr = np.zeros(len(rings) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(r) for r in rings])
    return s_in * vertices, s_out * vertices, ptr, np.concatenate(rings).astype(np.int64)


def _cube():
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    faces = [[i for i in range(8) if v[i, d] == s] for d in range(3) for s in (-1, 1)]
    return v, faces


def _hex_prism():
    """Regular hexagonal prism: side 1, height 1 (caps at z = +-1/2), so the six sides
    are unit squares."""
    ang = np.arange(6) * np.pi / 3
    top = np.c_[np.cos(ang), np.sin(ang), np.full(6, 0.5)]
    bot = np.c_[np.cos(ang), np.sin(ang), np.full(6, -0.5)]
    v = np.vstack([top, bot])
    faces = [list(range(6)), list(range(6, 12))]
    faces += [[k, (k + 1) % 6, 6 + (k + 1) % 6, 6 + k] for k in range(6)]
    return v, faces


ALPHA, BETA, K_CELL, K_LUMEN, V_LUMEN = 1.1, 0.6, 50.0, 30.0, 2.0


def _check_shell(apical, basal, ptr, verts, exp_apical, exp_basal, exp_lateral, exp_cells, exp_lumen, rtol=1e-12):
    tissue = Tissue.from_csr(apical, basal, ptr, verts)
    check_invariants(tissue)
    w, terms, ga, gb = energy_and_gradient(apical, basal, ptr, verts, ALPHA, BETA, K_CELL, K_LUMEN, V_LUMEN)
    assert terms["apical"] == pytest.approx(ALPHA * exp_apical, rel=rtol)
    assert terms["basal"] == pytest.approx(BETA * exp_basal, rel=rtol)
    assert terms["lateral"] == pytest.approx(exp_lateral, rel=rtol)
    assert terms["v_lumen"] == pytest.approx(exp_lumen, rel=rtol)
    np.testing.assert_allclose(terms["cell_volumes"], exp_cells, rtol=rtol)
    assert terms["cell_volume"] == pytest.approx(K_CELL * np.sum((np.asarray(exp_cells) - 1.0) ** 2), rel=1e-10)
    assert terms["lumen_volume"] == pytest.approx(K_LUMEN * (exp_lumen - V_LUMEN) ** 2, rel=1e-10)
    expected_w = (ALPHA * exp_apical + BETA * exp_basal + exp_lateral
                  + K_CELL * np.sum((np.asarray(exp_cells) - 1.0) ** 2) + K_LUMEN * (exp_lumen - V_LUMEN) ** 2)
    assert w == pytest.approx(expected_w, rel=1e-10)
    return ga, gb


def test_cube_shell_areas_and_volumes_by_hand():
    """Cube of half-size 1 scaled by r_in (apical) and r_out (basal): each of the 6 cells
    is a square frustum.  Apical face (2 r_in)^2, basal (2 r_out)^2; each of the 12
    lateral faces is a trapezoid with parallel sides 2 r_in, 2 r_out and height
    sqrt(2) (r_out - r_in), area sqrt(2)(r_out^2 - r_in^2); cell volume
    (4/3)(r_out^3 - r_in^3) (pyramids over a face from the centre); lumen (2 r_in)^3.
    All faces are planar and convex, so fan areas are exact (rel 1e-12)."""
    r_in, r_out = 0.7, 1.3
    v, faces = _cube()
    a, b, ptr, verts = _polyhedron_shell(v, faces, r_in, r_out)
    assert a.shape == (8, 3) and len(faces) == 6
    ga, gb = _check_shell(
        a, b, ptr, verts,
        exp_apical=6 * (2 * r_in) ** 2,
        exp_basal=6 * (2 * r_out) ** 2,
        exp_lateral=12 * math.sqrt(2.0) * (r_out ** 2 - r_in ** 2),
        exp_cells=np.full(6, 4.0 / 3.0 * (r_out ** 3 - r_in ** 3)),
        exp_lumen=(2 * r_in) ** 3,
    )
    # cube symmetry: every vertex's gradient is radial and the same for all 8 vertices
    for g, p in ((ga, a), (gb, b)):
        radial = np.einsum("ij,ij->i", g, p) / np.linalg.norm(p, axis=1)
        assert np.allclose(radial, radial[0], rtol=1e-12, atol=1e-12)
        tangential = g - radial[:, None] * p / np.linalg.norm(p, axis=1)[:, None]
        assert np.abs(tangential).max() <= 1e-12 * np.abs(g).max()


def test_hexagonal_prism_shell_areas_and_volumes_by_hand():
    """Hexagonal prism (side 1, height 1) scaled by s_in / s_out: 2 hexagonal cells and 6
    square cells, 12 vertices, 18 junctions.  Unit-scale face areas: hexagon 3 sqrt(3)/2,
    square 1.  Pyramids over a face from the centre: hexagon (1/3)(3 sqrt(3)/2)(1/2) =
    sqrt(3)/4, square (1/3)(1)(sqrt(3)/2) = sqrt(3)/6; cell = (s_out^3 - s_in^3) x pyramid;
    lumen = s_in^3 3 sqrt(3)/2.  Every prism edge (length 1) lies at distance 1 from the
    centre, so every lateral trapezoid has area (s_in + s_out)/2 (s_out - s_in)."""
    s_in, s_out = 0.9, 1.6
    v, faces = _hex_prism()
    a, b, ptr, verts = _polyhedron_shell(v, faces, s_in, s_out)
    hexagon = 3.0 * math.sqrt(3.0) / 2.0
    d3 = s_out ** 3 - s_in ** 3
    exp_cells = [d3 * math.sqrt(3.0) / 4.0] * 2 + [d3 * math.sqrt(3.0) / 6.0] * 6
    _check_shell(
        a, b, ptr, verts,
        exp_apical=s_in ** 2 * (2 * hexagon + 6),
        exp_basal=s_out ** 2 * (2 * hexagon + 6),
        exp_lateral=18 * 0.5 * (s_out ** 2 - s_in ** 2),
        exp_cells=exp_cells,
        exp_lumen=s_in ** 3 * hexagon,
    )


def test_hexagonal_prism_cell_faces_individually(geom):
    """Per-face check of the same prism: the package's cell volumes equal the
    independent divergence-theorem volumes, and a cell's apical / basal area is the
    hand value (hexagon or unit square, scaled) -- the fan area of a planar convex
    polygon equals its area."""
    s_in, s_out = 0.9, 1.6
    v, faces = _hex_prism()
    a, b, ptr, verts = _polyhedron_shell(v, faces, s_in, s_out)
    rings = geom.rings_from_csr(ptr, verts)
    hexagon = 3.0 * math.sqrt(3.0) / 2.0
    for c, ring in enumerate(rings):
        unit = hexagon if len(ring) == 6 else 1.0
        assert geom.fan_area(a, ring) == pytest.approx(s_in ** 2 * unit, rel=1e-12)
        assert geom.fan_area(b, ring) == pytest.approx(s_out ** 2 * unit, rel=1e-12)
    _, terms, _, _ = energy_and_gradient(a, b, ptr, verts, 1.0, 1.0)
    np.testing.assert_allclose(terms["cell_volumes"], geom.cell_volumes_independent(a, b, rings), rtol=1e-12)


# --------------------------------------------------------------------------------------
# 4. translation and rotation invariance: no net force, no net torque
# --------------------------------------------------------------------------------------


def test_net_force_and_torque_vanish(geom):
    """Perturbed Nc = 100 shell, all terms on (alpha 1.3, beta 0.8, K 100, 100):
    |sum_j g_j| <= 1e-10 max|g_j| and |sum_j r_j x g_j| <= 1e-10 max|r_j| max|g_j|.
    The torque is taken about the origin and about an offset point (both must vanish
    once the net force does)."""
    a, b, ptr, verts = geom.perturbed_shell(100, V_LUMEN_100)
    _, _, ga, gb = energy_and_gradient(a, b, ptr, verts, 1.3, 0.8, 100.0, 100.0, V_LUMEN_100)
    r = np.vstack([a, b])
    g = np.vstack([ga, gb])
    gmax = np.linalg.norm(g, axis=1).max()
    assert gmax > 1.0
    assert np.linalg.norm(g.sum(axis=0)) <= 1e-10 * gmax
    for centre in (np.zeros(3), np.array([0.3, -1.1, 2.0])):
        rr = r - centre
        torque = np.cross(rr, g).sum(axis=0)
        assert np.linalg.norm(torque) <= 1e-10 * np.linalg.norm(rr, axis=1).max() * gmax


def test_energy_invariant_under_rigid_motion(geom):
    """Rotating and translating the whole shell leaves every term unchanged (1e-12 rel)
    and rotates the gradient with it."""
    a, b, ptr, verts = geom.perturbed_shell(100, V_LUMEN_100)
    rng = np.random.default_rng(5)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1.0
    shift = np.array([1.5, -0.7, 0.2])
    args = (1.3, 0.8, 100.0, 100.0, V_LUMEN_100)
    w0, t0, ga0, gb0 = energy_and_gradient(a, b, ptr, verts, *args)
    w1, t1, ga1, gb1 = energy_and_gradient(a @ q.T + shift, b @ q.T + shift, ptr, verts, *args)
    assert w1 == pytest.approx(w0, rel=1e-12)
    for k in (*[term.name for term in ENERGY_TERMS], "v_lumen"):
        assert t1[k] == pytest.approx(t0[k], rel=1e-11, abs=1e-12)
    g0 = np.vstack([ga0, gb0]) @ q.T
    assert np.abs(np.vstack([ga1, gb1]) - g0).max() <= 1e-10 * np.abs(g0).max()


# --------------------------------------------------------------------------------------
# 5. the perfect shell
# --------------------------------------------------------------------------------------


def _cone_volume(points, ring):
    """Volume of the cone from the origin over a polygon's fan triangles (m, q_i, q_i+1)."""
    q = points[np.asarray(ring)]
    m = np.broadcast_to(q.mean(axis=0), q.shape)
    return float(np.linalg.det(np.stack([m, q, np.roll(q, -1, axis=0)], axis=1)).sum() / 6.0)


def test_perfect_shell_300_volumes(geom):
    """spherical_shell(300, v_lumen = 100): the faceted apical surface (vertices on the
    R_in sphere) encloses a little less than the sphere: 0.97 < V_lumen / 100 < 1.
    The basal layer is the apical one scaled by R_out / R_in, and every lateral quad
    lies in a plane through the centre (contributes no cone volume), so exactly
    V_c = ((R_out/R_in)^3 - 1) * (cone of c's apical face), hence
    mean V_c = V_lumen / 100 (both to 1e-12); the mean cell volume is within 5% of 1."""
    n, v_l = 300, 100.0
    a, b, ptr, verts = organoid_cli.spherical_shell(n, v_lumen=v_l)
    r_in, r_out = shell_radii(n, v_l)
    assert r_in == pytest.approx(2.8794, abs=1e-4) and r_out == pytest.approx(4.5708, abs=1e-4)
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), r_in, rtol=1e-13)
    np.testing.assert_allclose(np.linalg.norm(b, axis=1), r_out, rtol=1e-13)
    _, terms, _, _ = energy_and_gradient(a, b, ptr, verts, 1.2, 1.2, v_lumen=v_l)
    vl, vols = terms["v_lumen"], terms["cell_volumes"]
    assert 0.97 < vl / v_l < 1.0
    assert vols.mean() == pytest.approx(vl / v_l, rel=1e-12)
    assert abs(vols.mean() - 1.0) < 0.05
    rings = geom.rings_from_csr(ptr, verts)
    cones = np.array([_cone_volume(a, r) for r in rings])
    assert cones.sum() == pytest.approx(vl, rel=1e-12)
    np.testing.assert_allclose(vols, ((r_out / r_in) ** 3 - 1.0) * cones, rtol=1e-12)
    # 300 cells of unequal size (pentagons, heptagons of the scars): spread of a few %
    assert 0.0 < vols.std() < 0.05
