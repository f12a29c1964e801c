"""Whole-shell measures shared by the run loop (trace) and the analysis (MODEL.md "Observables").

One definition each of what both report: the polygon classes of the cell census and the
reduced volume of the midplane.  Shapes are in the public CSR layout: ``apical`` (V, 3),
``basal`` (V, 3), ``cell_ptr`` (Nc + 1,), ``cell_verts`` (rings counter-clockwise seen
from outside).  Units: lengths V_cell^(1/3), areas V_cell^(2/3), volumes V_cell.
"""
from __future__ import annotations

import numpy as np

#: polygon classes of the cell census (trace columns cells_n3 .. cells_n12, plus
#: cells_n13plus; analysis scalars n3 .. n12, n13plus)
SIDE_CLASSES = tuple(range(3, 13))


def polygon_counts(n_sides) -> dict[str, int]:
    """Cells per polygon class: {"n3": ..., ..., "n12": ..., "n13plus": ...}."""
    counts = np.bincount(np.asarray(n_sides, dtype=np.int64), minlength=SIDE_CLASSES[-1] + 2)
    out = {f"n{n}": int(counts[n]) for n in SIDE_CLASSES}
    out["n13plus"] = int(counts[SIDE_CLASSES[-1] + 1:].sum())
    return out


def midplane_area_volume(apical, basal, cell_ptr, cell_verts) -> tuple[float, float]:
    """(A, V) of the midplane surface (vertices (a_j + b_j)/2): area [V_cell^(2/3)] and
    enclosed volume [V_cell].

    The compiled kernel ``kernels.mechanics.midplane_area_volume``: fan triangles
    around each midplane face's vertex mean, V = sum over the fan triangles of
    det(m, p_i, p_{i+1}) / 6.  V is the enclosed volume only for a closed shell.
    """
    from ..kernels import mechanics as mk

    apical = np.asarray(apical, dtype=np.float64)
    pos = np.ascontiguousarray(np.vstack([apical, np.asarray(basal, dtype=np.float64)]))
    cell_ptr = np.asarray(cell_ptr, dtype=np.int64)
    area, vol = mk.midplane_area_volume(pos, int(apical.shape[0]), int(cell_ptr.size - 1),
                                        cell_ptr.astype(np.uint64),
                                        np.asarray(cell_verts, dtype=np.int64).astype(np.uint64))
    return float(area), float(vol)


def tissue_midplane_area_volume(tissue) -> tuple[float, float]:
    """(A, V) of the midplane of a live Tissue, over its face list (rosette vertices
    merged as the energy sees them), as :func:`midplane_area_volume`."""
    from ..kernels import mechanics as mk

    b = tissue.buffers()
    area, vol = mk.midplane_area_volume(tissue.pos, tissue.n_verts, tissue.n_cells, b["fptr"], b["fidx"])
    return float(area), float(vol)


def reduced_volume(area: float, volume: float) -> float:
    """Reduced volume v = 6 sqrt(pi) V / A^(3/2) (paper Eq. 2) of a closed surface of area
    A and volume V; 1 for a sphere.  With the midplane's (A, V) (:func:`midplane_area_volume`,
    :func:`tissue_midplane_area_volume`) it is the number the run trace records and the
    analysis reports."""
    return float(6.0 * np.sqrt(np.pi) * volume / area ** 1.5)
