"""Property: whatever run files and results directory a command is given -- random
damage of random files (tests/hostile_fixtures.py), a missing, crafted or foreign
manifest, stray files --, every command that reads them (catalog, status, analyze,
classify, plot, export, report) exits 0, 1 or 2, prints no traceback, and its process
stays under 1 GB (its own peak resident size, measured in the subprocess)."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from hostile_fixtures import DAMAGES, VICTIM, damage_file, make_victim

ROOT = Path(__file__).resolve().parents[2]
LIMIT_KB = 1 << 20  # 1 GB in the kilobytes of ru_maxrss

#: the command in-process (analyze -j 1: no pool), its peak resident size written at exit
DRIVER = ("import atexit, os, resource, sys\n"
          "atexit.register(lambda: open(os.environ['MAXRSS_FILE'], 'w').write(\n"
          "    str(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)))\n"
          "from organoid_cli.cli.app import app\n"
          "sys.argv = ['organoid', *sys.argv[1:]]\n"
          "app()\n")

MANIFESTS = st.sampled_from(["keep", "none", "junk", "list", "foreign-format"])
EXTRAS = st.lists(st.sampled_from(["empty.h5", "dir.h5", "text.h5", "notes.txt"]), max_size=2, unique=True)


def _organoid(*args, cwd: Path) -> tuple[int, str, int]:
    rss_file = cwd / "maxrss"
    env = {**os.environ, "MAXRSS_FILE": str(rss_file), "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", DRIVER, *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=600)
    return proc.returncode, proc.stdout + proc.stderr, int(rss_file.read_text() or 0)


def _results(good: Path, out: Path, damage: list[list[str]], manifest: str, extras: list[str]) -> Path:
    victim = make_victim(out.parent / "outside")
    (out / "runs").mkdir(parents=True)
    runs = sorted((good / "runs").glob("*.h5"))
    for src, kinds in zip(runs, damage):
        path = Path(shutil.copy(src, out / "runs" / src.name))
        for kind in kinds:
            try:
                damage_file(path, kind, victim)
            except (OSError, KeyError, ValueError, TypeError):
                break  # an earlier damage made the file unopenable for the next: damaged enough
    if manifest == "keep":
        shutil.copy(good / "sweep.json", out / "sweep.json")
    elif manifest != "none":
        doc = {"junk": "{not json", "list": [1, 2],
               "foreign-format": {"format": "organoid-sweep", "name": "x", "runs": [{"run_id": 5}]}}[manifest]
        (out / "sweep.json").write_text(doc if isinstance(doc, str) else json.dumps(doc))
    for name in extras:
        target = out / "runs" / name
        if name == "dir.h5":
            target.mkdir()
        else:
            target.write_bytes(b"" if name == "empty.h5" else b"not hdf5 at all\n")
    return out


@pytest.mark.slow
@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(damage=st.lists(st.lists(st.sampled_from(sorted(DAMAGES)), max_size=2), min_size=2, max_size=5),
       manifest=MANIFESTS, extras=EXTRAS)
@example(damage=[[], ["huge_trace"], ["huge_trace"]], manifest="keep", extras=[])  # 7.3 GB in report, 2.5 in analyze
def test_reading_commands_survive_any_results_directory(plot_results_raw, damage, manifest, extras):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        results = _results(plot_results_raw, tmp / "res", damage, manifest, extras)
        files = sorted(p for p in (results / "runs").glob("*.h5") if p.is_file())
        commands = [("catalog", results, "-q"), ("status", results), ("analyze", results, "-j", "1", "-q"),
                    ("classify", results, "-j", "1", "-q"), ("plot", "shape", files[-1], "-o", tmp / "s.png"),
                    ("export", files[0], "--vtk", tmp / "s.vtu"), ("plot", "phase-diagram", results, "-o",
                                                                   tmp / "p.png"), ("report", results)]
        for args in commands:
            code, text, rss_kb = _organoid(*args, cwd=tmp)
            assert code in (0, 1, 2), (args, code, text[-3000:])
            assert "Traceback" not in text, (args, text[-3000:])
            assert VICTIM[:20].decode() not in text
            assert rss_kb < LIMIT_KB, (args, rss_kb)
