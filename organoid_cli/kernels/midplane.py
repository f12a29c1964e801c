"""The midplane surface of the face list (Numba only): its area and enclosed volume, the
reduced volume's input (analysis and the trace)."""
from __future__ import annotations

import numpy as np
from numba import njit

from .geometry_pass import FASTMATH


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def midplane_area_volume(pos, n_verts, n_cells, fptr, fidx):
    """Area and enclosed volume of the midplane surface: vertices (a_j + b_j)/2 on the
    apical faces of the face list (so a rosette's merged vertex counts once, with its
    representative's basal partner b_j: under ``t1.collapse: apical`` the open rosette's
    b_k is left out), fan triangulated like every face."""
    area = 0.0
    vol = 0.0
    for c in range(n_cells):
        s0 = fptr[c]
        n = fptr[c + 1] - s0
        cx = 0.0
        cy = 0.0
        cz = 0.0
        for i in range(n):
            j = fidx[s0 + i]
            cx += 0.5 * (pos[j, 0] + pos[j + n_verts, 0])
            cy += 0.5 * (pos[j, 1] + pos[j + n_verts, 1])
            cz += 0.5 * (pos[j, 2] + pos[j + n_verts, 2])
        cx /= n
        cy /= n
        cz /= n
        j = fidx[s0 + n - 1]
        ax = 0.5 * (pos[j, 0] + pos[j + n_verts, 0]) - cx
        ay = 0.5 * (pos[j, 1] + pos[j + n_verts, 1]) - cy
        az = 0.5 * (pos[j, 2] + pos[j + n_verts, 2]) - cz
        for i in range(n):
            j = fidx[s0 + i]
            bx = 0.5 * (pos[j, 0] + pos[j + n_verts, 0]) - cx
            by = 0.5 * (pos[j, 1] + pos[j + n_verts, 1]) - cy
            bz = 0.5 * (pos[j, 2] + pos[j + n_verts, 2]) - cz
            mx = ay * bz - az * by
            my = az * bx - ax * bz
            mz = ax * by - ay * bx
            area += 0.5 * np.sqrt(mx * mx + my * my + mz * mz)
            vol += (cx * mx + cy * my + cz * mz) / 6.0
            ax = bx
            ay = by
            az = bz
    return area, vol
