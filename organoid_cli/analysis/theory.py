"""Theory lines for plots and tests (MODEL.md "Theory lines"; paper Results and
Supplementary Note 1).  Plain functions of the tensions; they accept numpy arrays.

Units: lengths in V_cell^(1/3), areas in V_cell^(2/3), energies in Gamma_l V_cell^(2/3),
curvatures in V_cell^(-1/3).  ``s = alpha + beta`` is the tissue tension,
``alpha - beta`` the differential tension.

Note the two flat reference heights of the paper: the reduced-volume line and the h(c)
intercept use regular *hexagonal* cells, h0 = 2^(1/3)/3^(1/6) s^(2/3); the elastic
constants c0, k_c, k_G of Supplementary Note 1 use *square* sides, h = s^(2/3).
"""
from __future__ import annotations

import numpy as np

#: 2^(1/3) / 3^(1/6) = 1.0491151...: flat hexagonal height prefactor
H0_PREFACTOR = 2.0 ** (1.0 / 3.0) / 3.0 ** (1.0 / 6.0)
#: midplane volume of the simulated shapes used by the paper's reduced-volume line
V_MIDPLANE = 223.0
#: slope line k = lambda1 + lambda2 (alpha - beta) of the h(c) fits (paper: -0.060 +- 0.004,
#: 0.45 +- 0.01)
LAMBDA1 = -0.060
LAMBDA2 = 0.45
#: the intercept and slope lines only describe shapes with alpha + beta below this
FIT_TENSION_MAX = 1.9


def flat_height(tension_sum):
    """Equilibrium height of a flat epithelium of regular hexagonal prisms of volume 1:
    h0 = 2^(1/3)/3^(1/6) (alpha+beta)^(2/3) (from dw/dh = 0 with w = s/h + sqrt(2 sqrt3) h^(1/2)).
    Also the paper's line for the h(c) intercept n."""
    return H0_PREFACTOR * np.asarray(tension_sum, dtype=np.float64) ** (2.0 / 3.0)


def flat_area(tension_sum):
    """Midplane (= apical = basal) area per cell of the flat epithelium, A0 = 1/h0
    = 3^(1/6)/2^(1/3) (alpha+beta)^(-2/3)."""
    return 1.0 / flat_height(tension_sum)


def flat_energy(tension_sum):
    """Energy per cell of the flat epithelium, w0 = 3 (alpha+beta) / h0
    (= s A0 + half the lateral area of one prism, at the optimum)."""
    s = np.asarray(tension_sum, dtype=np.float64)
    return 3.0 * s / flat_height(s)


def reduced_volume_line(tension_sum, n_cells=300, v_mid=V_MIDPLANE):
    """Reduced volume of non-spherical shapes (paper Eq. redvol_semianalytical):
    v = 2^(3/2) 3^(3/4) sqrt(pi) v_mid / Nc^(3/2) (alpha+beta), i.e. Eq. 2 with
    A = Nc A0 and V = v_mid."""
    s = np.asarray(tension_sum, dtype=np.float64)
    n = np.asarray(n_cells, dtype=np.float64)
    return 2.0 ** 1.5 * 3.0 ** 0.75 * np.sqrt(np.pi) * v_mid / n ** 1.5 * s


def spontaneous_curvature(alpha, beta):
    """c0 = 2 (alpha+beta)^(1/3) (alpha-beta) (Supplementary Note 1, square sides)."""
    a = np.asarray(alpha, dtype=np.float64)
    b = np.asarray(beta, dtype=np.float64)
    return 2.0 * (a + b) ** (1.0 / 3.0) * (a - b)


def bending_modulus(tension_sum):
    """Local bending modulus k_c = (alpha+beta)^(1/3) / 4 (Supplementary Note 1)."""
    return 0.25 * np.asarray(tension_sum, dtype=np.float64) ** (1.0 / 3.0)


def gaussian_modulus(tension_sum):
    """Gaussian bending modulus k_G = ((alpha+beta)^2/3 - 1/4) (alpha+beta)^(1/3)."""
    s = np.asarray(tension_sum, dtype=np.float64)
    return (s * s / 3.0 - 0.25) * s ** (1.0 / 3.0)


def slope_line(alpha, beta, lambda1=LAMBDA1, lambda2=LAMBDA2):
    """Slope of the h(c) fits, k = lambda1 + lambda2 (alpha - beta) (paper, thickness-curvature)."""
    return lambda1 + lambda2 * (np.asarray(alpha, dtype=np.float64) - np.asarray(beta, dtype=np.float64))


def shell_height_curvature(n_cells, v_lumen):
    """Height and mean curvature of the perfect spherical shell: h = R_out - R_in,
    c = 2 / (R_in + R_out) = 1 / R_mid (radii from ``protocol.shell_radii``)."""
    from ..model.protocol import shell_radii

    r_in, r_out = shell_radii(n_cells, v_lumen)
    return r_out - r_in, 2.0 / (r_in + r_out)


def _finite_pairs(x, y, who: str, what: str):
    """The pairs (x, y) with both finite, as flat float64 arrays, for a straight-line fit;
    ValueError naming ``who`` unless at least 2 remain with distinct x."""
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if x.size < 2 or np.ptp(x) == 0.0:
        raise ValueError(f"{who}: {x.size} {what} needed, at least 2")
    return x, y


def fit_slope_law(differential, slope):
    """Least-squares fit of the slope law k = lambda1 + lambda2 (alpha - beta) to the
    slopes k of the h(c) fits of a set of shapes (the paper's Supp. Fig. 10b).

    Parameters
    ----------
    differential : array_like
        alpha - beta of each shape.
    slope : array_like
        Slope k of its h(c) fit, in V_cell^(2/3).

    Returns
    -------
    dict
        ``lambda1``, ``lambda2`` and their standard errors ``se1``, ``se2`` (from the
        residual variance, n - 2 degrees of freedom; NaN for fewer than 3 shapes),
        ``rms`` the root-mean-square residual and ``n`` the number of shapes.
    """
    x, y = _finite_pairs(differential, slope, "fit_slope_law", "shape(s) with distinct alpha - beta")
    design = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    resid = y - design @ coef
    se = np.full(2, np.nan)
    if x.size > 2:
        cov = np.linalg.inv(design.T @ design) * (resid @ resid) / (x.size - 2)
        se = np.sqrt(np.diag(cov))
    return {"lambda1": float(coef[0]), "lambda2": float(coef[1]), "se1": float(se[0]), "se2": float(se[1]),
            "rms": float(np.sqrt(np.mean(resid ** 2))), "n": int(x.size)}


def collapse_statistics(x, y):
    """How closely rescaled h(c) points follow the identity line of Fig. 3e.

    Parameters
    ----------
    x : array_like
        (lambda1 + lambda2 (alpha - beta)) c of each cell, in V_cell^(1/3).
    y : array_like
        h - h0(alpha + beta) of each cell, in V_cell^(1/3) (h0: :func:`flat_height`).

    Returns
    -------
    dict
        ``slope`` and ``offset`` of the least-squares line y = slope x + offset,
        ``correlation`` (Pearson's r of x and y), ``rms`` the root-mean-square distance
        from the identity, sqrt(mean((y - x)^2)), ``mean_offset`` mean(y - x), and ``n``
        the number of cells (non-finite pairs left out).
    """
    x, y = _finite_pairs(x, y, "collapse_statistics", "point(s) with distinct x")
    slope, offset = np.polyfit(x, y, 1)
    return {"slope": float(slope), "offset": float(offset), "correlation": float(np.corrcoef(x, y)[0, 1]),
            "rms": float(np.sqrt(np.mean((y - x) ** 2))), "mean_offset": float(np.mean(y - x)), "n": int(x.size)}
