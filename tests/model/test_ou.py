"""The Ornstein--Uhlenbeck line-tension scheme (issue 15; MODEL.md "OU line-tension
scheme"): the exact OU transition (stationary variance, autocorrelation, the transient
from zero, independence of the update interval), the line-tension term in the run (zero
tensions change nothing, fresh junctions draw from the stationary law), the spec rules,
and reproducibility under any chunking.  The gradient of the term is checked by finite
differences in test_t1.py (with rosettes open) and here on a plain shell."""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli.model.dynamics import Integrator, Mechanics, T1Rule
from organoid_cli.model.energy import tissue_energy
from organoid_cli.model.initial import spherical_shell
from organoid_cli.kernels import dynamics as kd
from organoid_cli.kernels import mechanics as mk
from organoid_cli.kernels import params as kp
from organoid_cli.kernels import rng
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.simulate import simulate
from organoid_cli.model.spec import SpecError, spec_from_dict
from organoid_cli.model.tissue import Tissue

#: junctions of the statistical tests: the s.e. of a variance estimate is sqrt(2/N) = 0.7 %
N_JUNCTIONS = 40_000
V100 = rescaled_lumen_volume(100)


def _no_lengths(n):
    """pos and junctions for ou_update on bare tensions (every junction of zero length)."""
    return np.zeros((2, 3)), 1, np.zeros((n, 4), dtype=np.int32)


def _evolve(gamma, total, interval, sigma, state, tau=1.0):
    """Apply ou_update over ``total`` in steps of ``interval``."""
    pos, nv, junctions = _no_lengths(gamma.size)
    for _ in range(int(round(total / interval))):
        kd.ou_update(gamma, interval, tau, sigma, state, pos, nv, junctions)


def test_stationary_draw_has_variance_sigma2():
    """draw_line_tensions: mean 0 within 5 s.e. (sigma/sqrt(N)), variance sigma^2 within
    5 s.e. (sigma^2 sqrt(2/N) = 0.7 %), over 40,000 draws; an odd count fills every entry."""
    gamma = np.full(N_JUNCTIONS + 1, np.nan)
    kd.draw_line_tensions(gamma, 0, gamma.size, 0.35, rng.new_state(1))
    assert np.all(np.isfinite(gamma))
    n = gamma.size
    assert abs(gamma.mean()) < 5 * 0.35 / np.sqrt(n)
    assert gamma.var() == pytest.approx(0.35**2, rel=5 * np.sqrt(2 / n))


@pytest.mark.parametrize("interval", [1e-4, 1e-2, 0.5])
def test_ou_transition_is_exact_for_any_interval(interval):
    """From the stationary law at sigma = 0.25, tau = 1, after t = 0.5 (5000, 50 or one
    update): the variance is still sigma^2 (tolerance 5 s.e. = 3.5 %) and the
    correlation with the start is exp(-t/tau) = 0.6065 (tolerance 5 s.e., s.e. =
    (1 - rho^2)/sqrt(N) = 0.0032): the statistics do not depend on the update interval."""
    n = N_JUNCTIONS if interval >= 1e-2 else 4_000  # 5000 updates of 40,000 would take a while
    state = rng.new_state(2)
    gamma = np.empty(n)
    kd.draw_line_tensions(gamma, 0, n, 0.25, state)
    start = gamma.copy()
    _evolve(gamma, 0.5, interval, 0.25, state)
    rho = np.exp(-0.5)
    assert gamma.var() == pytest.approx(0.25**2, rel=5 * np.sqrt(2 / n))
    assert np.corrcoef(start, gamma)[0, 1] == pytest.approx(rho, abs=5 * (1 - rho**2) / np.sqrt(n))


def test_ou_transient_from_zero_follows_the_exact_variance():
    """From gamma = 0 the variance at time t is sigma^2 (1 - exp(-2t/tau)): t = 0.3,
    sigma = 0.2, tau = 0.5 (0.6988 sigma^2), within 5 s.e."""
    gamma = np.zeros(N_JUNCTIONS)
    _evolve(gamma, 0.3, 0.01, 0.2, rng.new_state(3), tau=0.5)
    want = 0.2**2 * (1 - np.exp(-2 * 0.3 / 0.5))
    assert gamma.var() == pytest.approx(want, rel=5 * np.sqrt(2 / N_JUNCTIONS))


def test_ou_update_returns_the_line_energy_change():
    """ou_update's return value is sum (gamma_new - gamma_old)(l_a + l_b) at pos."""
    a, b, ptr, verts = spherical_shell(30, v_lumen=rescaled_lumen_volume(30))
    tis = Tissue.from_csr(a, b, ptr, verts)
    state = rng.new_state(4)
    gamma = np.zeros(tis.n_junctions)
    kd.draw_line_tensions(gamma, 0, gamma.size, 0.3, state)
    old = gamma.copy()
    dw = kd.ou_update(gamma, 0.1, 1.0, 0.3, state, tis.pos, tis.n_verts, tis.junctions)
    j, k = tis.junctions[:, 0], tis.junctions[:, 1]
    nv = tis.n_verts
    length = (np.linalg.norm(tis.pos[j] - tis.pos[k], axis=1) + np.linalg.norm(tis.pos[j + nv] - tis.pos[k + nv], axis=1))
    assert dw == pytest.approx(float(((gamma - old) * length).sum()), rel=1e-12)


def test_line_tension_gradient_matches_central_differences(geom):
    """On a perturbed N_c = 30 shell with gamma ~ N(0, 0.3^2): the term's gradient (with it
    minus without it) against central differences of terms["line_tension"] on all 6V
    coordinates, h = 1e-6, |fd - analytic| <= 1e-6 max|analytic|; the term itself is
    sum gamma (l_a + l_b) computed here."""
    a, b, ptr, verts = geom.perturbed_shell(30, rescaled_lumen_volume(30))
    tis = Tissue.from_csr(a, b, ptr, verts)
    gamma = 0.3 * np.random.default_rng(6).standard_normal(tis.n_junctions)
    v_l = rescaled_lumen_volume(30)
    w, terms, g = tissue_energy(tis, 0.7, 0.5, 100.0, 100.0, v_l, line_tension=gamma)
    g = g - tissue_energy(tis, 0.7, 0.5, 100.0, 100.0, v_l)[2]
    j, k = tis.junctions[:, 0], tis.junctions[:, 1]
    nv = tis.n_verts
    length = (np.linalg.norm(tis.pos[j] - tis.pos[k], axis=1) + np.linalg.norm(tis.pos[j + nv] - tis.pos[k + nv], axis=1))
    assert terms["line_tension"] == pytest.approx(float((gamma * length).sum()), rel=1e-12)
    coords = np.arange(tis.pos.size)
    fd = geom.central_differences(
        tis, lambda t: tissue_energy(t, 0.7, 0.5, 100.0, 100.0, v_l, line_tension=gamma)[1]["line_tension"],
        coords, 1e-6)
    scale = np.abs(g).max()
    assert np.abs(fd - g.ravel()).max() <= 1e-6 * scale


def _ou_spec(scheme="ou", **activity):
    return spec_from_dict({
        "name": "ou", "seed": 3,
        "model": {"n_cells": 100, "alpha": 0.7, "beta": 0.5, "v_lumen": None, "lumen_rescaling": True},
        "protocol": {"dt": 1e-4, "t_pre": 0.2, "t_max": 2.0, "stop_when_converged": False},
        "t1": {"dl": 0.01},
        "activity": {"scheme": scheme, **activity},
        "output": {"trace_dt": 0.2},
    })


def test_zero_tensions_change_nothing():
    """The OU scheme with sigma = 0 (constant profile) against the rate scheme without
    activity: bit-identical energies along the trace and final positions (the normals are
    drawn, but no term, kick or T1 depends on them), and the energy never rises between
    trace rows (a gradient flow)."""
    ou = simulate(_ou_spec(profile="constant", sigma=0.0))
    plain = simulate(_ou_spec(scheme="rate", profile="none"))
    assert ou.status == plain.status == "finished"
    np.testing.assert_array_equal(ou.trace["energy"], plain.trace["energy"])
    np.testing.assert_array_equal(ou.apical, plain.apical)
    assert np.all(ou.trace["e_line_tension"] == 0.0)
    assert np.all(np.diff(ou.trace["energy"][1:]) <= 0.0)


def test_run_tensions_follow_sigma_and_make_t1s():
    """N_c = 100, (0.7, 0.5), constant sigma = 0.3, dl = 0.01, t = 2: from t = 0 the s.d. of
    the ~294 junction tensions stays at sigma within 20 % (s.e. of an s.d. over 294:
    4 %; the T1s redraw some), the trace's sigma column is 0.3 in the main phase and 0
    before t = 0, w_gamma is in the energy, and passive T1s (no active ones) happen."""
    res = simulate(_ou_spec(profile="constant", sigma=0.3))
    tr = res.trace
    main = tr["phase"] == 1
    assert res.status == "finished", res.message
    np.testing.assert_array_equal(tr["sigma"][main], 0.3)
    before = tr["t"] < 0.0
    assert np.all(tr["sigma"][before] == 0.0) and np.all(tr["gamma_sd"][before] == 0.0)
    np.testing.assert_allclose(tr["gamma_sd"][main], 0.3, rtol=0.2)
    assert np.all(tr["e_line_tension"][main] != 0.0)
    np.testing.assert_allclose(tr["energy"], sum(tr[c] for c in ("e_apical", "e_basal", "e_lateral",
                                                                  "e_cell_volume", "e_lumen_volume",
                                                                  "e_line_tension")), rtol=1e-12)
    assert tr["t1_passive"][-1] > 0 and tr["t1_active"][-1] == 0
    assert "Ornstein-Uhlenbeck" in res.rules["t1"]


def _integrator(sigma=0.3, profile="constant", t_max=1.0, seed=0):
    a, b, ptr, verts = spherical_shell(100, v_lumen=V100)
    tis = Tissue.from_csr(a, b, ptr, verts)
    rule = T1Rule(dl=0.01, profile=profile, t_max=t_max, activity="ou", sigma0=sigma, ou_dt=1e-3)
    return Integrator(tis, Mechanics(0.7, 0.5, v_lumen=V100), rule, dt=1e-4, seed=seed, t0=-0.01)


def test_loop_keeps_each_tension_on_its_junctions_quad_through_t1s():
    """The energy kernel carries w_gamma on the lateral quads (faces.set_line_tensions):
    after 3000 steps at sigma = 0.5 with passive T1s (face lists rebuilt, rosettes
    opened and resolved, fresh tensions drawn), the kernel's line term on the loop's own
    batches, as the loop left them, equals sum gamma_i (l_a + l_b) over the junctions not
    in a rosette at the current positions (to 1e-12), and its gradient is the same as
    the one tissue_energy builds afresh from the tensions."""
    integ = _integrator(sigma=0.5)
    assert integ.advance(3000)[0] == 0
    assert integ.t1_counts()["t1_passive"] > 0
    st = integ.loop_state()
    fp = st.fpar
    w = mk.energy_gradient(st.pos, st.n_sides.shape[0], fp[kp.F_ALPHA], fp[kp.F_BETA], fp[kp.F_K_CELL],
                           st.v0_cell, fp[kp.F_K_LUMEN], fp[kp.F_V_LUMEN], st.grad, st.cell_vol, st.terms,
                           st.batches)
    grad_loop = st.grad.copy()
    tis = integ.tissue
    open_ = tis.in_rosette == 0
    j, k = tis.junctions[open_, 0], tis.junctions[open_, 1]
    nv = tis.n_verts
    length = (np.linalg.norm(tis.pos[j] - tis.pos[k], axis=1)
              + np.linalg.norm(tis.pos[j + nv] - tis.pos[k + nv], axis=1))
    expected = float((integ.gamma[open_] * length).sum())
    assert st.terms[mk.T_LINE_TENSION] == pytest.approx(expected, rel=1e-12)
    w2, terms, grad = tissue_energy(tis, 0.7, 0.5, 100.0, 100.0, V100, line_tension=integ.gamma)
    assert w2 == pytest.approx(w, rel=1e-13)
    np.testing.assert_allclose(grad, grad_loop, rtol=0, atol=1e-12 * np.abs(grad).max())


@pytest.mark.parametrize("chunks", [[3000], [1, 99, 7, 893, 2000]])
def test_reruns_are_bit_identical_under_any_chunking(chunks):
    """3000 steps from t = -0.01 (through the draw at t = 0) in one call or in uneven
    chunks: the same tensions, positions and T1 counts bit for bit as a reference run."""
    ref = _integrator()
    assert ref.advance(3000) == (0, 3000)
    integ = _integrator()
    for n in chunks:
        assert integ.advance(n)[0] == 0
    np.testing.assert_array_equal(integ.gamma, ref.gamma)
    np.testing.assert_array_equal(integ.tissue.pos, ref.tissue.pos)
    assert integ.t1_counts() == ref.t1_counts()
    assert np.any(ref.gamma != 0.0)


def test_tensions_start_at_the_main_phase_and_fresh_junctions_draw_from_sigma_t():
    """Before t = 0 every gamma is 0; at the first main-phase step they are drawn.  With a
    step profile (sigma = 0.3 until T/2 = 0.05, then 0): a junction flipped after T/2
    leaves its rosette with gamma = 0 exactly (the stationary law at sigma = 0), while
    the others keep their decaying tensions."""
    integ = _integrator(profile="step", t_max=0.1)
    integ.advance(99)  # t = -0.0001: still the pre-relaxation
    assert np.all(integ.gamma == 0.0)
    integ.advance(2)
    assert np.count_nonzero(integ.gamma) == integ.tissue.n_junctions
    integ.advance(600)  # t ~ 0.06 > T/2: sigma = 0 from now on
    from organoid_cli.kernels import rosettes as kr

    tis = integ.tissue
    e = next(e for e in range(tis.n_junctions)
             if kr.start_rosette(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.n_junctions,
                                 tis.alias, tis.in_rosette, integ.cell_ros, integ.ros_e, integ.ros_cells,
                                 integ.ros_t, integ.counts, e, integ.t + integ.rule.rosette_time) == 0)
    before = integ.gamma[e]
    assert before != 0.0
    integ.tissue.topology_changed()
    integ.buf = integ.tissue.buffers()
    integ.counts[kp.C_N_FACES] = integ.buf["n_faces"]
    integ.advance(int(round(integ.rule.rosette_time / 1e-4)) + 1)
    assert integ.tissue.in_rosette[e] == 0
    assert integ.gamma[e] == 0.0
    assert np.count_nonzero(integ.gamma) >= integ.tissue.n_junctions - 1 - integ.counts[kp.C_PASSIVE]


@pytest.mark.parametrize("activity, message", [
    ({"scheme": "ou", "profile": "linear", "sigma": 0.2, "k_t1": 5.0}, "no active T1 rate"),
    ({"scheme": "rate", "profile": "linear", "sigma": 0.2}, "scheme: ou"),
    ({"scheme": "ou", "profile": "none", "sigma": 0.2}, "'none' with sigma"),
    ({"scheme": "ou", "profile": "linear", "sigma": 0.2, "ou_dt": 1.5e-4}, "activity.ou_dt"),
    ({"scheme": "ou", "profile": "linear", "sigma": 0.2, "rescale_with_n_cells": True}, "rescale_with_n_cells"),
])
def test_spec_refuses_what_the_ou_scheme_cannot_mean(activity, message):
    with pytest.raises(SpecError, match=message):
        spec_from_dict({"protocol": {"dt": 1e-4}, "activity": activity})


def test_spec_refuses_forces_resolution_with_ou():
    with pytest.raises(SpecError, match="use 'split'"):
        spec_from_dict({"t1": {"resolution": "forces"}, "activity": {"scheme": "ou", "profile": "linear",
                                                                     "sigma": 0.2}})


def test_bench_times_the_ou_scheme_beside_the_plain_step():
    """run_benchmarks(ou_sigma=...) adds, per N_c, a row with the OU scheme (its sigma and
    ou_dt in the row) after the plain one, both with finite positive rates."""
    from organoid_cli.bench import run_benchmarks

    rows = run_benchmarks([30], steps=200, repeats=2, relax_steps=200, ou_sigma=0.3, ou_dt=1e-3)
    assert [(r["n_cells"], r["ou_sigma"], r["ou_dt"]) for r in rows] == [(30, 0.0, 0.0), (30, 0.3, 1e-3)]
    assert all(np.isfinite(r["steps_per_s"]) and r["steps_per_s"] > 0 for r in rows)


def test_analysis_energy_of_an_ou_run_is_its_last_trace_row(tmp_path):
    """/final keeps no line tensions, so the analysis takes an OU run's energy and terms
    (e_line_tension included, non-zero at constant sigma) from its last trace row, which
    the run computed on that final shape; the run file stores the scheme in its spec and
    its rules."""
    from organoid_cli.analysis.runs import analyze_file
    from organoid_cli.store import read_run, write_run

    spec = _ou_spec(profile="constant", sigma=0.3).model_copy(
        update={"protocol": _ou_spec().protocol.model_copy(update={"t_max": 0.4})})
    res = simulate(spec)
    path = write_run(tmp_path / "ou.h5", spec, res)
    analyze_file(path)
    run = read_run(path)
    shape = run["analysis"]["shape"]
    assert run["spec"]["activity"]["scheme"] == "ou" and "Ornstein-Uhlenbeck" in run["rules"]["t1"]
    assert shape["e_line_tension"] == res.trace["e_line_tension"][-1] != 0.0
    assert shape["energy"] == res.trace["energy"][-1]


def test_render_title_names_the_ou_activity():
    """A run of the OU scheme is titled with sigma^(0) and its profile, not k_T1^(0)."""
    from organoid_cli.plot.render import run_title

    run = {"spec": {"model": {"alpha": 0.7, "beta": 0.5, "n_cells": 300},
                    "activity": {"scheme": "ou", "profile": "step", "sigma": 0.25, "k_t1": 0.0}}}
    title = run_title(run)
    assert r"$\sigma^{(0)}$ = 0.25 (step)" in title and "k_{\\rm T1}" not in title
    rate = run_title({"spec": {"model": run["spec"]["model"], "activity": {"k_t1": 200.0}}})
    assert r"$k_{\rm T1}^{(0)}$ = 200" in rate


def test_report_heading_names_the_ou_activity():
    """The report's run heading shows sigma^(0) and the profile for an OU run."""
    from organoid_cli.report.runpage import run_heading

    spec = {"model": {"alpha": 0.7, "beta": 0.5, "n_cells": 300},
            "activity": {"scheme": "ou", "profile": "linear", "sigma": 0.35, "k_t1": 0.0}}
    assert run_heading({"spec": spec}) == "\u03b1 = 0.7, \u03b2 = 0.5, \u03c3\u207d\u2070\u207e = 0.35 (linear), N_c = 300"
