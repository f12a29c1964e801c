"""Early stop of converged runs (``protocol.stop_when_converged``, simulate.converged).

The rule: over the last window the activity is over, no T1 happened, no rosette is
open, the energy changed by at most converge_energy |w| and no vertex moved farther
than converge_displacement.  Unit tests flip each condition on a synthetic trace; the
simulation tests run a relaxing N_c = 100 shell (rescaled lumen, alpha = beta = 1.2,
as in test_simulate) with and without the stop.
"""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli.model.dynamics import T1Rule
from organoid_cli.simulate import converged, simulate
from organoid_cli.store import PHASE_MAIN, PHASE_PRE, SHAPE_STATUSES
from organoid_cli.model.spec import spec_from_dict
from organoid_cli.campaign.results_dir import needs_run


def _trace(n=11, **over):
    tr = {"t": np.arange(n, dtype=float), "phase": np.full(n, PHASE_MAIN, dtype=float),
          "energy": np.full(n, 100.0), "force_max": np.full(n, 1e-4), "n_rosettes": np.zeros(n),
          "t1_passive": np.full(n, 3.0), "t1_active": np.full(n, 5.0)}
    for name, (i, value) in over.items():
        tr[name] = tr[name].copy()
        tr[name][i] = value
    return tr


def always(t):
    return True


@pytest.mark.parametrize("change, moved, expect", [
    ({}, 1e-4, True),
    ({"energy": (0, 100.0 + 2e-5)}, 1e-4, False),   # |dw| = 2e-5 > 1e-7 * 100
    ({"energy": (0, 100.0 + 5e-6)}, 1e-4, True),    # 5e-6 <= 1e-5
    ({}, 2e-3, False),                              # a vertex moved more than 1e-3
    ({"force_max": (-1, 5e-2)}, 1e-4, True),        # the force is no test (kinks keep it at ~1e-2)
    ({"t1_passive": (-1, 4.0)}, 1e-4, False),       # a passive T1 inside the window
    ({"t1_active": (-1, 6.0)}, 1e-4, False),
    ({"n_rosettes": (-1, 1.0)}, 1e-4, False),
    ({"phase": (0, PHASE_PRE)}, 1e-4, False),       # the window reaches into the pre-relaxation
])
def test_each_condition_of_the_rule(change, moved, expect):
    assert converged(_trace(**change), 10, 1e-7, moved, 1e-3, always) is expect


def test_needs_a_full_window_and_finished_activity():
    assert not converged(_trace(n=10), 10, 1e-7, 0.0, 1e-3, always)  # 10 rows span only 9 intervals
    seen = []
    assert not converged(_trace(), 10, 1e-7, 0.0, 1e-3, lambda t: seen.append(t) or False)
    assert seen == [0.0]  # the activity is asked about the start of the window


@pytest.mark.parametrize("profile, k0, t, over", [
    ("none", 0.0, 0.0, True), ("constant", 0.0, 0.0, True), ("constant", 5.0, 1e9, False),
    ("linear", 5.0, 99.9, False), ("linear", 5.0, 100.0, True),
    ("step", 5.0, 49.9, False), ("step", 5.0, 50.0, True),
])
def test_activity_over(profile, k0, t, over):
    assert T1Rule(profile=profile, k0=k0, t_max=100.0).activity_over(t) is over


def _spec(t_max=20.0, stop=True, **protocol):
    data = {"model": {"n_cells": 100, "alpha": 1.2, "beta": 1.2, "lumen_rescaling": True, "v_lumen": None},
            "protocol": {"t_pre": 0.5, "t_max": t_max, "dt": 1e-4, "stop_when_converged": stop,
                         "converge_window": 1.0, "converge_energy": 1e-6, "converge_displacement": 1e-3,
                         **protocol},
            "output": {"trace_dt": 0.25, "snapshot_dt": 5.0}}
    return spec_from_dict(data)


@pytest.fixture(scope="module")
def runs():
    return simulate(_spec(stop=True)), simulate(_spec(stop=False))


@pytest.mark.slow
def test_a_relaxed_shell_stops_early_with_the_same_shape(runs):
    """Stopped at t_c < t_max with status converged; its final energy, reduced volume and
    positions agree with the run to t_max within what the tolerances allow (measured:
    see the assertions' comments)."""
    early, full = runs
    assert early.status == "converged" and full.status == "finished"
    assert early.status in SHAPE_STATUSES
    t_c = early.trace["t"][-1]
    assert 1.0 <= t_c < 20.0
    assert f"converged at t = {t_c:.6g}" in early.message
    assert early.steps == int(round((0.5 + t_c) / 1e-4))
    # the early run is the full run up to t_c, bit for bit
    n = early.trace["t"].size
    for name, col in early.trace.items():
        np.testing.assert_array_equal(col, full.trace[name][:n], err_msg=name)
    # the energy left to lose after t_c is below the energy tolerance per window
    w_c, w_end = early.trace["energy"][-1], full.trace["energy"][-1]
    assert 0.0 <= w_c - w_end <= 1e-6 * abs(w_end) * 20
    assert early.trace["reduced_volume"][-1] == pytest.approx(full.trace["reduced_volume"][-1], abs=1e-4)
    assert np.abs(early.apical - full.apical).max() < 0.02
    # the last snapshot is the converged shape
    assert early.snapshots[-1]["t"] == t_c
    np.testing.assert_array_equal(early.snapshots[-1]["apical"], early.apical)
    assert "converged" in early.rules["convergence"] and full.rules["convergence"].startswith("off")


@pytest.mark.slow
def test_active_runs_do_not_stop_while_the_activity_lasts():
    """Without activity this shell stops at t = 14; with a step profile (k_T1 = 50 until
    t_max/2 = 6) it cannot stop before 6 + window, with a constant one not at all."""
    data = _spec(t_max=12.0).model_dump()
    data["activity"] = {"profile": "step", "k_t1": 50.0}
    r = simulate(spec_from_dict(data))
    assert r.trace["t1_active"][-1] > 0
    assert r.status in SHAPE_STATUSES and r.trace["t"][-1] >= 6.0 + 1.0
    data["activity"] = {"profile": "constant", "k_t1": 50.0}
    r = simulate(spec_from_dict(data))
    assert r.status == "finished" and r.trace["t"][-1] == 12.0


def test_the_window_is_rounded_up_to_whole_trace_rows_and_recorded():
    from organoid_cli.simulate import convergence_rows, model_rules

    spec = _spec(converge_window=0.3)  # trace_dt 0.25: two rows, an effective window of 0.5
    assert convergence_rows(spec) == 2
    assert "multiple of 0.5 " in model_rules(spec, 0)["convergence"]
    assert convergence_rows(_spec(converge_window=1.0)) == 4


def test_on_by_default():
    assert spec_from_dict({}).protocol.stop_when_converged


def test_a_converged_run_counts_as_done_in_a_sweep():
    assert not needs_run("converged") and not needs_run("converged", retry_failed=True)
    assert needs_run("unstable", retry_failed=True)
