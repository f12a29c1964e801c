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
from numba import literally, njit

from .faces import CENTRE_PERIMETER, META_CENTRE, META_LINE, U1

# Safe fast-math: contraction and reassociation, but NaN / Inf stay observable so the
# stability check keeps working.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
#: The group kernels' loops run vectorised or, where a run-time alias check fails, as
#: scalar code, and which depends on where the arrays happen to lie in memory; without
#: reassociation both paths do the same IEEE operations in the same order, so a run is
#: bit-identical in every process (measured: with FASTMATH the final positions of one
#: spec differed by 8e-15 between two processes).  Contraction (a * b + c as one fused
#: multiply-add) is allowed: it fuses the same products in the vector and the scalar
#: code (tests/test_simulate.py runs processes with other heap layouts) and makes the
#: step about 7 % faster (README "Performance", 2026-12-22).
EXACT_LANES = {"nsz", "arcp", "afn", "contract"}

#: indices into the ``terms`` output array
T_APICAL, T_BASAL, T_LATERAL, T_CELL_VOLUME, T_LUMEN_VOLUME, T_V_LUMEN, T_FORCE2 = 0, 1, 2, 3, 4, 5, 6
T_LINE_TENSION = 7  # w_gamma of the OU scheme (line tensions on in the batches, faces.set_line_tensions); else 0
N_TERMS = 8



@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy", inline="always")
def _group_geometry(m, nf, s0, f0, xs, ys, zs, cx, cy, cz, sx, sy, sz):
    """Centre c = (1/m) sum_k p_k and S = sum_k p_k x p_{k+1} of the nf faces of one group.

    Called with ``m`` a compile-time constant (:func:`_geometry_fixed`), the ring loop is
    unrolled, so the loop over the lanes is the innermost one, vectorised, with c and S
    in registers.
    """
    mu = np.uint64(m)  # unsigned index arithmetic throughout (no wrap-around checks)
    inv = 1.0 / m
    for i in range(nf):
        px = 0.0
        py = 0.0
        pz = 0.0
        qx = 0.0
        qy = 0.0
        qz = 0.0
        last = s0 + (mu - U1) * nf + i
        x0 = xs[last]
        y0 = ys[last]
        z0 = zs[last]
        for k in range(mu):
            a = s0 + k * nf + i
            x1 = xs[a]
            y1 = ys[a]
            z1 = zs[a]
            px += x1
            py += y1
            pz += z1
            qx += y0 * z1 - z0 * y1
            qy += z0 * x1 - x0 * z1
            qz += x0 * y1 - y0 * x1
            x0 = x1
            y0 = y1
            z0 = z1
        f = f0 + i
        cx[f] = px * inv
        cy[f] = py * inv
        cz[f] = pz * inv
        sx[f] = qx
        sy[f] = qy
        sz[f] = qz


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


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _line_energy(fb):
    """w_gamma = sum of ``fb.eline`` over the quad group (the lateral faces), after the
    gradient pass with the line tensions on (:func:`_group_gradient`)."""
    for g in range(fb.meta[0]):
        if fb.g_size[g] == 4:
            w = 0.0
            for f in range(fb.g_face0[g], fb.g_face0[g] + fb.g_nface[g]):
                w += fb.eline[f]
            return w
    return 0.0


# The passes over the groups.  Each heavy pass is its own compiled function (compiled
# with EXACT_LANES, whatever its caller's flags), once per ring size that occurs often
# (4: the lateral quads; 5, 6, 7: most cells; ``m`` a literal, so the ring loop unrolls
# and the loop over the lanes is the innermost one) and once for any other size (m at
# run time).  The loops over the groups are inlined into their caller (``inline``), so
# that the heavy passes are linked into as few compiled functions as possible: Numba
# re-optimises and re-generates the machine code of every function it links into each
# caller, and the cold compile time grows with that depth.

@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy")
def _geometry_fixed(m, nf, s0, f0, fb):
    """Geometry pass (:func:`_group_geometry`) on one group of ring size m, m a literal."""
    literally(m)
    _group_geometry(m, nf, s0, f0, fb.xs, fb.ys, fb.zs, fb.cx, fb.cy, fb.cz, fb.sx, fb.sy, fb.sz)


@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy")
def _geometry_any(m, nf, s0, f0, fb):
    """Geometry pass on one group, ring size m at run time (the rare sizes)."""
    _group_geometry(m, nf, s0, f0, fb.xs, fb.ys, fb.zs, fb.cx, fb.cy, fb.cz, fb.sx, fb.sy, fb.sz)


@njit(cache=True, fastmath=EXACT_LANES, error_model="numpy")
def _geometry_perimeter(m, nf, s0, f0, fb, line):
    """Geometry pass on one group with the perimeter-weighted centre (model.face_centre:
    perimeter), ring size m at run time; ``line`` is ignored.  After the vertex-mean pass
    (S, and c for a face of zero perimeter), c = sum_k l_k (p_k + p_{k+1}) / (2L),
    l_k = |p_{k+1} - p_k|, L = sum_k l_k into ``fb.perim``."""
    _group_geometry(m, nf, s0, f0, fb.xs, fb.ys, fb.zs, fb.cx, fb.cy, fb.cz, fb.sx, fb.sy, fb.sz)
    xs = fb.xs
    ys = fb.ys
    zs = fb.zs
    for i in range(nf):
        f = f0 + i
        wx = 0.0
        wy = 0.0
        wz = 0.0
        ll = 0.0
        a = s0 + (m - U1) * nf + i
        for k in range(m):
            b = s0 + k * nf + i
            ex = xs[b] - xs[a]
            ey = ys[b] - ys[a]
            ez = zs[b] - zs[a]
            le = np.sqrt(ex * ex + ey * ey + ez * ez)
            ll += le
            wx += le * (xs[a] + xs[b])
            wy += le * (ys[a] + ys[b])
            wz += le * (zs[a] + zs[b])
            a = b
        fb.perim[f] = ll
        if ll > 0.0:
            fb.cx[f] = 0.5 * wx / ll
            fb.cy[f] = 0.5 * wy / ll
            fb.cz[f] = 0.5 * wz / ll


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


def _over_groups(fixed, any_size, quads_line, perimeter):
    """A loop over every group of the batches, inlined into its caller, that runs one pass
    per group: ``fixed`` (m a literal) on the ring sizes 4, 5, 6 and 7, ``any_size`` on
    the others, and ``quads_line`` instead of ``fixed`` on the quad group when its
    argument ``line`` is true (the OU line tensions, ``fb.meta[META_LINE]``); with the
    perimeter-weighted centre (``fb.meta[META_CENTRE]``) ``perimeter`` on every group."""

    @njit(inline="always")
    def over_groups(fb, line):
        if fb.meta[META_CENTRE] == CENTRE_PERIMETER:
            for g in range(fb.meta[0]):
                perimeter(fb.g_size[g], fb.g_nface[g], fb.g_slot0[g], fb.g_face0[g], fb, line)
            return
        for g in range(fb.meta[0]):
            m = fb.g_size[g]
            nf = fb.g_nface[g]
            s0 = fb.g_slot0[g]
            f0 = fb.g_face0[g]
            if m == 4:
                if line:
                    quads_line(4, nf, s0, f0, fb)
                else:
                    fixed(4, nf, s0, f0, fb)
            elif m == 6:
                fixed(6, nf, s0, f0, fb)
            elif m == 5:
                fixed(5, nf, s0, f0, fb)
            elif m == 7:
                fixed(7, nf, s0, f0, fb)
            else:
                any_size(m, nf, s0, f0, fb)

    return over_groups


#: geometry pass over every group (``line`` is ignored: the geometry has no line term)
_every_geometry = _over_groups(_geometry_fixed, _geometry_any, _geometry_fixed, _geometry_perimeter)
#: gradient pass over every group, with the line tensions on the quads when ``line``
_every_gradient = _over_groups(_gradient_fixed, _gradient_any, _gradient_line_quads, _gradient_perimeter)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _gather(pos, fb):
    """Copy the position of every slot into ``fb.xs``, ``ys``, ``zs``."""
    xs = fb.xs
    ys = fb.ys
    zs = fb.zs
    row = fb.slot_row
    for s in range(np.uint64(fb.meta[1])):
        r = row[s]
        xs[s] = pos[r, 0]
        ys[s] = pos[r, 1]
        zs[s] = pos[r, 2]


@njit(inline="always")
def _volumes(pos, n_cells, fb, cell_vol):
    """(Inlined into its callers: :func:`face_volumes`, :func:`energy_gradient`.)  Pass 1: gather, face centres c and S = sum_k p_k x p_{k+1}, volumes.

    Face volume V_f = c . S / 6 (signed, MODEL.md "Mesh"); ``cell_vol`` (Nc,) receives
    the cell volumes.  Returns the lumen volume (enclosed by the apical faces).
    """
    _gather(pos, fb)
    _every_geometry(fb, False)
    cx = fb.cx
    cy = fb.cy
    cz = fb.cz
    sx = fb.sx
    sy = fb.sy
    sz = fb.sz
    nc = np.uint64(n_cells)
    for c in range(n_cells):
        cell_vol[c] = 0.0
    lumen = 0.0
    for f in range(np.uint64(fb.meta[2])):
        vol = (cx[f] * sx[f] + cy[f] * sy[f] + cz[f] * sz[f]) / 6.0
        p = fb.face_plus[f]
        q = fb.face_minus[f]
        if p < nc:
            cell_vol[p] += vol
        if q < nc:
            cell_vol[q] -= vol
        if fb.face_kind[f] == 0:
            lumen += vol
    return lumen


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def face_volumes(pos, n_cells, fb, cell_vol):
    """Pass 1 of the energy kernel on its own: gather, face centres c and
    S = sum_k p_k x p_{k+1}, volumes V_f = c . S / 6 (signed, MODEL.md "Mesh");
    ``cell_vol`` (Nc,) receives the cell volumes.  Returns the lumen volume (enclosed by
    the apical faces) [V_cell]."""
    return _volumes(pos, n_cells, fb, cell_vol)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def row_sums(grad, fb):
    """(Inlined into :func:`energy_gradient`.)  The gradient of every row of ``pos``,
    grad_r = sum of the slot gradients ``fb.ax``, ``ay``, ``az`` of its slots
    (``fb.row_ptr``, ``fb.row_slots``), into ``grad`` (2V, 3): a reduction per row, no
    scattered read-modify-write.  Returns the largest squared row gradient."""
    ax = fb.ax
    ay = fb.ay
    az = fb.az
    ptr = fb.row_ptr
    slots = fb.row_slots
    force2 = 0.0
    for r in range(grad.shape[0]):
        gx = 0.0
        gy = 0.0
        gz = 0.0
        for q in range(ptr[r], ptr[r + 1]):
            s = slots[q]
            gx += ax[s]
            gy += ay[s]
            gz += az[s]
        grad[r, 0] = gx
        grad[r, 1] = gy
        grad[r, 2] = gz
        force2 = max(force2, gx * gx + gy * gy + gz * gz)
    return force2


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def euler_update(pos, grad, dt):
    """(Inlined into the time loop, kernels.dynamics.run_steps.)  The explicit Euler step
    of the overdamped dynamics, r <- r - dt grad w, in place on ``pos`` (2V, 3)."""
    for i in range(pos.shape[0]):
        pos[i, 0] -= dt * grad[i, 0]
        pos[i, 1] -= dt * grad[i, 1]
        pos[i, 2] -= dt * grad[i, 2]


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
        hgam[f] = ha if kind == 0 else (hb if kind == 1 else 0.5)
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
        else:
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
    S of pass 1).  V_lumen = sum over apical faces of c . S / 6 with c the vertex mean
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
        for i in range(nf):
            f = f0 + i
            if fb.face_kind[f] != 0:
                break  # lanes keep face-list order, apical faces first: the rest is basal or lateral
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
