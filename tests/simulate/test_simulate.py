"""Physics smoke tests of organoid_cli.simulate (MODEL.md "Dynamics").

Runs are short (Nc = 100, lumen rescaling on, i.e. v_lumen = 8.534; dt = 1e-4;
t_pre = 0.5, t_max = 1.0: 15000 steps, about 0.6 s).  Measured on this spec: the
cell volumes relax within t ~ 0.5 (std 0.021 -> 6e-4) to a mean of 0.98679, below 1
because the tensions compress the cells against K_cell; the reduced volume stays
0.984.
"""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli import energy_and_gradient
from organoid_cli.model.dynamics import STEP_MESSAGES
from organoid_cli.model.energy import ENERGY_COLUMNS
from organoid_cli.kernels import mechanics as mk
from organoid_cli.model.protocol import rescaled_lumen_volume
from organoid_cli.simulate import RATE_ROWS, TRACE_COLUMNS, recent_t1_rates, simulate
from organoid_cli.model.spec import spec_from_dict

T_PRE, T_MAX, TRACE_DT, DT = 0.5, 1.0, 0.05, 1e-4


def _spec(**changes):
    data = {
        "model": {"n_cells": 100, "alpha": 1.2, "beta": 1.2, "lumen_rescaling": True, "v_lumen": None},
        "protocol": {"t_pre": T_PRE, "t_max": T_MAX, "dt": DT},
        "output": {"trace_dt": TRACE_DT},
    }
    for key, value in changes.items():
        if "__" not in key:  # a top-level field (seed)
            data[key] = value
            continue
        section, name = key.split("__")
        data.setdefault(section, {})[name] = value
    return spec_from_dict(data)


@pytest.fixture(scope="module")
def relaxed_run():
    return simulate(_spec())


def test_shell_stays_spherical_and_cell_volumes_relax(relaxed_run):
    r = relaxed_run
    assert r.status == "finished" and r.message == ""
    tr = r.trace
    assert tr["reduced_volume"][-1] > 0.98
    assert abs(tr["cell_volume_mean"][-1] - 1.0) < 0.02
    assert tr["cell_volume_std"][-1] < 0.02
    # it really relaxed: the initial faceted shell has std 0.021 and mean 0.956 ...
    assert tr["cell_volume_std"][0] > 0.015 and tr["cell_volume_mean"][0] < 0.96
    # ... and by the end the volumes are uniform and stationary
    assert tr["cell_volume_std"][-1] < 0.002
    half = np.flatnonzero(np.isclose(tr["t"], T_MAX - 0.5))[0]
    assert abs(tr["cell_volume_mean"][-1] - tr["cell_volume_mean"][half]) < 1e-5
    # lumen at its preferred volume to 0.1 %
    assert tr["v_lumen"][-1] == pytest.approx(rescaled_lumen_volume(100), rel=1e-3)


def test_energy_never_increases(relaxed_run):
    e = relaxed_run.trace["energy"]
    assert e.size == 31
    assert np.all(np.diff(e) <= 1e-9 * np.abs(e[1:]))
    assert e[-1] < e[0] - 20.0  # and it did go down (426.0 -> 397.0)


def test_trace_grid_and_phases(relaxed_run):
    tr = relaxed_run.trace
    assert list(tr)[: len(TRACE_COLUMNS)] == list(TRACE_COLUMNS)
    n = tr["t"].size
    assert all(tr[c].shape == (n,) for c in TRACE_COLUMNS)
    expected_t = np.round(np.arange(-T_PRE, T_MAX + TRACE_DT / 2, TRACE_DT), 12)
    assert n == expected_t.size == 31
    np.testing.assert_allclose(tr["t"], expected_t, rtol=0, atol=1e-9)
    n_pre = int(round(T_PRE / TRACE_DT)) + 1  # -t_pre ... 0 inclusive
    assert np.array_equal(tr["phase"], np.r_[np.zeros(n_pre), np.ones(n - n_pre)].astype(np.int8))
    assert relaxed_run.steps == int(round((T_PRE + T_MAX) / DT))
    terms = sum(tr[column] for column in ENERGY_COLUMNS)
    np.testing.assert_allclose(tr["energy"], terms, rtol=1e-12)


def test_final_state_matches_last_trace_row(relaxed_run):
    r = relaxed_run
    w, terms, _, _ = energy_and_gradient(r.apical, r.basal, r.cell_ptr, r.cell_verts, 1.2, 1.2,
                                         v_lumen=rescaled_lumen_volume(100))
    assert w == pytest.approx(r.trace["energy"][-1], rel=1e-12)
    assert terms["v_lumen"] == pytest.approx(r.trace["v_lumen"][-1], rel=1e-12)
    assert terms["cell_volumes"].std() == pytest.approx(r.trace["cell_volume_std"][-1], rel=1e-9)


def test_same_spec_is_bit_identical(relaxed_run):
    again = simulate(_spec())
    assert again.status == relaxed_run.status and again.steps == relaxed_run.steps
    for name in ("apical", "basal", "cell_ptr", "cell_verts"):
        assert np.array_equal(getattr(again, name), getattr(relaxed_run, name)), name
    assert list(again.trace) == list(relaxed_run.trace)
    for c in again.trace:
        assert np.array_equal(again.trace[c], relaxed_run.trace[c]), c


def test_without_activity_the_seed_changes_nothing(relaxed_run):
    """Fig. 2b: "at k_T1^(0) = 0 the mechanics is completely deterministic and the width
    of the error bar vanishes".  The replicas of a sweep differ only in their seed,
    which drives the active T1s (and the optional position noise); the initial shell
    comes from initial.shell_seed.  Without activity another seed gives the same bits;
    with activity it gives another run."""
    other = simulate(_spec(seed=987654321))
    for name in ("apical", "basal", "cell_ptr", "cell_verts"):
        assert np.array_equal(getattr(other, name), getattr(relaxed_run, name)), name
    active = {"activity__k_t1": 200.0, "activity__profile": "constant"}
    a, b = simulate(_spec(**active)), simulate(_spec(seed=987654321, **active))
    assert a.trace["t1_active"][-1] > 0 and not np.array_equal(a.apical, b.apical)


def test_unstable_run_is_reported():
    """Nc = 32 at the unrescaled v_lumen = 100 with dt = 1e-3 (MODEL.md: at v_lumen = 100
    even dt = 1e-4 is unstable below Nc ~ 50): the very first step would move a vertex
    more than max_step, and the message names that guard and the dt hint."""
    r = simulate(spec_from_dict({
        "model": {"n_cells": 32, "v_lumen": 100.0},
        "protocol": {"t_pre": 0.5, "t_max": 1.0, "dt": 1e-3},
        "output": {"trace_dt": 0.1},
    }))
    assert r.status == "unstable"
    assert STEP_MESSAGES[mk.STEP_TOO_LARGE] in r.message
    assert "dt = 0.001 is likely too large" in r.message and "lower protocol.dt" in r.message
    assert np.all(np.isfinite(r.apical)) and np.all(np.isfinite(r.basal))
    assert r.steps < int(round(1.5 / 1e-3))
    assert np.all(np.isfinite(r.trace["energy"]))


def test_growing_instability_is_caught_before_positions_blow_up():
    """Nc = 100 rescaled at dt = 5e-3 (MODEL.md: limit about 5e-3): a few steps are taken,
    then an oscillation grows; it shakes junctions through the T1 threshold back and forth,
    and the T1-storm guard is the one that stops the run (after 31 steps, measured), well
    before any vertex moves too far; the returned state is the last one before the
    refused update (finite, and it is the state of the last trace row)."""
    r = simulate(_spec(protocol__dt=5e-3, protocol__t_max=2.0, output__trace_dt=0.1))
    assert r.status == "unstable"
    assert STEP_MESSAGES[mk.STEP_T1_STORM] in r.message and "the T1 guard fired" in r.message
    assert 0 < r.steps < int(round(2.5 / 5e-3))
    assert np.all(np.isfinite(r.apical)) and np.all(np.isfinite(r.basal))
    assert r.trace["t"][-1] == pytest.approx(-0.5 + r.steps * 5e-3, abs=1e-12)
    w, _, _, _ = energy_and_gradient(r.apical, r.basal, r.cell_ptr, r.cell_verts, 1.2, 1.2,
                                     v_lumen=rescaled_lumen_volume(100))
    assert w == pytest.approx(r.trace["energy"][-1], rel=1e-12)


def test_an_unstable_run_is_rerun_at_half_the_step():
    """protocol.unstable_retries: the dt = 5e-3 run above stops after 31 steps; with one
    retry allowed it is rerun from the start at 2.5e-3, which finishes, and the result is
    that run bit for bit (trace, final shape), with the step it used, the first
    attempt's stop and both attempts' steps recorded.  With the retry the message says
    so; without one the result is the unstable run."""
    spec = _spec(protocol__dt=5e-3, protocol__t_max=2.0, output__trace_dt=0.1, protocol__unstable_retries=2)
    r = simulate(spec)
    direct = simulate(_spec(protocol__dt=2.5e-3, protocol__t_max=2.0, output__trace_dt=0.1))
    assert r.status == direct.status == "finished"
    assert list(r.trace) == list(direct.trace)
    for c in direct.trace:
        assert np.array_equal(r.trace[c], direct.trace[c]), c
    assert np.array_equal(r.apical, direct.apical) and np.array_equal(r.basal, direct.basal)
    assert r.rules["dt_used"] == "0.0025" and direct.rules["dt_used"] == "0.0025"
    assert r.rules["retries"].startswith("dt = 0.005: unstable at t = ")
    assert STEP_MESSAGES[mk.STEP_T1_STORM] in r.rules["retries"] and "(31 steps)" in r.rules["retries"]
    assert r.steps == 31 + direct.steps and direct.steps == int(round(2.5 / 2.5e-3))
    assert r.message == "after 1 unstable attempt(s) at dt = 0.005; this one at dt = 0.0025"
    assert "rerun from its start at half the step, up to 2 time(s)" in r.rules["instability"]
    assert "retries" not in direct.rules  # no retries allowed: nothing to record
    assert spec.protocol.dt == 5e-3  # the spec asked for is left as it was


def test_retries_stop_at_the_limit_and_leave_stable_runs_alone(relaxed_run):
    """A run that is unstable at every step tried ends unstable after the allowed
    retries, at the last dt; a run that does not stop unstable runs once, unchanged."""
    r = simulate(spec_from_dict({
        "model": {"n_cells": 32, "v_lumen": 100.0},
        "protocol": {"t_pre": 0.5, "t_max": 1.0, "dt": 1e-3, "unstable_retries": 1},
        "output": {"trace_dt": 0.1},
    }))
    assert r.status == "unstable" and r.rules["dt_used"] == "0.0005"
    assert r.rules["retries"].startswith("dt = 0.001: unstable at t = ")
    assert "dt = 0.0005 is likely too large" in r.message
    assert r.message.endswith("(after 1 unstable attempt(s) at dt = 0.001; this one at dt = 0.0005)")
    again = simulate(_spec(protocol__unstable_retries=3))
    assert again.status == "finished" and again.rules["retries"] == "none" and again.rules["dt_used"] == "0.0001"
    assert again.steps == relaxed_run.steps
    for c in relaxed_run.trace:
        assert np.array_equal(again.trace[c], relaxed_run.trace[c]), c


def test_one_step_is_explicit_euler():
    """t_pre = 0, t_max = dt: exactly one step r <- r - dt grad w from the initial shell
    (spherical_shell(100) at the rescaled lumen; no junction of it is below
    min_junction, so no flip; passive T1s off: the Euler step alone), to 1e-14 absolute."""
    import organoid_cli

    v_l = rescaled_lumen_volume(100)
    r = simulate(_spec(protocol__t_pre=0.0, protocol__t_max=DT, output__trace_dt=DT, t1__passive=False))
    assert r.status == "finished" and r.steps == 1
    a, b, ptr, verts = organoid_cli.spherical_shell(100, v_lumen=v_l)
    assert np.array_equal(r.cell_ptr, ptr) and np.array_equal(r.cell_verts, verts)
    _, _, ga, gb = energy_and_gradient(a, b, ptr, verts, 1.2, 1.2, v_lumen=v_l)
    assert np.abs(r.apical - (a - DT * ga)).max() <= 1e-14
    assert np.abs(r.basal - (b - DT * gb)).max() <= 1e-14
    assert np.abs(r.apical - a).max() > 1e-5  # the step did move the vertices
    np.testing.assert_allclose(r.trace["t"], [0.0, DT], atol=1e-15)


@pytest.mark.slow
def test_a_converged_shell_is_not_flagged_unstable():
    """A long run sitting at its minimum is not flagged by the rising-energy test (tolerance
    1e-6 relative).  The case that motivated the tolerance -- energy chatter of ~1e-8 in a
    quarter of the steps when a fan triangle of a folded face sits at zero area -- showed
    up only in a Nc = 300 branched shape after 10^7 steps, too slow for this suite; see the
    kernels/dynamics.py docstring.  Nc = 100 relaxes by t ~ 5; run to t = 20 (200k steps)."""
    r = simulate(_spec(protocol__t_pre=0.0, protocol__t_max=20.0, output__trace_dt=1.0))
    assert r.status == "finished", r.message
    e = r.trace["energy"]
    assert abs(e[-1] - e[-6]) < 1e-6 * abs(e[-1])  # converged: the last 5 time units are flat


def _lumen_gradient_fd(a, b, ptr, verts, v_lumen, h=1e-6):
    """dV_lumen/dr by central differences of the energy kernel's lumen volume (2V, 3)."""
    x = np.vstack([a, b])
    nv = a.shape[0]
    out = np.zeros_like(x)
    for i in range(nv):  # the lumen is bounded by the apical surface: basal rows are 0
        for d in range(3):
            vals = []
            for sign in (1.0, -1.0):
                y = x.copy()
                y[i, d] += sign * h
                vals.append(energy_and_gradient(y[:nv], y[nv:], ptr, verts, 1.2, 1.2, v_lumen=v_lumen)[1]["v_lumen"])
            out[i, d] = (vals[0] - vals[1]) / (2 * h)
    return out


def test_one_step_is_linearly_implicit_in_the_lumen():
    """integrator lumen_implicit, one step of dt = 1e-3 from the initial shell: the step is
    r <- r - dt (I + 2 K_lumen dt a a^T)^-1 grad w, with a = dV_lumen/dr taken here by
    central differences and the system solved densely (numpy.linalg.solve), to 1e-10
    absolute (the FD error of a, 1e-9 relative, enters at 2 K_lumen dt |a|^2 ~ 1)."""
    import organoid_cli

    dt = 1e-3
    v_l = rescaled_lumen_volume(100)
    r = simulate(_spec(protocol__t_pre=0.0, protocol__t_max=dt, protocol__dt=dt, output__trace_dt=dt,
                       protocol__integrator="lumen_implicit", t1__passive=False))
    assert r.status == "finished" and r.steps == 1
    a, b, ptr, verts = organoid_cli.spherical_shell(100, v_lumen=v_l)
    _, _, ga, gb = energy_and_gradient(a, b, ptr, verts, 1.2, 1.2, v_lumen=v_l)
    g = np.vstack([ga, gb]).ravel()
    lg = _lumen_gradient_fd(a, b, ptr, verts, v_l).ravel()
    m = np.eye(g.size) + 2.0 * 100.0 * dt * np.outer(lg, lg)
    step = (-dt * np.linalg.solve(m, g)).reshape(-1, 3)
    nv = a.shape[0]
    assert np.abs(r.apical - (a + step[:nv])).max() <= 1e-10
    assert np.abs(r.basal - (b + step[nv:])).max() <= 1e-10
    # and it is not the explicit step: along a the implicit step is shorter
    explicit = -dt * g
    assert abs(lg @ step.ravel()) < 0.9 * abs(lg @ explicit)
    assert "implicit" in r.rules["integrator"] and "Sherman-Morrison" in r.rules["integrator"]


@pytest.mark.slow
def test_lumen_implicit_is_stable_where_euler_is_not_and_agrees_with_it():
    """Nc = 100 at the unrescaled v_lumen = 100, where the lumen mode limits explicit Euler
    to dt < 2.0e-4 (MODEL.md "Time-step stability"): at dt = 5e-4 Euler goes unstable,
    the linearly implicit lumen step runs, and at t = 5 its energy, lumen volume and
    reduced volume are those of Euler at dt = 2.5e-5 to 1e-7 relative (measured: 3e-9
    in the energy), with no T1 in either.  (Euler at dt = 1e-4, where 2 K_lumen |a|^2 dt
    is about 1, is stable here but makes 18 spurious passive T1s by t = 10 and ends 7e-4
    higher in energy.)"""
    common = dict(model__lumen_rescaling=False, model__v_lumen=100.0, protocol__t_pre=0.0,
                  protocol__t_max=5.0, output__trace_dt=1.0)
    bad = simulate(_spec(protocol__dt=5e-4, **common))
    assert bad.status == "unstable"
    imp = simulate(_spec(protocol__dt=5e-4, protocol__integrator="lumen_implicit", **common))
    ref = simulate(_spec(protocol__dt=2.5e-5, **common))
    assert imp.status == ref.status == "finished", (imp.message, ref.message)
    assert imp.steps * 20 == ref.steps
    assert imp.trace["t1_passive"][-1] == ref.trace["t1_passive"][-1] == 0
    for col in ("energy", "v_lumen", "reduced_volume"):
        assert imp.trace[col][-1] == pytest.approx(ref.trace[col][-1], rel=1e-7), col


def test_initial_position_noise_is_seeded_gaussian_and_recorded():
    """initial.position_noise = 0.02: every coordinate of the Nc = 100 dual shell moves by
    an independent N(0, 0.02^2) draw (sample std within 5 % of 0.02 over 1176 values,
    mean within 4 standard errors of 0); the same seed gives the same shell, another seed
    another one; 0 leaves the exact shell; the rules say so."""
    from organoid_cli.simulate import initial_tissue, model_rules

    plain, _ = initial_tissue(_spec())
    noisy, _ = initial_tissue(_spec(initial__position_noise=0.02))
    again, _ = initial_tissue(_spec(initial__position_noise=0.02))
    other, _ = initial_tissue(spec_from_dict({**_spec(initial__position_noise=0.02).model_dump(), "seed": 7}))
    assert np.array_equal(plain.rings, noisy.rings)
    d = (noisy.pos - plain.pos).ravel()
    assert abs(d.std() / 0.02 - 1.0) < 0.05
    assert abs(d.mean()) < 4 * 0.02 / np.sqrt(d.size)
    assert np.array_equal(noisy.pos, again.pos)
    assert not np.allclose(other.pos, noisy.pos)
    rules = model_rules(_spec(initial__position_noise=0.02), 0)["initial_shell"]
    assert "N(0, 0.02^2)" in rules
    assert "N(0" not in model_rules(_spec(), 0)["initial_shell"]


def test_unstable_messages_name_the_guard():
    """Each instability stop names its guard and a remedy that fits it: the T1 storm is not
    blamed on dt alone, and the Euler hint points to the implicit lumen step."""
    from organoid_cli.model.dynamics import STEP_MESSAGES
    from organoid_cli.kernels import mechanics as mk
    from organoid_cli.simulate import unstable_hint

    storm = unstable_hint(mk.STEP_T1_STORM, 5e-4, "lumen_implicit")
    assert "T1 guard" in storm and "2000 T1s per unit time" in storm and "T1 rules" in storm
    assert "T1 storm" in STEP_MESSAGES[mk.STEP_T1_STORM]
    euler = unstable_hint(mk.STEP_TOO_LARGE, 1e-3, "euler")
    assert "dt = 0.001" in euler and "lumen_implicit" in euler
    assert "lumen mode is implicit" in unstable_hint(mk.STEP_TOO_LARGE, 1e-3, "lumen_implicit")
    # the other guards name their own likely causes first, not dt alone (issue 16, item 12)
    overflow = unstable_hint(mk.STEP_NONFINITE, 1e-3, "euler")
    assert "overflowed" in overflow and "alpha" in overflow and "likely too large" not in overflow
    rising = unstable_hint(mk.STEP_ENERGY_RISING, 1e-3, "euler")
    assert "activity" in rising and "rise_window" in rising and "likely too large" not in rising
    hints = [unstable_hint(c, 1e-3, "euler") for c in (mk.STEP_NONFINITE, mk.STEP_TOO_LARGE,
                                                        mk.STEP_ENERGY_RISING, mk.STEP_T1_STORM)]
    assert len(set(hints)) == 4
    assert "max_step" in STEP_MESSAGES[mk.STEP_TOO_LARGE] and "rising" in STEP_MESSAGES[mk.STEP_ENERGY_RISING]


def test_recent_t1_rates_are_count_differences_over_the_span():
    """The rates in an unstable run's message: differences of the cumulative counts over
    the rows' time span, stated with the span; nothing for rows that span no time."""
    cols = {"t": np.array([10.0, 11.0, 14.0]), "t1_passive": np.array([100, 150, 4100]),
            "t1_active": np.array([7, 9, 27])}
    assert recent_t1_rates(cols) == "1000 passive and 5 active T1s per unit time over t = 10 ... 14"
    one = {name: values[-1:] for name, values in cols.items()}
    assert recent_t1_rates(one) == ""
    assert recent_t1_rates({name: values[[0, 0]] for name, values in cols.items()}) == ""


@pytest.mark.parametrize("dt, k_t1, storm", [(1e-4, 5e4, True), (1e-4, 2e3, False), (5e-4, 5e3, True)])
def test_t1_storm_guard_counts_per_step(dt, k_t1, storm):
    """The T1-storm guard: more than one T1 per step, averaged over the rise window, stops
    the run with the T1-storm message.  Constant active rates with rosettes of one step (so
    that few T1s are refused): 5e4 per unit time at dt = 1e-4 (5 per step) stops within
    t = 0.2; 2e3 (0.2 per step) does not; 5e3 at dt = 5e-4 (measured: 1.8 successful T1s
    per step) stops too -- per step, not per unit time, on purpose (MODEL.md "Time-step
    stability": counted per unit time, the guard let an oscillating dt = 5e-3 run finish)."""
    r = simulate(_spec(protocol__t_pre=0.0, protocol__t_max=0.2, protocol__dt=dt, output__trace_dt=0.1,
                       activity__profile="constant", activity__k_t1=k_t1, t1__passive=False,
                       t1__rosette_time=dt))
    if storm:
        assert r.status == "unstable" and "T1 storm" in r.message and "T1 guard" in r.message
        assert r.trace["t"][-1] < 0.2
        # the message ends with the T1 rates of the last trace rows, which the trace repeats
        last = {name: r.trace[name][-RATE_ROWS:] for name in ("t", "t1_passive", "t1_active")}
        assert r.message.endswith(f"({recent_t1_rates(last)})")
        span = last["t"][-1] - last["t"][0]
        assert (last["t1_active"][-1] - last["t1_active"][0]) / span > 1.0 / dt  # over one T1 per step
    else:
        assert r.status == "finished", r.message
        assert r.trace["t1_active"][-1] > 0.5 * k_t1 * 0.2


@pytest.mark.parametrize("integrator", ["euler", "lumen_implicit"])
def test_perimeter_face_centre_runs_with_t1s_and_its_final_energy_is_its_own(integrator):
    """model.face_centre: perimeter through the whole run (time loop, T1s, rosettes, the
    implicit lumen step): the run finishes with active and passive T1s (k_T1 = 200), its
    last trace row is the energy of the final shape with the perimeter-weighted fans
    (1e-12) and not that of vertex-mean fans of the same shape, the rules say which centre,
    and analysis.runs recomputes the same energy from the stored spec."""
    from organoid_cli.analysis.runs import final_energy

    dt = 1e-4 if integrator == "euler" else 5e-4
    spec = _spec(model__face_centre="perimeter", protocol__integrator=integrator, protocol__dt=dt,
                 activity__k_t1=200.0, activity__profile="constant")
    r = simulate(spec)
    assert r.status == "finished", r.message
    assert r.trace["t1_active"][-1] > 50 and r.trace["t1_passive"][-1] > 0
    v_l = rescaled_lumen_volume(100)
    w, terms, _, _ = energy_and_gradient(r.apical, r.basal, r.cell_ptr, r.cell_verts, 1.2, 1.2, v_lumen=v_l,
                                         face_centre="perimeter")
    assert w == pytest.approx(r.trace["energy"][-1], rel=1e-12)
    assert terms["v_lumen"] == pytest.approx(r.trace["v_lumen"][-1], rel=1e-12)
    w_mean = energy_and_gradient(r.apical, r.basal, r.cell_ptr, r.cell_verts, 1.2, 1.2, v_lumen=v_l)[0]
    assert abs(w_mean - w) > 1e-9 * w
    assert "perimeter-weighted" in r.rules["faces"]
    resolved = spec.model_dump(mode="json")
    resolved["model"]["v_lumen"] = v_l  # as a run file stores it (the resolved spec)
    stored = {"spec": resolved, "final": {"apical": r.apical, "basal": r.basal,
                                                              "cell_ptr": r.cell_ptr, "cell_verts": r.cell_verts},
              "path": "in-memory", "trace": r.trace}
    assert final_energy(stored)["energy"] == pytest.approx(w, rel=1e-12)
