"""Tests of the growth process wired into the run (MODEL.md "Growth and division"; issue 14):
growth onsets in the compiled loop, V0 rising at 1/tau_g, divisions by the Integrator,
the spec's growth section, the trace's n_cells, the target stop and the store.

Shells: spherical_shell(50) (short junctions flipped, as bench_tissue) at the rescaled
lumen v(50) = 0.943, alpha = beta = 1.2, K_cell = K_lumen = 100, dt = 1e-4.  The growth
is sped up so that a short run has enough events: tau_d = 5 (50 cells make about 10
onsets per unit time, instead of 0.025 at the paper's tau_d = 2000) and tau_g = 0.2
(a growing cell divides 2000 steps after its onset).  The module's run: 0.1 of
pre-relaxation (no onsets before t = 0) and 1.5 of growth in chunks of 10 steps.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from organoid_cli import Tissue, check_invariants
from organoid_cli.model.dynamics import TARGET_REACHED, Growth, Integrator, Mechanics, T1Rule
from organoid_cli.model.energy import tissue_energy
from organoid_cli.model.initial import spherical_shell
from organoid_cli.kernels import params as kp
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.model.rearrange import resolve_short_junctions
from organoid_cli.simulate import model_rules, simulate
from organoid_cli.model.spec import SpecError, spec_from_dict

NC = 50
V_LUMEN = rescaled_lumen_volume(NC)
ALPHA = BETA = 1.2
DT = 1e-4
TAU_D, TAU_G = 5.0, 0.2
T_PRE, T_RUN, CHUNK = 0.1, 1.5, 10
N_PRE, N_RUN = int(round(T_PRE / DT)), int(round(T_RUN / DT))


def _shell() -> Tissue:
    tissue = Tissue.from_csr(*spherical_shell(NC, v_lumen=V_LUMEN))
    resolve_short_junctions(tissue, 0.05)
    return tissue


@pytest.fixture(scope="module")
def shell():
    return _shell()


def _clone(t: Tissue) -> Tissue:
    return Tissue(t.pos.copy(), t.rings.copy(), t.n_sides.copy(), t.junctions.copy(), t.v0_cell.copy(),
                  t.alias.copy(), t.in_rosette.copy())


class _Logged(Integrator):
    """An Integrator that checks the invariants after every division and keeps a log."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.log = []

    def divide(self, c):
        n_before = self.tissue.n_cells
        code = super().divide(c)
        if code == 0:
            check_invariants(self.tissue)
            assert self.tissue.n_cells == n_before + 1
            self.log.append(dict(t=self.t, cell=int(c), n_cells=self.tissue.n_cells, tissue=_clone(self.tissue),
                                 v_lumen=self.mechanics.v_lumen))
        return code


def _integrator(shell, seed=0, k0=0.0, target=10_000, cls=_Logged):
    rule = T1Rule(passive=True, profile="constant" if k0 else "none", k0=k0)
    growth = Growth(tau_d=TAU_D, tau_g=TAU_G, target_n_cells=target, rescale_lumen=True,
                    k_t1=k0 if k0 else None)
    return cls(_clone(shell), Mechanics(ALPHA, BETA, v_lumen=V_LUMEN), rule, DT, seed, t0=-T_PRE,
               growth=growth)


def _state(integ):
    """Copies of everything a run carries (dstate without D_STEPS)."""
    t = integ.tissue
    arrays = [t.pos, t.rings, t.n_sides, t.junctions, t.v0_cell, t.alias, t.in_rosette, integ.cell_ros,
              integ.ros_e, integ.ros_cells, integ.ros_t, integ.prev_len, integ.free_at, integ.counts,
              integ.grow_cells, integ.divide_at, integ.rng_state, np.delete(integ.dstate, kp.D_STEPS)]
    return [np.array(x, copy=True) for x in arrays]


def _same(a, b):
    return len(a) == len(b) and all(x.shape == y.shape and np.array_equal(x, y) for x, y in zip(a, b))


@pytest.fixture(scope="module")
def growing_run(shell):
    """The module's run, in chunks of CHUNK steps; per chunk: the expected number of onsets
    (non-growing cells x chunk time / tau_d, main phase only) and the V0 of the cells that
    were growing at both ends of the chunk."""
    integ = _integrator(shell)
    code, steps = integ.advance(N_PRE)
    assert (code, steps) == (0, N_PRE)
    assert integ.growth_counts()["growth_onsets"] == 0  # none in the pre-relaxation
    expected = 0.0
    rises = []
    for _ in range(N_RUN // CHUNK):
        non_growing = integ.tissue.n_cells - integ.n_growing
        before = {int(c): float(integ.tissue.v0_cell[c]) for c in integ.growing_cells()}
        code, steps = integ.advance(CHUNK)
        assert (code, steps) == (0, CHUNK), code
        expected += non_growing * CHUNK * DT / TAU_D
        after = {int(c): float(integ.tissue.v0_cell[c]) for c in integ.growing_cells()}
        rises.extend((before[c], after[c]) for c in before if c in after)
    return dict(integ=integ, expected=expected, rises=rises)


def test_invariants_after_every_division_and_cells_counted(growing_run):
    """check_invariants after every division of the run (_Logged.divide); N_c grows by one per
    division; the counters agree; the growing list holds only growing cells (divide_at
    -inf, or a waiting time) and every other cell has divide_at +inf."""
    integ = growing_run["integ"]
    log = integ.log
    g = integ.growth_counts()
    assert len(log) >= 8, len(log)  # measured: see the rate test
    assert [e["n_cells"] for e in log] == list(range(NC + 1, NC + 1 + len(log)))
    assert g["divisions"] == len(log) and g["n_cells"] == NC + len(log)
    assert g["growth_onsets"] == g["divisions"] + g["n_growing"]
    check_invariants(integ.tissue)
    listed = integ.growing_cells()
    assert len(set(listed.tolist())) == listed.size
    others = np.setdiff1d(np.arange(integ.tissue.n_cells), listed)
    assert np.all(np.isinf(integ.divide_at[others]) & (integ.divide_at[others] > 0))
    assert np.all(integ.divide_at[listed] < np.inf)
    assert np.all(integ.tissue.v0_cell[others] == 1.0)
    assert np.all((integ.tissue.v0_cell[listed] > 1.0) & (integ.tissue.v0_cell[listed] <= 2.0))
    # the lumen follows the total preferred volume after each division
    for e in log:
        assert e["v_lumen"] == pytest.approx(rescaled_lumen_volume(e["tissue"].v0_cell.sum()), rel=1e-12)
    assert log[-1]["v_lumen"] > V_LUMEN
    # the rise guard saw no rising energy: the V0 rise is corrected for, divisions are not compared
    assert integ.dstate[kp.D_RISING] < 1.0


def test_growth_onsets_are_poisson_with_rate_non_growing_over_tau_d(growing_run):
    """Onsets over the run against the compensator sum_chunks (non-growing cells) x chunk /
    tau_d (tau_d = 5: with the paper's 2000 a test run would see no event): within 3 sigma
    of the Poisson count, sigma = sqrt(expected).  Measured (seed 0): 17 onsets against
    16.45 expected (sigma 4.1), 16 divisions, none refused."""
    integ = growing_run["integ"]
    onsets = integ.growth_counts()["growth_onsets"]
    mu = growing_run["expected"]
    assert mu > 15.0
    assert abs(onsets - mu) <= 3.0 * math.sqrt(mu), (onsets, mu)


def test_v0_of_growing_cells_rises_at_one_over_tau_g(growing_run):
    """Over every chunk, a cell growing at both ends gains CHUNK dt / tau_g of V0 exactly
    (to rounding) until it is capped at 2; none exceeds 2."""
    rises = [(a, b) for a, b in growing_run["rises"] if b >= a]  # b < a only if c divided and restarted
    assert len(growing_run["rises"]) - len(rises) <= 1
    step = CHUNK * DT / TAU_G
    free = [(a, b) for a, b in rises if b < 2.0]
    assert len(free) > 100
    np.testing.assert_allclose([b - a for a, b in free], step, rtol=0, atol=1e-12)
    capped = [(a, b) for a, b in rises if b == 2.0]
    assert all(a > 2.0 - step - 1e-12 for a, _ in capped)
    assert max(b for _, b in rises) <= 2.0  # a cell at 2 divides right after that step, unless it waits


def test_reruns_are_bit_identical_and_chunking_does_not_matter(growing_run, shell):
    """The same seed in one advance() per phase and in uneven chunks gives the module's run
    (chunks of 10) bit for bit: positions, topology, rosette table, growth state, counters,
    random state."""
    ref = _state(growing_run["integ"])
    whole = _integrator(shell, cls=Integrator)
    assert whole.advance(N_PRE) == (0, N_PRE)
    assert whole.advance(N_RUN) == (0, N_RUN)
    assert _same(_state(whole), ref)
    uneven = _integrator(shell, cls=Integrator)
    chunks = [N_PRE, 1, 1999, 3333, 7, 4000]
    chunks.append(N_PRE + N_RUN - sum(chunks))
    for n in chunks:
        assert uneven.advance(n) == (0, n)
    assert _same(_state(uneven), ref)


def test_gradient_exact_right_after_a_division_in_the_run(growing_run, geom):
    """Central differences of the energy of the tissue taken right after the first division
    of the run (at its v_lumen) against the exact gradient: every coordinate of the two new
    vertex pairs and of the daughters' vertices, and 60 random ones (seed 3).  With
    h = 1e-7, |fd - g| <= 1e-6 max|g|; where h = 1e-6 misses that, its error must be the
    difference quotient's truncation (falling like h^2: more than 30x from 1e-6 to 1e-7),
    not a wrong gradient.  Measured (seed 0, first division at t = 0.338): worst 1.8e-4
    at h = 1e-6, 1.9e-6 at 1e-7 (max|g| = 57), on a vertex of the mother -- the apical faces
    of this 50-cell shell sit on the tiny rescaled lumen (0.94, R_in = 0.6), whose short
    apical edges make the third derivative large (MODEL.md "Time-step stability")."""
    entry = growing_run["integ"].log[0]
    tis = _clone(entry["tissue"])
    v_l = entry["v_lumen"]
    _, _, g = tissue_energy(tis, ALPHA, BETA, 100.0, 100.0, v_l)
    nv = tis.n_verts
    rows = {nv - 2, nv - 1, 2 * nv - 2, 2 * nv - 1}
    for cell in (entry["cell"], tis.n_cells - 1):
        for v in tis.rings[cell, : tis.n_sides[cell]]:
            rows.update([int(v), int(v) + nv])
    coords = {3 * r + d for r in rows for d in range(3)}
    coords.update(np.random.default_rng(3).choice(tis.pos.size, 60, replace=False).tolist())
    coords = np.array(sorted(coords))
    scale = np.abs(g).max()
    err = {}
    for h in (1e-6, 1e-7):
        fd = geom.central_differences(tis, lambda t: tissue_energy(t, ALPHA, BETA, 100.0, 100.0, v_l)[0], coords, h)
        err[h] = np.abs(fd - g.ravel()[coords])
    assert err[1e-7].max() <= 1e-6 * scale, (err[1e-7].max(), scale)
    coarse = err[1e-6] > 1e-6 * scale
    assert np.all(err[1e-6][coarse] > 30.0 * err[1e-7][coarse]), (err[1e-6][coarse], err[1e-7][coarse])


def test_active_rate_follows_the_junction_count(shell):
    """With the rate rescaled (growth.k_t1 set), after each division k0 = k_T1^(0) E/E(300) with
    the current E = 3 N_c - 6, in the rule and in the loop's parameters."""
    integ = _integrator(shell, k0=200.0, target=NC + 2)
    integ.advance(N_PRE)
    code, _ = integ.advance(N_RUN)
    assert code == TARGET_REACHED and integ.tissue.n_cells == NC + 2
    want = 200.0 * integ.tissue.n_junctions / (3 * 300 - 6)
    assert integ.tissue.n_junctions == 3 * (NC + 2) - 6
    assert integ.rule.k0 == pytest.approx(want, rel=1e-15)
    assert integ.fpar[kp.F_K0] == integ.rule.k0


def test_a_cell_next_to_a_rosette_waits_one_rosette_time(shell):
    """A cell at V0 = 2 with a rosette opened by hand on one of its junctions: the loop returns
    for it after the first step, division_refusal refuses (rosette), the cell waits with
    divide_at = t + rosette_time and divides after the step at that time, one step after the
    rosette resolved (the loop returns for it again then); nothing else changes meanwhile (tau_d huge: no onsets;
    no passive T1s)."""
    from organoid_cli.kernels import rosettes as kr

    rule = T1Rule(passive=False, profile="none")
    integ = Integrator(_clone(shell), Mechanics(ALPHA, BETA, v_lumen=V_LUMEN), rule, DT, 0,
                       growth=Growth(tau_d=1e12, tau_g=TAU_G, target_n_cells=NC + 5))
    tis = integ.tissue
    c = 7
    e = int(np.flatnonzero((tis.junctions[:, 2] == c) | (tis.junctions[:, 3] == c))[0])
    code = kr.start_rosette(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.n_junctions,
                            tis.alias, tis.in_rosette, integ.cell_ros, integ.ros_e, integ.ros_cells,
                            integ.ros_t, integ.counts, e, integ.t + rule.rosette_time)
    assert code == 0
    tis.topology_changed()
    integ.buf = tis.buffers()
    integ.counts[kp.C_N_FACES] = integ.buf["n_faces"]
    tis.v0_cell[c] = 2.0
    integ.grow_cells[0] = c
    integ.counts[kp.C_N_GROWING] = 1
    integ.divide_at[c] = -np.inf
    assert integ.advance(1) == (0, 1)
    g = integ.growth_counts()
    assert (g["division_waits"], g["divisions"], g["n_cells"]) == (1, 0, NC)
    assert integ.divide_at[c] == pytest.approx(DT + rule.rosette_time, abs=1e-15)
    n_ros_steps = int(round(rule.rosette_time / DT))
    for step in range(2, n_ros_steps + 1):  # the rosette resolves at the end of step 20 (t = 2e-3)
        assert integ.advance(1) == (0, 1)
        assert integ.tissue.n_cells == NC and integ.n_rosettes == (1 if step < n_ros_steps else 0)
    assert integ.advance(1) == (0, 1)  # one rosette time after the refusal: c divides
    g = integ.growth_counts()
    assert (g["division_waits"], g["divisions"], g["n_cells"], g["n_growing"]) == (1, 1, NC + 1, 0)
    assert integ.t == pytest.approx(DT + rule.rosette_time, abs=1e-12)
    check_invariants(integ.tissue)
    assert integ.tissue.v0_cell[c] == 1.0 and integ.tissue.v0_cell[NC] == 1.0


# --------------------------------------------------------------------------------------
# the spec, simulate() and the store
# --------------------------------------------------------------------------------------


def _spec(**changes):
    data = {
        "model": {"n_cells": NC, "alpha": ALPHA, "beta": BETA, "lumen_rescaling": True, "v_lumen": None},
        "protocol": {"t_pre": T_PRE, "t_max": 2.0, "dt": DT},
        "growth": {"enabled": True, "tau_d": TAU_D, "tau_g": TAU_G, "target_n_cells": NC + 4},
        "output": {"trace_dt": 0.05, "snapshot_dt": 0.5},
    }
    for key, value in changes.items():
        section, name = key.split("__")
        data.setdefault(section, {})[name] = value
    return spec_from_dict(data)


@pytest.fixture(scope="module")
def target_run():
    """simulate() with growth to the target N_c + 4, divisions logged (t, N_c after)."""
    divisions = []
    original = Integrator.divide

    def logged(self, c):
        code = original(self, c)
        if code == 0:
            divisions.append((self.t, self.tissue.n_cells))
        return code

    Integrator.divide = logged
    try:
        result = simulate(_spec())
    finally:
        Integrator.divide = original
    return result, divisions


def test_trace_n_cells_rises_by_one_per_division_and_the_target_stops_the_run(target_run):
    """The trace's n_cells at every row is N_c(0) plus the divisions up to that time; the run
    stops with status finished at the division that reaches the target (t < t_max), and
    the final shape has the target's cells."""
    r, divisions = target_run
    assert r.status == "finished" and "reached N_c = 54" in r.message, r.message
    assert [n for _, n in divisions] == [NC + 1, NC + 2, NC + 3, NC + 4]
    t_div = np.array([t for t, _ in divisions])
    tr = r.trace
    assert tr["n_cells"].dtype == np.int64
    want = NC + np.searchsorted(t_div, tr["t"] + 1e-9, side="right")
    assert np.array_equal(tr["n_cells"], want)
    assert tr["t"][-1] == pytest.approx(t_div[-1], abs=1e-6) and tr["t"][-1] < 2.0
    assert r.cell_ptr.size - 1 == NC + 4 and tr["n_cells"][-1] == NC + 4
    assert r.apical.shape[0] == 2 * (NC + 4) - 4
    assert tr["phase"][-1] == 1


def test_the_same_growing_spec_is_bit_identical(target_run):
    r, _ = target_run
    again = simulate(_spec())
    assert again.steps == r.steps
    for name in ("apical", "basal", "cell_ptr", "cell_verts"):
        assert np.array_equal(getattr(again, name), getattr(r, name)), name
    for c in r.trace:
        assert np.array_equal(again.trace[c], r.trace[c]), c


def test_store_round_trip_with_snapshots_of_different_cell_counts(target_run, tmp_path):
    from organoid_cli.store import read_run, write_run

    r, _ = target_run
    spec = _spec()
    counts = [s["cell_ptr"].size - 1 for s in r.snapshots]
    assert len(set(counts)) > 1, counts
    path = write_run(tmp_path / "grow.h5", spec, r)
    run = read_run(path)
    assert len(run["snapshots"]) == len(r.snapshots)
    for got, want in zip(run["snapshots"], r.snapshots):
        assert got["t"] == want["t"]
        for key in ("apical", "basal", "cell_ptr", "cell_verts"):
            assert np.array_equal(got[key], want[key]), key
    assert [s["cell_ptr"].size - 1 for s in run["snapshots"]] == counts
    assert np.array_equal(run["trace"]["n_cells"], r.trace["n_cells"])
    assert run["final"]["cell_ptr"].size - 1 == NC + 4
    assert run["spec"]["growth"] == {"enabled": True, "tau_d": TAU_D, "tau_g": TAU_G, "target_n_cells": NC + 4}
    assert "1/tau_d = 1/5" in run["rules"]["growth"]


def test_rules_and_resolved_spec_say_the_growth_rule():
    on = model_rules(_spec(), 0)
    assert "1/tau_d = 1/5" in on["growth"] and "1/tau_g = 1/0.2" in on["growth"]
    assert "stop at N_c = 54" in on["growth"] and "sum V0" in on["growth"]
    assert "growing run stops" in on["convergence"]
    off_spec = _spec(growth__enabled=False)
    off = model_rules(off_spec, 0)
    assert off["growth"] == "off (N_c fixed)"
    assert off_spec.resolved()["growth"]["enabled"] is False
    default = spec_from_dict({})
    assert default.growth.model_dump() == {"enabled": False, "tau_d": 2000.0, "tau_g": 1.0, "target_n_cells": 300}


@pytest.mark.parametrize("changes, words", [
    (dict(growth__target_n_cells=NC), "growth.target_n_cells: 50 is not above the initial model.n_cells"),
    (dict(growth__target_n_cells=30), "growth.target_n_cells: 30 is not above"),
    (dict(model__v0_cell=1.5), "growth.enabled: needs model.v0_cell = 1"),
    (dict(growth__tau_g=5e-5), "growth.tau_g: 5e-05 is shorter than one time step"),
    (dict(growth__tau_d=0.0), "growth.tau_d"),
    (dict(growth__rate=1.0), "growth.rate: unknown key"),
])
def test_spec_refuses_what_makes_no_sense(changes, words):
    with pytest.raises(SpecError) as err:
        _spec(**changes)
    assert words in str(err.value)


def test_a_100_cell_growing_run_with_activity_reaches_its_target():
    """N_c = 100 at the paper's tau_g = 1 (tau_d = 20), linear k_T1^(0) = 200 rescaled with the
    junction count, to 110 cells: finished at the target, k_T1 in the trace follows E(N_c)
    (at t = 0: 200 x 294/894), the rules say the rescaling follows the divisions.  Measured:
    the 10th division at t = 2.71, 87 active and 217 passive T1s, about 1 s."""
    data = {"model": {"n_cells": 100, "alpha": 0.7, "beta": 0.5, "lumen_rescaling": True, "v_lumen": None},
            "protocol": {"t_pre": 0.5, "t_max": 3.0, "dt": DT},
            "activity": {"profile": "linear", "k_t1": 200.0, "rescale_with_n_cells": True},
            "growth": {"enabled": True, "tau_d": 20.0, "tau_g": 1.0, "target_n_cells": 110},
            "output": {"trace_dt": 0.1}}
    spec = spec_from_dict(data)
    r = simulate(spec)
    assert r.status == "finished" and "reached N_c = 110" in r.message, r.message
    tr = r.trace
    assert tr["n_cells"][-1] == 110 and r.cell_ptr.size == 111
    main = np.flatnonzero(tr["phase"] == 1)
    e_nc = 3 * tr["n_cells"][main] - 6
    want = 200.0 * e_nc / 894.0 * np.maximum(0.0, (3.0 - tr["t"][main]) / 3.0)
    np.testing.assert_allclose(tr["k_t1"][main], want, rtol=1e-12, atol=1e-12)
    start = int(np.flatnonzero(np.isclose(tr["t"], 0.0, atol=1e-12))[0])
    assert tr["k_t1"][start] == pytest.approx(200.0 * 294 / 894, rel=1e-12)
    assert "after each division" in r.rules["t1_rate_rescaling"]


def test_growth_off_leaves_targets_alone():
    """A spec without growth may have any target (it is not used)."""
    assert _spec(growth__enabled=False, growth__target_n_cells=13).growth.enabled is False
