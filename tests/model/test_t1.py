"""Tests of the T1 machinery: rosettes (kernels.dynamics.start_rosette / resolve_rosette),
the passive threshold rule, the active Poisson process, activity profiles and the T1
parts of the spec and of simulate().  MODEL.md "T1 transitions", "Mesh".

Shells: spherical_shell(100) at the rescaled lumen volume v(100) = 8.534, alpha = beta =
1.2, K_cell = K_lumen = 100, dt = 1e-4.  "Relaxed" = that shell after 5000 steps
(t = 0.5) with passive T1s on and k_T1 = 0 (module fixture).

Rosettes are opened by hand with ``start_rosette`` on the arrays of an ``Integrator``
(so that a later ``advance`` sees a consistent rosette table) and closed with
``resolve_rosette`` / ``resolve_all``.

Measured here (under load, 2 busy cores): whole file about 6 s once Numba's cache is warm.
Storm: 10,007 T1s in 692 batches, 17,548 refused attempts (cells already in a rosette),
volume identity worst 9e-16.  Poisson (k_T1 = 500, t = 1, seeds 0-3): 524, 472, 474, 499
attempts (expectation 500, sigma 22.4).  simulate() run (k_T1 = 200 linear, t_max = 0.5):
52 attempts (expectation 50), 328 passive T1s.

Former failures, fixed and kept as regression tests: a fresh junction was flipped back
in the very step its rosette resolved about half of the time (now resolve_rosette leaves
it no "last step": prev_len = 0); the pre-relaxation step ending at t = 0 ran at
k_T1(0) = k0 (now no active attempt before t = 0); the energy was not continuous through
a rosette (now the collapsed pair is one aliased vertex in every ring, so the only jump
left is the vertex mean's, tested below).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from organoid_cli import Tissue, check_invariants
from organoid_cli.model.dynamics import Integrator, Mechanics, T1Rule
from organoid_cli.model.energy import tissue_energy
from organoid_cli.model.initial import spherical_shell
from organoid_cli.kernels import dynamics as kd
from organoid_cli.kernels import faces as kf
from organoid_cli.kernels import params as kp
from organoid_cli.kernels import rosettes as kr
from organoid_cli.kernels import t1 as kt
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.model.geometry import SIDE_CLASSES
from organoid_cli.simulate import simulate, t1_rule
from organoid_cli.model.spec import SpecError, spec_from_dict
from organoid_cli.model.tissue import MAX_SIDES, cell_volumes
from organoid_cli.model.rearrange import junction_lengths, t1
from conftest import TERM_PARAMS
from rosette_fixtures import resolved_copy

NC = 100
V_LUMEN = rescaled_lumen_volume(NC)
ALPHA = BETA = 1.2
K_CELL = K_LUMEN = 100.0
DT = 1e-4
MECH = Mechanics(ALPHA, BETA, K_CELL, K_LUMEN, v_lumen=V_LUMEN)
SPLIT = 5e-4


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------


def _clone(t: Tissue) -> Tissue:
    return Tissue(t.pos.copy(), t.rings.copy(), t.n_sides.copy(), t.junctions.copy(), t.v0_cell.copy(),
                  t.alias.copy(), t.in_rosette.copy(), t.face_centre)


def _integrator(tissue, passive=True, k0=0.0, profile="constant", seed=0, t_max=1.0, split=SPLIT, length="mean",
                flip_back="decreased", refractory_time=0.1, resolution="split", active_on="any", dl=0.15):
    rule = T1Rule(passive=passive, dl=dl, split_length=split, profile=profile, k0=k0, t_max=t_max, length=length,
                  flip_back=flip_back, refractory_time=refractory_time, resolution=resolution, active_on=active_on)
    return Integrator(tissue, MECH, rule, dt=DT, seed=seed, t0=0.0)


def _refresh_faces(integ):
    tis = integ.tissue
    tis.topology_changed()
    integ.buf = tis.buffers()
    integ.counts[kp.C_N_FACES] = integ.buf["n_faces"]


def _start(integ, e, refresh=True, kind=kp.ROSETTE_ACTIVE):
    """start_rosette on junction e with the integrator's rosette table (as an active T1
    begins one, or a passive T1 with ``kind`` ROSETTE_PASSIVE); returns the code."""
    tis = integ.tissue
    code = kr.start_rosette(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.n_junctions,
                            tis.alias, tis.in_rosette, integ.cell_ros, integ.ros_e, integ.ros_cells,
                            integ.ros_t, integ.counts, int(e), integ.t + integ.rule.rosette_time, kind)
    if refresh:
        _refresh_faces(integ)
    return int(code)


def _resolve_all(integ, split):
    tis = integ.tissue
    kr.resolve_all(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.alias, tis.in_rosette,
                   integ.cell_ros, integ.ros_e, integ.ros_cells, integ.ros_t, integ.counts, float(split),
                   np.zeros((4, 3)), integ.prev_len)
    _refresh_faces(integ)


def _energy(tissue, params=(ALPHA, BETA, K_CELL, K_LUMEN)):
    a, b, kc, kl = params
    return tissue_energy(tissue, a, b, kc, kl, V_LUMEN)


def _cells_at(tissue, v):
    return set(np.flatnonzero((tissue.rings[:, :] == v).any(axis=1)).tolist())


def _four_cells(tissue, e):
    """(L, R, C, D) of junction e computed from the rings (C at j, D at k)."""
    j, k, left, right = (int(x) for x in tissue.junctions[e])
    (c,) = _cells_at(tissue, j) - {left, right}
    (d,) = _cells_at(tissue, k) - {left, right}
    return left, right, c, d


def _full_state(integ):
    t = integ.tissue
    return [t.pos, t.rings, t.n_sides, t.junctions, t.alias, t.in_rosette, integ.cell_ros, integ.ros_e,
            integ.ros_cells, integ.ros_t, integ.counts, integ.prev_len]


def _snapshot(integ):
    """Copies of everything a run carries, except dstate[D_STEPS] (steps of the last call)."""
    dstate = np.delete(integ.dstate, kp.D_STEPS)
    return [np.array(x, copy=True) for x in _full_state(integ)] + [integ.rng_state.copy(), dstate]


def _same(a, b):
    return len(a) == len(b) and all(x.shape == y.shape and np.array_equal(x, y) for x, y in zip(a, b))


@pytest.fixture(scope="module")
def shell():
    return Tissue.from_csr(*spherical_shell(NC, v_lumen=V_LUMEN))


@pytest.fixture(scope="module")
def relaxed(shell):
    tis = _clone(shell)
    integ = _integrator(tis, passive=True, k0=0.0)
    code, steps = integ.advance(5000)
    assert (code, steps) == (0, 5000)
    integ.resolve_rosettes()
    assert integ.n_rosettes == 0
    check_invariants(tis)
    return _clone(tis)


# --------------------------------------------------------------------------------------
# (a) storm of random T1s through rosettes
# --------------------------------------------------------------------------------------


def test_storm_of_10000_rosette_t1s_keeps_invariants_and_volume_identity(shell, geom):
    """>= 10,000 T1s, each through start_rosette (collapse) and resolve_all (split 5e-4).

    Batches of up to 15 rosettes on uniformly random junctions shorter than 0.4 (collapsing
    a junction of length ~1 at once can invert a cell -- measured: a square whose 1.02-long
    side collapses becomes a triangle of volume -0.029 -- a legitimate negative volume that
    check_invariants flags; without relaxation the positions also contract until cells
    invert), with 10 Euler steps of pure mechanics between batches (no T1 of the
    integrator's own).  Every batch: sum_c (6 - n_c) = 12,
    3..MAX_SIDES sides, finite positions, collapsed partners sit on their representative
    (alias, in_rosette, cell_ros consistent with the table), and after resolution no alias
    remains.  Every 10th batch (and the last): check_invariants with the rosettes OPEN and
    again after resolution, and sum V_c + V_lumen = volume inside the basal surface
    (independent helper on the aliased rings) to 1e-10 relative.
    """
    tis = _clone(shell)
    integ = _integrator(tis, passive=False, k0=0.0)
    nv, ne = tis.n_verts, tis.n_junctions
    rng = np.random.default_rng(12345)
    done = refused = batches = full_checks = 0
    max_open = 0
    worst_identity = 0.0
    while done < 10_000:
        lengths = junction_lengths(tis)
        cand = rng.permutation(np.flatnonzero(lengths < 0.4))
        for e in cand[:45]:
            code = _start(integ, e, refresh=False)
            if code == kt.T1_OK:
                done += 1
            else:
                refused += 1
            if integ.n_rosettes >= 15:
                break
        _refresh_faces(integ)
        batches += 1
        n_open = integ.n_rosettes
        max_open = max(max_open, n_open)
        # rosettes open: bookkeeping
        assert int(np.sum(6 - tis.n_sides.astype(np.int64))) == 12
        assert tis.n_sides.min() >= 3 and tis.n_sides.max() <= MAX_SIDES
        assert np.all(np.isfinite(tis.pos))
        assert int(tis.in_rosette.sum()) == n_open
        assert int(np.sum(tis.alias != np.arange(nv))) == n_open
        assert int(integ.cell_ros.sum()) == 4 * n_open and integ.cell_ros.max() <= 1  # disjoint rosettes
        assert tis.buffers()["n_faces"] == 2 * NC + ne - n_open
        for r in range(n_open):
            e = integ.ros_e[r]
            j, k = tis.junctions[e, :2]
            if tis.alias[k] != j:
                j, k = k, j
            assert tis.alias[k] == j and tis.alias[j] == j and tis.in_rosette[e] == 1
            assert np.array_equal(tis.pos[k], tis.pos[j]) and np.array_equal(tis.pos[k + nv], tis.pos[j + nv])
        last = done >= 10_000
        full = batches % 10 == 0 or last
        if full:
            check_invariants(tis)  # with the rosettes open
            worst_identity = max(worst_identity, geom.volume_identity_error(tis))
        integ.resolve_rosettes()
        assert integ.n_rosettes == 0
        assert np.array_equal(tis.alias, np.arange(nv)) and not tis.in_rosette.any() and not integ.cell_ros.any()
        assert int(np.sum(6 - tis.n_sides.astype(np.int64))) == 12
        assert np.all(np.isfinite(tis.pos))
        if full:
            check_invariants(tis)
            worst_identity = max(worst_identity, geom.volume_identity_error(tis))
            full_checks += 1
        code, steps = integ.advance(10)
        assert (code, steps) == (0, 10)
    assert done >= 10_000
    assert worst_identity <= 1e-10, worst_identity
    assert full_checks >= 60
    # the storm really exercised conflicts and changed the topology a lot
    assert refused > 0 and max_open >= 8
    assert np.bincount(tis.n_sides).nonzero()[0].size >= 4  # at least four polygon classes present
    check_invariants(tis)


# --------------------------------------------------------------------------------------
# (b) energy continuity through collapse, swap and split
# --------------------------------------------------------------------------------------


def _collapse_by_hand(tissue, e):
    nv = tissue.n_verts
    j, k = tissue.junctions[e, :2]
    for off in (0, nv):
        m = 0.5 * (tissue.pos[j + off] + tissue.pos[k + off])
        tissue.pos[j + off] = m
        tissue.pos[k + off] = m
    tissue.topology_changed()


def _continuity_junctions(relaxed):
    """The shortest (l = 0.107, passive-like) and the longest (l = 0.657) junction of the
    relaxed shell."""
    lengths = junction_lengths(relaxed)
    order = np.argsort(lengths)
    return [int(order[0]), int(order[-1])]


@pytest.mark.parametrize("which", [0, 1], ids=["short", "long"])
def test_swap_of_a_collapsed_junction_changes_the_energy_only_through_the_vertex_mean(relaxed, which):
    """Collapse the pairs of junction e to their midpoints by hand (old topology): energy
    E_old.  start_rosette on that state (swap + alias; the midpoints are already there).

    With the MODEL.md faces (fans around the plain vertex mean) the swap cannot be exactly
    continuous: before it, L and R list j and k at the same point, so their vertex means
    weigh it twice; the rosette's merged rings weigh it once (the next test pins that this
    is the whole difference, to 1e-13).  The jump is small: measured -5.3e-3 (-1.3e-5
    relative, short junction) and -8.1e-3 (-1.9e-5, long) of w = 397.6, against a collapse
    of +0.78 / +19.6.  Asserted: |jump| < 1e-4 w and < 2 % of the collapse itself."""
    e = _continuity_junctions(relaxed)[which]
    tis = _clone(relaxed)
    w0 = _energy(tis)[0]
    _collapse_by_hand(tis, e)
    w_old = _energy(tis)[0]
    assert abs(w_old - w0) > 1e-3  # the collapse itself does change the energy
    integ = _integrator(tis)
    pos_before = tis.pos.copy()
    assert _start(integ, e) == kt.T1_OK
    assert np.array_equal(tis.pos, pos_before)  # positions untouched by the swap
    w_ros = _energy(tis)[0]
    assert abs(w_ros - w_old) <= 1e-4 * abs(w_old), (
        f"swap of a collapsed junction changed the energy by {w_ros - w_old:.3e} "
        f"({(w_ros - w_old) / w_old:.2e} relative)")
    assert abs(w_ros - w_old) <= 0.02 * abs(w_old - w0)


def test_rosette_faces_equal_the_old_topology_with_the_pair_aliased(relaxed):
    """Diagnostic for the test above: with the OLD rings and alias[k] = j, in_rosette[e] = 1
    (no swap), the face list and hence the energy are identical to start_rosette's (1e-13
    relative) -- the swap only reorders which rings list k; any energy difference between
    'collapsed by hand' and 'rosette' comes from the duplicated vertex in the rings of L and
    R, which the vertex-mean fan counts twice."""
    for e in _continuity_junctions(relaxed):
        tis = _clone(relaxed)
        _collapse_by_hand(tis, e)
        aliased = _clone(tis)
        j, k = aliased.junctions[e, :2]
        aliased.alias[k] = j
        aliased.in_rosette[e] = 1
        w_alias = _energy(aliased)[0]
        integ = _integrator(tis)
        assert _start(integ, e) == kt.T1_OK
        w_ros = _energy(tis)[0]
        assert abs(w_ros - w_alias) <= 1e-13 * abs(w_ros)


def _perimeter(tis):
    out = _clone(tis)
    out.face_centre = "perimeter"
    return out


@pytest.mark.parametrize("which", [0, 1], ids=["short", "long"])
def test_perimeter_centre_makes_the_swap_and_the_split_continuous(relaxed, which):
    """model.face_centre: perimeter.  The two jumps the vertex mean makes at a T1 (the two
    tests above and below: the doubly counted coincident point) vanish, because an edge of
    zero length has zero weight in c = sum_i l_i (p_i + p_{i+1}) / (2L):

    * swapping a junction collapsed by hand: |E_rosette - E_old| <= 1e-12 E (the vertex
      mean: 1.3e-5 and 1.9e-5 relative);
    * resolving the rosette with split length s: dE(s) -> 0 linearly (dE(5e-5)/dE(5e-4)
      in [0.05, 0.2], |dE(5e-6)| <= 1e-6 E), where the vertex mean tends to a finite
      limit (3.5e-3, -0.34)."""
    e = _continuity_junctions(relaxed)[which]
    tis = _perimeter(relaxed)
    _collapse_by_hand(tis, e)
    w_old = _energy(tis)[0]
    integ = _integrator(tis)
    assert _start(integ, e) == kt.T1_OK
    w_ros = _energy(tis)[0]
    assert abs(w_ros - w_old) <= 1e-12 * abs(w_old), (w_ros - w_old)
    base = _perimeter(relaxed)
    d = []
    for s in (5e-4, 5e-5, 5e-6):
        w_r, w_s, _ = _rosette_then_split(base, e, s)
        d.append(w_s - w_r)
    assert 0.05 <= d[1] / d[0] <= 0.2, d
    assert abs(d[2]) <= 1e-6 * abs(w_ros), d


def _rosette_then_split(relaxed, e, split):
    tis = _clone(relaxed)
    integ = _integrator(tis)
    assert _start(integ, e) == kt.T1_OK
    w_ros = _energy(tis)[0]
    _resolve_all(integ, split)
    return w_ros, _energy(tis)[0], tis


@pytest.mark.parametrize("which", [0, 1], ids=["short", "long"])
def test_resolution_energy_change_has_a_finite_vertex_mean_limit(relaxed, which):
    """Resolving a rosette changes the energy by dE(s).  As s -> 0 it tends to a finite
    limit, not to 0: after the split C and D list both j and k, and the plain vertex mean
    of their faces weighs the (nearly) coincident point twice, where the rosette weighed it
    once (the next test shows that the split itself, from the unmerged zero-length state,
    is continuous).  Measured: short dE = 9.38e-3, 3.99e-3, 3.45e-3 for s = 5e-4, 5e-5,
    5e-6; long -0.308, -0.337, -0.340.  Asserted: dE converges linearly in s (the step from
    5e-5 to 5e-6 is 0.05..0.2 of the step from 5e-4 to 5e-5) and the limit is below 1e-3 of
    the energy."""
    e = _continuity_junctions(relaxed)[which]
    w_ros, w_big, _ = _rosette_then_split(relaxed, e, 5e-4)
    _, w_mid, _ = _rosette_then_split(relaxed, e, 5e-5)
    _, w_small, _ = _rosette_then_split(relaxed, e, 5e-6)
    d_big, d_mid, d_small = w_big - w_ros, w_mid - w_ros, w_small - w_ros
    ratio = (d_small - d_mid) / (d_mid - d_big)
    assert 0.05 <= ratio <= 0.2, (d_big, d_mid, d_small)
    assert abs(d_small) < 1e-3 * abs(w_ros)


@pytest.mark.parametrize("which", [0, 1], ids=["short", "long"])
def test_split_is_continuous_from_the_unaliased_zero_length_junction(relaxed, which):
    """Diagnostic: measured from the NEW topology with the pair at zero length and no alias
    (the s -> 0 limit of a split), the split's energy change is proportional to s
    (ratio dE(5e-5)/dE(5e-4) in [0.05, 0.2]) -- so the finite jump of the test above is the
    switch from the aliased rosette faces to faces listing both coincident vertices.
    Measured ratio 0.0998 (short) and 0.1000 (long)."""
    e = _continuity_junctions(relaxed)[which]
    _, w_big, _ = _rosette_then_split(relaxed, e, 5e-4)
    _, w_small, _ = _rosette_then_split(relaxed, e, 5e-5)
    tis = _clone(relaxed)
    integ = _integrator(tis)
    assert _start(integ, e) == kt.T1_OK
    tis.alias[:] = np.arange(tis.n_verts)
    tis.in_rosette[:] = 0
    tis.topology_changed()
    w_zero = _energy(tis)[0]
    ratio = (w_small - w_zero) / (w_big - w_zero)
    assert 0.05 <= ratio <= 0.2, ratio
    assert abs(w_big - w_zero) < 0.1


# --------------------------------------------------------------------------------------
# (c) finite differences with rosettes open
# --------------------------------------------------------------------------------------



@pytest.fixture(scope="module")
def open_rosettes(relaxed):
    """Relaxed shell with 3 rosettes open (a short, a medium and a long junction), slightly
    perturbed (seed 3, sigma 0.02, partners kept on their representative) so that no term
    sits at a symmetric point."""
    tis = _clone(relaxed)
    integ = _integrator(tis)
    order = np.argsort(junction_lengths(tis))
    started = []
    for e in [order[0], order[len(order) // 2], order[-1], *order[1:]]:
        if len(started) == 3:
            break
        if _start(integ, e) == kt.T1_OK:
            started.append(int(e))
    assert len(started) == 3 and integ.n_rosettes == 3
    nv = tis.n_verts
    tis.pos += 0.02 * np.random.default_rng(3).standard_normal(tis.pos.shape)
    pairs = []
    for e in started:
        j, k = (int(x) for x in tis.junctions[e, :2])
        if tis.alias[k] != j:
            j, k = k, j
        tis.pos[k] = tis.pos[j]
        tis.pos[k + nv] = tis.pos[j + nv]
        pairs.append((j, k))
    tis.topology_changed()
    check_invariants(tis)
    return tis, pairs


def test_line_tension_gradient_with_open_rosettes_matches_central_differences(open_rosettes, geom):
    """The OU scheme's w_gamma = sum gamma_i (l_a,i + l_b,i) (seeded gamma ~ N(0, 0.3^2) on
    every junction, rosette junctions included) with 3 rosettes open: the gradient of the
    whole energy with the term minus the one without it against central differences of
    ``terms["line_tension"]`` (h = 1e-6, |fd - analytic| <= 1e-6 max|analytic|) on every
    coordinate of the merged vertices and of their neighbours along a junction, and 60
    random ones (seed 5); a collapsed junction adds nothing (its pair is one vertex), the
    hidden partner rows get no gradient and moving them changes nothing."""
    tis0, pairs = open_rosettes
    tis = _clone(tis0)
    nv = tis.n_verts
    gamma = 0.3 * np.random.default_rng(5).standard_normal(tis.n_junctions)

    def with_line(tissue):
        return tissue_energy(tissue, ALPHA, BETA, K_CELL, K_LUMEN, V_LUMEN, line_tension=gamma)

    w, terms, g = with_line(tis)
    w0, _, g0 = _energy(tis)
    g = g - g0
    assert terms["line_tension"] != 0.0 and w == pytest.approx(w0 + terms["line_tension"], rel=1e-14)
    hidden = [k for _, k in pairs] + [k + nv for _, k in pairs]
    assert np.all(g[hidden] == 0.0)
    rows = set()
    for j, _ in pairs:
        rows.update([j, j + nv])
        for e in np.flatnonzero((tis.alias[tis.junctions[:, :2]] == j).any(axis=1)):
            for v in tis.junctions[e, :2]:
                rows.update([int(tis.alias[v]), int(tis.alias[v]) + nv])
    coords = {3 * r + d for r in rows for d in range(3)}
    visible = np.setdiff1d(np.arange(tis.pos.size), [3 * r + d for r in hidden for d in range(3)])
    coords.update(np.random.default_rng(5).choice(visible, 60, replace=False).tolist())
    coords = np.array(sorted(coords))
    fd = geom.central_differences(tis, lambda t: with_line(t)[1]["line_tension"], coords, 1e-6)
    scale = np.abs(g).max()
    err = np.abs(fd - g.ravel()[coords])
    assert err.max() <= 1e-6 * scale, (err.max(), scale, coords[np.argmax(err)])
    for r in hidden:
        x0 = tis.pos.copy()
        tis.pos[r, 0] += 1e-3
        assert with_line(tis)[1]["line_tension"] == terms["line_tension"]
        tis.pos[:] = x0


@pytest.mark.parametrize("term", list(TERM_PARAMS))
def test_gradient_with_open_rosettes_matches_central_differences(open_rosettes, term):
    """Per term (isolated as in test_energy.py), |fd - analytic| <= 1e-6 max|analytic|,
    h = 1e-6, on: every coordinate of each merged vertex (apical row j and basal row
    j + V, moved as ONE vertex: the faces never read row k), every coordinate of the
    other vertices of the rosette cells, and 60 random coordinates (seed 4).  The gradient
    is finite and exactly 0 at the hidden partner rows k and k + V (and the energy does
    not depend on them at all: their finite difference is exactly 0)."""
    tis0, pairs = open_rosettes
    tis = _clone(tis0)
    nv = tis.n_verts
    params = TERM_PARAMS[term]
    _, terms, g = _energy(tis, params)
    if term != "lateral":
        g = g - _energy(tis, TERM_PARAMS["lateral"])[2]
    assert terms[term] > 0.0
    assert np.all(np.isfinite(g))
    hidden = [k for _, k in pairs] + [k + nv for _, k in pairs]
    assert np.all(g[hidden] == 0.0)
    rows = set()
    for j, _ in pairs:
        rows.update([j, j + nv])
        for c in _cells_at(tis, j):
            for v in tis.rings[c, : tis.n_sides[c]]:
                if tis.alias[v] == v:
                    rows.update([int(v), int(v) + nv])
    coords = {3 * r + d for r in rows for d in range(3)}
    visible = np.setdiff1d(np.arange(tis.pos.size), [3 * r + d for r in hidden for d in range(3)])
    coords.update(np.random.default_rng(4).choice(visible, 60, replace=False).tolist())
    coords = np.array(sorted(coords))
    h = 1e-6
    x0 = tis.pos.copy()

    def term_energy(x):
        tis.pos[:] = x
        return _energy(tis, params)[1][term]

    fd = np.empty(coords.size)
    for q, i in enumerate(coords):
        xp = x0.copy()
        xm = x0.copy()
        xp.flat[i] += h
        xm.flat[i] -= h
        fd[q] = (term_energy(xp) - term_energy(xm)) / (2 * h)
    scale = np.abs(g).max()
    assert scale > 1e-3
    err = np.abs(fd - g.ravel()[coords])
    assert err.max() <= 1e-6 * scale, (term, err.max(), scale, coords[np.argmax(err)])
    # the merged vertices themselves carry a non-trivial gradient in every term
    merged = [3 * r + d for j, _ in pairs for r in (j, j + nv) for d in range(3)]
    assert np.abs(g.ravel()[merged]).max() > 1e-6 * scale
    # hidden rows: moving them changes nothing
    for r in hidden:
        for d in range(3):
            xp = x0.copy()
            xp[r, d] += 1e-3
            assert term_energy(xp) == term_energy(x0)


# --------------------------------------------------------------------------------------
# (d) Poisson statistics of the active attempts
# --------------------------------------------------------------------------------------

POISSON_K0, POISSON_T = 500.0, 1.0
POISSON_SEEDS = (0, 1, 2, 3)


@pytest.fixture(scope="module")
def poisson_runs(shell):
    out = []
    for seed in POISSON_SEEDS:
        integ = _integrator(_clone(shell), passive=False, k0=POISSON_K0, seed=seed)
        code, steps = integ.advance(int(round(POISSON_T / DT)))
        assert (code, steps) == (0, 10_000)
        out.append(integ.t1_counts())
    return out


def test_active_attempts_are_poisson_with_mean_k_t(poisson_runs):
    """k_T1 = 500 constant, t = 1.0, passive off: attempts (t1_active + t1_active_lost) of
    each seed within 4 sigma of k t = 500 (sigma = sqrt(500) = 22.4); their mean over the
    4 seeds within 4 sigma / 2 of 500; the seeds differ; no passive T1 happened."""
    mu = POISSON_K0 * POISSON_T
    sigma = math.sqrt(mu)
    attempts = np.array([c["t1_active"] + c["t1_active_lost"] for c in poisson_runs])
    assert np.all(np.abs(attempts - mu) <= 4 * sigma), attempts
    assert abs(attempts.mean() - mu) <= 4 * sigma / math.sqrt(len(attempts)), attempts
    assert len(set(attempts.tolist())) > 1
    assert all(c["t1_passive"] == 0 and c["t1_refused"] == 0 for c in poisson_runs)
    assert all(c["t1_active"] > 0.5 * mu for c in poisson_runs)  # most attempts succeed


def test_no_active_attempt_during_pre_relaxation(shell):
    """k_T1 = 0 for the whole pre-relaxation t in [-t_pre, 0] (MODEL.md protocol,
    k_t1 docstring: zero for t < 0).  Start one step before the main phase (t0 = -dt, as
    the last pre-relaxation step of simulate()) at a huge rate k0 = 1e5 (10 expected
    attempts per step): the step that ends at t = 0 belongs to pre-relaxation and must make
    no attempt and integrate no rate; the next step (the first of the main phase) must."""
    integ = _integrator(_clone(shell), passive=False, k0=1e5)
    integ.dstate[kp.D_T] = -DT
    assert integ.advance(1) == (0, 1)
    assert integ.t == pytest.approx(0.0, abs=1e-15)
    c = integ.t1_counts()
    pre = (c["t1_active"] + c["t1_active_lost"], float(integ.dstate[kp.D_LAMBDA]))
    assert integ.advance(1) == (0, 1)
    c = integ.t1_counts()
    assert c["t1_active"] + c["t1_active_lost"] > 0  # the main phase is active
    assert pre == (0, 0.0), (
        f"the pre-relaxation step ending at t = 0 made {pre[0]} active attempts and integrated "
        f"{pre[1]:.3g} of rate (k_T1 evaluated at the end of the step, k_t1(0) = k0)")


@pytest.mark.parametrize("length", ["mean", "midplane"])
def test_active_on_longer_than_dl_drops_exactly_the_events_on_short_junctions(shell, length):
    """t1.active_on longer_than_dl, passive T1s off, k_T1 = 500 for 2000 steps (about 100
    events), the same seed throughout.  dl above every junction: every event is dropped,
    the topology stays, and the run is bit-identical to one without activity (a dropped
    event only draws random numbers).  dl = 1e-9, below every junction, the fresh ones
    (split to 5e-4) too: the run is bit-identical to active_on any (no event is dropped).  dl at the median junction length, stepping
    one step at a time: the dropped events match their expectation (each event drops
    with the step's fraction of free junctions shorter than dl; binomial, 4 sigma), and
    every kept T1 began on a junction at least dl long (its length before the step)."""
    from organoid_cli.model.rearrange import junction_lengths

    lengths = junction_lengths(shell, length)
    steps = 2000
    runs = {}
    for name, dl, active_on, k0 in [("none", 0.15, "any", 0.0), ("above", 1.01 * lengths.max(), "longer_than_dl", 500.0),
                                    ("below", 1e-9, "longer_than_dl", 500.0), ("any", 1e-9, "any", 500.0)]:
        integ = _integrator(_clone(shell), passive=False, k0=k0, seed=5, length=length, active_on=active_on, dl=dl)
        assert integ.advance(steps) == (0, steps)
        runs[name] = integ
    above = runs["above"].t1_counts()
    assert above["t1_active"] == 0 and above["t1_active_lost"] == 0 and above["t1_active_short"] > 50
    assert _same(_full_state(runs["above"])[:6], _full_state(runs["none"])[:6])  # positions and topology
    below, any_ = runs["below"].t1_counts(), runs["any"].t1_counts()
    assert below["t1_active_short"] == 0 and below["t1_active"] > 50
    assert below == any_ and _same(_full_state(runs["below"]), _full_state(runs["any"]))

    median = float(np.median(lengths))
    integ = _integrator(_clone(shell), passive=False, k0=500.0, seed=5, length=length,
                        active_on="longer_than_dl", dl=median)
    kept_lengths = []
    expected = variance = 0.0  # of the dropped events: each event drops with p = (short, free junctions) / E
    for _ in range(steps):
        before = junction_lengths(integ.tissue, length)
        in_before = integ.tissue.in_rosette.copy()
        p = float(np.mean((before < median) & (in_before == 0)))
        c0 = integ.t1_counts()
        assert integ.advance(1) == (0, 1)
        c1 = integ.t1_counts()
        n_events = sum(c1[k] - c0[k] for k in ("t1_active", "t1_active_lost", "t1_active_short"))
        expected += n_events * p
        variance += n_events * p * (1.0 - p)
        if c1["t1_active"] > c0["t1_active"]:
            started = np.flatnonzero((integ.tissue.in_rosette == kp.ROSETTE_ACTIVE) & (in_before == 0))
            kept_lengths.extend(before[started].tolist())
    c = integ.t1_counts()
    assert c["t1_active_short"] > 0 and abs(c["t1_active_short"] - expected) <= 4 * math.sqrt(variance), (c, expected)
    assert kept_lengths and min(kept_lengths) >= median


# --------------------------------------------------------------------------------------
# (e) reproducibility and chunking
# --------------------------------------------------------------------------------------


def _active_run(shell, seed, chunks):
    integ = _integrator(_clone(shell), passive=True, k0=2000.0, seed=seed)
    for n in chunks:
        code, steps = integ.advance(n)
        assert (code, steps) == (0, n)
    return integ


def test_same_seed_is_bit_identical_and_seeds_differ(shell):
    """1000 steps at k_T1 = 2000 with passive T1s: same seed -> identical positions, rings,
    junctions, rosette table, counters and random state; another seed -> different."""
    a = _active_run(shell, 7, [1000])
    b = _active_run(shell, 7, [1000])
    c = _active_run(shell, 8, [1000])
    assert a.t1_counts()["t1_active"] > 50  # the run was really active
    assert _same(_snapshot(a), _snapshot(b))
    assert not np.array_equal(a.tissue.pos, c.tissue.pos)
    assert not np.array_equal(a.rng_state, c.rng_state)
    assert (not np.array_equal(a.tissue.rings, c.tissue.rings)) or a.t1_counts() != c.t1_counts()


@pytest.mark.parametrize("chunks", [[250] * 4, [1, 99, 400, 500]], ids=["4x250", "uneven"])
def test_chunking_does_not_change_the_run(shell, chunks):
    """advance(1000) once == advance in chunks, bit for bit (state carried in dstate/counts)."""
    whole = _active_run(shell, 11, [1000])
    parts = _active_run(shell, 11, chunks)
    assert _same(_snapshot(whole), _snapshot(parts))


@pytest.mark.parametrize("scheme", ["euler", "lumen_implicit"])
@pytest.mark.parametrize("length, flip_back", [("mean", "decreased"), ("midplane", "decreased"),
                                               ("apical", "hysteresis"), ("min", "refractory")])
def test_the_passive_scan_skips_only_junctions_that_cannot_flip(shell, scheme, length, flip_back):
    """The passive scan measures a junction only when the vertex moves since it was last
    measured could have brought it below dl (kernels.dynamics.run_steps); every call
    starts by measuring all of them.  So 1500 single-step calls are the scan without any
    skip, and one call of 1500 steps must give the same run to the bit: positions,
    topology, rosettes, counters and the remembered lengths, at k_T1 = 2000 with every
    length measure, flip-back rule and both schemes."""
    def run(chunks):
        rule = T1Rule(passive=True, dl=0.15, split_length=SPLIT, profile="constant", k0=2000.0, length=length,
                      flip_back=flip_back, refractory_time=0.01)
        integ = Integrator(_clone(shell), MECH, rule, dt=DT, seed=5, t0=0.0, scheme=scheme)
        for n in chunks:
            assert integ.advance(n) == (0, n)
        return integ

    whole = run([1500])
    single = run([1] * 1500)
    assert whole.t1_counts()["t1_passive"] >= 20  # the threshold really fired
    assert _same(_snapshot(whole), _snapshot(single))


# --------------------------------------------------------------------------------------
# (f) the anti-flip-flop rule
# --------------------------------------------------------------------------------------

FLIP_JUNCTIONS = 8
FLIP_STEPS = 1200


def _blocked(integ, e):
    """True when a T1 on junction e would be refused now: L or R has 3 sides, or one of
    L, R, C, D is in a rosette (computed from the rings and the rosette table)."""
    tis = integ.tissue
    if tis.in_rosette[e]:
        return True
    cells = list(_four_cells(tis, e))
    return bool(min(tis.n_sides[cells[:2]]) <= 3 or integ.cell_ros[cells].any())


@pytest.fixture(scope="module")
def flip_histories(relaxed):
    """For the 8 longest junctions of the relaxed shell: a T1 by start_rosette, then
    1200 single steps (advance(1)) with passive T1s on and k_T1 = 0, following row e.

    Per step: observed length before / after (junction_lengths), whether a T1 happened on
    row e (its cell pair changed: a swap replaces (L, R) by (D, C); other swaps only
    rename its vertices), the length that the rule saw (``prev_len[e]`` is written with
    it in the passive loop) and whether e is in a rosette after the step."""
    lengths = junction_lengths(relaxed)
    out = []
    for e in np.argsort(-lengths)[:FLIP_JUNCTIONS]:
        e = int(e)
        tis = _clone(relaxed)
        integ = _integrator(tis, passive=True, k0=0.0)
        assert _start(integ, e) == kt.T1_OK
        steps = []
        before = junction_lengths(tis)[e]
        for _ in range(FLIP_STEPS):
            pair = frozenset(tis.junctions[e, 2:4].tolist())
            was_rosette = bool(tis.in_rosette[e])
            blocked = _blocked(integ, e)
            code, n = integ.advance(1)
            assert (code, n) == (0, 1)
            after = junction_lengths(tis)[e]
            flipped = frozenset(tis.junctions[e, 2:4].tolist()) != pair
            steps.append(dict(before=before, after=after, flipped=flipped, seen=float(integ.prev_len[e]),
                              was_rosette=was_rosette, rosette=bool(tis.in_rosette[e]),
                              blocked=blocked or _blocked(integ, e)))
            before = after
        out.append((e, steps))
    return out


def test_no_passive_t1_on_a_junction_whose_length_increased(flip_histories):
    """The rule (MODEL.md): a passive T1 needs l < dl AND l decreased over the last step.
    Whenever row e flipped during a step, the length the rule saw must be below the
    observed length before that step; in particular a fresh junction (0 while collapsed,
    0.0005 at the resolution step) must not be flipped back in the very step it is split.

    Regression test: it once failed with 8 violations on 6 of the 8 junctions, all at a
    resolution step (resolve_rosette set prev_len[e] = split and the passive loop of the
    same step compared the freshly split length, equal to split only up to rounding, with
    it); resolve_rosette now sets prev_len[e] = 0, so a fresh junction cannot flip in the
    step it is split."""
    violations = []
    for e, steps in flip_histories:
        for s, st in enumerate(steps):
            if st["flipped"] and not st["seen"] < st["before"]:
                violations.append((e, s, st["before"], st["seen"], st["was_rosette"]))
    assert not violations, (
        f"{len(violations)} passive T1s on a junction whose length grew over the step "
        f"(junction, step, length before, length seen by the rule, was in a rosette): {violations[:6]}")


def test_fresh_junctions_closed_by_the_forces_flip_back_and_opened_ones_survive(flip_histories):
    """Both kinds exist among the tracked junctions:
    closed -- after a resolution (not in a rosette, length grew from 0.0005) the length
    later decreases below dl and the junction is flipped back at that step;
    opened -- after its last resolution the junction grows past dl and is never flipped
    again (still unflipped at the end, length > dl).
    Converse: a step on which the junction was out of a rosette, ended below dl and shorter
    than before, yet did not flip, is only allowed when the T1 was blocked (L or R with 3
    sides, or one of L, R, C, D in a rosette, before or after the step)."""
    closed = opened = 0
    missed = []
    for e, steps in flip_histories:
        for s, st in enumerate(steps):
            if (s and not st["was_rosette"] and st["flipped"] and steps[s - 1]["after"] > SPLIT * 1.5
                    and st["seen"] < st["before"] < 0.15):
                closed += 1
            if (not st["was_rosette"] and not st["flipped"] and st["after"] < 0.15
                    and st["after"] < st["before"] and not st["rosette"] and not st["blocked"]):
                missed.append((e, s, st["before"], st["after"]))
        last_split = max(s for s, st in enumerate(steps) if st["was_rosette"] and not st["rosette"]) \
            if any(st["was_rosette"] and not st["rosette"] for st in steps) else None
        if last_split is not None:
            tail = steps[last_split + 1:]
            if tail and not any(st["flipped"] or st["rosette"] for st in tail) and tail[-1]["after"] > 0.15:
                opened += 1
    assert closed >= 1
    assert opened >= 1
    assert not missed, missed[:5]


@pytest.mark.parametrize("length, flips", [("mean", False), ("midplane", True)])
def test_passive_threshold_length_measures_on_a_twisted_junction(relaxed, length, flips):
    """A hand-built junction whose apical edge (length 0.2, along t1) and basal edge (0.2,
    along t2 perpendicular to t1 in the tangent plane) are crossed: the mean length
    (0.2 + 0.2)/2 = 0.2 is above dl = 0.15, the midplane edge |0.1 t1 + 0.1 t2| = 0.141
    below.  With its previous length set to infinity (it "decreased"), one step of dt =
    1e-4 flips it under the midplane measure and not under the mean (which it remembers as
    infinitely long, as every length >= dl), and the topology stays valid."""
    tis = _clone(relaxed)
    nv = tis.n_verts
    e = int(np.argsort(junction_lengths(tis))[len(tis.junctions) // 2])
    j, k = (int(x) for x in tis.junctions[e, :2])
    ma = 0.5 * (tis.pos[j] + tis.pos[k])
    mb = 0.5 * (tis.pos[j + nv] + tis.pos[k + nv])
    t1v = tis.pos[j] - tis.pos[k]
    t1v /= np.linalg.norm(t1v)
    normal = ma / np.linalg.norm(ma)
    t2v = np.cross(normal, t1v)
    t2v /= np.linalg.norm(t2v)
    tis.pos[j], tis.pos[k] = ma + 0.1 * t1v, ma - 0.1 * t1v
    tis.pos[j + nv], tis.pos[k + nv] = mb + 0.1 * t2v, mb - 0.1 * t2v
    tis.topology_changed()
    assert junction_lengths(tis, "mean")[e] == pytest.approx(0.2, abs=1e-12)
    assert junction_lengths(tis, "midplane")[e] == pytest.approx(0.1 * math.sqrt(2), abs=1e-12)
    integ = _integrator(tis, passive=True, k0=0.0, length=length)
    integ.prev_len[e] = np.inf
    pair = frozenset(tis.junctions[e, 2:4].tolist())
    assert integ.advance(1) == (0, 1)
    flipped = bool(tis.in_rosette[e]) or frozenset(tis.junctions[e, 2:4].tolist()) != pair
    assert flipped == flips
    if not flips:  # the rule saw the mean length, at or above dl: remembered as infinitely long
        assert integ.prev_len[e] == np.inf
    check_invariants(tis, check_volumes=False)
    assert ("midplane" in integ.rule.describe()) == (length == "midplane")


# --------------------------------------------------------------------------------------
# (g) refusals
# --------------------------------------------------------------------------------------


def _make_triangle(tissue):
    """Reduce a pentagon to a triangle by two T1s on its junctions (topology.t1, split
    0.1); returns the triangle's index."""
    for cell in np.flatnonzero(tissue.n_sides == 5):
        work = _clone(tissue)
        for _ in range(2):
            js = [e for e in range(work.n_junctions) if cell in work.junctions[e, 2:4]
                  and min(work.n_sides[work.junctions[e, 2:4]]) > 3]
            if not js or t1(work, js[0], separation=0.1) != kt.T1_OK:
                break
        if work.n_sides[cell] == 3:
            check_invariants(work)
            tissue.pos[:], tissue.rings[:], tissue.n_sides[:], tissue.junctions[:] = (
                work.pos, work.rings, work.n_sides, work.junctions)
            tissue.topology_changed()
            return int(cell)
    raise AssertionError("no pentagon could be reduced to a triangle")


def test_t1_refused_when_a_cell_losing_a_side_has_three_sides(shell):
    tis = _clone(shell)
    tri = _make_triangle(tis)
    integ = _integrator(tis)
    sides_of_tri = [e for e in range(tis.n_junctions) if tri in tis.junctions[e, 2:4]]
    assert len(sides_of_tri) == 3
    for e in sides_of_tri:
        before = _snapshot(integ)
        assert _start(integ, e) == kt.T1_FORBIDDEN_SIDES
        assert _same(_snapshot(integ), before)
    # a junction at the triangle's corner (the triangle is C or D) may flip: it gains a side
    corners = [e for e in range(tis.n_junctions) if tri not in tis.junctions[e, 2:4]
               and tri in _four_cells(tis, e)[2:] and min(tis.n_sides[tis.junctions[e, 2:4]]) > 3]
    assert corners
    assert _start(integ, corners[0]) == kt.T1_OK
    assert tis.n_sides[tri] == 4
    check_invariants(tis)


def test_t1_refused_when_a_cell_is_already_in_a_rosette(shell):
    """With one rosette open on junction e0 (cells L, R, C, D), every junction having one
    of these four cells among its own (L, R, C, D) -- computed from the rings -- is refused
    without any change; every other junction may flip (tried on a copy); e0 itself is
    refused too."""
    tis = _clone(shell)
    integ = _integrator(tis)
    e0 = int(np.argmax(junction_lengths(tis)))
    assert _start(integ, e0) == kt.T1_OK
    ros = set(integ.ros_cells[0].tolist())
    assert len(ros) == 4 and set(np.flatnonzero(integ.cell_ros).tolist()) == ros
    check_invariants(tis)  # rosette open
    refused = allowed = 0
    for e in range(tis.n_junctions):
        before = _snapshot(integ)
        touching = e == e0 or bool(set(_four_cells(tis, e)) & ros)
        if touching:
            assert _start(integ, e, refresh=False) == kt.T1_IN_ROSETTE, e  # the reason, not "3 sides"
            assert _same(_snapshot(integ), before), e
            refused += 1
        else:
            copy = _integrator(_clone(tis))
            copy.cell_ros[:], copy.ros_e[:], copy.ros_cells[:] = integ.cell_ros, integ.ros_e, integ.ros_cells
            copy.ros_t[:], copy.counts[:] = integ.ros_t, integ.counts
            assert _start(copy, e, refresh=False) == kt.T1_OK, e
            allowed += 1
    assert refused >= 10 and allowed > 200


# --------------------------------------------------------------------------------------
# (h) activity profiles and the spec
# --------------------------------------------------------------------------------------


def test_activity_profiles():
    k0, t_max = 200.0, 10.0
    for t in (0.0, 1.0, 4.999, 5.0, 9.0, 10.0, 12.0):
        assert kd.activity_level(t, kp.PROFILE_NONE, k0, t_max) == 0.0
        assert kd.activity_level(t, kp.PROFILE_CONSTANT, k0, t_max) == k0
        assert kd.activity_level(t, kp.PROFILE_LINEAR, k0, t_max) == pytest.approx(max(0.0, k0 * (t_max - t) / t_max),
                                                                       rel=1e-14, abs=0)
        assert kd.activity_level(t, kp.PROFILE_STEP, k0, t_max) == (k0 if t < t_max / 2 else 0.0)
    assert kd.activity_level(t_max, kp.PROFILE_LINEAR, k0, t_max) == 0.0
    assert kd.activity_level(0.0, kp.PROFILE_LINEAR, k0, t_max) == k0
    for profile in (kp.PROFILE_NONE, kp.PROFILE_CONSTANT, kp.PROFILE_LINEAR, kp.PROFILE_STEP):
        assert kd.activity_level(-1e-9, profile, k0, t_max) == 0.0  # pre-relaxation
        assert kd.activity_level(-3.0, profile, k0, t_max) == 0.0
    # every profile a run spec accepts has its own kernel code
    from typing import get_args

    from organoid_cli.model.spec import ActivityParams

    accepted = get_args(ActivityParams.model_fields["profile"].annotation)
    assert sorted(accepted) == sorted(kp.PROFILES) and len(set(kp.PROFILES.values())) == len(accepted)


def test_spec_profile_none_with_rate_is_refused():
    with pytest.raises(SpecError) as err:
        spec_from_dict({"activity": {"profile": "none", "k_t1": 5.0}})
    assert str(err.value).startswith("activity.profile")
    assert "\n" not in str(err.value)
    spec_from_dict({"activity": {"profile": "none", "k_t1": 0.0}})  # no rate: fine


@pytest.mark.parametrize("n_cells", [50, 64, 100])
def test_rate_rescaling_with_n_cells_reaches_the_integrator(shell, n_cells):
    data = {"model": {"n_cells": n_cells, "lumen_rescaling": True, "v_lumen": None},
            "activity": {"profile": "linear", "k_t1": 200.0, "rescale_with_n_cells": True},
            "protocol": {"t_max": 30.0}}
    rule = t1_rule(spec_from_dict(data))
    expected = 200.0 * (3 * n_cells - 6) / 894
    assert rule.k0 == pytest.approx(expected, rel=1e-14)
    assert rule.profile == "linear" and rule.t_max == 30.0
    if n_cells == NC:  # (building a 50- or 64-cell shell costs seconds of Thomson minimisation)
        integ = Integrator(_clone(shell), MECH, rule, dt=DT, seed=0)
        assert integ.fpar[kp.F_K0] == pytest.approx(expected, rel=1e-14)
        assert integ.fpar[kp.F_T_MAX] == 30.0
        assert integ.ipar[kp.I_PROFILE] == kp.PROFILE_LINEAR
    data["activity"]["rescale_with_n_cells"] = False
    assert t1_rule(spec_from_dict(data)).k0 == 200.0


# --------------------------------------------------------------------------------------
# (i) simulate() of a short active run
# --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def active_run():
    spec = spec_from_dict({
        "model": {"n_cells": NC, "alpha": ALPHA, "beta": BETA, "lumen_rescaling": True, "v_lumen": None},
        "protocol": {"t_pre": 0.1, "t_max": 0.5, "dt": DT},
        "activity": {"profile": "linear", "k_t1": 200.0},
        "output": {"trace_dt": 0.05},
        "seed": 3,
    })
    return simulate(spec)


def test_simulate_active_run_trace_and_final_state(active_run):
    r = active_run
    assert r.status == "finished", r.message
    tr = r.trace
    assert tr["t"].size == 13  # -0.1, -0.05, 0 | 0.05 ... 0.5
    for name in ("t1_passive", "t1_active", "t1_refused", "t1_active_lost"):
        col = tr[name]
        assert col.dtype.kind == "i"
        assert np.all(np.diff(col) >= 0), name
    counts = sum(tr[f"cells_n{n}"] for n in SIDE_CLASSES) + tr["cells_n13plus"]
    assert np.all(counts == NC)
    main = tr["phase"] == 1
    assert main.sum() == 10
    np.testing.assert_allclose(tr["k_t1"][main], 200.0 * (0.5 - tr["t"][main]) / 0.5, rtol=1e-12, atol=1e-9)
    assert tr["k_t1"][-1] == pytest.approx(0.0, abs=1e-9)
    assert np.all(tr["k_t1"][tr["t"] < -1e-12] == 0.0)
    # active attempts: Poisson with mean int_0^0.5 200 (1 - t/0.5) dt = 50 -> within 4 sigma
    attempts = tr["t1_active"][-1] + tr["t1_active_lost"][-1]
    assert abs(attempts - 50) <= 4 * math.sqrt(50), attempts
    assert tr["t1_active"][-1] > 0
    assert tr["n_rosettes"][-1] == 0
    tis = Tissue.from_csr(r.apical, r.basal, r.cell_ptr, r.cell_verts)
    check_invariants(tis)
    assert int(np.sum(6 - tis.n_sides.astype(np.int64))) == 12
    assert "t1" in r.rules and "threshold" in r.rules["t1"]


def test_face_batches_are_the_face_list_regrouped(open_rosettes):
    """The energy kernel's batches (kernels.faces.FaceBatches) hold every face of the
    face list once, with its ring in order and its owners, grouped by ring size, then
    the group's dead lanes (``g_ndead``: none at a first build; no owner, slots in no row); every live slot is
    listed under its row once; the collapsed partners of the open rosettes have no slot.
    Checked on a tissue with three open rosettes (faces of 3 to 7+ vertices)."""
    tis, pairs = open_rosettes
    b = tis.buffers()
    fb = b["batches"]
    fptr, fidx, fown = b["fptr"], b["fidx"], b["fown"]
    n_faces, nc = b["n_faces"], tis.n_cells
    n_groups, n_slots = int(fb.meta[0]), int(fb.meta[1])
    sizes = [int(m) for m in fb.g_size[:n_groups]]
    dead = [int(d) for d in fb.g_ndead[:n_groups]]
    assert int(fb.meta[2]) == n_faces + sum(dead)
    assert n_slots == int(fptr[n_faces]) + sum(d * m for d, m in zip(dead, sizes))
    assert sizes == sorted(set(np.diff(fptr[: n_faces + 1]).astype(int)))
    seen = set()
    for g in range(n_groups):
        m, f0, nf, s0 = (int(x) for x in (fb.g_size[g], fb.g_face0[g], fb.g_nface[g], fb.g_slot0[g]))
        for lane in range(nf):
            ring = tuple(int(fb.slot_row[s0 + k * nf + lane]) for k in range(m))
            kind, plus, minus = int(fb.face_kind[f0 + lane]), int(fb.face_plus[f0 + lane]), int(fb.face_minus[f0 + lane])
            if lane >= nf - dead[g]:
                assert (kind, plus, minus) == (kf.KIND_DEAD, nc, nc)
                continue
            seen.add((ring, kind, plus, minus))
    listed = set()
    for f in range(n_faces):
        ring = tuple(int(v) for v in fidx[fptr[f]: fptr[f + 1]])
        o0, o1 = int(fown[f, 0]), int(fown[f, 1])
        kind = 0 if f < nc else (1 if f < 2 * nc else 2)
        listed.add((ring, kind, *((nc, o0) if kind == 0 else ((o0, nc) if kind == 1 else (o0, o1)))))
    assert seen == listed and len(seen) == n_faces
    ptr = fb.row_ptr.astype(np.int64)
    cnt = fb.row_cnt.astype(np.int64)
    rows = [fb.row_slots[ptr[r]: ptr[r] + cnt[r]].astype(np.int64) for r in range(tis.pos.shape[0])]
    live = [int(fb.g_slot0[g] + k * fb.g_nface[g] + lane) for g in range(n_groups) for k in range(int(fb.g_size[g]))
            for lane in range(int(fb.g_nface[g]) - dead[g])]
    assert np.array_equal(np.sort(np.concatenate(rows)), np.sort(live))
    for r in range(tis.pos.shape[0]):
        assert np.all(fb.slot_row[rows[r]] == r) and np.all(np.diff(rows[r]) > 0)
        assert ptr[r] + cnt[r] <= ptr[r + 1]
    for _, k in pairs:
        assert cnt[k] == 0 and cnt[k + tis.n_verts] == 0
    # volumes from the batches against the divergence theorem on the plain face list
    vol_c, lumen = cell_volumes(tis)
    ref = np.zeros(nc)
    ref_lumen = 0.0
    for f in range(n_faces):
        p = tis.pos[fidx[fptr[f]: fptr[f + 1]].astype(np.int64)]
        c = p.mean(axis=0)
        v = float(c @ np.cross(p, np.roll(p, -1, axis=0)).sum(axis=0)) / 6.0
        if f < nc:
            ref[fown[f, 0]] -= v
            ref_lumen += v
        elif f < 2 * nc:
            ref[fown[f, 0]] += v
        else:
            ref[fown[f, 0]] += v
            ref[fown[f, 1]] -= v
    np.testing.assert_allclose(vol_c, ref, rtol=0, atol=1e-12)
    assert lumen == pytest.approx(ref_lumen, rel=1e-13)
    assert kf.MAX_RING >= MAX_SIDES


@pytest.mark.parametrize("face_centre", ["vertex_mean", "perimeter"])
def test_lumen_volume_gradient_matches_central_differences(open_rosettes, face_centre):
    """kernels.mechanics.lumen_volume_gradient (the vector a of the linearly implicit lumen
    step) against central differences of the lumen volume, h = 1e-6, on every coordinate
    of a tissue with three open rosettes: |fd - a| <= 1e-7 max|a|; basal rows and the
    collapsed partners are exactly 0 (moving them does not change V_lumen).  Both fan
    centres (model.face_centre)."""
    from organoid_cli.kernels import mechanics as mk

    tis, pairs = open_rosettes
    tis = _clone(tis)
    tis.face_centre = face_centre
    nv = tis.n_verts
    tissue_energy(tis, ALPHA, BETA, K_CELL, K_LUMEN, V_LUMEN)
    fb = tis.buffers()["batches"]
    mk.lumen_volume_gradient(fb, nv)
    a = fb.lumen_grad.copy()
    x0 = tis.pos.copy()
    fd = np.zeros_like(a)
    h = 1e-6
    for i in range(nv):  # apical rows; a partner moved alone has no slot, so FD there is 0 too
        for d in range(3):
            vals = []
            for sign in (1.0, -1.0):
                tis.pos[:] = x0
                tis.pos[i, d] += sign * h
                vals.append(tissue_energy(tis, ALPHA, BETA, K_CELL, K_LUMEN, V_LUMEN)[1]["v_lumen"])
            fd[i, d] = (vals[0] - vals[1]) / (2 * h)
    tis.pos[:] = x0
    assert np.abs(a).max() > 0.1
    assert np.abs(fd - a).max() <= 1e-7 * np.abs(a).max()
    assert np.all(a[nv:] == 0.0)
    for _, k in pairs:
        assert np.all(a[k] == 0.0)


def _opening_rate_numpy(tis, j, k):
    """dw/ds of the split pair (j, k) from the Python energy: sum over the layers of
    (grad_j - grad_k) . u / 2, u the unit vector from k to j."""
    _, _, g = tissue_energy(tis, ALPHA, BETA, K_CELL, K_LUMEN, V_LUMEN)
    rate = 0.0
    for off in (0, tis.n_verts):
        u = tis.pos[j + off] - tis.pos[k + off]
        rate += 0.5 * float((g[j + off] - g[k + off]) @ u) / float(np.linalg.norm(u))
    return rate


def test_force_decided_resolution_matches_the_opening_rates_and_restores_the_state(relaxed):
    """t1.resolution = forces (kernels.dynamics.rosette_decision) on rosettes opened by
    hand on 6 long and 6 short junctions of the relaxed shell: the decision is the one the
    opening rates dw/ds of the two possible splits give when computed independently here
    (resolve a copy in the new topology, or reverse the swap and resolve, then the Python
    energy's gradient): split if the new way opens (rate < 0), else revert if the old way
    opens, else hold; with ``fastest`` (forces_fastest) the faster-opening way wins.  The call leaves positions,
    topology, alias and rosette flags exactly as they were.  Both the new and the old
    junction split here keep the topology valid, and the reverted one separates the
    original two cells again."""
    lengths = junction_lengths(relaxed)
    order = np.argsort(lengths)
    decisions = []
    for e in [*order[:6], *order[-6:]]:
        tis = _clone(relaxed)
        integ = _integrator(tis)
        cells_before = frozenset(tis.junctions[e, 2:4].tolist())
        if _start(integ, int(e)) != kt.T1_OK:
            continue
        before = _snapshot(integ)
        b = tis.buffers()
        got, got_fastest = (kr.rosette_decision(
            tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.alias, tis.in_rosette, tis.v0_cell,
            integ.ros_e, integ.ros_cells, 0, SPLIT, integ.work, b["fptr"], b["fidx"], b["fown"], b["batches"],
            b["grad"], b["cell_vol"], b["terms"], integ.fpar, integ.trial, fastest) for fastest in (False, True))
        assert _same(_snapshot(integ), before)
        new, jn, kn, _ = resolved_copy(integ, SPLIT, revert=False)
        old, jo, ko, cells_old = resolved_copy(integ, SPLIT, revert=True)
        assert cells_old == cells_before
        rate_new, rate_old = _opening_rate_numpy(new, jn, kn), _opening_rate_numpy(old, jo, ko)
        want = (kr.DECIDE_SPLIT if rate_new < 0 else kr.DECIDE_REVERT if rate_old < 0 else kr.DECIDE_HOLD)
        want_fastest = (kr.DECIDE_SPLIT if rate_new < 0 and rate_new <= rate_old else
                        kr.DECIDE_REVERT if rate_old < 0 else kr.DECIDE_HOLD)
        assert (got, got_fastest) == (want, want_fastest), (e, rate_new, rate_old)
        decisions.append(got)
    assert len(decisions) >= 10
    assert kr.DECIDE_REVERT in decisions  # a long junction flipped by hand wants to come back


def test_force_decided_resolution_in_an_active_run(shell):
    """An active run (k_T1 = 200, t = 1) with t1.resolution = forces: T1s are reverted,
    the topology is valid every 100 steps (rosettes open) and at the end; the counters and
    the rule text are reported."""
    tis = _clone(shell)
    rule = T1Rule(passive=True, dl=0.15, split_length=SPLIT, profile="constant", k0=200.0, t_max=1.0,
                  resolution="forces")
    integ = Integrator(tis, MECH, rule, dt=DT, seed=3, t0=0.0)
    for _ in range(100):  # invariants (rosettes open) every 100 steps
        assert integ.advance(100) == (0, 100)
        check_invariants(tis, check_volumes=False)
        assert int(np.sum(6 - tis.n_sides.astype(np.int64))) == 12
    c = integ.t1_counts()
    resolved = c["t1_active"] + c["t1_passive"] - c["n_rosettes"]
    assert c["t1_active"] > 100
    assert 0 < c["t1_reverted"] < resolved  # both decisions happen: reverted and split
    integ.resolve_rosettes()
    check_invariants(tis)
    assert "forces decide" in rule.describe()


def test_forces_passive_decides_the_rosettes_of_passive_t1s_and_splits_the_active_ones(relaxed):
    """t1.resolution = forces_passive: the longest junctions of the relaxed shell, which the
    forces want back (rosette_decision says DECIDE_REVERT), are flipped by hand, once as an
    active T1 begins its rosette (in_rosette = ROSETTE_ACTIVE) and once as a passive one
    does (ROSETTE_PASSIVE), passive and active T1s off.  When the rosette is due, the active
    one is split in the new topology (the new pair of cells keeps the junction, nothing
    reverted), the passive one is reverted (the original pair back, t1_reverted = 1), as
    the forces rule would; the topology is valid after each."""
    lengths = junction_lengths(relaxed)
    steps = int(round(2e-3 / DT)) + 1  # rosette_time, and one step more
    checked = 0
    for e in np.argsort(-lengths)[:8]:
        e = int(e)
        probe = _clone(relaxed)
        integ = _integrator(probe, passive=False, resolution="forces")
        assert _start(integ, e) == kt.T1_OK
        b = probe.buffers()
        decision = kr.rosette_decision(
            probe.pos, probe.n_verts, probe.rings, probe.n_sides, probe.junctions, probe.alias, probe.in_rosette,
            probe.v0_cell, integ.ros_e, integ.ros_cells, 0, SPLIT, integ.work, b["fptr"], b["fidx"], b["fown"],
            b["batches"], b["grad"], b["cell_vol"], b["terms"], integ.fpar, integ.trial)
        assert probe.in_rosette[e] == kp.ROSETTE_ACTIVE  # rosette_decision restores the flag
        if decision != kr.DECIDE_REVERT:
            continue
        old_pair = frozenset(relaxed.junctions[e, 2:4].tolist())
        for kind in (kp.ROSETTE_ACTIVE, kp.ROSETTE_PASSIVE):
            tis = _clone(relaxed)
            integ = _integrator(tis, passive=False, resolution="forces_passive")
            assert _start(integ, e, kind=kind) == kt.T1_OK
            new_pair = frozenset(tis.junctions[e, 2:4].tolist())
            assert tis.in_rosette[e] == kind and new_pair != old_pair
            assert integ.advance(steps) == (0, steps)
            assert integ.n_rosettes == 0 and tis.in_rosette[e] == kp.ROSETTE_NONE
            check_invariants(tis, check_volumes=False)
            c = integ.t1_counts()
            pair = frozenset(tis.junctions[e, 2:4].tolist())
            if kind == kp.ROSETTE_ACTIVE:
                assert pair == new_pair and c["t1_reverted"] == 0 and c["t1_held"] == 0
            else:
                assert pair == old_pair and c["t1_reverted"] == 1
        checked += 1
    assert checked >= 2


def test_forces_passive_in_an_active_run(shell):
    """An active run (k_T1 = 200, t = 1) with t1.resolution = forces_passive: the topology
    is valid every 100 steps and at the end; some rosettes (passive ones) are reverted,
    fewer than under forces, where the active ones are decided by the forces too; the rule
    text says which rosettes the forces decide."""
    reverted = {}
    for resolution in ("forces_passive", "forces"):
        tis = _clone(shell)
        rule = T1Rule(passive=True, dl=0.15, split_length=SPLIT, profile="constant", k0=200.0, t_max=1.0,
                      resolution=resolution)
        integ = Integrator(tis, MECH, rule, dt=DT, seed=3, t0=0.0)
        for _ in range(100):
            assert integ.advance(100) == (0, 100)
            check_invariants(tis, check_volumes=False)
            assert set(np.unique(tis.in_rosette)) <= {kp.ROSETTE_NONE, kp.ROSETTE_ACTIVE, kp.ROSETTE_PASSIVE}
        c = integ.t1_counts()
        assert c["t1_active"] > 100 and c["t1_passive"] > 0
        reverted[resolution] = c["t1_reverted"]
        integ.resolve_rosettes()
        check_invariants(tis)
    assert 0 < reverted["forces_passive"] < reverted["forces"]
    assert "for one a passive T1 began the forces decide" in T1Rule(resolution="forces_passive").describe()


def test_hysteresis_exempts_a_fresh_junction_until_it_was_once_longer_than_dl(relaxed):
    """t1.flip_back = hysteresis: the 8 longest junctions of the relaxed shell are flipped
    by hand; under the default rule at least one fresh junction is closed by the forces
    and flipped back within 1200 steps (as in the flip-history test).  Under hysteresis
    no fresh junction flips while it has never been >= dl: its previous length stays the
    EXEMPT mark until it reaches dl, and then the normal rule applies."""
    lengths = junction_lengths(relaxed)
    flipped_back = {"decreased": 0, "hysteresis": 0}
    for rule in ("decreased", "hysteresis"):
        for e in np.argsort(-lengths)[:FLIP_JUNCTIONS]:
            e = int(e)
            tis = _clone(relaxed)
            integ = _integrator(tis, passive=True, k0=0.0, flip_back=rule)
            assert _start(integ, e) == kt.T1_OK
            pair = frozenset(tis.junctions[e, 2:4].tolist())
            reached = False
            for _ in range(FLIP_STEPS):
                assert integ.advance(1) == (0, 1)
                if tis.in_rosette[e]:
                    continue
                if frozenset(tis.junctions[e, 2:4].tolist()) != pair:
                    flipped_back[rule] += 1
                    assert rule == "decreased" or reached, (e, "flipped while exempt")
                    break
                now = junction_lengths(tis)[e]
                reached = reached or now >= 0.15
                if rule == "hysteresis" and not reached:
                    assert integ.prev_len[e] == kp.EXEMPT
    assert flipped_back["decreased"] >= 1
    assert flipped_back["hysteresis"] < flipped_back["decreased"]


def test_refractory_exempts_a_fresh_junction_for_the_refractory_time(relaxed):
    """t1.flip_back = refractory: the 8 longest junctions of the relaxed shell are flipped
    by hand.  When the rosette resolves at time t_r, the fresh junction's free_at becomes
    t_r + refractory_time exactly, and no fresh junction flips back before it: with a
    refractory time longer than the 1200 steps watched none does; with one of a single
    step the rule is the default's (the same junctions flip back, at the same step)."""
    lengths = junction_lengths(relaxed)
    back_at = {}
    for rule, refractory in (("decreased", 0.1), ("refractory", DT), ("refractory", 2 * FLIP_STEPS * DT)):
        back_at[rule, refractory] = []
        for e in np.argsort(-lengths)[:FLIP_JUNCTIONS]:
            e = int(e)
            tis = _clone(relaxed)
            integ = _integrator(tis, passive=True, k0=0.0, flip_back=rule, refractory_time=refractory)
            assert _start(integ, e) == kt.T1_OK
            pair = frozenset(tis.junctions[e, 2:4].tolist())
            step_back, resolved_at = None, None
            for step in range(FLIP_STEPS):
                assert integ.advance(1) == (0, 1)
                if tis.in_rosette[e]:
                    continue
                if resolved_at is None:
                    resolved_at = integ.t
                    if rule == "refractory":
                        assert integ.free_at[e] == resolved_at + refractory
                if frozenset(tis.junctions[e, 2:4].tolist()) != pair:
                    step_back = step
                    if rule == "refractory":
                        assert integ.t >= resolved_at + refractory - 1e-12, (e, "flipped while refractory")
                    break
            back_at[rule, refractory].append(step_back)
    assert any(s is not None for s in back_at["decreased", 0.1])
    assert back_at["refractory", DT] == back_at["decreased", 0.1]
    assert all(s is None for s in back_at["refractory", 2 * FLIP_STEPS * DT])


def test_activity_duration_ends_the_profile_before_t_max():
    """activity.duration = T sets the profile's own length: with a linear ramp of T = 1 in a
    run of t_max = 2 the trace's k_T1 is k0 (1 - t) up to t = 1 and 0 after it, and no active
    T1 happens once it is 0; without it T is protocol.t_max (k0 (2 - t)/2)."""
    data = {"model": {"n_cells": 50, "lumen_rescaling": True, "v_lumen": None},
            "activity": {"profile": "linear", "k_t1": 400.0, "duration": 1.0},
            "protocol": {"t_pre": 0.1, "t_max": 2.0}, "output": {"trace_dt": 0.25}}
    r = simulate(spec_from_dict(data))
    tr = r.trace
    main = tr["t"] >= 0
    t, k = tr["t"][main], tr["k_t1"][main]
    np.testing.assert_allclose(k, 400.0 * np.clip(1.0 - t, 0.0, None), rtol=1e-12, atol=1e-12)
    active = tr["t1_active"][main]
    assert active[t <= 1.0][-1] > 0 and np.all(active[t >= 1.0] == active[t <= 1.0][-1])
    data["activity"].pop("duration")
    spec = spec_from_dict(data)
    assert t1_rule(spec).t_max == 2.0
