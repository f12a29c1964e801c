"""Tests of organoid_cli.analysis.shape and analysis.theory: every observable on a shape
with a known answer.

Shapes: the perfect shell spherical_shell(Nc, v_lumen) (apical a_j = R_in u_j, basal
b_j = R_out u_j, u_j unit dual vectors), for which the polyhedral expectations are exact
(see the shell tests); a flat honeycomb patch of regular hexagonal prisms; a single
tilted truncated cone (similar regular polygons, axis not normal to the faces); a
rectangle and regular polygons for the anisometry.  Tolerances: rtol 1e-12 where the
expectation is exact (round-off only), the stated bound where it is a polyhedral error.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import organoid_cli
from organoid_cli import energy_and_gradient
from organoid_cli.model import geometry
from organoid_cli.analysis import shape, theory
from organoid_cli.model.protocol import shell_radii

EXACT = 1e-12


@pytest.fixture(scope="module")
def shell300():
    return organoid_cli.spherical_shell(300, v_lumen=100.0)


def _random_rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1.0
    return q


def regular_polygon(n, radius, center=(0.0, 0.0, 0.0), phase=0.0):
    """n corners counter-clockwise seen from +z in the plane z = center[2]."""
    t = phase + 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([radius * np.cos(t), radius * np.sin(t), np.zeros(n)]) + np.asarray(center)


def regular_polygon_area(n, radius):
    return 0.5 * n * radius ** 2 * math.sin(2.0 * math.pi / n)


def single_cell(apical_ring_points, basal_ring_points):
    n = apical_ring_points.shape[0]
    return (apical_ring_points, basal_ring_points, np.array([0, n], dtype=np.int64),
            np.arange(n, dtype=np.int64))


def honeycomb_patch(side, height):
    """7 regular hexagonal prisms (a centre cell and its ring of 6), apical at z = 0,
    basal at z = height; flat-top hexagons of side ``side``; rings CCW seen from +z
    (outside = basal side).  Cell 0 is the centre, cell 1 + k sits at angle 30 + 60 k deg."""
    centres = [np.zeros(2)] + [math.sqrt(3.0) * side * np.array([math.cos(math.radians(30 + 60 * k)),
                                                                    math.sin(math.radians(30 + 60 * k))])
                               for k in range(6)]
    index: dict[tuple[int, int], int] = {}
    pts, verts, ptr = [], [], [0]
    for c in centres:
        for k in range(6):
            p = c + side * np.array([math.cos(math.radians(60 * k)), math.sin(math.radians(60 * k))])
            key = (round(p[0] * 1e9), round(p[1] * 1e9))
            if key not in index:
                index[key] = len(pts)
                pts.append(p)
            verts.append(index[key])
        ptr.append(len(verts))
    xy = np.asarray(pts)
    apical = np.column_stack([xy, np.zeros(len(pts))])
    basal = np.column_stack([xy, np.full(len(pts), height)])
    return apical, basal, np.asarray(ptr, dtype=np.int64), np.asarray(verts, dtype=np.int64)


# --------------------------------------------------------------------------------------
# faces
# --------------------------------------------------------------------------------------


def test_face_areas_match_energy_terms(geom):
    """alpha sum(apical areas) = e_apical and beta sum(basal areas) = e_basal of the energy
    (rtol 1e-12) on a perturbed Nc = 100 shell (non-planar faces); each face area also
    equals the independent fan area of conftest and each centroid the ring's vertex mean."""
    a, b, ptr, verts = geom.perturbed_shell(100, 8.534)
    alpha, beta = 1.3, 0.8
    _, terms, _, _ = energy_and_gradient(a, b, ptr, verts, alpha, beta)
    ca, aa, _ = shape.face_centroids_areas(a, ptr, verts)
    cb, ab, _ = shape.face_centroids_areas(b, ptr, verts)
    assert alpha * aa.sum() == pytest.approx(terms["apical"], rel=EXACT)
    assert beta * ab.sum() == pytest.approx(terms["basal"], rel=EXACT)
    rings = geom.rings_from_csr(ptr, verts)
    np.testing.assert_allclose(aa, [geom.fan_area(a, r) for r in rings], rtol=EXACT)
    np.testing.assert_allclose(cb, [b[r].mean(axis=0) for r in rings], rtol=EXACT)


def test_normals_point_outward_on_shell(shell300):
    a, b, ptr, verts = shell300
    for layer in (a, b):
        c, _, n = shape.face_centroids_areas(layer, ptr, verts)
        np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=EXACT)
        cosines = np.einsum("ij,ij->i", n, c) / np.linalg.norm(c, axis=1)
        assert cosines.min() > 0.99


def test_hexagonal_prism_patch():
    """Regular hexagonal prisms of side s and height H: both areas 3 sqrt(3)/2 s^2, centroid
    over the hexagon centre, h = H, c = 0, normals +z, anisometry 0 (rtol 1e-12 / atol 1e-12)."""
    s, height = 0.62, 1.7
    a, b, ptr, verts = honeycomb_patch(s, height)
    assert a.shape[0] == 24  # 7 hexagons share vertices
    for layer in (a, b):
        c, area, n = shape.face_centroids_areas(layer, ptr, verts)
        np.testing.assert_allclose(area, 1.5 * math.sqrt(3.0) * s * s, rtol=EXACT)
        np.testing.assert_allclose(n, np.tile([0.0, 0.0, 1.0], (7, 1)), atol=EXACT)
        np.testing.assert_allclose(c[0], [0.0, 0.0, layer[0, 2]], atol=EXACT)
        np.testing.assert_allclose(np.linalg.norm(c[1:, :2], axis=1), math.sqrt(3.0) * s, rtol=EXACT)
        kappa, _ = shape.face_anisometry(layer, ptr, verts)
        np.testing.assert_allclose(kappa, 0.0, atol=EXACT)
    np.testing.assert_allclose(shape.cell_heights(a, b, ptr, verts), height, rtol=EXACT)
    np.testing.assert_allclose(shape.cell_curvatures(a, b, ptr, verts), 0.0, atol=EXACT)
    np.testing.assert_allclose(shape.cell_centers(a, b, ptr, verts)[0], [0.0, 0.0, height / 2], atol=EXACT)


@pytest.mark.parametrize("n, r_a, r_b", [(5, 0.8, 1.3), (6, 1.1, 0.7), (7, 0.9, 0.9)])
def test_tilted_truncated_cone(n, r_a, r_b):
    """Apical regular n-gon of circumradius r_a at the origin, basal similar n-gon of
    circumradius r_b centred at t = (0.4, -0.3, 1.5) (axis tilted by 18 deg to the faces'
    normal), whole cell rotated randomly: A = n r^2 sin(2 pi/n)/2, h = |t|,
    c = 2 (r_b - r_a) / (|t| (r_a + r_b)) (rtol 1e-12); negative when basal < apical."""
    t = np.array([0.4, -0.3, 1.5])
    rot = _random_rotation(n)
    a = regular_polygon(n, r_a, phase=0.3) @ rot.T
    b = regular_polygon(n, r_b, center=t, phase=0.3) @ rot.T
    a, b, ptr, verts = single_cell(a, b)
    _, aa, na = shape.face_centroids_areas(a, ptr, verts)
    _, ab, nb = shape.face_centroids_areas(b, ptr, verts)
    np.testing.assert_allclose(aa, regular_polygon_area(n, r_a), rtol=EXACT)
    np.testing.assert_allclose(ab, regular_polygon_area(n, r_b), rtol=EXACT)
    np.testing.assert_allclose(na[0], rot[:, 2], atol=EXACT)
    np.testing.assert_allclose(nb[0], rot[:, 2], atol=EXACT)
    h = shape.cell_heights(a, b, ptr, verts)
    np.testing.assert_allclose(h, np.linalg.norm(t), rtol=EXACT)
    c = shape.cell_curvatures(a, b, ptr, verts)
    expected = 2.0 * (r_b - r_a) / (np.linalg.norm(t) * (r_a + r_b))
    np.testing.assert_allclose(c, expected, rtol=EXACT, atol=EXACT)
    assert np.sign(c[0]) == np.sign(r_b - r_a)


def test_truncated_cone_curvature_of_a_shell_sector():
    """A spherical-shell sector (A ~ R^2, h = R_b - R_a) gives 1/R_mid exactly."""
    r_a, r_b, omega = 2.0, 3.5, 0.07
    c = shape.truncated_cone_curvature(omega * r_a ** 2, omega * r_b ** 2, r_b - r_a)
    assert c == pytest.approx(2.0 / (r_a + r_b), rel=EXACT)


# --------------------------------------------------------------------------------------
# the perfect shell
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("n_cells, v_lumen", [(300, 100.0), (100, 8.534)])
def test_perfect_shell_height_and_curvature(n_cells, v_lumen):
    """Perfect shell: basal faces are the apical faces scaled by s = R_out/R_in about the
    origin, so with mu_c = |mean of cell c's unit vectors u_j| (< 1, the polygon's
    centroid lies inside the sphere):

        h_c = (R_out - R_in) mu_c,   A_b / A_a = s^2,   c_c = 2 / ((R_in + R_out) mu_c)

    exactly (rtol 1e-12).  The polyhedral error: 1 - 3/Nc < mu_c < 1 (a face covers
    about 4 pi/Nc of the unit sphere; measured min mu 0.9733 at Nc = 100, 0.9908 at 300),
    so h is within 3/Nc below R_out - R_in and c within 3/Nc above 1/R_mid."""
    a, b, ptr, verts = organoid_cli.spherical_shell(n_cells, v_lumen=v_lumen)
    r_in, r_out = shell_radii(n_cells, v_lumen)
    u = a / r_in
    mu = np.array([np.linalg.norm(u[verts[ptr[c]:ptr[c + 1]]].mean(axis=0)) for c in range(n_cells)])
    tol = 3.0 / n_cells
    assert 1.0 - tol < mu.min() and mu.max() < 1.0
    _, aa, _ = shape.face_centroids_areas(a, ptr, verts)
    _, ab, _ = shape.face_centroids_areas(b, ptr, verts)
    np.testing.assert_allclose(ab / aa, (r_out / r_in) ** 2, rtol=EXACT)
    h = shape.cell_heights(a, b, ptr, verts)
    np.testing.assert_allclose(h, (r_out - r_in) * mu, rtol=EXACT)
    c = shape.cell_curvatures(a, b, ptr, verts)
    np.testing.assert_allclose(c, 2.0 / ((r_in + r_out) * mu), rtol=EXACT)
    h_ideal, c_ideal = theory.shell_height_curvature(n_cells, v_lumen)
    assert np.all((h < h_ideal) & (h > (1.0 - tol) * h_ideal))
    assert np.all((c > c_ideal) & (c < c_ideal / (1.0 - tol)))


def test_perfect_shell_reduced_volume(geom, shell300):
    """Midplane of the perfect Nc = 300 shell: area and volume equal the independent fan
    computation of conftest (flux of (x - x0) e_x; rtol 1e-12), v = 6 sqrt(pi) V/A^(3/2)
    of those (rtol 1e-12), and 0.99 < v < 1 (isoperimetric: a polyhedron is below 1;
    the inscribed 300-face polyhedron loses about 0.5 %)."""
    a, b, ptr, verts = shell300
    mid = shape.midplane(a, b)
    np.testing.assert_allclose(mid, (a + b) / 2, rtol=EXACT)
    rings = geom.rings_from_csr(ptr, verts)
    area_ref = sum(geom.fan_area(mid, r) for r in rings)
    vol_ref = geom.enclosed_volume(mid, rings)
    area, vol = geometry.midplane_area_volume(a, b, ptr, verts)
    assert area == pytest.approx(area_ref, rel=EXACT)
    assert vol == pytest.approx(vol_ref, rel=EXACT)
    v = geometry.reduced_volume(area, vol)
    assert v == pytest.approx(6.0 * math.sqrt(math.pi) * vol_ref / area_ref ** 1.5, rel=EXACT)
    assert 0.99 < v < 1.0


def test_reduced_volume_of_a_flattened_shell(geom, shell300):
    """Squashing the shell along z by 1/2 lowers v well below 1; still equal to the
    independent midplane computation (rtol 1e-12)."""
    a, b, ptr, verts = shell300
    squash = np.array([1.0, 1.0, 0.5])
    a, b = a * squash, b * squash
    rings = geom.rings_from_csr(ptr, verts)
    mid = (a + b) / 2
    area = sum(geom.fan_area(mid, r) for r in rings)
    vol = geom.enclosed_volume(mid, rings)
    v = geometry.reduced_volume(*geometry.midplane_area_volume(a, b, ptr, verts))
    assert v == pytest.approx(6.0 * math.sqrt(math.pi) * vol / area ** 1.5, rel=EXACT)
    assert v < 0.9


# --------------------------------------------------------------------------------------
# anisometry
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("a_len, b_len", [(3.0, 1.0), (2.0, 1.5), (1.0, 1.0)])
def test_anisometry_of_a_rectangle(a_len, b_len):
    """Corners (+-a/2, +-b/2) of an a x b rectangle, rotated: G = diag(a^2, b^2, 0)/4, so
    kappa = (a^2 - b^2)/(a^2 + b^2) and the long axis is the rotated x axis (up to sign)."""
    rot = _random_rotation(7)
    corners = np.array([[1, 1, 0], [-1, 1, 0], [-1, -1, 0], [1, -1, 0]]) * [a_len / 2, b_len / 2, 0.0]
    corners = corners @ rot.T + [0.3, -2.0, 5.0]
    kappa, axis = shape.anisometry(corners)
    assert kappa == pytest.approx((a_len ** 2 - b_len ** 2) / (a_len ** 2 + b_len ** 2), rel=EXACT, abs=EXACT)
    if a_len > b_len:
        assert abs(np.dot(axis, rot[:, 0])) == pytest.approx(1.0, rel=EXACT)
        assert axis[np.argmax(np.abs(axis))] > 0.0


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 9])
def test_anisometry_of_regular_polygons_is_zero(n):
    kappa, axis = shape.anisometry(regular_polygon(n, 1.3, center=(1.0, 2.0, 3.0), phase=0.2) @ _random_rotation(n).T)
    assert kappa == pytest.approx(0.0, abs=EXACT)
    assert np.linalg.norm(axis) == pytest.approx(1.0, rel=EXACT)


def test_face_anisometry_matches_single_faces(shell300):
    """The per-cell version equals anisometry() of each face's points (kappa rtol 1e-10,
    axes the same up to the sign convention, which both share)."""
    a, _, ptr, verts = shell300
    kappa, axes = shape.face_anisometry(a, ptr, verts)
    for c in range(0, 300, 7):
        k1, ax1 = shape.anisometry(a[verts[ptr[c]:ptr[c + 1]]])
        assert kappa[c] == pytest.approx(k1, rel=1e-10, abs=1e-12)
        if k1 > 1e-6:
            np.testing.assert_allclose(axes[c], ax1, atol=1e-8)


def _ellipse_ring(n, a_len, b_len, z, along_x=True):
    """n corners at uniform angles on an ellipse with semi-axes a (long) and b in the plane
    z; for n >= 3 the gyration tensor is diag(a^2, b^2, 0)/2, so kappa = (a^2 - b^2)/(a^2 + b^2)."""
    t = 2.0 * np.pi * np.arange(n) / n
    x, y = a_len * np.cos(t), b_len * np.sin(t)
    if not along_x:
        x, y = -y, x  # the same ellipse turned by 90 degrees
    return np.column_stack([x, y, np.full(n, z)])


def test_cell_shape_by_sidedness_of_known_cells():
    """Three cells: a pentagonal frustum (basal radius twice the apical: area ratio 4,
    kappa 0 on both sides), and two heptagons whose apical side is an ellipse along x
    and whose basal side is one along y (axes perpendicular, kappa (a^2-b^2)/(a^2+b^2)),
    one with areas 1:1 and one with the basal side scaled by 3 (ratio 9). Hexagons: none."""
    rings = [(regular_polygon(5, 1.0), regular_polygon(5, 2.0, center=(0, 0, 1.5))),
             (_ellipse_ring(7, 2.0, 1.0, 0.0), _ellipse_ring(7, 2.0, 1.0, 1.0, along_x=False)),
             (_ellipse_ring(7, 2.0, 1.0, 0.0), 3.0 * _ellipse_ring(7, 2.0, 1.0, 1.0 / 3.0, along_x=False))]
    apical = np.vstack([r[0] for r in rings])
    basal = np.vstack([r[1] for r in rings])
    ptr = np.array([0, 5, 12, 19], dtype=np.int64)
    verts = np.arange(19, dtype=np.int64)
    ca, aa, _ = shape.face_centroids_areas(apical, ptr, verts)
    cb, ab, _ = shape.face_centroids_areas(basal, ptr, verts)
    ka, axa = shape.face_anisometry(apical, ptr, verts)
    kb, axb = shape.face_anisometry(basal, ptr, verts)
    out = shape.cell_shape_by_sidedness(np.diff(ptr), aa, ab, ka, kb, axa, axb)
    assert set(out) == {f"{q}_n{n}_{s}" for q in shape.SIDEDNESS_QUANTITIES for n in shape.SIDEDNESS_CLASSES
                        for s in ("mean", "sd")}
    assert out["area_ratio_n5_mean"] == pytest.approx(4.0, rel=EXACT) and out["area_ratio_n5_sd"] == pytest.approx(0.0, abs=EXACT)
    assert out["kappa_apical_n5_mean"] == pytest.approx(0.0, abs=EXACT)
    assert out["area_ratio_n7_mean"] == pytest.approx(5.0, rel=EXACT)  # ratios 1 and 9
    assert out["area_ratio_n7_sd"] == pytest.approx(4.0, rel=EXACT)
    assert out["axis_alignment_n7_mean"] == pytest.approx(0.0, abs=EXACT)
    for side in ("apical", "basal"):
        assert out[f"kappa_{side}_n7_mean"] == pytest.approx(3.0 / 5.0, rel=EXACT)
        assert out[f"kappa_{side}_n7_sd"] == pytest.approx(0.0, abs=EXACT)
    assert all(math.isnan(out[f"{q}_n6_{s}"]) for q in shape.SIDEDNESS_QUANTITIES for s in ("mean", "sd"))


def test_pooled_statistics_equal_those_of_all_members():
    """Pooling per-group (n, mean, population s.d.) gives the statistics of the union, to
    rounding; empty groups are ignored; no members at all: NaN."""
    rng = np.random.default_rng(3)
    groups = [rng.normal(loc, scale, size) for loc, scale, size in ((1.0, 0.2, 40), (1.4, 0.1, 7), (0.8, 0.5, 1))]
    groups.append(np.array([]))
    stats = [(len(g), g.mean() if len(g) else np.nan, g.std() if len(g) else np.nan) for g in groups]
    mean, sd, n = shape.pooled_mean_sd(*zip(*stats))
    union = np.concatenate(groups)
    assert n == len(union) == 48
    assert mean == pytest.approx(union.mean(), rel=1e-13) and sd == pytest.approx(union.std(), rel=1e-12)
    nan_mean, nan_sd, zero = shape.pooled_mean_sd([0], [np.nan], [np.nan])
    assert zero == 0 and math.isnan(nan_mean) and math.isnan(nan_sd)


# --------------------------------------------------------------------------------------
# thickness modulation and the h(c) fit
# --------------------------------------------------------------------------------------


def test_thickness_modulation_sign_follows_correlation():
    """h = 1, 1.01, ..., 2 (101 cells): linear-interpolation percentiles h_2.5 = 1.025,
    h_97.5 = 1.975, mean 1.5, so |delta| = 0.95/1.5; sign + for c = h, - for c = -h,
    + when corr is undefined (constant c) or exactly 0."""
    h = np.linspace(1.0, 2.0, 101)
    mag = 0.95 / 1.5
    assert shape.thickness_modulation(h, 3.0 * h - 1.0) == pytest.approx(mag, rel=EXACT)
    assert shape.thickness_modulation(h, -h) == pytest.approx(-mag, rel=EXACT)
    assert shape.thickness_modulation(h, np.full_like(h, 0.2)) == pytest.approx(mag, rel=EXACT)
    hz = np.array([1.0, 2.0, 1.0, 2.0])
    cz = np.array([1.0, 1.0, -1.0, -1.0])
    assert shape.curvature_height_correlation(hz, cz) == 0.0
    assert shape.thickness_modulation(hz, cz) > 0.0
    # a noisy anticorrelated cloud: delta < 0
    rng = np.random.default_rng(3)
    c = rng.normal(0.0, 0.2, 500)
    h = 1.5 - 0.8 * c + rng.normal(0.0, 0.05, 500)
    assert shape.thickness_modulation(h, c) < 0.0


def test_fit_recovers_a_line():
    """h = 1.2 - 0.7 c exactly: (n, k) = (1.2, -0.7) (rtol 1e-12); with noise it equals
    numpy's polyfit (rtol 1e-10); constant c gives (nan, nan)."""
    c = np.linspace(-0.3, 0.5, 40)
    n, k = shape.fit_h_of_c(1.2 - 0.7 * c, c)
    assert (n, k) == (pytest.approx(1.2, rel=EXACT), pytest.approx(-0.7, rel=EXACT))
    h = 1.2 - 0.7 * c + np.random.default_rng(4).normal(0.0, 0.1, c.size)
    k_ref, n_ref = np.polyfit(c, h, 1)
    n, k = shape.fit_h_of_c(h, c)
    assert n == pytest.approx(n_ref, rel=1e-10) and k == pytest.approx(k_ref, rel=1e-10)
    assert all(math.isnan(x) for x in shape.fit_h_of_c(h, np.full_like(c, 0.1)))


# --------------------------------------------------------------------------------------
# observe()
# --------------------------------------------------------------------------------------


def test_observe_structure_and_consistency(geom):
    """observe() on a perturbed Nc = 300 shell: only numbers and numpy arrays; every entry
    agrees with the single-purpose function; class counts add up to Nc; charge 12."""
    a, b, ptr, verts = geom.perturbed_shell(300, 100.0, sigma=0.1)
    out = shape.observe(a, b, ptr, verts)
    assert set(out) == {"scalars", "cells", "correlations"}
    sc, cells, corr = out["scalars"], out["cells"], out["correlations"]
    for key, value in sc.items():
        assert type(value) in (int, float), key
    nc = 300
    shapes = {"height": (nc,), "curvature": (nc,), "apical_area": (nc,), "basal_area": (nc,),
              "n_sides": (nc,), "apical_anisometry": (nc,), "basal_anisometry": (nc,),
              "apical_long_axis": (nc, 3), "basal_long_axis": (nc, 3), "center": (nc, 3)}
    assert {k: v.shape for k, v in cells.items()} == shapes
    assert all(isinstance(v, np.ndarray) and v.dtype.kind in "if" for v in cells.values())
    assert np.array_equal(corr["d"], np.arange(shape.D_MAX + 1)) and set(corr) == {"d", "g5", "g7"}

    assert sc["n_cells"] == nc
    np.testing.assert_allclose(cells["height"], shape.cell_heights(a, b, ptr, verts), rtol=EXACT)
    np.testing.assert_allclose(cells["curvature"], shape.cell_curvatures(a, b, ptr, verts), rtol=EXACT)
    np.testing.assert_allclose(cells["center"], shape.cell_centers(a, b, ptr, verts), rtol=EXACT)
    np.testing.assert_array_equal(cells["n_sides"], np.diff(ptr))
    assert sc["reduced_volume"] == pytest.approx(
        6.0 * math.sqrt(math.pi) * sc["midplane_volume"] / sc["midplane_area"] ** 1.5, rel=EXACT)
    assert sc["mean_height"] == pytest.approx(cells["height"].mean(), rel=EXACT)
    assert sc["delta"] == shape.thickness_modulation(cells["height"], cells["curvature"])
    assert (sc["fit_n"], sc["fit_k"]) == shape.fit_h_of_c(cells["height"], cells["curvature"])
    counts = [sc[f"n{n}"] for n in range(3, 13)] + [sc["n13plus"]]
    assert sum(counts) == nc
    assert sc["topological_charge"] == 12 and sc["charge_ok"] == 1
    assert corr["g5"].sum() == pytest.approx(sc["n5"] - 1, rel=EXACT)  # diameter < D_MAX here
    assert sc["diameter"] < shape.D_MAX
    by_class = shape.cell_shape_by_sidedness(cells["n_sides"], cells["apical_area"], cells["basal_area"],
                                             cells["apical_anisometry"], cells["basal_anisometry"],
                                             cells["apical_long_axis"], cells["basal_long_axis"])
    assert {k: sc[k] for k in by_class} == pytest.approx(by_class, rel=EXACT, nan_ok=True)
    hexagons = cells["n_sides"] == 6
    assert sc["area_ratio_n6_mean"] == pytest.approx(
        (cells["basal_area"][hexagons] / cells["apical_area"][hexagons]).mean(), rel=EXACT)


# --------------------------------------------------------------------------------------
# theory lines
# --------------------------------------------------------------------------------------


def _hex_prism_energy(h, s):
    """Energy per cell of a flat layer of regular hexagonal prisms of volume 1 and height h:
    s A + (half the lateral area) with A = 1/h = 3 sqrt(3)/2 l^2, lateral area 6 l h."""
    side = math.sqrt(2.0 / (3.0 * math.sqrt(3.0) * h))
    return s / h + 3.0 * side * h


@pytest.mark.parametrize("s", [0.6, 1.2, 2.4])
def test_flat_epithelium_minimises_the_hexagonal_prism(s):
    """h0, A0, w0 agree with a numerical minimisation of the prism energy (rtol 1e-6);
    prefactor 2^(1/3)/3^(1/6) = 1.0491151 (MODEL.md)."""
    assert theory.H0_PREFACTOR == pytest.approx(1.0491151, abs=1e-7)
    res = minimize_scalar(_hex_prism_energy, bounds=(0.05, 10.0), args=(s,), method="bounded",
                          options={"xatol": 1e-12})
    assert theory.flat_height(s) == pytest.approx(res.x, rel=1e-6)
    assert theory.flat_area(s) == pytest.approx(1.0 / res.x, rel=1e-6)
    assert theory.flat_energy(s) == pytest.approx(res.fun, rel=1e-9)


def test_reduced_volume_line_is_eq2_with_flat_area():
    """v = 6 sqrt(pi) v_mid / (Nc A0)^(3/2) (Eq. 2 with A = Nc A0), rtol 1e-12."""
    s = np.array([0.8, 1.4, 2.0])
    for nc in (100, 300):
        ref = 6.0 * math.sqrt(math.pi) * 223.0 / (nc * theory.flat_area(s)) ** 1.5
        np.testing.assert_allclose(theory.reduced_volume_line(s, nc), ref, rtol=EXACT)
    # Nc = 300: 2^(3/2) 3^(3/4) sqrt(pi) 223 / 300^(3/2) = 0.49044 per unit tension, so the
    # line reaches v = 1 at alpha + beta = 2.04, where the paper's shapes turn spherical
    assert theory.reduced_volume_line(1.0) == pytest.approx(0.49044, abs=1e-5)


@pytest.mark.parametrize("alpha, beta", [(1.1, 0.5), (0.5, 1.1), (0.7, 0.7)])
def test_elastic_constants_from_the_energy_density(alpha, beta):
    """Supplementary Note 1 at the square-side height h = (alpha+beta)^(2/3): the local
    bending term sqrt(h)/8 (c1 + c2 - 2 sqrt(h)(alpha-beta))^2 = k_c/2 (2H - c0)^2 and the
    Gaussian coefficient (s/4 + h^(3/2)/12 - 1/(4 h^(3/2))) h^2 = k_G (rtol 1e-12)."""
    s = alpha + beta
    h = s ** (2.0 / 3.0)
    assert theory.bending_modulus(s) == pytest.approx(math.sqrt(h) / 4.0, rel=EXACT)
    assert theory.spontaneous_curvature(alpha, beta) == pytest.approx(2.0 * math.sqrt(h) * (alpha - beta), abs=EXACT)
    k_g = (s / 4.0 + h ** 1.5 / 12.0 - 1.0 / (4.0 * h ** 1.5)) * h * h
    assert theory.gaussian_modulus(s) == pytest.approx(k_g, rel=EXACT)


def test_slope_line_and_shell_radii():
    assert theory.slope_line(1.1, 0.5) == pytest.approx(-0.060 + 0.45 * 0.6, rel=EXACT)
    assert theory.slope_line(0.5, 1.1) == pytest.approx(-0.060 - 0.45 * 0.6, rel=EXACT)
    r_in, r_out = shell_radii(300, 100.0)
    assert r_in == pytest.approx(2.8794, abs=5e-5)
    assert r_out == pytest.approx(4.5708, abs=5e-5)
    h, c = theory.shell_height_curvature(300, 100.0)
    assert h == pytest.approx(r_out - r_in, rel=EXACT) and c == pytest.approx(2.0 / (r_in + r_out), rel=EXACT)
