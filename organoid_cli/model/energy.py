"""Energy and exact gradient of a tissue (Python front of ``kernels.mechanics``).

w = sum_cells (alpha A_a + beta A_b) + sum_junctions A_l
    + K_cell sum_cells (V_c - V0)^2 + K_lumen (V_lumen - v_lumen)^2      (MODEL.md "Energy")
    [+ sum_junctions gamma_i (l_a,i + l_b,i)   with the OU activity scheme]

Units: energy in Gamma_l V_cell^(2/3), gradient in Gamma_l V_cell^(1/3).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..kernels import faces as kf
from ..kernels import mechanics as mk
from .tissue import Tissue



class EnergyTerm(NamedTuple):
    """One term of w (MODEL.md "Energy"): its key in the ``terms`` dicts, its trace and
    catalog column, the kernel's slot in ``terms``, the formula and its units."""

    name: str
    column: str
    slot: int
    formula: str
    units: str


#: The energy terms, in the kernel's order; every energy unit is Gamma_l V_cell^(2/3).
#: The energy, the run trace (columns e_*), the catalog, the analysis and the tests read
#: the terms from this table.
ENERGY_TERMS = (
    EnergyTerm("apical", "e_apical", mk.T_APICAL, "alpha sum_c A_apical,c", "Gamma_l V_cell^(2/3)"),
    EnergyTerm("basal", "e_basal", mk.T_BASAL, "beta sum_c A_basal,c", "Gamma_l V_cell^(2/3)"),
    EnergyTerm("lateral", "e_lateral", mk.T_LATERAL, "sum_junctions A_lateral", "Gamma_l V_cell^(2/3)"),
    EnergyTerm("cell_volume", "e_cell_volume", mk.T_CELL_VOLUME, "K_cell sum_c (V_c - V0_c)^2",
               "Gamma_l V_cell^(2/3)"),
    EnergyTerm("lumen_volume", "e_lumen_volume", mk.T_LUMEN_VOLUME, "K_lumen (V_lumen - v_lumen)^2",
               "Gamma_l V_cell^(2/3)"),
    EnergyTerm("line_tension", "e_line_tension", mk.T_LINE_TENSION,
               "sum_junctions gamma_i (l_apical,i + l_basal,i) (OU scheme; 0 otherwise)", "Gamma_l V_cell^(2/3)"),
)
#: trace / catalog columns of the terms, e_apical .. e_lumen_volume
ENERGY_COLUMNS = tuple(term.column for term in ENERGY_TERMS)


def tissue_energy(tissue: Tissue, alpha: float, beta: float, k_cell: float = 100.0,
                  k_lumen: float = 100.0, v_lumen: float = 100.0, line_tension: np.ndarray | None = None):
    """(w, terms, grad (2V,3)) of a Tissue; ``terms`` as in :func:`energy_and_gradient`.

    ``line_tension``: the OU scheme's gamma per junction (E,) [Gamma_l V_cell^(1/3)], or
    None (no line-tension term)."""
    b = tissue.buffers()
    if line_tension is not None:
        kf.set_line_tensions(b["batches"], tissue.n_cells, np.asarray(line_tension, dtype=np.float64),
                             tissue.in_rosette)
    else:
        b["batches"].meta[kf.META_LINE] = 0
    w = mk.energy_gradient(tissue.pos, tissue.n_cells, float(alpha), float(beta), float(k_cell),
                           tissue.v0_cell, float(k_lumen), float(v_lumen), b["grad"], b["cell_vol"],
                           b["terms"], b["batches"])
    t = b["terms"]
    terms = {term.name: float(t[term.slot]) for term in ENERGY_TERMS}
    terms["v_lumen"] = float(t[mk.T_V_LUMEN])
    terms["force_max"] = float(np.sqrt(t[mk.T_FORCE2]))  # largest vertex force max_i |grad_i w|
    terms["cell_volumes"] = b["cell_vol"].copy()
    return float(w), terms, b["grad"].copy()


def energy_and_gradient(apical, basal, cell_ptr, cell_verts, alpha, beta, k_cell=100.0,
                        k_lumen=100.0, v_lumen=100.0, face_centre="vertex_mean"):
    """Energy of an organoid and its exact gradient with respect to every vertex.

    Arguments: apical and basal vertex positions (V, 3) [V_cell^(1/3)], rings in CSR form
    (cell_ptr (Nc+1,), cell_verts), tensions alpha, beta [Gamma_l], moduli K_cell, K_lumen
    [Gamma_l V_cell^(-4/3)], preferred lumen volume v_lumen [V_cell]; V0 = 1; the fan
    centre of the faces, "vertex_mean" or "perimeter" (model.face_centre).

    Returns (w, terms, grad_apical (V,3), grad_basal (V,3)); ``terms`` holds the energies
    of ENERGY_TERMS by name ("apical", ..., "lumen_volume"), the lumen volume
    "v_lumen" and the cell volumes "cell_volumes" (Nc,).
    """
    tissue = Tissue.from_csr(apical, basal, cell_ptr, cell_verts, face_centre=face_centre)
    w, terms, grad = tissue_energy(tissue, alpha, beta, k_cell, k_lumen, v_lumen)
    nv = tissue.n_verts
    return w, terms, grad[:nv].copy(), grad[nv:].copy()
