"""organoid bench --profile: the timing loops do what the step does, and the profile adds up."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from organoid_cli.bench import PROFILE_PASSES, _profile_calls
from organoid_cli.kernels import mechanics as mk
from organoid_cli.kernels import profile as kprof
from organoid_cli.kernels import params as kp

ROOT = Path(__file__).resolve().parents[2]


def test_profile_loops_compute_the_passes_of_the_step():
    calls, integ = _profile_calls(32)
    assert tuple(calls) == PROFILE_PASSES
    st = integ.loop_state()
    fp, fb, nc = st.fpar, st.batches, st.n_sides.shape[0]
    args = (st.pos, nc, fp[kp.F_ALPHA], fp[kp.F_BETA], fp[kp.F_K_CELL], st.v0_cell, fp[kp.F_K_LUMEN],
            fp[kp.F_V_LUMEN])
    grad = np.zeros_like(st.pos)
    terms = np.zeros(mk.N_TERMS)
    w = mk.energy_gradient(*args, grad, st.cell_vol.copy(), terms, fb)
    # n calls of energy_gradient: n times its energy, the same gradient
    g3 = np.zeros_like(st.pos)
    assert kprof.energy_gradient_loop(3, *args, g3, st.cell_vol.copy(), np.zeros(mk.N_TERMS), fb) == \
        pytest.approx(3 * w, rel=1e-14)
    np.testing.assert_array_equal(g3, grad)
    # the gather: every slot holds its row's position
    fb.xs[:] = 0.0
    kprof.gather_loop(1, st.pos, fb)
    n_slots = int(fb.meta[1])
    np.testing.assert_array_equal(fb.xs[:n_slots], st.pos[fb.slot_row[:n_slots], 0])
    # the row sums: the largest squared force of energy_gradient, its gradient
    g = np.zeros_like(st.pos)
    assert kprof.row_sums_loop(2, g, fb) == pytest.approx(2 * terms[mk.T_FORCE2], rel=1e-14)
    np.testing.assert_array_equal(g, grad)
    # the Euler update, twice
    p = st.pos.copy()
    kprof.euler_update_loop(2, p, grad, 1e-3)
    np.testing.assert_allclose(p, st.pos - 2e-3 * grad, rtol=0, atol=1e-14)
    # the volumes pass returns the lumen volume energy_gradient reported
    assert kprof.face_volumes_loop(1, st.pos, nc, fb, st.cell_vol.copy()) == pytest.approx(terms[mk.T_V_LUMEN],
                                                                                            rel=1e-14)


def test_bench_profile_cli_prints_every_pass_and_the_parts_add_up():
    cmd = [sys.executable, "-m", "organoid_cli.cli", "bench", "--profile", "--nc", "32", "--steps", "20",
           "--repeats", "2"]
    res = subprocess.run([*cmd, "--json"], capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert res.returncode == 0, res.stderr
    (row,) = json.loads(res.stdout)
    assert row["n_cells"] == 32 and row["steps"] == 20 and row["repeats"] == 2
    for name in PROFILE_PASSES:
        assert row[f"{name}_us"] > 0.0, name
    assert row["geometry_us"] == pytest.approx(row["volumes_us"] - row["gather_us"])
    parts = row["gather_us"] + row["geometry_us"] + row["gradient_pass_us"] + row["row_sums_us"]
    assert parts == pytest.approx(row["energy_gradient_us"])
    assert parts + row["euler_update_us"] + row["rest_us"] == pytest.approx(row["step_us"])
    text = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert text.returncode == 0, text.stderr
    lines = text.stdout.strip().splitlines()
    assert lines[0].startswith("Nc = 32: ") and [ln.split()[0] for ln in lines[2:8]] == \
        ["gather", "geometry", "gradient", "row", "Euler", "rest"]
    bad = subprocess.run([*cmd, "--k-t1", "200"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert bad.returncode == 2 and bad.stderr.strip() == (
        "organoid: error: --profile: times the default step only (explicit Euler, dt = 1e-4, no T1s); drop --k-t1")


def test_simulate_rate_runs_the_benchmark_shell_through_simulate():
    """``organoid bench --simulate``'s row: the whole simulate() path of the benchmark's
    shell, relax_steps + steps steps, with the T1 count of the active run."""
    from organoid_cli.bench import simulate_rate, simulate_spec, simulate_table
    from organoid_cli.model.spec import RunSpec

    spec = RunSpec.model_validate(simulate_spec(40, 300, k_t1=200.0, relax_steps=100))
    assert spec.t1.passive and spec.activity.k_t1 == 200.0 and not spec.protocol.stop_when_converged
    assert round(spec.protocol.t_pre / spec.protocol.dt) == 100 and round(spec.protocol.t_max / spec.protocol.dt) == 300
    row = simulate_rate(40, 300, k_t1=200.0, relax_steps=100)
    assert row["steps"] == 400 and row["steps_per_s"] > 0
    assert row["us_per_step"] == pytest.approx(1e6 / row["steps_per_s"])
    passive = simulate_rate(40, 300, relax_steps=100)
    assert passive["t1_per_1000_steps"] == 0.0
    text = simulate_table([row, passive]).splitlines()
    assert text[0].startswith("whole simulate() path") and len(text) == 3 and text[1].split()[:2] == ["40", "200"]


def test_bench_simulate_refuses_profile_and_growth():
    from typer.testing import CliRunner

    from organoid_cli.cli.app import app

    runner = CliRunner()
    res = runner.invoke(app, ["bench", "--profile", "--simulate"])
    assert res.exit_code == 2 and "drop --simulate" in res.stderr
    res = runner.invoke(app, ["bench", "--nc", "32", "--simulate", "--growth", "20"])
    assert res.exit_code == 2 and "drop --growth" in res.stderr
