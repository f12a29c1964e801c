"""Snapshots streamed to the run file as they are taken (store.RunWriter as the
``snapshot_sink`` of simulate): the same file as an in-memory run, memory that does not
grow with the number of snapshots, a rerun (protocol.unstable_retries) that starts the
file again, and a full disk met in the middle of a run."""
from __future__ import annotations

import subprocess
import sys
import tracemalloc

import numpy as np
import pytest

from organoid_cli import store
from organoid_cli.model.spec import spec_from_dict
from organoid_cli.simulate import simulate
from organoid_cli.store import RunWriter, read_run, write_run


def _spec(trace_dt=1e-3, **protocol):
    """N_c = 32 at dt = 1e-3, a snapshot every step."""
    return spec_from_dict({
        "model": {"n_cells": 32, "alpha": 1.2, "beta": 1.2, "lumen_rescaling": True, "v_lumen": None},
        "protocol": {"t_pre": 0.0, "t_max": 0.3, "dt": 1e-3, **protocol},
        "output": {"trace_dt": trace_dt, "snapshot_dt": 1e-3},
    })


def _stream(path, spec):
    with RunWriter(path, spec) as writer:
        result = simulate(spec, snapshot_sink=writer)
        writer.finish(result)
    return result


def test_streamed_file_holds_what_an_in_memory_run_holds(tmp_path):
    """Every snapshot of the run, in order, bit for bit the snapshots simulate() keeps
    without a sink; the result itself holds none."""
    spec = _spec()
    streamed = _stream(tmp_path / "s.h5", spec)
    in_memory = simulate(spec)
    write_run(tmp_path / "m.h5", spec, in_memory)
    assert streamed.snapshots == [] and len(in_memory.snapshots) == 301
    a, b = read_run(tmp_path / "s.h5"), read_run(tmp_path / "m.h5")
    assert len(a["snapshots"]) == len(b["snapshots"]) == 301
    for x, y in zip(a["snapshots"], b["snapshots"]):
        assert x["t"] == y["t"]
        for key in store.SHAPE_KEYS:
            assert np.array_equal(x[key], y[key]), key
    for key in store.SHAPE_KEYS:
        assert np.array_equal(a["final"][key], b["final"][key])
    assert [n for n in a["trace"]] == [n for n in b["trace"]]
    assert list(tmp_path.iterdir()) and not list(tmp_path.glob(".*"))  # no temporary file left


def test_memory_does_not_grow_with_the_snapshots(tmp_path):
    """Traced Python memory at its peak during a streamed run of 1,001 snapshots (and few
    trace rows) stays far below what the snapshots take in memory: 4.6 MB kept by an
    in-memory run, 0.16 MB at the streamed run's peak."""
    spec = _spec(trace_dt=0.1, t_max=1.0)
    kept = simulate(spec).snapshots
    snapshot_bytes = sum(sum(s[k].nbytes for k in store.SHAPE_KEYS) for s in kept)
    tracemalloc.start()
    try:
        _stream(tmp_path / "s.h5", spec)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < snapshot_bytes / 10, (peak, snapshot_bytes)


def test_a_rerun_at_half_the_step_starts_the_file_again(tmp_path):
    """protocol.unstable_retries with a sink: the unstable attempt's snapshots are dropped,
    the file holds exactly the successful attempt's (as the in-memory run keeps)."""
    spec = spec_from_dict({
        "model": {"n_cells": 100, "alpha": 1.2, "beta": 1.2, "lumen_rescaling": True, "v_lumen": None},
        "protocol": {"t_pre": 0.5, "t_max": 2.0, "dt": 5e-3, "unstable_retries": 2},
        "output": {"trace_dt": 0.1, "snapshot_dt": 0.05},
    })
    streamed = _stream(tmp_path / "s.h5", spec)
    in_memory = simulate(spec)
    assert streamed.rules["retries"].startswith("dt = 0.005: unstable")
    snaps = read_run(tmp_path / "s.h5")["snapshots"]
    assert [s["t"] for s in snaps] == [s["t"] for s in in_memory.snapshots]
    assert np.array_equal(snaps[-1]["apical"], in_memory.snapshots[-1]["apical"])
    assert len(list(tmp_path.iterdir())) == 1


def test_an_error_in_the_run_leaves_no_file(tmp_path, monkeypatch):
    """The run raises after some snapshots were written: the temporary file goes."""
    spec = _spec()
    calls = []

    def failing_snapshot(self, *args):
        calls.append(1)
        if len(calls) > 5:
            raise RuntimeError("the run broke")
        return original(self, *args)

    original = RunWriter.snapshot
    monkeypatch.setattr(RunWriter, "snapshot", failing_snapshot)
    with pytest.raises(RuntimeError, match="the run broke"):
        _stream(tmp_path / "s.h5", spec)
    assert list(tmp_path.iterdir()) == []


def test_a_full_disk_mid_run_is_one_line_and_leaves_nothing(tmp_path):
    """A file-size limit (ulimit -f, as a full disk) reached by the snapshots of a running
    simulation: StoreError "disk full" at once (the run does not go on to its end), no
    temporary file, no crash of the process at exit."""
    out = tmp_path / "full"
    out.mkdir()
    code = (
        "import resource, sys\n"
        "from organoid_cli.model.spec import spec_from_dict\n"
        "from organoid_cli.simulate import simulate\n"
        "from organoid_cli.store import RunWriter, StoreError\n"
        "spec = spec_from_dict({'model': {'n_cells': 32, 'lumen_rescaling': True, 'v_lumen': None},\n"
        "    'protocol': {'t_pre': 0.0, 't_max': 5.0, 'dt': 1e-3}, 'output': {'snapshot_dt': 1e-3}})\n"
        "steps = []\n"
        "resource.setrlimit(resource.RLIMIT_FSIZE, (200000, 200000))\n"
        "try:\n"
        "    with RunWriter(sys.argv[1], spec) as w:\n"
        "        r = simulate(spec, snapshot_sink=w, progress=lambda done, total: steps.append(done))\n"
        "        w.finish(r)\n"
        "except StoreError as err:\n"
        "    print(err)\n"
        "    print('reached t =', steps[-1] if steps else 0.0)\n"
        "    sys.exit(1)\n")
    proc = subprocess.run([sys.executable, "-c", code, str(out / "r.h5")], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 1, (proc.returncode, proc.stdout, proc.stderr[-2000:])
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 2 and "disk full" in lines[0] and "r.h5" in lines[0], proc.stdout
    assert float(lines[1].split("=")[1]) < 2.5, lines  # stopped early, not at t = 5
    assert "Traceback" not in proc.stderr and "HDF5-DIAG" not in proc.stderr, proc.stderr[-2000:]
    assert list(out.iterdir()) == []


def test_snapshot_names_widen_past_ten_thousand(tmp_path):
    """Names stay one width, so that they sort as numbers: 10,001 snapshots are 00000 ...
    10000 (as write_run always named them)."""
    spec = _spec()
    shape = dict(apical=np.zeros((3, 3)), basal=np.ones((3, 3)), cell_ptr=np.array([0, 3]),
                 cell_verts=np.array([0, 1, 2]))
    result = simulate(_spec(t_max=0.001))
    with RunWriter(tmp_path / "w.h5", spec) as writer:
        for i in range(10_001):
            writer.snapshot(float(i), **shape)
        writer.finish(result)
    import h5py

    with h5py.File(tmp_path / "w.h5") as f:
        names = list(f["snapshots"])
    assert len(names) == 10_001 + 2 and {len(n) for n in names} == {5}
    assert names[:3] == ["00000", "00001", "00002"]
    times = [s["t"] for s in read_run(tmp_path / "w.h5")["snapshots"]]
    assert times[:10_001] == [float(i) for i in range(10_001)]
