"""``t1.collapse: apical`` (issue 12, the Methods' literal wording): a T1 merges only the
apical pair of its junction into the rosette and splits only that pair at the end; the
basal vertices stay where they are and only the basal network is reconnected, so while
the rosette lasts the junction's lateral face is the triangle (a_j, b_k, b_j).

Shell and parameters as tests/model/test_t1.py (N_c = 100 at the rescaled lumen, alpha = beta
= 1.2, relaxed for 5000 steps with passive T1s on).
"""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli import Tissue, check_invariants
from organoid_cli.model.dynamics import Integrator, Mechanics, T1Rule
from organoid_cli.model.energy import tissue_energy
from organoid_cli.model.initial import spherical_shell
from organoid_cli.kernels import params as kp
from organoid_cli.kernels import rosettes as kr
from organoid_cli.kernels import t1 as kt
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.model.rearrange import junction_lengths
from organoid_cli.simulate import simulate
from organoid_cli.model.spec import SpecError, spec_from_dict
from organoid_cli.model.tissue import cell_volumes
from rosette_fixtures import resolved_copy

NC = 100
V_LUMEN = rescaled_lumen_volume(NC)
MECH = Mechanics(1.2, 1.2, 100.0, 100.0, v_lumen=V_LUMEN)
SPLIT = 5e-4


def _clone(t: Tissue, collapse: str | None = None) -> Tissue:
    return Tissue(t.pos.copy(), t.rings.copy(), t.n_sides.copy(), t.junctions.copy(), t.v0_cell.copy(),
                  t.alias.copy(), t.in_rosette.copy(), t.face_centre, collapse or t.collapse)


def _integrator(tissue, collapse="apical", **rule):
    return Integrator(tissue, MECH, T1Rule(split_length=SPLIT, collapse=collapse, **rule), dt=1e-4, seed=0)


def _refresh(integ):
    integ.tissue.topology_changed()
    integ.buf = integ.tissue.buffers()
    integ.counts[kp.C_N_FACES] = integ.buf["n_faces"]


def _start(integ, e):
    tis = integ.tissue
    code = kr.start_rosette(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.n_junctions,
                            tis.alias, tis.in_rosette, integ.cell_ros, integ.ros_e, integ.ros_cells, integ.ros_t,
                            integ.counts, int(e), integ.t + integ.rule.rosette_time, kp.ROSETTE_ACTIVE,
                            tis.collapses_basal)
    _refresh(integ)
    return int(code)


def _faces(tis):
    b = tis.buffers()
    ptr, idx = b["fptr"].astype(np.int64), b["fidx"].astype(np.int64)
    return [idx[ptr[f]: ptr[f + 1]].tolist() for f in range(b["n_faces"])], b["fown"][: b["n_faces"]]


def _enclosed(points, rings):
    """Volume inside the closed surface of polygon ``rings`` (divergence theorem on the
    vertex-mean fans, computed here independently of the package)."""
    vol = 0.0
    for ring in rings:
        p = points[ring]
        c = p.mean(axis=0)
        for i in range(len(ring)):
            vol += np.dot(c, np.cross(p[i], p[(i + 1) % len(ring)])) / 6.0
    return vol


@pytest.fixture(scope="module")
def relaxed():
    tis = Tissue.from_csr(*spherical_shell(NC, v_lumen=V_LUMEN))
    integ = _integrator(tis, collapse="both")
    assert integ.advance(5000) == (0, 5000)
    integ.resolve_rosettes()
    check_invariants(tis)
    return _clone(tis)


@pytest.fixture(scope="module")
def opened(relaxed):
    """Three apical-only rosettes opened by hand on the longest flippable junctions."""
    tis = _clone(relaxed, "apical")
    integ = _integrator(tis)
    before = tis.pos.copy()
    started = []
    for e in np.argsort(junction_lengths(tis))[::-1]:
        if len(started) == 3:
            break
        if _start(integ, e) == kt.T1_OK:
            started.append(int(e))
    return tis, integ, started, before


def test_apical_collapse_merges_only_the_apical_pair(opened):
    """After start_rosette: a_j = a_k = the old apical midpoint, both basal vertices where
    they were, k aliased to j; the face list keeps every junction's lateral face (F =
    2 Nc + E), the collapsed junction's as the triangle (a_j, b_k, b_j) between the two
    cells that now share it; the basal rings list b_k (not aliased); invariants hold and
    the cell volumes plus the lumen fill the basal surface exactly."""
    tis, integ, started, before = opened
    nv = tis.n_verts
    assert len(started) == 3 and integ.n_rosettes == 3
    faces, owners = _faces(tis)
    assert len(faces) == 2 * tis.n_cells + tis.n_junctions
    for e in started:
        j, k = (int(x) for x in tis.junctions[e, :2])
        if tis.alias[k] != j:
            j, k = k, j
        mid = 0.5 * (before[j] + before[k])
        assert np.array_equal(tis.pos[j], mid) and np.array_equal(tis.pos[k], mid)
        assert np.array_equal(tis.pos[j + nv], before[j + nv]) and np.array_equal(tis.pos[k + nv], before[k + nv])
        assert np.linalg.norm(tis.pos[j + nv] - tis.pos[k + nv]) > 0.3  # a long basal edge, kept
        j0, k0 = (int(x) for x in tis.junctions[e, :2])
        tri = [f for f, own in zip(faces, owners) if len(f) == 3 and {j0 + nv, k0 + nv} <= set(f)]
        assert tri == [[j, k0 + nv, j0 + nv]]
        assert set(owners[faces.index(tri[0])].tolist()) == set(tis.junctions[e, 2:].tolist())
        basal_rings = [f for f in faces[tis.n_cells: 2 * tis.n_cells]]
        assert sum(k + nv in f for f in basal_rings) == 3  # b_k still a 3-fold basal vertex
        assert sum(k in f for f in faces[: tis.n_cells]) == 0  # a_k hidden behind a_j
    check_invariants(tis)
    vols, lumen = cell_volumes(tis)
    basal = [np.asarray(f) - nv for f in faces[tis.n_cells: 2 * tis.n_cells]]
    v_basal = _enclosed(tis.pos[nv:], basal)
    assert abs(vols.sum() + lumen - v_basal) <= 1e-12 * v_basal


def test_gradient_with_apical_only_rosettes_matches_central_differences(opened, geom):
    """The whole energy with the three rosettes open: |fd - analytic| <= 1e-6 max|analytic|
    (h = 1e-6) on every coordinate of the merged apical vertices, of both basal vertices of
    each collapsed junction and of the other vertices of the four cells, and 60 random
    coordinates (seed 6); the hidden apical partner rows get no gradient."""
    tis0, _, started, _ = opened
    tis = _clone(tis0)
    nv = tis.n_verts
    _, _, g = tissue_energy(tis, 1.2, 1.2, 100.0, 100.0, V_LUMEN)
    hidden = []
    rows = set()
    for e in started:
        j, k = (int(x) for x in tis.junctions[e, :2])
        if tis.alias[k] != j:
            j, k = k, j
        hidden.append(k)
        rows.update([j, j + nv, k + nv])
        for c in np.flatnonzero((tis.rings == j).any(axis=1) | (tis.rings == k).any(axis=1)):
            for v in tis.rings[c, : tis.n_sides[c]]:
                rows.update([int(tis.alias[v]), int(v) + nv])
    assert np.all(g[hidden] == 0.0)
    coords = {3 * r + d for r in rows for d in range(3)}
    visible = np.setdiff1d(np.arange(tis.pos.size), [3 * r + d for r in hidden for d in range(3)])
    coords.update(np.random.default_rng(6).choice(visible, 60, replace=False).tolist())
    coords = np.array(sorted(coords))
    fd = geom.central_differences(tis, lambda t: tissue_energy(t, 1.2, 1.2, 100.0, 100.0, V_LUMEN)[0], coords, 1e-6)
    scale = np.abs(g).max()
    err = np.abs(fd - g.ravel()[coords])
    assert err.max() <= 1e-6 * scale, (err.max(), scale, coords[np.argmax(err)])


def test_resolution_splits_only_the_apical_pair(opened):
    """resolve_all: the apical pair split by SPLIT about its midpoint, the basal vertices
    untouched, every alias and rosette flag cleared, F = 2 Nc + E, invariants hold."""
    tis0, integ0, started, _ = opened
    tis = _clone(tis0)
    integ = _integrator(tis)
    for name in ("cell_ros", "ros_e", "ros_cells", "ros_t", "counts"):
        getattr(integ, name)[...] = getattr(integ0, name)
    nv = tis.n_verts
    before = tis.pos.copy()
    integ.resolve_rosettes()
    assert integ.n_rosettes == 0 and np.array_equal(tis.alias, np.arange(nv)) and not tis.in_rosette.any()
    assert np.array_equal(tis.pos[nv:], before[nv:])
    for e in started:
        j, k = (int(x) for x in tis.junctions[e, :2])
        assert np.linalg.norm(tis.pos[j] - tis.pos[k]) == pytest.approx(SPLIT, rel=1e-9)
        assert np.allclose(0.5 * (tis.pos[j] + tis.pos[k]), before[j], atol=1e-15)
    faces, _ = _faces(tis)
    assert len(faces) == 2 * tis.n_cells + tis.n_junctions and all(len(f) >= 4 for f in faces[2 * tis.n_cells:])
    check_invariants(tis)


def test_active_run_with_apical_collapse_keeps_the_mesh_and_differs_from_both(relaxed):
    """An active N_c = 100 run (k_T1 = 300 constant for t = 0.3, passive T1s on): the
    rosettes open and close through the loop (active and passive T1s), the final mesh
    passes the invariants with every rosette resolved, and it is not the run in which
    both pairs collapse (same seed, same events drawn)."""
    ends = {}
    for collapse in ("apical", "both"):
        tis = _clone(relaxed, collapse)
        integ = _integrator(tis, collapse=collapse, profile="constant", k0=300.0, t_max=1.0)
        code, steps = integ.advance(3000)
        assert (code, steps) == (0, 3000)
        c = integ.t1_counts()
        assert c["t1_active"] >= 40, c
        integ.resolve_rosettes()
        check_invariants(tis)
        ends[collapse] = tis.pos.copy()
    assert not np.allclose(ends["apical"], ends["both"])


def test_spec_records_refuses_and_passes_the_rule():
    """t1.collapse reaches the rule text of a run; the combinations it does not support are
    refused by the spec naming the field, and by the integrator for hand-made rules."""
    base = {"model": {"n_cells": 32, "lumen_rescaling": True, "v_lumen": None},
            "protocol": {"t_pre": 0.0, "t_max": 0.05}, "output": {"trace_dt": 0.05},
            "activity": {"profile": "constant", "k_t1": 200.0}}
    r = simulate(spec_from_dict({**base, "t1": {"collapse": "apical"}}))
    assert r.status == "finished" and "the apical pair merged at its midpoint, the basal pair left" in r.rules["t1"]
    assert "the apical and the basal pair each merged" in simulate(spec_from_dict(base)).rules["t1"]
    for extra, needle in (({"t1": {"collapse": "apical"}, "activity": {"scheme": "ou", "profile": "constant",
                                                                        "sigma": 0.1}}, "activity.scheme"),
                          ({"t1": {"collapse": "apical"}, "growth": {"enabled": True, "target_n_cells": 40},
                            "activity": {"profile": "none", "k_t1": 0.0}}, "growth.enabled")):
        with pytest.raises(SpecError, match="t1.collapse") as err:
            spec_from_dict({**base, **extra})
        assert needle in str(err.value)
    with pytest.raises(ValueError, match="t1.collapse"):
        Integrator(Tissue.from_csr(*spherical_shell(32)), MECH,
                   T1Rule(collapse="apical", activity="ou", profile="constant", sigma0=0.1), dt=1e-4, seed=0)
    forces = spec_from_dict({**base, "t1": {"collapse": "apical", "resolution": "forces"}})
    assert "the forces decide" in simulate(forces).rules["t1"]


def _apical_opening_rate_numpy(tis, j, k):
    """dw/ds of the split apical pair (j, k) from the Python energy: (grad_j - grad_k) . u / 2,
    u the unit vector from a_k to a_j (the basal pair was never merged: not weighed)."""
    _, _, g = tissue_energy(tis, 1.2, 1.2, 100.0, 100.0, V_LUMEN)
    u = tis.pos[j] - tis.pos[k]
    return 0.5 * float((g[j] - g[k]) @ u) / float(np.linalg.norm(u))


def test_forces_resolve_a_four_fold_apical_vertex_either_way(relaxed):
    """t1.collapse apical with t1.resolution forces (issue 39, hypothesis 6: a collapsed
    apical edge as a four-fold apical vertex over a reconnected basal network, resolved by
    the forces in either direction).  On apical-only rosettes opened by hand on 6 short
    and 6 long junctions, rosette_decision (layers = 1) gives the decision that the apical
    opening rates of the two splits give when computed independently from the Python
    energy (split if the new way opens, else revert if the old way does, else hold),
    leaves every array as it was, and the reverted split separates the original cells."""
    order = np.argsort(junction_lengths(relaxed))
    decisions = []
    for e in [*order[:6], *order[-6:]]:
        tis = _clone(relaxed, "apical")
        integ = _integrator(tis, resolution="forces")
        cells_before = frozenset(tis.junctions[e, 2:4].tolist())
        if _start(integ, int(e)) != kt.T1_OK:
            continue
        before = [a.copy() for a in (tis.pos, tis.rings, tis.n_sides, tis.junctions, tis.alias, tis.in_rosette)]
        b = tis.buffers()
        got = kr.rosette_decision(
            tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.alias, tis.in_rosette, tis.v0_cell,
            integ.ros_e, integ.ros_cells, 0, SPLIT, integ.work, b["fptr"], b["fidx"], b["fown"], b["batches"],
            b["grad"], b["cell_vol"], b["terms"], integ.fpar, integ.trial, False, 1)
        after = (tis.pos, tis.rings, tis.n_sides, tis.junctions, tis.alias, tis.in_rosette)
        assert all(np.array_equal(x, y) for x, y in zip(before, after))
        new, jn, kn, _ = resolved_copy(integ, SPLIT, revert=False)
        old, jo, ko, cells_old = resolved_copy(integ, SPLIT, revert=True)
        assert cells_old == cells_before
        assert np.array_equal(new.pos[new.n_verts:], tis.pos[tis.n_verts:])  # the basal layer never moves
        rate_new, rate_old = _apical_opening_rate_numpy(new, jn, kn), _apical_opening_rate_numpy(old, jo, ko)
        want = kr.DECIDE_SPLIT if rate_new < 0 else kr.DECIDE_REVERT if rate_old < 0 else kr.DECIDE_HOLD
        assert got == want, (e, rate_new, rate_old)
        decisions.append(got)
    assert len(decisions) >= 10
    assert kr.DECIDE_REVERT in decisions  # the relaxed shell wants its junctions back (measured: all 12)


def test_active_run_with_apical_collapse_and_forces_keeps_the_mesh(relaxed):
    """The same rule in the loop: an active run (k_T1 = 300 for t = 0.3) reverts some T1s
    and splits others, with the invariants every 300 steps and at the end."""
    tis = _clone(relaxed, "apical")
    integ = _integrator(tis, resolution="forces", profile="constant", k0=300.0, t_max=1.0)
    for _ in range(10):
        assert integ.advance(300) == (0, 300)
        check_invariants(tis, check_volumes=False)
    c = integ.t1_counts()
    assert c["t1_active"] >= 40 and 0 < c["t1_reverted"] < c["t1_active"] + c["t1_passive"], c
    integ.resolve_rosettes()
    check_invariants(tis)
