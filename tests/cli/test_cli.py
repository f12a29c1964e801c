"""The `organoid` command line: exit codes, one-line errors, run files, bench output.

Tests marked "needs simulate/bench" call the real library functions; the others
replace them with fakes so the CLI contract is checked on its own.
"""
from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import types

import numpy as np
import pytest
from typer.testing import CliRunner

import organoid_cli
from organoid_cli.cli.app import app
from organoid_cli.simulate import SimulationResult
from organoid_cli.model.spec import RunSpec
from organoid_cli.store import read_run

TINY = textwrap.dedent("""\
    name: tiny
    model:
      n_cells: 32
      lumen_rescaling: true
      v_lumen: null
    protocol:
      t_pre: 0.1
      t_max: 0.2
      dt: 1.0e-4
    output:
      trace_dt: 0.05
""")


def _runner() -> CliRunner:
    try:  # click < 8.2 mixes stderr into stdout unless told not to
        return CliRunner(mix_stderr=False)
    except TypeError:
        return CliRunner()


def invoke(*args: str):
    return _runner().invoke(app, [str(a) for a in args])


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    return path


@pytest.fixture
def outdir(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    return d


# ------------------------------------------------------------------ bad input: exit 2


def _assert_bad_input(res, outdir, *needles, keep=()):
    assert res.exit_code == 2, (res.exit_code, res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("organoid: error: ")
    for needle in needles:
        assert needle in lines[0], lines[0]
    assert res.stdout == ""
    assert sorted(p.name for p in outdir.iterdir()) == sorted(keep)


@pytest.mark.parametrize("text, needle", [
    ("model:\n  alfa: 1.0\n", "model.alfa"),
    ("model:\n  alpha: abc\n", "model.alpha"),
    ("protocol:\n  dt: -1.0e-4\n", "protocol.dt"),
    ("model:\n  n_cells: 16\n  lumen_rescaling: true\n  v_lumen: null\n", "n_cells"),
    ("model: [1, 2\n", "unreadable YAML"),
    ("- just\n- a list\n", "mapping"),
])
def test_bad_spec_exit_2(tmp_path, outdir, text, needle):
    spec = tmp_path / "bad.yaml"
    spec.write_text(text)
    _assert_bad_input(invoke("run", spec, "-o", outdir / "r.h5"), outdir, needle)


def test_missing_spec_file(tmp_path, outdir):
    _assert_bad_input(invoke("run", tmp_path / "nope.yaml", "-o", outdir / "r.h5"), outdir,
                      "nope.yaml", "no such spec file")


def test_binary_spec_file(tmp_path, outdir):
    spec = tmp_path / "bin.yaml"
    spec.write_bytes(b"\xff\xfe\x00\x81garbage")
    _assert_bad_input(invoke("run", spec, "-o", outdir / "r.h5"), outdir, "unreadable YAML")


@pytest.mark.parametrize("override, needle", [
    ("model.alpha", "--set"),            # no '='
    ("model.alpha=abc", "model.alpha"),  # wrong type
    ("model.alfa=1", "model.alfa"),      # unknown key
    ("protocol.dt=-1", "protocol.dt"),   # out of range
    ("model.n_cells.x=1", "model.n_cells"),  # not a section
    ("=1", "--set"),                     # empty key
])
def test_bad_set_exit_2(tiny, outdir, override, needle):
    _assert_bad_input(invoke("run", tiny, "-o", outdir / "r.h5", "--set", override), outdir, needle)


def test_output_not_h5(tiny, outdir):
    _assert_bad_input(invoke("run", tiny, "-o", outdir / "r.hdf"), outdir, ".h5")


def test_output_directory_missing_is_created(tiny, outdir, fake_simulate):
    out = outdir / "sub" / "deeper" / "r.h5"
    res = invoke("run", tiny, "-o", out, "--quiet")
    assert res.exit_code == 0, res.stderr
    assert read_run(out)["status"] == "finished"


def test_output_below_a_file_is_refused(tiny, outdir):
    (outdir / "afile").write_text("x")
    _assert_bad_input(invoke("run", tiny, "-o", outdir / "afile" / "r.h5"), outdir, "is not a directory",
                      keep=["afile"])


def test_existing_run_file_needs_force(tiny, outdir, fake_simulate):
    out = outdir / "r.h5"
    assert invoke("run", tiny, "-o", out, "-q").exit_code == 0
    before = out.read_bytes()
    res = invoke("run", tiny, "-o", out, "-q", "--set", "model.alpha=0.7")
    assert res.exit_code == 2 and res.stderr.strip() == f"organoid: error: {out}: exists; --force overwrites it"
    assert out.read_bytes() == before and len(fake_simulate.calls) == 1
    res = invoke("run", tiny, "-o", out, "-q", "--set", "model.alpha=0.7", "--force")
    assert res.exit_code == 0, res.stderr
    assert read_run(out)["spec"]["model"]["alpha"] == 0.7


def test_output_is_directory(tiny, outdir):
    d = outdir / "dir.h5"
    d.mkdir()
    res = invoke("run", tiny, "-o", d)
    assert res.exit_code == 2 and len(res.stderr.strip().splitlines()) == 1
    assert [p.name for p in outdir.iterdir()] == ["dir.h5"] and not any(d.iterdir())


@pytest.mark.parametrize("args", [
    ["run"],                               # missing argument
    ["run", "x.yaml"],                     # missing -o
    ["run", "x.yaml", "-o", "r.h5", "--frobnicate"],  # unknown option
    ["frobnicate"],                        # unknown command
    ["bench", "--steps", "zero"],          # bad type
])
def test_usage_errors_exit_2(args):
    assert invoke(*args).exit_code == 2


def test_bad_input_real_process(tmp_path, outdir):
    """The real process (not CliRunner) exits 2 with one stderr line."""
    spec = tmp_path / "bad.yaml"
    spec.write_text("model:\n  alfa: 1\n")
    proc = subprocess.run(
        [sys.executable, "-c", "from organoid_cli.cli.app import app; app()",
         "run", str(spec), "-o", str(outdir / "r.h5")],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ["organoid: error: model.alfa: unknown key (did you mean model.alpha?)"]
    assert list(outdir.iterdir()) == []


def test_sigterm_during_a_run_is_one_line_and_exit_143(tmp_path, outdir):
    """kill (a batch system's time limit) ends a single run the way Ctrl-C does: one
    stderr line saying so, exit 128 + 15, no file."""
    import signal
    import time

    spec = tmp_path / "long.yaml"
    spec.write_text(TINY.replace("t_max: 0.2", "t_max: 1000.0"))
    out = outdir / "r.h5"
    proc = subprocess.Popen([sys.executable, "-c", "from organoid_cli.cli.app import app; app()",
                             "run", str(spec), "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    header = proc.stderr.readline()  # printed just before the simulation starts
    assert header.startswith("organoid: run tiny"), header
    time.sleep(2.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 143, err
    assert err.strip().splitlines()[-1] == "organoid: error: terminated (SIGTERM); nothing written"
    assert not out.exists()


def test_version():
    res = invoke("--version")
    assert res.exit_code == 0
    assert res.stdout.strip() == f"organoid {organoid_cli._version.full_version()}"
    assert organoid_cli.__version__ in res.stdout


# --------------------------------------------------------------- run with a fake simulate


def _fake_result(spec: RunSpec, status: str = "finished") -> SimulationResult:
    """A closed toy shell (a cube: 6 square cells) sized by the spec."""
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    rings = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    t = np.arange(0.0, spec.protocol.t_pre + spec.protocol.t_max + 1e-12, spec.output.trace_dt)
    return SimulationResult(
        status=status,
        message="" if status == "finished" else "vertex step 0.3 > max_step 0.05 at t = 0.15",
        apical=cube, basal=1.5 * cube,
        cell_ptr=np.array([0, 4, 8, 12, 16, 20, 24], np.int64),
        cell_verts=np.array(sum(rings, []), np.int64),
        trace={"t": t, "energy": 50.0 + np.exp(-t), "reduced_volume": 0.9 + 0 * t},
        steps=3000, wall_s=0.5, rules={"dynamics": "explicit Euler"},
    )


@pytest.fixture
def fake_simulate(monkeypatch):
    """Replace organoid_cli.simulate.simulate; set .status to make the next run fail."""
    state = types.SimpleNamespace(calls=[], status="finished")

    def simulate(spec, progress=None, snapshot_sink=None):
        state.calls.append(spec)
        total = spec.protocol.t_pre + spec.protocol.t_max
        if progress is not None:
            for k in range(5):
                progress(total * k / 4, total)
        return _fake_result(spec, state.status)

    monkeypatch.setattr("organoid_cli.simulate.simulate", simulate, raising=False)
    return state


def test_run_fake_ok(tiny, outdir, fake_simulate):
    out = outdir / "r.h5"
    res = invoke("run", tiny, "-o", out, "--set", "model.alpha=0.9", "--set", "model.beta=0.4")
    assert res.exit_code == 0, res.stderr
    assert f"wrote {out}" in res.stdout
    summary = res.stdout.strip().splitlines()[-1]
    assert summary.startswith("finished:")
    assert "energy" in summary and "reduced volume 0.9," in summary and "steps/s" in summary
    assert "100%" in res.stderr  # plain progress lines when stderr is not a terminal
    assert fake_simulate.calls[0].model.alpha == 0.9
    run = read_run(out)
    assert run["status"] == "finished"
    assert run["spec"]["model"]["alpha"] == 0.9 and run["spec"]["model"]["beta"] == 0.4
    assert [p.name for p in outdir.iterdir()] == ["r.h5"]


def test_run_fake_quiet(tiny, outdir, fake_simulate):
    res = invoke("run", tiny, "-o", outdir / "r.h5", "--quiet")
    assert res.exit_code == 0
    assert res.stderr == ""
    assert res.stdout.strip().splitlines()[-1].startswith("finished:")


def test_run_fake_unstable_exit_1_file_written(tiny, outdir, fake_simulate):
    fake_simulate.status = "unstable"
    out = outdir / "r.h5"
    res = invoke("run", tiny, "-o", out)
    assert res.exit_code == 1
    assert res.stderr.strip().splitlines()[-1].startswith("organoid: error: run unstable: vertex step")
    run = read_run(out)
    assert run["status"] == "unstable" and "max_step" in run["message"]


# ------------------------------------------------------------------ bench with a fake


@pytest.fixture
def fake_bench(monkeypatch):
    calls = []

    from organoid_cli.bench import bench_table

    def run_benchmarks(n_cells, steps, repeats=5, k_t1=0.0, scheme="euler", dt=1e-4, growth_tau_d=0.0,
                       ou_sigma=0.0, ou_dt=1e-3, face_centre="vertex_mean"):
        calls.append((list(n_cells), steps, repeats, scheme, dt) + ((growth_tau_d,) if growth_tau_d else ())
                     + ((ou_sigma, ou_dt) if ou_sigma else ()) + ((face_centre,) if face_centre != "vertex_mean" else ()))
        return [dict(n_cells=n, steps=steps, repeats=repeats, compile_s=1.5, scheme=scheme, dt=dt,
                     steps_per_s=1e6 / n, us_per_step=n / 1.0, growth_tau_d=g, divisions=3 if g else 0,
                     ou_sigma=sig, ou_dt=ou_dt if sig else 0.0, face_centre=face_centre)
                for n in n_cells for sig in [0.0] + ([ou_sigma] if ou_sigma else [])
                for g in [0.0] + ([growth_tau_d] if growth_tau_d else [])]

    mod = types.ModuleType("organoid_cli.bench")
    mod.run_benchmarks = run_benchmarks
    mod.bench_table = bench_table
    monkeypatch.setitem(sys.modules, "organoid_cli.bench", mod)
    return calls


def test_bench_fake_table(fake_bench):
    res = invoke("bench", "--nc", "32", "--nc", "100", "--steps", "50", "--repeats", "3")
    assert res.exit_code == 0, res.stderr
    assert fake_bench == [([32, 100], 50, 3, "euler", 1e-4)]
    lines = res.stdout.strip().splitlines()
    assert "Nc" in lines[0] and "steps/s" in lines[0] and "us/step" in lines[0] and "compile" in lines[0]
    assert lines[2].split()[0] == "32" and lines[3].split()[0] == "100"


def test_bench_fake_json(fake_bench):
    res = invoke("bench", "--nc", "32", "--json")
    assert res.exit_code == 0
    rows = json.loads(res.stdout)
    assert rows[0]["n_cells"] == 32 and rows[0]["repeats"] == 7


def test_bench_fake_integrator(fake_bench):
    res = invoke("bench", "--nc", "100", "--integrator", "lumen_implicit", "--dt", "5e-4")
    assert res.exit_code == 0, res.stderr
    assert fake_bench == [([100], 2000, 7, "lumen_implicit", 5e-4)]
    row = res.stdout.strip().splitlines()[2].split()
    assert row[3] == "lumen_implicit" and float(row[4]) == 5e-4
    assert float(row[8]) == pytest.approx(1e6 / 100 * 5e-4, abs=0.01)  # tau_0 per second = steps/s x dt
    bad = invoke("bench", "--integrator", "rk4")
    assert bad.exit_code == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert bad.stderr.startswith("organoid: error: ") and "'rk4' is not one of 'euler', 'lumen_implicit'" in bad.stderr


def test_bench_fake_growth(fake_bench):
    res = invoke("bench", "--nc", "100", "--growth", "20")
    assert res.exit_code == 0, res.stderr
    assert fake_bench == [([100], 2000, 7, "euler", 1e-4, 20.0)]
    lines = res.stdout.strip().splitlines()
    assert "growth tau_d" in lines[0] and "divisions" in lines[0]
    assert lines[2].split()[-3:] == ["-", "0", "100"] and lines[3].split()[-3:] == ["20", "3", "100"]


def test_bench_fake_ou(fake_bench):
    """--ou SIGMA adds a row with the OU scheme; its 'OU sigma' column reads sigma/ou_dt."""
    res = invoke("bench", "--nc", "100", "--ou", "0.35", "--ou-dt", "1e-4")
    assert res.exit_code == 0, res.stderr
    assert fake_bench == [([100], 2000, 7, "euler", 1e-4, 0.35, 1e-4)]
    lines = res.stdout.strip().splitlines()
    assert "OU sigma" in lines[0]
    assert lines[2].split()[2] == "-" and lines[3].split()[2] == "0.35/0.0001"


def test_bench_fake_face_centre(fake_bench):
    """--face-centre perimeter reaches run_benchmarks and shows in the scheme column; a bad
    value is one line, exit 2."""
    res = invoke("bench", "--nc", "100", "--face-centre", "perimeter")
    assert res.exit_code == 0, res.stderr
    assert fake_bench == [([100], 2000, 7, "euler", 1e-4, "perimeter")]
    assert res.stdout.strip().splitlines()[2].split()[3] == "euler+perimeter"
    bad = invoke("bench", "--face-centre", "barycentre")
    assert bad.exit_code == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "'barycentre' is not one of 'vertex_mean', 'perimeter'" in bad.stderr


def test_bench_bad_nc():
    res = invoke("bench", "--nc", "5")
    assert res.exit_code == 2 and res.stderr.strip().startswith("organoid: error: --nc 5")


# ------------------------------------------------------- end to end (needs simulate/bench)


def test_run_tiny_end_to_end(tiny, outdir):
    out = outdir / "tiny.h5"
    res = invoke("run", tiny, "-o", out, "--set", "model.alpha=0.9")
    assert res.exit_code == 0, (res.stdout, res.stderr)
    assert f"wrote {out}" in res.stdout
    assert res.stdout.strip().splitlines()[-1].startswith("finished:")
    run = read_run(out)
    assert run["status"] == "finished"
    spec = RunSpec.model_validate(run["spec"])
    assert spec.model.alpha == 0.9 and spec.model.n_cells == 32
    assert run["spec"]["model"]["v_lumen"] == pytest.approx(0.092, abs=5e-4)  # resolved
    assert run["spec"]["protocol"]["t_max"] == 0.2
    assert run["final"]["cell_ptr"].shape == (33,)
    assert run["final"]["apical"].shape == (2 * 32 - 4, 3)
    assert run["steps"] > 0 and "t" in run["trace"]
    assert [p.name for p in outdir.iterdir()] == ["tiny.h5"]


def test_bench_json_end_to_end():
    res = invoke("bench", "--nc", "32", "--steps", "200", "--repeats", "2", "--json")
    assert res.exit_code == 0, (res.stdout, res.stderr)
    rows = json.loads(res.stdout)
    assert len(rows) == 1
    row = rows[0]
    assert row["n_cells"] == 32 and row["steps"] == 200 and row["repeats"] == 2
    assert row["steps_per_s"] > 0 and row["us_per_step"] > 0 and row["compile_s"] >= 0
