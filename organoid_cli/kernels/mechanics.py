"""Compiled energy and exact gradient of the face list (Numba only; the face list and its
batches are kernels.faces, the time loop kernels.dynamics).

Every face is a fan of triangles around its vertex mean c = (1/n) sum_i p_i (MODEL.md
"Mesh").  With a_i = p_i - c and m_i = a_i x a_{i+1}:

    area    A   = 1/2 sum_i |m_i|
    volume  V_f = 1/6 c . sum_i p_i x p_{i+1} = 1/6 c . sum_i m_i      (signed)

    dA/dp_k   = 1/2 [u_{k-1} x a_{k-1} - u_k x a_{k+1}] + (1/n) dA/dc,
    dA/dc     = 1/2 sum_i u_i x (a_{i+1} - a_i),
    dV_f/dp_k = 1/6 [S/n + c x (p_{k-1} - p_{k+1})],   S = sum_i m_i,

with u_i = m_i / |m_i|.  The gradient pass fuses both: with W_k = gamma u_k / 2 + P c / 6
(gamma the face tension, P its signed pressure coefficient dw/dV_f), triangle k gives
a_{k+1} x W_k to vertex k and W_k x a_k to vertex k+1, and every ring vertex gets
(P S / 6 - sum of those) / n, its share of the centre.  The energy (MODEL.md "Energy",
no factor 1/2 on the harmonic terms):

    w = sum_cells (alpha A_a + beta A_b) + sum_junctions A_l
        + K_cell sum_cells (V_c - V0_c)^2 + K_lumen (V_lumen - v_lumen)^2
        [+ sum_junctions gamma_i (l_a,i + l_b,i), the OU scheme's line tensions, on the
           lateral quads' apical and basal edges]

V_lumen is the volume enclosed by the apical surface; V_c = V(basal) - V(apical) +
sum of its lateral quads (signed), so sum_c V_c + V_lumen = volume inside the basal
surface exactly.

With ``model.face_centre: perimeter`` (``fb.meta[META_CENTRE]``) c is the boundary
centroid c = sum_i l_i (p_i + p_{i+1}) / (2L) instead, l_i = |p_{i+1} - p_i|,
L = sum_i l_i, and the centre's share of the gradient goes through dc/dp
(:func:`_gradient_perimeter`); the formulas above hold with c so chosen, except the (1/n)
dA/dc distribution.

The passes run over the face batches of :mod:`kernels.faces` (``FaceBatches``).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .faces import CENTRE_PERIMETER, META_CENTRE, META_LINE, U1
from .geometry_pass import EXACT_LANES, FASTMATH, _line_energy  # noqa: F401  (FASTMATH: the kernels' flags)
from .gradient_pass import _every_gradient, _perimeter_edge
from .midplane import midplane_area_volume  # noqa: F401  (re-exported: callers use mk.midplane_area_volume)
from .reductions import _gather, _volumes, euler_update, face_volumes, row_sums  # noqa: F401

#: indices into the ``terms`` output array
T_APICAL, T_BASAL, T_LATERAL, T_CELL_VOLUME, T_LUMEN_VOLUME, T_V_LUMEN, T_FORCE2 = 0, 1, 2, 3, 4, 5, 6
T_LINE_TENSION = 7  # w_gamma of the OU scheme (line tensions on in the batches, faces.set_line_tensions); else 0
N_TERMS = 8


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def energy_gradient(pos, n_cells, alpha, beta, k_cell, v0_cell, k_lumen, v_lumen, grad, cell_vol, terms, fb):
    """Energy w (returned) and its exact gradient (written into ``grad``, (2V, 3)),
    with the OU scheme's line-tension term sum_i gamma_i (l_a,i + l_b,i) when the
    batches have it on (:func:`kernels.faces.set_line_tensions`; computed in :func:`_group_gradient`).

    ``fb`` is the :class:`kernels.faces.FaceBatches` of the current face list; ``v0_cell`` (Nc,) the
    preferred cell volumes; ``cell_vol`` (Nc,) receives the cell volumes; ``terms``
    (N_TERMS,) the apical, basal, lateral, cell-volume and lumen-volume energies, the
    lumen volume and the largest squared vertex force max_i |grad_i w|^2.  Pass 2, per triangle k of a face (vertices k, k+1, centre c,
    a_k = p_k - c, m_k = a_k x a_{k+1}, W_k = gamma m_k / (2|m_k|) + P c / 6):
    vertex k gets a_{k+1} x W_k and vertex k+1 gets W_k x a_k; every ring vertex then
    gets (P S / 6 - sum of those)/n, the centre's share.  No allocation.
    """
    lumen = _volumes(pos, n_cells, fb, cell_vol)
    n_faces = np.uint64(fb.meta[2])
    pres = fb.pres
    e_cv = 0.0
    for c in range(n_cells):
        d = cell_vol[c] - v0_cell[c]
        e_cv += d * d
        pres[c] = 2.0 * k_cell * d
    pres[n_cells] = 0.0
    dl = lumen - v_lumen
    p_lumen = 2.0 * k_lumen * dl
    ha = 0.5 * alpha
    hb = 0.5 * beta
    pcoef = fb.pcoef
    hgam = fb.hgam
    area2 = fb.area2
    for f in range(n_faces):
        kind = fb.face_kind[f]
        pc = pres[fb.face_plus[f]] - pres[fb.face_minus[f]]
        if kind == 0:
            pc += p_lumen
        pcoef[f] = pc / 6.0
        hgam[f] = ha if kind == 0 else (hb if kind == 1 else (0.5 if kind == 2 else 0.0))  # a dead lane: none
    _every_gradient(fb, fb.meta[META_LINE] != 0)
    w_line = _line_energy(fb) if fb.meta[META_LINE] != 0 else 0.0
    force2 = row_sums(grad, fb)
    area_a = 0.0
    area_b = 0.0
    area_l = 0.0
    for f in range(n_faces):
        kind = fb.face_kind[f]
        if kind == 0:
            area_a += area2[f]
        elif kind == 1:
            area_b += area2[f]
        elif kind == 2:  # not a dead lane (kernels.faces.KIND_DEAD)
            area_l += area2[f]
    terms[T_APICAL] = 0.5 * alpha * area_a
    terms[T_BASAL] = 0.5 * beta * area_b
    terms[T_LATERAL] = 0.5 * area_l
    terms[T_CELL_VOLUME] = k_cell * e_cv
    terms[T_LUMEN_VOLUME] = k_lumen * dl * dl
    terms[T_V_LUMEN] = lumen
    terms[T_FORCE2] = force2
    terms[T_LINE_TENSION] = w_line
    return (terms[T_APICAL] + terms[T_BASAL] + terms[T_LATERAL]
            + terms[T_CELL_VOLUME] + terms[T_LUMEN_VOLUME] + w_line)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def lumen_volume_gradient(fb, n_verts):
    """Gradient of the lumen volume, a = dV_lumen/dr, into ``fb.lumen_grad`` (2V, 3).

    Call after :func:`face_volumes` (it uses the gathered positions, the centres c and
    S of pass 1), over the lanes of each group below ``fb.g_apend`` (kernels.faces.FaceBatches:
    every apical face is there).  V_lumen = sum over apical faces of c . S / 6 with c the vertex mean
    of the m ring vertices, so ring vertex j of a face gets
    a_j = (S / m + c x (p_{j-1} - p_{j+1})) / 6 [V_cell^(2/3)]; only apical rows
    (r < ``n_verts``) are non-zero.  A collapsed partner row (no slot) stays 0.  With
    the perimeter-weighted centre (``fb.meta[META_CENTRE]``) the centre's share S / 6
    goes through dc/dp as in :func:`_group_gradient` instead of S / (6 m) to each vertex.
    """
    out = fb.lumen_grad
    for r in range(n_verts):
        out[r, 0] = 0.0
        out[r, 1] = 0.0
        out[r, 2] = 0.0
    xs = fb.xs
    ys = fb.ys
    zs = fb.zs
    sixth = 1.0 / 6.0
    perim = fb.meta[META_CENTRE] == CENTRE_PERIMETER
    for g in range(fb.meta[0]):
        m = fb.g_size[g]
        nf = fb.g_nface[g]
        s0 = fb.g_slot0[g]
        f0 = fb.g_face0[g]
        inv = 1.0 / m
        for i in range(fb.g_apend[g]):  # the apical faces are in the lanes below g_apend (first after a rebuild)
            f = f0 + i
            if fb.face_kind[f] != 0:
                continue
            ccx = fb.cx[f] * sixth
            ccy = fb.cy[f] * sixth
            ccz = fb.cz[f] * sixth
            weighted = perim and fb.perim[f] > 0.0
            bx = 0.0 if weighted else fb.sx[f] * inv * sixth  # the vertex mean's share S / (6 m)
            by = 0.0 if weighted else fb.sy[f] * inv * sixth
            bz = 0.0 if weighted else fb.sz[f] * inv * sixth
            sp = s0 + (m - U1) * nf + i  # slot of vertex j - 1, j, j + 1
            sa = s0 + i
            for k in range(m):
                sq = sa + nf if k + U1 < m else s0 + i
                dx = xs[sp] - xs[sq]
                dy = ys[sp] - ys[sq]
                dz = zs[sp] - zs[sq]
                r = fb.slot_row[sa]
                out[r, 0] += bx + ccy * dz - ccz * dy
                out[r, 1] += by + ccz * dx - ccx * dz
                out[r, 2] += bz + ccx * dy - ccy * dx
                sp = sa
                sa = sq
            if weighted:  # G = S / 6 through dc/dp (see _gradient_perimeter)
                gx = fb.sx[f] * sixth
                gy = fb.sy[f] * sixth
                gz = fb.sz[f] * sixth
                il = 1.0 / fb.perim[f]
                cx0 = fb.cx[f]
                cy0 = fb.cy[f]
                cz0 = fb.cz[f]
                sa = s0 + (m - U1) * nf + i
                for k in range(m):
                    sb = s0 + k * nf + i
                    half, sk, ex, ey, ez = _perimeter_edge(xs, ys, zs, sa, sb, cx0, cy0, cz0, gx, gy, gz, il)
                    ra = fb.slot_row[sa]
                    rb = fb.slot_row[sb]
                    out[ra, 0] += half * gx - sk * ex
                    out[ra, 1] += half * gy - sk * ey
                    out[ra, 2] += half * gz - sk * ez
                    out[rb, 0] += half * gx + sk * ex
                    out[rb, 1] += half * gy + sk * ey
                    out[rb, 2] += half * gz + sk * ez
                    sa = sb


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def implicit_lumen_direction(grad, a, n_verts, c):
    """Turn ``grad`` into the linearly implicit step direction of the lumen term, in place.

    The lumen term K_L (V_L - v_L)^2 has the rank-one stiff Hessian 2 K_L a a^T
    (a = dV_L/dr, :func:`lumen_volume_gradient`).  Solving (I + c a a^T) d = g with
    c = 2 K_L dt by Sherman--Morrison gives d = g - a c (a . g) / (1 + c |a|^2), and
    r <- r - dt d is the step that treats the lumen volume implicitly and everything
    else explicitly.  Only apical rows (r < ``n_verts``) change.  Returns a . g.
    """
    ag = 0.0
    aa = 0.0
    for r in range(n_verts):
        ag += a[r, 0] * grad[r, 0] + a[r, 1] * grad[r, 1] + a[r, 2] * grad[r, 2]
        aa += a[r, 0] * a[r, 0] + a[r, 1] * a[r, 1] + a[r, 2] * a[r, 2]
    f = c * ag / (1.0 + c * aa)
    for r in range(n_verts):
        grad[r, 0] -= f * a[r, 0]
        grad[r, 1] -= f * a[r, 1]
        grad[r, 2] -= f * a[r, 2]
    return ag


# status codes of the time loop (kernels.dynamics.run_steps)


STEP_OK = 0
STEP_NONFINITE = 1
STEP_TOO_LARGE = 2
STEP_ENERGY_RISING = 3
STEP_T1_STORM = 4
STEP_DIVIDE = 5  # not an instability: a growing cell is ready to divide (counts[C_DIVIDE_CELL]); Python divides

