"""The perimeter-weighted face centre (model.face_centre: perimeter; MODEL.md "Mesh"):
its energy against a NumPy computation of the same fans, the volume identity, the OU
line-tension term's gradient through it, and what a run records.  Its gradient per term
is in test_energy (finite differences, both centres); the lumen gradient of the implicit
step and the continuity at T1s in test_t1.
"""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli import Tissue
from organoid_cli.model.energy import tissue_energy
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.model.tissue import cell_volumes

V_LUMEN_100 = rescaled_lumen_volume(100)


def _perimeter_centre(p):
    """sum_i l_i (p_i + p_{i+1}) / (2L) of the polygon p (n, 3), in NumPy."""
    q = np.roll(p, -1, axis=0)
    ln = np.linalg.norm(q - p, axis=1)
    return (ln[:, None] * (p + q)).sum(axis=0) / (2.0 * ln.sum())


def _fan(p, c):
    """(area, signed volume c . S / 6) of the fan of polygon p around c."""
    q = np.roll(p, -1, axis=0)
    area = 0.5 * np.linalg.norm(np.cross(p - c, q - c), axis=1).sum()
    return area, float(c @ np.cross(p, q).sum(axis=0)) / 6.0


def _reference(tis: Tissue):
    """Apical, basal and lateral areas, cell volumes and the lumen volume of every fan
    around its perimeter-weighted centre, from the rings and junctions (no kernel)."""
    nv, nc = tis.n_verts, tis.n_cells
    pos = tis.pos
    areas = {"apical": 0.0, "basal": 0.0, "lateral": 0.0}
    vols = np.zeros(nc)
    lumen = 0.0
    for c in range(nc):
        ring = tis.rings[c, : tis.n_sides[c]]
        a, va = _fan(pos[ring], _perimeter_centre(pos[ring]))
        b, vb = _fan(pos[ring + nv], _perimeter_centre(pos[ring + nv]))
        areas["apical"] += a
        areas["basal"] += b
        vols[c] += vb - va
        lumen += va
    for j, k, left, right in tis.junctions:
        quad = pos[[j, k, k + nv, j + nv]]
        a, v = _fan(quad, _perimeter_centre(quad))
        areas["lateral"] += a
        vols[left] += v
        vols[right] -= v
    return areas, vols, lumen


@pytest.mark.parametrize("n_cells, v_lumen", [(12, 1.0), (100, V_LUMEN_100)])
def test_perimeter_centre_energy_matches_numpy_fans(geom, n_cells, v_lumen):
    """Energy terms and volumes of the kernel with model.face_centre perimeter equal the
    NumPy fans around sum_i l_i (p_i + p_{i+1}) / (2L) (rtol 1e-12) on a perturbed shell,
    and differ from the vertex-mean fans (the test would notice a centre left unchanged)."""
    tis = Tissue.from_csr(*geom.perturbed_shell(n_cells, v_lumen), face_centre="perimeter")
    alpha, beta = 1.3, 0.7
    _, terms, _ = tissue_energy(tis, alpha, beta, 100.0, 100.0, v_lumen)
    areas, vols, lumen = _reference(tis)
    assert terms["apical"] == pytest.approx(alpha * areas["apical"], rel=1e-12)
    assert terms["basal"] == pytest.approx(beta * areas["basal"], rel=1e-12)
    assert terms["lateral"] == pytest.approx(areas["lateral"], rel=1e-12)
    np.testing.assert_allclose(terms["cell_volumes"], vols, rtol=0, atol=1e-12)
    assert terms["v_lumen"] == pytest.approx(lumen, rel=1e-12)
    assert cell_volumes(tis)[1] == pytest.approx(lumen, rel=1e-12)
    mean = Tissue.from_csr(*geom.perturbed_shell(n_cells, v_lumen))
    _, terms_mean, _ = tissue_energy(mean, alpha, beta, 100.0, 100.0, v_lumen)
    assert abs(terms_mean["lateral"] - terms["lateral"]) > 1e-6 * terms["lateral"]


def test_perimeter_centre_volumes_add_up_to_the_basal_enclosed_volume(geom):
    """sum_c V_c + V_lumen = the volume inside the basal surface, to 1e-12, with the
    perimeter-weighted centres (each lateral fan is counted +/- by its two cells)."""
    tis = Tissue.from_csr(*geom.perturbed_shell(100, V_LUMEN_100, sigma=0.3), face_centre="perimeter")
    vols, lumen = cell_volumes(tis)
    nv = tis.n_verts
    basal = sum(_fan(tis.pos[tis.rings[c, : tis.n_sides[c]] + nv],
                     _perimeter_centre(tis.pos[tis.rings[c, : tis.n_sides[c]] + nv]))[1] for c in range(tis.n_cells))
    assert vols.sum() + lumen == pytest.approx(basal, rel=1e-12)


def test_perimeter_centre_with_line_tensions_matches_central_differences(geom):
    """The OU line-tension term sum_i gamma_i (l_a,i + l_b,i) on top of the perimeter-weighted
    fans: the whole gradient against central differences of w (h = 1e-6) on 150 random
    coordinates of a perturbed 100-cell shell with random tensions (seed 4):
    |fd - g| <= 1e-6 max|g|."""
    tis = Tissue.from_csr(*geom.perturbed_shell(100, V_LUMEN_100), face_centre="perimeter")
    rng = np.random.default_rng(4)
    gamma = 0.3 * rng.standard_normal(tis.n_junctions)
    args = (1.1, 0.6, 100.0, 100.0, V_LUMEN_100)
    w0, terms, g = tissue_energy(tis, *args, line_tension=gamma)
    assert abs(terms["line_tension"]) > 1e-3
    x0 = tis.pos.copy()
    idx = rng.choice(x0.size, 150, replace=False)
    h = 1e-6
    fd = np.empty(idx.size)
    for q, i in enumerate(idx):
        vals = []
        for sign in (1.0, -1.0):
            tis.pos[:] = x0
            tis.pos.flat[i] += sign * h
            vals.append(tissue_energy(tis, *args, line_tension=gamma)[0])
        fd[q] = (vals[0] - vals[1]) / (2 * h)
    tis.pos[:] = x0
    assert np.abs(fd - g.ravel()[idx]).max() <= 1e-6 * np.abs(g).max()


def test_unknown_face_centre_is_refused(geom):
    with pytest.raises(ValueError, match="face_centre"):
        Tissue.from_csr(*geom.perturbed_shell(12, 1.0), face_centre="barycentre")
