"""Local updates of the face batches (kernels.face_update.refresh_faces) against full rebuilds.

Thousands of random topology changes -- T1 starts (rosettes), resolutions, reverts (the
force rule's reverse swap, then the split) and divisions (dynamics.Integrator.divide,
whose new tissue builds its batches afresh) -- on a small shell, with the both-layer and
the apical-only collapse and both face centres.  After each change the locally updated
batches must hold the same faces (ring in order, kind, owners, by stable id) as a full
rebuild and as the plain face list; every row must list exactly its live slots; every
dead lane must be dead (no owner, in the group's stack, its slots in no row) and every
apical face below its group's ``g_apend``; and energy, gradient (with and without the
OU line tensions) and the lumen-volume gradient must agree with the rebuild's to 1e-12
relative.  The mesh invariants are checked on a copy after each change
(check_invariants marks a tissue's faces stale, which would rebuild them).  (Adapted
from the first local-update attempt, branch localupd, c707be6.)
"""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli import Tissue, check_invariants
from organoid_cli.kernels import face_update as ku
from organoid_cli.kernels import faces as kf
from organoid_cli.kernels import mechanics as mk
from organoid_cli.kernels import params as kp
from organoid_cli.kernels import rosettes as kr
from organoid_cli.kernels import t1 as kt
from organoid_cli.model.dynamics import Growth, Integrator, Mechanics, T1Rule
from organoid_cli.model.initial import spherical_shell
from organoid_cli.model.protocol import rescaled_lumen_volume

NC = 60
V_LUMEN = rescaled_lumen_volume(NC)
MECH = Mechanics(1.2, 1.2, 100.0, 100.0, v_lumen=V_LUMEN)
SPLIT = 0.05
#: worst relative deviations seen, per quantity (printed by the test, for the record)
WORST = {"energy": 0.0, "gradient": 0.0, "lumen_gradient": 0.0}


def _integrator(collapse, face_centre="vertex_mean"):
    tis = Tissue.from_csr(*spherical_shell(NC, v_lumen=V_LUMEN), face_centre=face_centre)
    rule = T1Rule(passive=False, dl=0.05, split_length=SPLIT, profile="constant", k0=0.0, t_max=1.0,
                  collapse=collapse)
    growth = Growth(tau_d=1.0, tau_g=0.1, target_n_cells=10 * NC)
    return Integrator(tis, MECH, rule, dt=1e-4, seed=0, t0=0.0, growth=growth)


def _faces(fb, n_rows, n_cells):
    """{stable id: (ring, kind, plus, minus)} of the live lanes, after checking the layout:
    dead lanes dead and stacked, face_at and lane_face inverse, apical faces below
    g_apend, every row listing its live slots."""
    out = {}
    live_slots = []
    for g in range(int(fb.meta[0])):
        m, f0, nf, s0 = (int(x) for x in (fb.g_size[g], fb.g_face0[g], fb.g_nface[g], fb.g_slot0[g]))
        nd = int(fb.g_ndead[g])
        dead = {int(x) for x in fb.g_dead[f0: f0 + nd]}
        assert len(dead) == nd
        for lane in range(nf):
            b = f0 + lane
            if fb.face_kind[b] == kf.KIND_DEAD:
                assert lane in dead and fb.lane_face[b] == -1
                assert fb.face_plus[b] == n_cells and fb.face_minus[b] == n_cells and fb.fgam[b] == 0.0
                continue
            assert lane not in dead
            fid = int(fb.lane_face[b])
            assert fid >= 0 and int(fb.face_at[fid]) == b and fid not in out
            if fb.face_kind[b] == 0:
                assert lane < int(fb.g_apend[g])
            slots = [s0 + k * nf + lane for k in range(m)]
            live_slots += slots
            out[fid] = (tuple(int(fb.slot_row[s]) for s in slots), int(fb.face_kind[b]), int(fb.face_plus[b]),
                        int(fb.face_minus[b]))
    assert int(fb.meta[1]) == int(fb.g_slot0[int(fb.meta[0]) - 1] + fb.g_size[int(fb.meta[0]) - 1]
                                  * fb.g_nface[int(fb.meta[0]) - 1])
    assert np.all(fb.slot_row[: int(fb.meta[1])] < n_rows)  # dead lanes too: the gather reads valid rows
    listed = []
    for r in range(n_rows):
        p0, n = int(fb.row_ptr[r]), int(fb.row_cnt[r])
        assert p0 + n <= int(fb.row_ptr[r + 1])
        rs = fb.row_slots[p0: p0 + n].astype(np.int64)
        assert np.all(fb.slot_row[rs] == r)
        listed += rs.tolist()
    assert sorted(listed) == sorted(live_slots)
    absent = set(range(fb.face_at.shape[0])) - set(out)
    assert all(fb.face_at[f] == kf.NONE for f in absent)
    return out


def _face_list(tis):
    """The same faces, from the plain face list (kernels.faces.build_faces) of a fresh copy."""
    b = tis.buffers()
    nc = tis.n_cells
    fptr, fidx, fown = b["fptr"], b["fidx"], b["fown"]
    out = set()
    for f in range(int(b["n_faces"])):
        ring = tuple(int(v) for v in fidx[fptr[f]: fptr[f + 1]])
        kind = 0 if f < nc else (1 if f < 2 * nc else 2)
        o0, o1 = int(fown[f, 0]), int(fown[f, 1])
        out.add((ring, kind, *((nc, o0) if kind == 0 else ((o0, nc) if kind == 1 else (o0, o1)))))
    return out


def _copy(tis):
    return Tissue(tis.pos.copy(), tis.rings.copy(), tis.n_sides.copy(), tis.junctions.copy(), tis.v0_cell.copy(),
                  tis.alias.copy(), tis.in_rosette.copy(), tis.face_centre, tis.collapse)


def _energy(tis, fb, gamma=None):
    if gamma is None:
        fb.meta[kf.META_LINE] = 0
    else:
        kf.set_line_tensions(fb, tis.n_cells, gamma, tis.in_rosette)
    grad = np.zeros_like(tis.pos)
    terms = np.zeros(mk.N_TERMS)
    w = mk.energy_gradient(tis.pos, tis.n_cells, MECH.alpha, MECH.beta, MECH.k_cell, tis.v0_cell, MECH.k_lumen,
                           MECH.v_lumen, grad, np.zeros(tis.n_cells), terms, fb)
    return w, grad, terms.copy()


def _dev(key, a, b):
    d = float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))
    WORST[key] = max(WORST[key], d)
    return d


def _check(integ, rng):
    tis = integ.tissue
    fb = integ.buf["batches"]
    n_rows = tis.pos.shape[0]
    got = _faces(fb, n_rows, tis.n_cells)
    ref_tis = _copy(tis)
    fb_ref = ref_tis.buffers()["batches"]
    ref = _faces(fb_ref, n_rows, tis.n_cells)
    assert got == ref
    assert set(got.values()) == _face_list(ref_tis)
    gamma = rng.normal(0.0, 0.1, tis.n_junctions) if tis.collapses_basal and rng.random() < 0.5 else None
    w, g, terms = _energy(tis, fb, gamma)
    w_ref, g_ref, terms_ref = _energy(ref_tis, fb_ref, gamma)
    assert np.isfinite(w) and _dev("energy", np.array([w]), np.array([w_ref])) <= 1e-12
    assert _dev("gradient", g, g_ref) <= 1e-12
    assert np.allclose(terms, terms_ref, rtol=1e-12, atol=0.0)
    # the lumen gradient of the implicit step (its loop skips the faces that are not apical)
    mk.lumen_volume_gradient(fb, tis.n_verts)
    mk.lumen_volume_gradient(fb_ref, tis.n_verts)
    assert _dev("lumen_gradient", fb.lumen_grad, fb_ref.lumen_grad) <= 1e-12
    check_invariants(_copy(tis), check_volumes=False)


def _refresh(integ, cells, e):
    tis, b = integ.tissue, integ.buf
    ku.refresh_faces(tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.alias, tis.in_rosette,
                     tis.collapses_basal, cells, tis.junctions[e, 0], tis.junctions[e, 1], b["fptr"], b["fidx"],
                     b["fown"], b["batches"])


def _resolve(integ, r, revert):
    tis = integ.tissue
    e = int(integ.ros_e[r])
    if revert and kr.revert_rosette(tis.rings, tis.n_sides, tis.junctions, integ.ros_e, integ.ros_cells, r,
                                    integ.trial.cells) == kt.T1_OK:
        integ.counts[kp.C_REVERTED] += 1
    cells = integ.ros_cells[r].copy()
    kr.resolve_rosette(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.alias, tis.in_rosette,
                       integ.cell_ros, integ.ros_e, integ.ros_cells, integ.ros_t, integ.counts, r, SPLIT,
                       integ.work, integ.prev_len, 0.0, tis.collapses_basal)
    _refresh(integ, cells, e)


def _start(integ, e):
    tis = integ.tissue
    code = kr.start_rosette(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.n_junctions,
                            tis.alias, tis.in_rosette, integ.cell_ros, integ.ros_e, integ.ros_cells, integ.ros_t,
                            integ.counts, e, 1.0, kp.ROSETTE_ACTIVE, tis.collapses_basal)
    if code == kt.T1_OK:
        _refresh(integ, integ.ros_cells[integ.n_rosettes - 1], e)
    return code


@pytest.mark.parametrize("collapse,face_centre,n_ops", [("both", "vertex_mean", 2500), ("apical", "vertex_mean", 800),
                                                        ("both", "perimeter", 500)])
def test_local_updates_match_full_rebuilds(collapse, face_centre, n_ops):
    integ = _integrator(collapse, face_centre)
    rng = np.random.default_rng(1)
    kinds = {"start": 0, "resolve": 0, "revert": 0, "divide": 0}
    rebuilds = 0
    for _ in range(n_ops):
        fb = integ.buf["batches"]
        before = int(fb.meta[kf.META_REBUILDS])
        u = rng.random()
        if u < 0.01:  # a division of a cell away from the rosettes (Integrator.divide; fresh batches)
            integ.tissue.v0_cell[:] = 1.0
            if integ.divide(int(rng.integers(integ.tissue.n_cells))) == 0:
                kinds["divide"] += 1
        elif integ.n_rosettes and u < 0.5:
            revert = collapse == "both" and rng.random() < 0.3
            _resolve(integ, int(rng.integers(integ.n_rosettes)), revert)
            kinds["revert" if revert else "resolve"] += 1
        elif _start(integ, int(rng.integers(integ.tissue.n_junctions))) == kt.T1_OK:
            kinds["start"] += 1
        rebuilds += int(integ.buf["batches"].meta[kf.META_REBUILDS]) - before if integ.buf["batches"] is fb else 0
        _check(integ, rng)
    assert min(n for kind, n in kinds.items() if kind != "revert" or collapse == "both") > 0, kinds
    n_changes = kinds["start"] + kinds["resolve"] + kinds["revert"]
    print(f"{collapse}/{face_centre}: {kinds}, {rebuilds} rebuilds, worst deviations {WORST}")
    # the slack runs out now and then (both paths are exercised), but most changes are local
    assert 0 < rebuilds < n_changes / 3, (rebuilds, kinds)
