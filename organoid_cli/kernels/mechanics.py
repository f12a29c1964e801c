"""Compiled energy, exact gradient and explicit-Euler time loop (Numba only).

Layout (structure of arrays, see ``organoid_cli.tissue``):

* ``pos``       (2V, 3) float64: apical vertices in rows 0..V-1, their basal partners in
  rows V..2V-1 (basal j = row V + j).
* ``rings``     (Nc, MAX_SIDES) int32: apical vertex indices of each cell, counter-clockwise
  seen from outside; ``n_sides`` (Nc,) int32 says how many entries are used.
* ``junctions`` (E, 4) int32: (j, k, left, right); cell ``left`` has j -> k in its ring,
  cell ``right`` has k -> j.  Its lateral quad (a_j, a_k, b_k, b_j) is oriented outward
  of ``left``.
* the **face list** derived from them by :func:`build_faces`: faces 0..Nc-1 are the apical
  polygons, Nc..2Nc-1 the basal polygons, 2Nc..2Nc+E-1 the lateral quads; ``fptr``
  (F+1,) and ``fidx`` (8E,) hold each face's rows of ``pos`` in order (apical and basal
  polygons counter-clockwise seen from outside), ``fown`` (F, 2) the owning cell(s);
  all three uint64.

Every face is a fan of triangles around its vertex mean c = (1/n) sum_i p_i (MODEL.md
"Mesh").  With a_i = p_i - c and m_i = a_i x a_{i+1}:

    area    A   = 1/2 sum_i |m_i|
    volume  V_f = 1/6 c . sum_i p_i x p_{i+1} = 1/6 c . sum_i m_i      (signed)

    dA/dp_k   = 1/2 [u_{k-1} x a_{k-1} - u_k x a_{k+1}] + (1/n) dA/dc,
    dA/dc     = 1/2 sum_i u_i x (a_{i+1} - a_i),
    dV_f/dp_k = 1/6 [S/n + c x (p_{k-1} - p_{k+1})],   S = sum_i m_i,

with u_i = m_i / |m_i|.  The gradient pass fuses both: with W_k = gamma u_k / 2 + P c / 6
(gamma the face tension, P its signed pressure coefficient), the face adds
W_{k-1} x a_{k-1} - W_k x a_{k+1} + (gamma dA/dc + P S / 6) / n to vertex k.  The energy (MODEL.md "Energy", no factor 1/2 on the harmonic
terms):

    w = sum_cells (alpha A_a + beta A_b) + sum_junctions A_l
        + K_cell sum_cells (V_c - V0_c)^2 + K_lumen (V_lumen - v_lumen)^2

V_lumen is the volume enclosed by the apical surface; V_c = V(basal) - V(apical) +
sum of its lateral quads (signed), so sum_c V_c + V_lumen = volume inside the basal
surface exactly.  Each step makes two passes over the faces: geometry (centroid,
triangle normals, areas, volumes), then the gradient with the pressures
2 K (V - V0) known.
"""
from __future__ import annotations

import numpy as np
from numba import njit

# Face-list indices are unsigned (uint64): Numba then emits no negative-index
# wrap-around on the hot gathers (about 20 % of the step at Nc = 300).
U0 = np.uint64(0)
U1 = np.uint64(1)

# Safe fast-math: contraction and reassociation, but NaN / Inf stay observable so the
# stability check keeps working.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}

#: indices into the ``terms`` output array
T_APICAL, T_BASAL, T_LATERAL, T_CELL_VOLUME, T_LUMEN_VOLUME, T_V_LUMEN = 0, 1, 2, 3, 4, 5
N_TERMS = 6

#: columns of the per-face scratch array ``fgeo``: 0-2 centroid c, 3-5 S, 6-8 gamma dA/dc, 9 area
N_FGEO = 10


@njit(cache=True)
def _emit_ring(rings, n_sides, c, alias, off, fidx, q):
    """Write cell c's ring (aliased, consecutive repeats dropped) at fidx[q:]; returns new q."""
    start = q
    for i in range(n_sides[c]):
        v = alias[rings[c, i]] + off
        if q > start and fidx[q - 1] == v:
            continue
        fidx[q] = v
        q += 1
    if q - start > 1 and fidx[q - 1] == fidx[start]:
        q -= 1
    return q


@njit(cache=True)
def build_faces(n_verts, rings, n_sides, junctions, n_junctions, alias, in_rosette, fptr, fidx, fown):
    """Fill the face list from rings and junctions; returns the number of faces F.

    ``fptr`` (>= 2Nc+E+1,), ``fidx`` (>= 8E,), ``fown`` (>= 2Nc+E, 2).  Rosettes
    (MODEL.md "T1 transitions"): while junction e = (j, k) is collapsed
    (``in_rosette[e]`` != 0, ``alias[k] == j``) its lateral quad is left out and every
    ring refers to the merged vertex j, so the four cells meet at one true 4-fold vertex
    and the energy stays a smooth function of its position (no degenerate triangles).
    F = 2 Nc + E - (number of rosettes).  Called at start and after every topology change.
    """
    n_cells = n_sides.shape[0]
    q = 0
    fptr[0] = 0
    for c in range(n_cells):
        q = _emit_ring(rings, n_sides, c, alias, 0, fidx, q)
        fptr[c + 1] = q
        fown[c, 0] = c
        fown[c, 1] = c  # second owner: lateral faces only
    for c in range(n_cells):
        q = _emit_ring(rings, n_sides, c, alias, n_verts, fidx, q)
        fptr[n_cells + c + 1] = q
        fown[n_cells + c, 0] = c
        fown[n_cells + c, 1] = c
    f = 2 * n_cells
    for e in range(n_junctions):
        if in_rosette[e] != 0:
            continue
        j = alias[junctions[e, 0]]
        k = alias[junctions[e, 1]]
        fidx[q] = j
        fidx[q + 1] = k
        fidx[q + 2] = k + n_verts
        fidx[q + 3] = j + n_verts
        q += 4
        fptr[f + 1] = q
        fown[f, 0] = junctions[e, 2]
        fown[f, 1] = junctions[e, 3]
        f += 1
    return f


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def face_volumes(pos, n_cells, n_faces, fptr, fidx, fown, alpha, beta, fgeo, fu, cell_vol):
    """Pass 1 over all faces: geometry into ``fgeo``/``fu``; cell volumes into ``cell_vol``.

    For face f with tension gamma (alpha apical, beta basal, 1 lateral), ``fgeo[f]`` =
    (c, S, gamma dA/dc, A) and ``fu[t]`` = gamma u_t / 2 for its triangles.  Returns the
    lumen volume (enclosed by the apical faces, faces 0..Nc-1).
    """
    nc = np.uint64(n_cells)
    for c in range(n_cells):
        cell_vol[c] = 0.0
    lumen = 0.0
    for f in range(np.uint64(n_faces)):
        tension = alpha if f < nc else (beta if f < nc + nc else 1.0)
        s0 = fptr[f]
        n = fptr[f + U1] - s0
        inv = 1.0 / np.float64(n)
        cx = 0.0
        cy = 0.0
        cz = 0.0
        for i in range(n):
            v = fidx[s0 + i]
            cx += pos[v, 0]
            cy += pos[v, 1]
            cz += pos[v, 2]
        cx *= inv
        cy *= inv
        cz *= inv
        v = fidx[s0]
        ax = pos[v, 0] - cx
        ay = pos[v, 1] - cy
        az = pos[v, 2] - cz
        sx = 0.0
        sy = 0.0
        sz = 0.0
        dx = 0.0
        dy = 0.0
        dz = 0.0
        area2 = 0.0
        for i in range(n):
            w = fidx[s0 + i + U1] if i + U1 < n else fidx[s0]
            bx = pos[w, 0] - cx
            by = pos[w, 1] - cy
            bz = pos[w, 2] - cz
            mx = ay * bz - az * by
            my = az * bx - ax * bz
            mz = ax * by - ay * bx
            m = np.sqrt(mx * mx + my * my + mz * mz)
            area2 += m
            sx += mx
            sy += my
            sz += mz
            h = 0.5 * tension / m if m > 0.0 else 0.0
            ux = mx * h
            uy = my * h
            uz = mz * h
            fu[s0 + i, 0] = ux
            fu[s0 + i, 1] = uy
            fu[s0 + i, 2] = uz
            ex = bx - ax
            ey = by - ay
            ez = bz - az
            dx += uy * ez - uz * ey
            dy += uz * ex - ux * ez
            dz += ux * ey - uy * ex
            ax = bx
            ay = by
            az = bz
        fgeo[f, 0] = cx
        fgeo[f, 1] = cy
        fgeo[f, 2] = cz
        fgeo[f, 3] = sx
        fgeo[f, 4] = sy
        fgeo[f, 5] = sz
        fgeo[f, 6] = dx
        fgeo[f, 7] = dy
        fgeo[f, 8] = dz
        fgeo[f, 9] = 0.5 * area2
        vol = (cx * sx + cy * sy + cz * sz) / 6.0
        if f < nc:  # apical: inward for the cell, outward for the lumen
            cell_vol[fown[f, U0]] -= vol
            lumen += vol
        elif f < nc + nc:  # basal
            cell_vol[fown[f, U0]] += vol
        else:  # lateral quad, outward of fown[f, U0]
            cell_vol[fown[f, U0]] += vol
            cell_vol[fown[f, U1]] -= vol
    return lumen


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def energy_gradient(pos, n_cells, n_faces, fptr, fidx, fown, alpha, beta, k_cell, v0_cell, k_lumen,
                    v_lumen, grad, cell_vol, fgeo, fu, terms):
    """Energy w (returned) and its exact gradient (written into ``grad``, (2V, 3)).

    ``v0_cell`` (Nc,) preferred cell volumes; ``cell_vol`` (Nc,) receives the cell
    volumes; ``terms`` (N_TERMS,) receives the apical, basal, lateral, cell-volume and
    lumen-volume energies and the lumen volume.  ``fgeo`` (F, N_FGEO) and ``fu`` (8E, 3)
    are scratch.  No allocation.
    """
    nc = np.uint64(n_cells)
    lumen = face_volumes(pos, n_cells, n_faces, fptr, fidx, fown, alpha, beta, fgeo, fu, cell_vol)
    for i in range(grad.shape[0]):
        grad[i, 0] = 0.0
        grad[i, 1] = 0.0
        grad[i, 2] = 0.0
    dl = lumen - v_lumen
    p_lumen = 2.0 * k_lumen * dl
    area_a = 0.0
    area_b = 0.0
    area_l = 0.0
    for f in range(np.uint64(n_faces)):
        o = fown[f, U0]
        if f < nc:
            vcoef = p_lumen - 2.0 * k_cell * (cell_vol[o] - v0_cell[o])
            area_a += fgeo[f, 9]
        elif f < nc + nc:
            vcoef = 2.0 * k_cell * (cell_vol[o] - v0_cell[o])
            area_b += fgeo[f, 9]
        else:
            r = fown[f, U1]
            vcoef = 2.0 * k_cell * (cell_vol[o] - v0_cell[o] - cell_vol[r] + v0_cell[r])
            area_l += fgeo[f, 9]
        s0 = fptr[f]
        n = fptr[f + U1] - s0
        inv = 1.0 / np.float64(n)
        cx = fgeo[f, 0]
        cy = fgeo[f, 1]
        cz = fgeo[f, 2]
        v6 = vcoef / 6.0
        ox = (fgeo[f, 6] + v6 * fgeo[f, 3]) * inv
        oy = (fgeo[f, 7] + v6 * fgeo[f, 4]) * inv
        oz = (fgeo[f, 8] + v6 * fgeo[f, 5]) * inv
        # g_k = W_{k-1} x a_{k-1} - W_k x a_{k+1} + o,  W_k = gamma u_k / 2 + vcoef c / 6
        vp = fidx[s0 + n - U1]
        px = pos[vp, 0] - cx
        py = pos[vp, 1] - cy
        pz = pos[vp, 2] - cz
        wpx = fu[s0 + n - U1, 0] + v6 * cx
        wpy = fu[s0 + n - U1, 1] + v6 * cy
        wpz = fu[s0 + n - U1, 2] + v6 * cz
        v0 = fidx[s0]
        ax = pos[v0, 0] - cx
        ay = pos[v0, 1] - cy
        az = pos[v0, 2] - cz
        for i in range(n):
            vn = fidx[s0 + i + U1] if i + U1 < n else v0
            nx = pos[vn, 0] - cx
            ny = pos[vn, 1] - cy
            nz = pos[vn, 2] - cz
            wx = fu[s0 + i, 0] + v6 * cx
            wy = fu[s0 + i, 1] + v6 * cy
            wz = fu[s0 + i, 2] + v6 * cz
            vi = fidx[s0 + i]
            grad[vi, 0] += (wpy * pz - wpz * py) - (wy * nz - wz * ny) + ox
            grad[vi, 1] += (wpz * px - wpx * pz) - (wz * nx - wx * nz) + oy
            grad[vi, 2] += (wpx * py - wpy * px) - (wx * ny - wy * nx) + oz
            px = ax
            py = ay
            pz = az
            ax = nx
            ay = ny
            az = nz
            wpx = wx
            wpy = wy
            wpz = wz
    e_cv = 0.0
    for c in range(n_cells):
        d = cell_vol[c] - v0_cell[c]
        e_cv += d * d
    terms[T_APICAL] = alpha * area_a
    terms[T_BASAL] = beta * area_b
    terms[T_LATERAL] = area_l
    terms[T_CELL_VOLUME] = k_cell * e_cv
    terms[T_LUMEN_VOLUME] = k_lumen * dl * dl
    terms[T_V_LUMEN] = lumen
    return (terms[T_APICAL] + terms[T_BASAL] + terms[T_LATERAL]
            + terms[T_CELL_VOLUME] + terms[T_LUMEN_VOLUME])


# status codes of the time loop (kernels.dynamics.run_steps)
STEP_OK = 0
STEP_NONFINITE = 1
STEP_TOO_LARGE = 2
STEP_ENERGY_RISING = 3
STEP_T1_STORM = 4


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def midplane_area_volume(pos, n_verts, n_cells, fptr, fidx):
    """Area and enclosed volume of the midplane surface: vertices (a_j + b_j)/2 on the
    apical faces of the face list (so a rosette's merged vertex counts once), fan
    triangulated like every face."""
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
