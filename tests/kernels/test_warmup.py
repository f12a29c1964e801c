"""The kernels are compiled in a helper process, so that runs only load them
(organoid_cli/warmup.py: a process that compiles them runs them about 1.5x slower)."""
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import organoid_cli.kernels as kernels
from organoid_cli.model import warmup

ROOT = Path(__file__).resolve().parents[2]


class FakeChild:
    """Stands in for subprocess.run: records the calls, writes the marker (or fails)."""

    def __init__(self, directory, returncode=0):
        self.directory, self.returncode, self.calls = directory, returncode, []

    def __call__(self, argv, env, **kwargs):
        self.calls.append((argv, env))
        if self.returncode == 0:
            (self.directory / warmup.marker_name()).write_text("fake\n")
        return subprocess.CompletedProcess(argv, self.returncode, "", "Traceback ...\nboom: it broke\n")


@pytest.fixture
def fake_cache(tmp_path, monkeypatch):
    directory = tmp_path / "cache"
    monkeypatch.setattr(warmup, "cache_dir", lambda: directory)
    monkeypatch.delenv(warmup.ENV_SWITCH, raising=False)
    return directory


def test_the_marker_names_the_kernels_numba_and_the_cpu(monkeypatch):
    name = warmup.marker_name()
    assert name.startswith("warm-") and name.endswith(".ok") and name == warmup.marker_name()
    monkeypatch.setattr(kernels, "KERNELS_DIGEST", b"another kernel source")
    assert warmup.marker_name() != name
    monkeypatch.undo()
    import numba
    monkeypatch.setattr(numba, "__version__", "0.0.1")
    assert warmup.marker_name() != name


def test_a_cold_cache_is_compiled_once_by_a_child_process(fake_cache, monkeypatch):
    child = FakeChild(fake_cache)
    monkeypatch.setattr(warmup.subprocess, "run", child)
    lines = []
    assert not warmup.is_warm()
    assert warmup.ensure_warm(log=lines.append)
    assert warmup.is_warm()
    assert warmup.ensure_warm(log=lines.append)  # warm now: no second child
    assert len(child.calls) == 1
    argv, env = child.calls[0]
    assert argv[1:] == ["-m", "organoid_cli.warm_runs", str(fake_cache)]
    assert env[warmup.ENV_SWITCH] == "0"  # the child does not warm up again
    assert env["PYTHONPATH"].split(os.pathsep)[0] == str(ROOT)  # the same package as this process
    assert lines[0].startswith("organoid: compiling the kernels in a helper process")
    assert lines[1].startswith("organoid: kernels compiled and cached in ") and len(lines) == 2


def test_a_failed_child_is_reported_and_the_run_goes_on(fake_cache, monkeypatch):
    child = FakeChild(fake_cache, returncode=1)
    monkeypatch.setattr(warmup.subprocess, "run", child)
    lines = []
    assert not warmup.ensure_warm(log=lines.append)
    assert lines[-1] == ("organoid: the kernels' helper compile failed (boom: it broke); "
                         "compiling in this process")
    assert not warmup.is_warm() and len(child.calls) == 1


def test_switched_off_or_without_a_file_cache_nothing_is_started(fake_cache, monkeypatch):
    child = FakeChild(fake_cache)
    monkeypatch.setattr(warmup.subprocess, "run", child)
    monkeypatch.setenv(warmup.ENV_SWITCH, "0")
    assert not warmup.ensure_warm(log=print)
    monkeypatch.delenv(warmup.ENV_SWITCH)
    monkeypatch.setattr(warmup, "cache_dir", lambda: None)
    assert not warmup.ensure_warm(log=print)
    assert child.calls == []


def test_the_tiny_runs_take_every_path_through_the_kernels():
    from organoid_cli.simulate import simulate
    from organoid_cli.model.spec import RunSpec

    seen = {}
    from organoid_cli.warm_runs import WARM_SPECS

    for spec in WARM_SPECS:
        res = simulate(RunSpec.model_validate(spec))
        assert res.status == "finished", (spec["name"], res.message)
        seen[spec["name"]] = {k: float(v[-1]) for k, v in res.trace.items() if k.startswith(("t1_", "n_cells"))}
    assert seen["warm-rate"]["t1_passive"] > 0 and seen["warm-rate"]["t1_active"] > 0
    assert seen["warm-forces"]["t1_reverted"] > 0 and seen["warm-forces"]["t1_active"] > 0
    assert seen["warm-ou"]["t1_passive"] > 0
    assert seen["warm-growth"]["n_cells"] > 32  # divisions


# One run of a small active organoid (T1 starts, resolutions, both layers), printed as the
# bytes of its final shape; the process's arrays lie elsewhere in memory for each argv[1].
RUN = """
import sys
import numpy as np
from organoid_cli.model.spec import spec_from_dict
from organoid_cli.simulate import simulate
junk = [np.zeros(int(sys.argv[1]) + k) for k in range(7)]  # another heap layout in each process
data = {"model": {"n_cells": 100, "alpha": 0.7, "beta": 0.5, "lumen_rescaling": True, "v_lumen": None},
        "protocol": {"t_pre": 0.2, "t_max": 0.4, "dt": 1e-4}, "activity": {"profile": "linear", "k_t1": 100.0},
        "output": {"trace_dt": 0.2}}
res = simulate(spec_from_dict(data))
shape = np.vstack([res.apical, res.basal]).tobytes().hex()
"""

COMPILE_HERE = RUN + "print(shape)\n"

CHECK = textwrap.dedent("""\
    import json, sys
    import numba
    from organoid_cli.model import warmup
    warm = warmup.ensure_warm()
""") + RUN + textwrap.dedent("""\
    compiled, loaded = [], []
    for name, mod in list(sys.modules.items()):
        if name.startswith("organoid_cli"):
            for obj in vars(mod).values():
                if isinstance(obj, numba.core.registry.CPUDispatcher):
                    compiled += [obj.py_func.__qualname__] * sum(obj.stats.cache_misses.values())
                    loaded += [obj.py_func.__qualname__] * sum(obj.stats.cache_hits.values())
    print(json.dumps(dict(warm=warm, status=res.status, shape=shape, compiled=compiled, loaded=loaded)))
""")


@pytest.mark.slow
def test_a_cold_cache_compiles_once_and_every_process_gives_the_same_bits(tmp_path):
    """One fresh Numba cache (a cold compile costs minutes, so one test makes it), two
    processes with their arrays elsewhere in memory:

    1. with the warm-up off, a run compiles its kernels itself and prints its final shape;
    2. ensure_warm finds no marker, so its child compiles what the warm-up runs need and
       writes the marker; the same run in this process then compiles nothing itself (every
       kernel, run_steps included, is loaded from the cache) and gives the same shape to
       the bit.

    Measured: group kernels with contraction and reassociation (kernels/mechanics.
    EXACT_LANES keeps them off) differed by 8e-15 between heap layouts; a version that
    called the inlined run-time-size pass from the literal-size one differed between the
    compiling and the loading process (caught by CI's dask test on a cold cache)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), ORGANOID_CACHE=str(tmp_path / "thomson"))
    # the bounds only guard against a hang: the cold compile took 8 min on the 2-core AMD
    # machine of 2026-12-21 with a second test session on the cores
    first = subprocess.run([sys.executable, "-c", COMPILE_HERE, "1"], env={**env, warmup.ENV_SWITCH: "0"}, cwd=ROOT,
                           capture_output=True, text=True, timeout=1800)
    assert first.returncode == 0, first.stderr[-3000:]
    env.pop(warmup.ENV_SWITCH, None)
    done = subprocess.run([sys.executable, "-c", CHECK, "3"], env=env, cwd=ROOT, capture_output=True, text=True,
                          timeout=1800)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["warm"] and out["status"] == "finished"
    assert out["shape"] and out["shape"] == first.stdout.strip().splitlines()[-1]
    assert out["compiled"] == []
    assert "run_steps" in out["loaded"] and "build_faces" in out["loaded"]
    assert "organoid: compiling the kernels in a helper process" in done.stderr
    assert any(p.name == warmup.marker_name() for p in (tmp_path / "numba").rglob("warm-*.ok"))
    assert not list((tmp_path / "thomson").glob("*n32*"))  # the child's shells went to its own cache
