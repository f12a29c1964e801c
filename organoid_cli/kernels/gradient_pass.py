"""The gradient pass of the face batches (Numba only): per face the fused area and volume
gradient of the fan triangles (W_k = gamma u_k / 2 + P c / 6, :mod:`kernels.mechanics`),
the centre's share (vertex mean, or through dc/dp for the perimeter-weighted centre),
and the OU line tensions on the lateral quads' apical and basal edges; one group of
equal ring size at a time (:func:`kernels.geometry_pass._over_groups`)."""
from __future__ import annotations

import numpy as np
from numba import literally, njit

from .faces import U1
from .geometry_pass import EXACT_LANES, _over_groups


@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy", inline="always")
def _edge_pull(dx, dy, dz, a, b, fx, fy, fz):
    """Gradient of a tension on the edge from slot a to slot b: f = gamma (p_a - p_b)/l
    onto slot a, -f onto slot b."""
    dx[a] += fx
    dy[a] += fy
    dz[a] += fz
    dx[b] -= fx
    dy[b] -= fy
    dz[b] -= fz


@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy", inline="always")
def _fan_triangles(mu, nf, s0, i, xs, ys, zs, ccx, ccy, ccz, hg, w, dx, dy, dz):
    """The fan of the face in lane i around its centre c = (ccx, ccy, ccz), vertices held
    fixed: triangle k (vertices k, k+1, a = p - c) gives a_{k+1} x W_k to vertex k and
    W_k x a_k to vertex k+1, W_k = hg m_k / |m_k| + w c (hg = gamma/2, w = P/6); each
    slot's sum is written (not added) to ``dx``, ``dy``, ``dz``.  Returns twice the area,
    sum_k |m_k|, and the sum of all those terms (the centre's gradient is then
    w S - that sum)."""
    area = 0.0
    ox = 0.0
    oy = 0.0
    oz = 0.0
    first_x = 0.0
    first_y = 0.0
    first_z = 0.0
    prev_x = 0.0
    prev_y = 0.0
    prev_z = 0.0
    a = s0 + i
    ux = xs[a] - ccx
    uy = ys[a] - ccy
    uz = zs[a] - ccz
    for k in range(mu):
        b = s0 + ((k + U1) % mu) * nf + i
        vx = xs[b] - ccx
        vy = ys[b] - ccy
        vz = zs[b] - ccz
        nx = uy * vz - uz * vy
        ny = uz * vx - ux * vz
        nz = ux * vy - uy * vx
        ln = np.sqrt(nx * nx + ny * ny + nz * nz)
        sc = hg / ln if ln > 0.0 else 0.0  # a zero-area triangle has no area gradient
        area += ln
        hx = sc * nx + w * ccx
        hy = sc * ny + w * ccy
        hz = sc * nz + w * ccz
        dax = vy * hz - vz * hy
        day = vz * hx - vx * hz
        daz = vx * hy - vy * hx
        dbx = hy * uz - hz * uy
        dby = hz * ux - hx * uz
        dbz = hx * uy - hy * ux
        ox += dax + dbx
        oy += day + dby
        oz += daz + dbz
        if k == 0:
            first_x = dax
            first_y = day
            first_z = daz
        else:
            a = s0 + k * nf + i
            dx[a] = dax + prev_x
            dy[a] = day + prev_y
            dz[a] = daz + prev_z
        prev_x = dbx
        prev_y = dby
        prev_z = dbz
        ux = vx
        uy = vy
        uz = vz
    dx[s0 + i] = first_x + prev_x
    dy[s0 + i] = first_y + prev_y
    dz[s0 + i] = first_z + prev_z
    return area, ox, oy, oz


@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy", inline="always")
def _quad_line_tension(nf, s0, i, xs, ys, zs, g, dx, dy, dz):
    """The OU line tension g of the lateral quad in lane i (ring (a_j, a_k, b_k, b_j)):
    adds the gradient of w_gamma = g (l_a + l_b), l_a = |p_0 - p_1| (the junction's
    apical edge), l_b = |p_2 - p_3| (its basal edge), d l/d p_0 = (p_0 - p_1)/l, the
    opposite on p_1 (and on p_2, p_3 for l_b); returns w_gamma.
    [g: Gamma_l V_cell^(1/3); w: Gamma_l V_cell^(2/3)]"""
    a0 = s0 + i
    a1 = a0 + nf
    a2 = a1 + nf
    a3 = a2 + nf
    ux = xs[a0] - xs[a1]
    uy = ys[a0] - ys[a1]
    uz = zs[a0] - zs[a1]
    vx = xs[a2] - xs[a3]
    vy = ys[a2] - ys[a3]
    vz = zs[a2] - zs[a3]
    la = np.sqrt(ux * ux + uy * uy + uz * uz)
    lb = np.sqrt(vx * vx + vy * vy + vz * vz)
    sa = g / la if la > 0.0 else 0.0
    sb = g / lb if lb > 0.0 else 0.0
    _edge_pull(dx, dy, dz, a0, a1, sa * ux, sa * uy, sa * uz)
    _edge_pull(dx, dy, dz, a2, a3, sb * vx, sb * vy, sb * vz)
    return g * (la + lb)


@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy", inline="always")
def _group_gradient(m, nf, s0, f0, xs, ys, zs, cx, cy, cz, sx, sy, sz, hgam, pcoef, area2, dx, dy, dz,
                    line, fgam, eline):
    """Twice the area and the gradient of the nf faces of one group, slot by slot.

    Per face :func:`_fan_triangles`; then every vertex gets (P S / 6 - sum of those) / m,
    its share of the vertex-mean centre.  The slot's total goes to ``dx``, ``dy``,
    ``dz``.  ``m`` is a compile-time constant, as in _group_geometry.

    With ``line`` (a constant True, only for the quad group m = 4, whose lateral faces
    have the ring (a_j, a_k, b_k, b_j)) the OU scheme's line tension of each face's
    junction, gamma_f = ``fgam[f]`` (0 on the polygons of 4-sided cells), is added in
    the same lane (:func:`_quad_line_tension`), its energy into ``eline[f]``.
    """
    mu = np.uint64(m)  # unsigned index arithmetic throughout (no wrap-around checks)
    inv = 1.0 / m
    for i in range(nf):
        f = f0 + i
        w = pcoef[f]
        area, ox, oy, oz = _fan_triangles(mu, nf, s0, i, xs, ys, zs, cx[f], cy[f], cz[f], hgam[f], w, dx, dy, dz)
        area2[f] = area
        ox = (w * sx[f] - ox) * inv
        oy = (w * sy[f] - oy) * inv
        oz = (w * sz[f] - oz) * inv
        for k in range(mu):
            a = s0 + k * nf + i
            dx[a] += ox
            dy[a] += oy
            dz[a] += oz
        if line:
            eline[f] = _quad_line_tension(nf, s0, i, xs, ys, zs, fgam[f], dx, dy, dz)




@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy")
def _gradient_fixed(m, nf, s0, f0, fb):
    """Gradient pass (:func:`_group_gradient`, no line tensions) on one group of ring size
    m, m a literal."""
    literally(m)
    _group_gradient(m, nf, s0, f0, fb.xs, fb.ys, fb.zs, fb.cx, fb.cy, fb.cz, fb.sx, fb.sy, fb.sz, fb.hgam,
                    fb.pcoef, fb.area2, fb.ax, fb.ay, fb.az, False, fb.fgam, fb.eline)


@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy")
def _gradient_any(m, nf, s0, f0, fb):
    """Gradient pass on one group, ring size m at run time (the rare sizes)."""
    _group_gradient(m, nf, s0, f0, fb.xs, fb.ys, fb.zs, fb.cx, fb.cy, fb.cz, fb.sx, fb.sy, fb.sz, fb.hgam,
                    fb.pcoef, fb.area2, fb.ax, fb.ay, fb.az, False, fb.fgam, fb.eline)


@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy")
def _gradient_line_quads(m, nf, s0, f0, fb):
    """Gradient pass with the OU line tensions on the quad group (m the literal 4: the
    lateral faces, ring (a_j, a_k, b_k, b_j))."""
    literally(m)
    _group_gradient(m, nf, s0, f0, fb.xs, fb.ys, fb.zs, fb.cx, fb.cy, fb.cz, fb.sx, fb.sy, fb.sz, fb.hgam,
                    fb.pcoef, fb.area2, fb.ax, fb.ay, fb.az, True, fb.fgam, fb.eline)


@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy", inline="always")
def _perimeter_edge(xs, ys, zs, a, b, ccx, ccy, ccz, gx, gy, gz, il):
    """One edge's share of a gradient G = (gx, gy, gz) with respect to the perimeter-weighted
    centre c = sum_k l_k q_k / L (il = 1/L), edge from slot a to slot b, e = p_b - p_a,
    l = |e|, q its midpoint: both ends get h G with h = l / (2L), and b gets s e, a gets
    -s e, s = G . (q - c) / (L l) (0 on an edge of zero length, whose length has no
    gradient).  Returns (h, s, e)."""
    ex = xs[b] - xs[a]
    ey = ys[b] - ys[a]
    ez = zs[b] - zs[a]
    le = np.sqrt(ex * ex + ey * ey + ez * ez)
    sk = 0.0
    if le > 0.0:
        sk = ((0.5 * (xs[a] + xs[b]) - ccx) * gx + (0.5 * (ys[a] + ys[b]) - ccy) * gy
              + (0.5 * (zs[a] + zs[b]) - ccz) * gz) * il / le
    return 0.5 * le * il, sk, ex, ey, ez


@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy")
def _gradient_perimeter(m, nf, s0, f0, fb, line):
    """Gradient pass on one group with the perimeter-weighted centre (model.face_centre:
    perimeter, :func:`_geometry_perimeter`), ring size m at run time, with the OU line
    tensions on the quad group when ``line``.

    Per face :func:`_fan_triangles`; the centre's gradient G = P S / 6 - sum of those
    goes through dc/dp: from c = sum_k l_k q_k / L (q_k the midpoint of edge k, from p_k
    to p_{k+1}), edge k gives G l_k / (2L) to both of its vertices and
    s_k (p_{k+1} - p_k) / l_k to p_{k+1}, minus that to p_k, s_k = G . (q_k - c) / L.
    A face of zero perimeter (its centre the vertex mean) gives G / m to each vertex.
    """
    xs = fb.xs
    ys = fb.ys
    zs = fb.zs
    dx = fb.ax
    dy = fb.ay
    dz = fb.az
    mu = np.uint64(m)
    inv = 1.0 / m
    quads_line = line and m == 4
    for i in range(nf):
        f = f0 + i
        ccx = fb.cx[f]
        ccy = fb.cy[f]
        ccz = fb.cz[f]
        w = fb.pcoef[f]
        area, ox, oy, oz = _fan_triangles(mu, nf, s0, i, xs, ys, zs, ccx, ccy, ccz, fb.hgam[f], w, dx, dy, dz)
        fb.area2[f] = area
        ox = w * fb.sx[f] - ox
        oy = w * fb.sy[f] - oy
        oz = w * fb.sz[f] - oz
        if fb.perim[f] > 0.0:
            il = 1.0 / fb.perim[f]
            a = s0 + (mu - U1) * nf + i
            for k in range(mu):
                b = s0 + k * nf + i
                half, sk, ex, ey, ez = _perimeter_edge(xs, ys, zs, a, b, ccx, ccy, ccz, ox, oy, oz, il)
                dx[a] += half * ox - sk * ex
                dy[a] += half * oy - sk * ey
                dz[a] += half * oz - sk * ez
                dx[b] += half * ox + sk * ex
                dy[b] += half * oy + sk * ey
                dz[b] += half * oz + sk * ez
                a = b
        else:
            for k in range(mu):
                a = s0 + k * nf + i
                dx[a] += ox * inv
                dy[a] += oy * inv
                dz[a] += oz * inv
        if quads_line:
            fb.eline[f] = _quad_line_tension(nf, s0, i, xs, ys, zs, fb.fgam[f], dx, dy, dz)




#: gradient pass over every group, with the line tensions on the quads when ``line``
_every_gradient = _over_groups(_gradient_fixed, _gradient_any, _gradient_line_quads, _gradient_perimeter)
