"""Per-cell shape observables of an organoid (MODEL.md "Observables (analysis)", Methods).

All functions take the public CSR layout: ``apical`` (V, 3) inner vertices, ``basal``
(V, 3) outer vertices with the same indices, ``cell_ptr`` (Nc+1,) and ``cell_verts``:
cell c is the ring ``cell_verts[cell_ptr[c]:cell_ptr[c+1]]``, counter-clockwise seen
from outside.  Units (MODEL.md "Units"): lengths in V_cell^(1/3), areas in V_cell^(2/3),
volumes in V_cell, curvatures in V_cell^(-1/3).

Faces follow the energy's geometry exactly (MODEL.md "Mesh", kernels/mechanics.py): a
face with vertices p_1..p_n is the fan of triangles (m, p_i, p_{i+1}) around its vertex
mean m = (1/n) sum_i p_i, so alpha * sum(apical areas) is the energy term e_apical.
The *centroid* of a face is that vertex mean m (the fan centre the energy uses), not
the area-weighted centroid of the fan.

Everything is vectorised over the corners of all rings (no Python loop over vertices
or cells); a 632-cell shape takes a few milliseconds plus the all-pairs topological
distances of :mod:`organoid_cli.analysis.neighbours`.
"""
from __future__ import annotations

import math

import numpy as np

from ..model.geometry import midplane_area_volume, polygon_counts, reduced_volume
from . import neighbours

#: percentiles of the thickness modulation delta (MODEL.md "Observables")
DELTA_PERCENTILES = (2.5, 97.5)
#: polygon classes whose pair correlations :func:`observe` reports
CORRELATION_CLASSES = (5, 7)
#: polygon classes of the cell-shape statistics of :func:`cell_shape_by_sidedness`
#: (pentagons, hexagons, heptagons: Fig. 2d, Supp. Fig. 9)
SIDEDNESS_CLASSES = (5, 6, 7)
#: the per-cell quantities of :func:`cell_shape_by_sidedness`, in Supp. Fig. 9's panel order
SIDEDNESS_QUANTITIES = ("area_ratio", "axis_alignment", "kappa_basal", "kappa_apical")
#: default largest topological distance of g_gamma(d) in :func:`observe` (fixed so that
#: every shape gives arrays of the same length; ``scalars["diameter"]`` tells whether
#: the tail was cut)
D_MAX = 30


# --------------------------------------------------------------------------------------
# faces
# --------------------------------------------------------------------------------------


def _rings(cell_ptr, cell_verts):
    """(cell_ptr int64, cell_verts int64, n_sides (Nc,), cell of each corner, next corner)."""
    cell_ptr = np.asarray(cell_ptr, dtype=np.int64)
    cell_verts = np.asarray(cell_verts, dtype=np.int64)
    n_sides = np.diff(cell_ptr)
    if n_sides.size == 0 or n_sides.min() < 3:
        raise ValueError("every cell needs at least 3 vertices (and there must be a cell)")
    corner_cell = np.repeat(np.arange(n_sides.size, dtype=np.int64), n_sides)
    nxt = np.arange(1, cell_verts.size + 1, dtype=np.int64)
    nxt[cell_ptr[1:] - 1] = cell_ptr[:-1]
    return cell_ptr, cell_verts, n_sides, corner_cell, nxt


def _vertex_means(p, cell_ptr, n_sides):
    """Mean of each ring's corner points p (corners, 3) -> (Nc, 3)."""
    return np.add.reduceat(p, cell_ptr[:-1], axis=0) / n_sides[:, None]


def face_centroids_areas(points, cell_ptr, cell_verts):
    """Centroids, areas and unit normals of one layer's faces (apical or basal).

    With m = (1/n) sum_i p_i the vertex mean (the centroid returned) and
    m_i = (p_i - m) x (p_{i+1} - m) (ring order, p_{n+1} = p_1):

        area   A = 1/2 sum_i |m_i|                              [V_cell^(2/3)]
        normal N = S / |S|,  S = sum_i m_i  (2 x the vector area)  [unit]

    N points outward (away from the lumen) because rings run counter-clockwise seen
    from outside; |S|/2 <= A, with equality for a planar convex face.

    Returns (centroids (Nc, 3), areas (Nc,), normals (Nc, 3)).
    """
    cell_ptr, cell_verts, n_sides, corner_cell, nxt = _rings(cell_ptr, cell_verts)
    p = np.asarray(points, dtype=np.float64)[cell_verts]
    m = _vertex_means(p, cell_ptr, n_sides)
    d = p - m[corner_cell]
    tri = np.cross(d, d[nxt])
    areas = 0.5 * np.add.reduceat(np.linalg.norm(tri, axis=1), cell_ptr[:-1])
    s = np.add.reduceat(tri, cell_ptr[:-1], axis=0)
    norm = np.linalg.norm(s, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        normals = s / norm[:, None]
    return m, areas, normals


# --------------------------------------------------------------------------------------
# midplane
# --------------------------------------------------------------------------------------


def midplane(apical, basal):
    """Midplane vertices (a_j + b_j) / 2, same rings (MODEL.md "Observables") -> (V, 3)."""
    return 0.5 * (np.asarray(apical, dtype=np.float64) + np.asarray(basal, dtype=np.float64))


# --------------------------------------------------------------------------------------
# height, curvature, thickness modulation
# --------------------------------------------------------------------------------------


def height_from_centroids(apical_centroids, basal_centroids):
    """h = |basal centroid - apical centroid| per cell [V_cell^(1/3)] (Methods)."""
    return np.linalg.norm(np.asarray(basal_centroids) - np.asarray(apical_centroids), axis=-1)


def cell_heights(apical, basal, cell_ptr, cell_verts):
    """Cell height h = |c_b - c_a| [V_cell^(1/3)], c_a / c_b the apical / basal face
    centroids (vertex means, see module docstring) -> (Nc,)."""
    ca = face_centroids_areas(apical, cell_ptr, cell_verts)[0]
    cb = face_centroids_areas(basal, cell_ptr, cell_verts)[0]
    return height_from_centroids(ca, cb)


def truncated_cone_curvature(apical_area, basal_area, height):
    """Mean curvature of the truncated cone with the given apical area A_a, basal area A_b
    and height h (Methods; MODEL.md "Observables"):

        c = 2 (sqrt(A_b) - sqrt(A_a)) / (h (sqrt(A_a) + sqrt(A_b)))     [V_cell^(-1/3)]

    positive when the basal side is larger (a cell of a convex shell); a spherical-shell
    sector between radii R_a and R_b gives c = 2 / (R_a + R_b) = 1 / R_mid.  h = 0 gives
    +-inf (or nan for equal areas).
    """
    sa = np.sqrt(np.asarray(apical_area, dtype=np.float64))
    sb = np.sqrt(np.asarray(basal_area, dtype=np.float64))
    with np.errstate(divide="ignore", invalid="ignore"):
        return 2.0 * (sb - sa) / (np.asarray(height, dtype=np.float64) * (sa + sb))


def cell_curvatures(apical, basal, cell_ptr, cell_verts):
    """Truncated-cone mean curvature of every cell (:func:`truncated_cone_curvature` of
    its fan areas and :func:`cell_heights`) -> (Nc,) [V_cell^(-1/3)]."""
    ca, aa, _ = face_centroids_areas(apical, cell_ptr, cell_verts)
    cb, ab, _ = face_centroids_areas(basal, cell_ptr, cell_verts)
    return truncated_cone_curvature(aa, ab, height_from_centroids(ca, cb))


def curvature_height_correlation(h, c):
    """Pearson correlation coefficient corr(c, h); nan when undefined (fewer than two
    cells, or h or c constant)."""
    h = np.asarray(h, dtype=np.float64)
    c = np.asarray(c, dtype=np.float64)
    if h.size < 2 or np.all(h == h[0]) or np.all(c == c[0]):
        return float("nan")
    dh = h - h.mean()
    dc = c - c.mean()
    return float(np.dot(dh, dc) / np.sqrt(np.dot(dh, dh) * np.dot(dc, dc)))


def thickness_modulation(h, c):
    """Relative thickness modulation delta = p (h_97.5 - h_2.5) / mean(h) (dimensionless).

    h_q is the q-th percentile of the cell heights (numpy's default linear
    interpolation); p = sign(corr(c, h)) with the Pearson correlation
    :func:`curvature_height_correlation`, and p = +1 when the correlation is exactly 0
    or undefined (constant h or c).  Paper: delta = p Delta h / mean h, p = +1 when
    curvature and thickness are correlated, -1 when anticorrelated.
    """
    h = np.asarray(h, dtype=np.float64)
    lo, hi = np.percentile(h, DELTA_PERCENTILES)
    r = curvature_height_correlation(h, c)
    p = -1.0 if r < 0.0 else 1.0  # nan < 0 is False: p = +1 when undefined
    return float(p * (hi - lo) / h.mean())


def fit_h_of_c(h, c):
    """Least-squares straight line h = n + k c through the cells' (c, h) points.

    Returns (n intercept [V_cell^(1/3)], k slope [V_cell^(2/3)]); (nan, nan) when c
    takes fewer than two distinct values.
    """
    h = np.asarray(h, dtype=np.float64)
    c = np.asarray(c, dtype=np.float64)
    if h.size < 2 or np.all(c == c[0]):
        return float("nan"), float("nan")
    dc = c - c.mean()
    k = np.dot(dc, h - h.mean()) / np.dot(dc, dc)
    return float(h.mean() - k * c.mean()), float(k)


# --------------------------------------------------------------------------------------
# anisometry
# --------------------------------------------------------------------------------------


def _anisometry_from_gyration(g):
    """(kappa, long axis) from gyration tensors g (..., 3, 3)."""
    w, v = np.linalg.eigh(g)  # ascending eigenvalues
    g1, g2 = w[..., 2], w[..., 1]
    s = g1 + g2
    with np.errstate(invalid="ignore", divide="ignore"):
        kappa = np.where(s > 0.0, (g1 - g2) / s, 0.0)
    axis = v[..., :, 2]
    # an eigenvector has no sign: make its largest-magnitude component positive
    big = np.take_along_axis(axis, np.argmax(np.abs(axis), axis=-1)[..., None], axis=-1)
    axis = np.where(big < 0.0, -axis, axis)
    return kappa, axis


def anisometry(points):
    """Side anisometry of one face from the gyration tensor of its vertices (Methods).

    G = (1/n) sum_i (p_i - m)(p_i - m)^T, m the vertex mean; g1 >= g2 >= g3 its
    eigenvalues.  kappa = (g1 - g2) / (g1 + g2) (dimensionless, 0 for a regular polygon,
    (a^2 - b^2)/(a^2 + b^2) for the corners of an a x b rectangle); long axis = unit
    eigenvector of g1, sign fixed so that its largest-magnitude component is positive
    (meaningless when kappa = 0).  All points equal: kappa = 0.

    Returns (kappa float, long_axis (3,)).
    """
    p = np.asarray(points, dtype=np.float64)
    d = p - p.mean(axis=0)
    kappa, axis = _anisometry_from_gyration(d.T @ d / p.shape[0])
    return float(kappa), axis


def face_anisometry(points, cell_ptr, cell_verts):
    """:func:`anisometry` of every face of one layer -> (kappa (Nc,), long axes (Nc, 3))."""
    cell_ptr, cell_verts, n_sides, corner_cell, _ = _rings(cell_ptr, cell_verts)
    p = np.asarray(points, dtype=np.float64)[cell_verts]
    d = p - _vertex_means(p, cell_ptr, n_sides)[corner_cell]
    g = np.add.reduceat(d[:, :, None] * d[:, None, :], cell_ptr[:-1], axis=0) / n_sides[:, None, None]
    return _anisometry_from_gyration(g)


def cell_shape_by_sidedness(n_sides, apical_area, basal_area, apical_anisometry, basal_anisometry,
                            apical_long_axis, basal_long_axis) -> dict[str, float]:
    """Cell shape by sidedness (Fig. 2d, Supp. Fig. 9): mean and s.d. over the n-sided
    cells, n in :data:`SIDEDNESS_CLASSES`, of four per-cell quantities.

    - ``area_ratio`` = A_basal / A_apical (dimensionless; Supp. Fig. 9a);
    - ``axis_alignment`` = |r_a . r_b|, the unit long axes of the apical and basal sides
      (:func:`anisometry`; 1 parallel, 0 perpendicular; Supp. Fig. 9b);
    - ``kappa_basal``, ``kappa_apical``: the side anisometries (Supp. Fig. 9c, d).

    Parameters
    ----------
    n_sides : (Nc,) int
        Sides of each cell (apical and basal sides have the same number).
    apical_area, basal_area : (Nc,) float
        Side areas [V_cell^(2/3)], positive.
    apical_anisometry, basal_anisometry : (Nc,) float
        kappa of each side.
    apical_long_axis, basal_long_axis : (Nc, 3) float
        Unit long axes.

    Returns
    -------
    dict
        ``{q}_n{n}_mean`` and ``{q}_n{n}_sd`` for every quantity q and class n: the mean
        and the population s.d. (ddof = 0, so that the statistics of several shapes pool
        exactly with the counts ``n{n}`` of :func:`observe`); NaN for a class without
        cells.
    """
    n_sides = np.asarray(n_sides)
    values = {
        "area_ratio": np.asarray(basal_area, dtype=float) / np.asarray(apical_area, dtype=float),
        "axis_alignment": np.abs(np.einsum("ij,ij->i", np.asarray(apical_long_axis, dtype=float),
                                           np.asarray(basal_long_axis, dtype=float))),
        "kappa_basal": np.asarray(basal_anisometry, dtype=float),
        "kappa_apical": np.asarray(apical_anisometry, dtype=float),
    }
    out = {}
    for q in SIDEDNESS_QUANTITIES:
        for n in SIDEDNESS_CLASSES:
            x = values[q][n_sides == n]
            out[f"{q}_n{n}_mean"] = float(x.mean()) if x.size else float("nan")
            out[f"{q}_n{n}_sd"] = float(x.std()) if x.size else float("nan")
    return out


def pooled_mean_sd(counts, means, sds) -> tuple[float, float, int]:
    """Mean and population s.d. of the union of groups given by their sizes, means and
    population s.d.s (the per-shape statistics of :func:`cell_shape_by_sidedness`):
    M = sum n_i m_i / N, S^2 = sum n_i (s_i^2 + (m_i - M)^2) / N, N = sum n_i, exactly
    the statistics of all the cells together.  Groups with n_i = 0 are left out.

    Returns (M, S, N); (nan, nan, 0) when no group has a member.
    """
    n = np.asarray(counts, dtype=float)
    m = np.asarray(means, dtype=float)
    sd = np.asarray(sds, dtype=float)
    keep = n > 0
    n, m, sd = n[keep], m[keep], sd[keep]
    total = n.sum()
    if total == 0:
        return float("nan"), float("nan"), 0
    mean = float((n * m).sum() / total)
    var = float((n * (sd ** 2 + (m - mean) ** 2)).sum() / total)
    return mean, math.sqrt(max(var, 0.0)), int(total)


# --------------------------------------------------------------------------------------
# centres and the whole record
# --------------------------------------------------------------------------------------


def cell_centers(apical, basal, cell_ptr, cell_verts):
    """Cell centre = mean of its apical and basal face centroids -> (Nc, 3) [V_cell^(1/3)]."""
    ca = face_centroids_areas(apical, cell_ptr, cell_verts)[0]
    cb = face_centroids_areas(basal, cell_ptr, cell_verts)[0]
    return 0.5 * (ca + cb)


def observe(apical, basal, cell_ptr, cell_verts, d_max: int = D_MAX) -> dict:
    """Every per-shape observable of one closed shell, as plain numbers and arrays.

    Returns a dict of three dicts (only Python ints/floats and numpy arrays):

    ``scalars``
        n_cells, midplane_area [V_cell^(2/3)], midplane_volume [V_cell],
        reduced_volume (v = 6 sqrt(pi) V / A^(3/2)), mean_height, delta
        (:func:`thickness_modulation`), corr_ch (corr(c, h), nan if undefined), fit_n,
        fit_k (:func:`fit_h_of_c`), n3 .. n12, n13plus (polygon classes),
        topological_charge (sum_c (6 - n_c), 12 on a closed shell), charge_ok (1 if it
        is 12, else 0), diameter (largest topological distance; g below is cut at d_max),
        and the cell shape by sidedness of :func:`cell_shape_by_sidedness`
        (area_ratio_n5_mean, ..., kappa_apical_n7_sd).
    ``cells`` (one row per cell)
        height, curvature, apical_area, basal_area, n_sides (int64),
        apical_anisometry, basal_anisometry, apical_long_axis (Nc, 3),
        basal_long_axis (Nc, 3), center (Nc, 3).
    ``correlations``
        d = 0..d_max (int64), g5, g7: g_gamma(d) of :func:`topology.pair_correlation`
        (distinct pairs only, so g(0) = 0; zeros when there is no gamma-sided cell).
    """
    cell_ptr = np.asarray(cell_ptr, dtype=np.int64)
    cell_verts = np.asarray(cell_verts, dtype=np.int64)
    ca, aa, _ = face_centroids_areas(apical, cell_ptr, cell_verts)
    cb, ab, _ = face_centroids_areas(basal, cell_ptr, cell_verts)
    h = height_from_centroids(ca, cb)
    c = truncated_cone_curvature(aa, ab, h)
    ka, axa = face_anisometry(apical, cell_ptr, cell_verts)
    kb, axb = face_anisometry(basal, cell_ptr, cell_verts)
    n_sides = np.diff(cell_ptr)
    area, vol = midplane_area_volume(apical, basal, cell_ptr, cell_verts)
    fit_n, fit_k = fit_h_of_c(h, c)
    dist = neighbours.topological_distances(neighbours.cell_adjacency(cell_ptr, cell_verts))
    charge = neighbours.topological_charge(n_sides)

    scalars = {
        "n_cells": int(n_sides.size),
        "midplane_area": area,
        "midplane_volume": vol,
        "reduced_volume": reduced_volume(area, vol),
        "mean_height": float(h.mean()),
        "delta": thickness_modulation(h, c),
        "corr_ch": curvature_height_correlation(h, c),
        "fit_n": fit_n,
        "fit_k": fit_k,
        **polygon_counts(n_sides),
        "topological_charge": charge,
        "charge_ok": int(charge == neighbours.CLOSED_SHELL_CHARGE),
        "diameter": int(dist.max()),
        **cell_shape_by_sidedness(n_sides, aa, ab, ka, kb, axa, axb),
    }
    cells = {
        "height": h,
        "curvature": c,
        "apical_area": aa,
        "basal_area": ab,
        "n_sides": n_sides,
        "apical_anisometry": ka,
        "basal_anisometry": kb,
        "apical_long_axis": axa,
        "basal_long_axis": axb,
        "center": 0.5 * (ca + cb),
    }
    correlations = {"d": np.arange(d_max + 1, dtype=np.int64)}
    for gamma in CORRELATION_CLASSES:
        correlations[f"g{gamma}"] = neighbours.pair_correlation(dist, n_sides, gamma, d_max)
    return {"scalars": scalars, "cells": cells, "correlations": correlations}
