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


CHECK = textwrap.dedent("""\
    import json, sys
    import numba
    from organoid_cli.model import warmup
    warm = warmup.ensure_warm()
    from organoid_cli.simulate import simulate
    from organoid_cli.model.spec import RunSpec
    spec = RunSpec.model_validate(dict(model=dict(n_cells=40, lumen_rescaling=True, v_lumen=None, alpha=0.9),
                                       protocol=dict(t_pre=0.01, t_max=0.05),
                                       activity=dict(profile="linear", k_t1=300.0), output=dict(trace_dt=0.01)))
    status = simulate(spec).status
    compiled, loaded = [], []
    for name, mod in list(sys.modules.items()):
        if name.startswith("organoid_cli"):
            for obj in vars(mod).values():
                if isinstance(obj, numba.core.registry.CPUDispatcher):
                    compiled += [obj.py_func.__qualname__] * sum(obj.stats.cache_misses.values())
                    loaded += [obj.py_func.__qualname__] * sum(obj.stats.cache_hits.values())
    print(json.dumps(dict(warm=warm, status=status, compiled=compiled, loaded=loaded)))
""")


@pytest.mark.slow
def test_after_the_warm_up_a_run_compiles_nothing_itself(tmp_path):
    """A fresh Numba cache: ensure_warm's child compiles everything, then the run in this
    process only loads from the cache (no kernel compiled here, run_steps loaded)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), ORGANOID_CACHE=str(tmp_path / "thomson"))
    env.pop(warmup.ENV_SWITCH, None)
    done = subprocess.run([sys.executable, "-c", CHECK], env=env, cwd=ROOT, capture_output=True, text=True,
                          timeout=900)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["warm"] and out["status"] == "finished"
    assert out["compiled"] == []
    assert "run_steps" in out["loaded"] and "build_faces" in out["loaded"]
    assert "organoid: compiling the kernels in a helper process" in done.stderr
    assert any(p.name == warmup.marker_name() for p in (tmp_path / "numba").rglob("warm-*.ok"))
    assert not list((tmp_path / "thomson").glob("*n32*"))  # the child's shells went to its own cache
