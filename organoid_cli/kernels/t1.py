"""Compiled topology operations on the ring / junction arrays (Numba only).

T1 swap (MODEL.md "T1 transitions"): junction e = (j, k, L, R) with j -> k in cell L and
k -> j in cell R; C is the third cell at j, D the third cell at k.  Before, the rings
read  L: p_L j k n_L,  R: p_R k j n_R,  C: n_R j p_L,  D: n_L k p_R.  After,
L: p_L j n_L,  R: p_R k n_R,  C: n_R k j p_L,  D: n_L j k p_R, so that j is shared by
(L, C, D), k by (R, C, D), and the junction (j, k) separates D (j -> k) from C (k -> j).
The junctions (k, n_L) and (j, n_R) become (j, n_L) and (k, n_R).
"""
from __future__ import annotations

import numpy as np
from numba import njit

T1_OK = 0
T1_FORBIDDEN_SIDES = 1  # L or R has 3 sides
T1_TOO_MANY_SIDES = 2  # C or D would exceed the ring capacity
T1_BAD_TOPOLOGY = 3  # the neighbourhood is not the 3-fold pattern above
T1_IN_ROSETTE = 4  # the junction or one of its four cells is in a rosette (kernels.dynamics)


@njit(cache=True)
def ring_position(rings, n_sides, c, v):
    """Index of vertex v in the ring of cell c, or -1."""
    for i in range(n_sides[c]):
        if rings[c, i] == v:
            return i
    return -1


@njit(cache=True)
def find_junction(junctions, n_junctions, a, b):
    """Row of the junction joining vertices a and b (either order), or -1."""
    for e in range(n_junctions):
        if (junctions[e, 0] == a and junctions[e, 1] == b) or (junctions[e, 0] == b and junctions[e, 1] == a):
            return e
    return -1


@njit(cache=True)
def _remove_at(rings, n_sides, c, i):
    n = n_sides[c]
    for q in range(i, n - 1):
        rings[c, q] = rings[c, q + 1]
    rings[c, n - 1] = -1
    n_sides[c] = n - 1


@njit(cache=True)
def _insert_before(rings, n_sides, c, i, v):
    n = n_sides[c]
    for q in range(n, i, -1):
        rings[c, q] = rings[c, q - 1]
    rings[c, i] = v
    n_sides[c] = n + 1


@njit(cache=True)
def third_cell(junctions, n_junctions, v, not_a, not_b):
    """The cell at 3-fold vertex v that is neither not_a nor not_b (-1 if none)."""
    for e in range(n_junctions):
        if junctions[e, 0] == v or junctions[e, 1] == v:
            for s in range(2, 4):
                c = junctions[e, s]
                if c != not_a and c != not_b:
                    return c
    return -1


@njit(cache=True)
def _set_junction(junctions, e, a, b, left_of_ab, right_of_ab):
    """Store junction e as (min, max, left, right) for the directed edge a -> b in left_of_ab."""
    if a < b:
        junctions[e, 0] = a
        junctions[e, 1] = b
        junctions[e, 2] = left_of_ab
        junctions[e, 3] = right_of_ab
    else:
        junctions[e, 0] = b
        junctions[e, 1] = a
        junctions[e, 2] = right_of_ab
        junctions[e, 3] = left_of_ab


@njit(cache=True)
def t1_swap(rings, n_sides, junctions, n_junctions, e, cells_out):
    """Swap junction e in place (apical and basal networks share the topology).

    ``cells_out`` (4,) int32 receives (L, R, C, D).  Returns T1_OK or the reason the
    swap was refused (nothing is changed then).
    """
    j0 = junctions[e, 0]
    k0 = junctions[e, 1]
    L = junctions[e, 2]
    R = junctions[e, 3]
    # orient: j -> k in L
    j = j0
    k = k0
    cells_out[0] = L
    cells_out[1] = R
    if n_sides[L] <= 3 or n_sides[R] <= 3:
        return T1_FORBIDDEN_SIDES
    C = third_cell(junctions, n_junctions, j, L, R)
    D = third_cell(junctions, n_junctions, k, L, R)
    cells_out[2] = C
    cells_out[3] = D
    if C < 0 or D < 0 or C == D:
        return T1_BAD_TOPOLOGY
    rows = rings.shape[1]
    if n_sides[C] >= rows or n_sides[D] >= rows:
        return T1_TOO_MANY_SIDES
    iL = ring_position(rings, n_sides, L, k)
    iR = ring_position(rings, n_sides, R, j)
    iCj = ring_position(rings, n_sides, C, j)
    iDk = ring_position(rings, n_sides, D, k)
    if iL < 0 or iR < 0 or iCj < 0 or iDk < 0:
        return T1_BAD_TOPOLOGY
    nL = n_sides[L]
    nR = n_sides[R]
    n_L = rings[L, (iL + 1) % nL]  # after k in L
    n_R = rings[R, (iR + 1) % nR]  # after j in R
    if rings[L, (iL - 1 + nL) % nL] != j or rings[R, (iR - 1 + nR) % nR] != k:
        return T1_BAD_TOPOLOGY
    e_kn = find_junction(junctions, n_junctions, k, n_L)
    e_jn = find_junction(junctions, n_junctions, j, n_R)
    if e_kn < 0 or e_jn < 0:
        return T1_BAD_TOPOLOGY
    _remove_at(rings, n_sides, L, iL)
    _remove_at(rings, n_sides, R, iR)
    _insert_before(rings, n_sides, C, iCj, k)
    _insert_before(rings, n_sides, D, iDk, j)
    # new junction j -> k in D, k -> j in C
    _set_junction(junctions, e, j, k, D, C)
    # L had k -> n_L (L | D); now j -> n_L in L
    _set_junction(junctions, e_kn, j, n_L, L, D)
    # R had j -> n_R (R | C); now k -> n_R in R
    _set_junction(junctions, e_jn, k, n_R, R, C)
    return T1_OK


@njit(cache=True, inline="always")
def junction_squared_lengths(pos, n_verts, j, k):
    """(l_apical^2, l_basal^2) of the junction (j, k) [V_cell^(2/3)]."""
    la = 0.0
    lb = 0.0
    for d in range(3):
        x = pos[j, d] - pos[k, d]
        y = pos[j + n_verts, d] - pos[k + n_verts, d]
        la += x * x
        lb += y * y
    return la, lb


@njit(cache=True)
def junction_midplane_squared_length(pos, n_verts, j, k):
    """|m_j - m_k|^2 of the junction (j, k), m = (apical + basal)/2 its midplane vertices
    [V_cell^(2/3)]: the junction "projected onto the midplane" (paper, Results)."""
    s = 0.0
    for d in range(3):
        x = 0.5 * (pos[j, d] + pos[j + n_verts, d] - pos[k, d] - pos[k + n_verts, d])
        s += x * x
    return s


@njit(cache=True)
def junction_measure(pos, n_verts, j, k, mode):
    """The length the T1 threshold compares with dl, of the junction (j, k)
    [V_cell^(1/3)], by ``mode`` (t1.length, params.LENGTH_*): 0, l = (l_apical +
    l_basal)/2; 1, the midplane edge length |m_j - m_k|; 2, the apical edge l_apical;
    3, min(l_apical, l_basal)."""
    if mode == 1:
        return np.sqrt(junction_midplane_squared_length(pos, n_verts, j, k))
    la2, lb2 = junction_squared_lengths(pos, n_verts, j, k)
    if mode == 2:
        return np.sqrt(la2)
    if mode == 3:
        return np.sqrt(min(la2, lb2))
    return 0.5 * (np.sqrt(la2) + np.sqrt(lb2))


@njit(cache=True)
def junction_lengths(pos, n_verts, junctions, n_junctions, out, mode=0):
    """Junction length of every junction into ``out`` (:func:`junction_measure`)."""
    for e in range(n_junctions):
        out[e] = junction_measure(pos, n_verts, junctions[e, 0], junctions[e, 1], mode)


@njit(cache=True)
def _face_centroid(pos, rings, n_sides, c, off, out):
    n = n_sides[c]
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    for i in range(n):
        v = rings[c, i] + off
        for d in range(3):
            out[d] += pos[v, d]
    for d in range(3):
        out[d] /= n


@njit(cache=True)
def split_pair(pos, n_verts, rings, n_sides, j, k, L, R, separation, work, layers=2):
    """Place the vertex pairs (a_j, a_k) and (b_j, b_k) of a fresh junction.

    Each pair is centred on its midpoint and separated by ``separation`` along the
    direction from cell L's face centroid to cell R's (j on L's side), made
    perpendicular to the local apico-basal axis (midpoint of the basal pair minus that
    of the apical pair).  ``work`` is a (4, 3) float64 scratch array.  With ``layers``
    = 1 only the apical pair is placed (``t1.collapse: apical``: the basal pair was
    never collapsed and stays where it is).
    """
    ma = work[0]
    mb = work[1]
    cl = work[2]
    cr = work[3]
    for d in range(3):
        ma[d] = 0.5 * (pos[j, d] + pos[k, d])
        mb[d] = 0.5 * (pos[j + n_verts, d] + pos[k + n_verts, d])
    ax = mb[0] - ma[0]
    ay = mb[1] - ma[1]
    az = mb[2] - ma[2]
    an = np.sqrt(ax * ax + ay * ay + az * az)
    if an > 0.0:
        ax /= an
        ay /= an
        az /= an
    for layer in range(layers):
        off = layer * n_verts
        _face_centroid(pos, rings, n_sides, L, off, cl)
        _face_centroid(pos, rings, n_sides, R, off, cr)
        dx = cr[0] - cl[0]
        dy = cr[1] - cl[1]
        dz = cr[2] - cl[2]
        p = dx * ax + dy * ay + dz * az
        dx -= p * ax
        dy -= p * ay
        dz -= p * az
        dn = np.sqrt(dx * dx + dy * dy + dz * dz)
        if dn > 0.0:
            dx /= dn
            dy /= dn
            dz /= dn
        m = ma if layer == 0 else mb
        h = 0.5 * separation
        pos[j + off, 0] = m[0] - h * dx
        pos[j + off, 1] = m[1] - h * dy
        pos[j + off, 2] = m[2] - h * dz
        pos[k + off, 0] = m[0] + h * dx
        pos[k + off, 1] = m[1] + h * dy
        pos[k + off, 2] = m[2] + h * dz
