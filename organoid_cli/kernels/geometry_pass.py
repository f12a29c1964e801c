"""The geometry pass of the face batches (Numba only): per face its centre c, area A and
S = sum_i p_i x p_{i+1} (so the volume term 1/6 c . S), one group of equal ring size at
a time, and the OU line-tension energy of the lateral quads.  The formulas are those of
:mod:`kernels.mechanics`; the loop over groups (:func:`_over_groups`) is shared with the
gradient pass (:mod:`kernels.gradient_pass`).  The fast-math flag sets of every kernel
live here."""
from __future__ import annotations

import numpy as np
from numba import literally, njit

from .faces import CENTRE_PERIMETER, META_CENTRE, U1

# Safe fast-math: contraction and reassociation, but NaN / Inf stay observable so the
# stability check keeps working.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
#: The group kernels' loops run vectorised or, where a run-time alias check fails, as
#: scalar code, and which depends on where the arrays happen to lie in memory; without
#: reassociation both paths do the same IEEE operations in the same order, so a run is
#: bit-identical in every process (measured: with FASTMATH the final positions of one
#: spec differed by 8e-15 between two processes).  Contraction (a * b + c as one fused
#: multiply-add) is allowed: it fuses the same products in the vector and the scalar
#: code (tests/simulate/test_simulate.py runs processes with other heap layouts) and makes the
#: step about 7 % faster (README "Performance", 2026-12-22).
EXACT_LANES = {"nsz", "arcp", "afn", "contract"}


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
