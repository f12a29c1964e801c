"""Golden results: what a fixed spec and seed must give, pinned in tests/simulate/golden.json.

The guarantee (docs/MODEL.md "Reproducibility"): **bit for bit on the same CPU family and
library versions; statistically elsewhere.**  The kernels are compiled by LLVM for the
host CPU (Numba's default target), so vector width (AVX2, AVX-512) and fused multiply-add
change the rounding of reductions; numpy, Numba, llvmlite and Python versions change the
generated code.  So:

* where Numba compiles for a target that is known to give the recorded bits (the LLVM CPU
  name and which of avx2, avx512f, fma its features enable: ``codegen_target()``; the one
  the file was checked on, or one of ``targets`` with ``same_bits``) and the four versions
  are the recorded ones, the SHA-256 of the final state (apical, basal, cell_ptr,
  cell_verts as little-endian bytes) of both golden runs must be the recorded one, and
  their final energies equal to 1e-12 (relative).  The /proc/cpuinfo flags alone do not
  decide it: LLVM's skylake-avx512 target has all three but prefers 256-bit vectors and
  gives other bits (golden.json ``targets``);
* elsewhere the deterministic k_T1 = 0 run (a relaxation to the same local minimum) must
  end within ENERGY_RTOL of the recorded energy, and the active run (a random sequence of
  T1s, chaotic: one differently rounded step sends it elsewhere) must only be sane:
  finished, the same cell count, its energy within ACTIVE_RTOL.

The golden runs are made in a process that loads the kernels from the warm on-disk cache
(``organoid_cli.model.warmup.ensure_warm()`` first, the normal path of every command): a
process that compiles the kernels itself runs different (interposed) copies of them and
differs in the last bits (organoid_cli/kernels/__init__.py).  Regenerate (after a change
of the kernels, or on purpose on a new reference machine) with::

    PYTHONPATH=. python tests/simulate/test_golden.py --regenerate
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

GOLDEN = Path(__file__).with_name("golden.json")
ROOT = Path(__file__).resolve().parents[2]
#: relative tolerance of the k_T1 = 0 energy on another CPU family or library version
ENERGY_RTOL = 1e-6
#: relative tolerance of the active run's energy there (sanity only)
ACTIVE_RTOL = 0.05
#: the golden runs' spec, written out here so that no preset's edit changes it (the demo
#: preset of 0.1.0, which the first golden file was made from: the same run ids)
SPEC = {"name": "demo", "seed": 0,
        "model": {"n_cells": 100, "alpha": 0.7, "beta": 0.5, "v_lumen": None, "lumen_rescaling": True,
                  "k_cell": 100.0, "k_lumen": 100.0, "v0_cell": 1.0},
        "protocol": {"dt": 1e-4, "t_pre": 5.0, "t_max": 50.0, "max_step": 0.5, "rise_window": 100,
                     "stop_when_converged": True},
        "initial": {"shell_seed": 0, "thomson_starts": 8, "min_junction": 0.05},
        "t1": {"passive": True, "dl": 0.15, "rosette_time": 2e-3, "split_length": 5e-4},
        "activity": {"profile": "none", "k_t1": 0.0, "rescale_with_n_cells": False},
        "output": {"trace_dt": 0.5, "snapshot_dt": 10.0}}
#: the two golden runs: N_c = 100, 20,000 steps of dt = 1e-4 (t_pre 0.2 + t_max 1.8)
BASE = ["model.n_cells=100", "protocol.t_pre=0.2", "protocol.t_max=1.8", "protocol.dt=1e-4",
        "protocol.stop_when_converged=false", "output.trace_dt=0.1", "output.snapshot_dt=null", "seed=3"]
RUNS = {"active": BASE + ["activity.profile=constant", "activity.k_t1=200"],
        "passive": BASE + ["activity.profile=none", "activity.k_t1=0"]}
CPU_FLAGS = ("avx2", "avx512f", "fma")


def environment() -> dict:
    """The CPU features and library versions a result depends on."""
    import llvmlite
    import numba
    import numpy

    flags: set[str] = set()
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags") and not flags:
                flags = set(line.split(":", 1)[1].split())
            elif line.startswith("model name") and not model:
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    return {"cpu_flags": {f: f in flags for f in CPU_FLAGS}, "cpu_model": model, "codegen": codegen_target(),
            "versions": {"numpy": numpy.__version__, "numba": numba.__version__,
                         "llvmlite": llvmlite.__version__, "python": sys.version.split()[0]}}


def codegen_target() -> dict:
    """The target Numba compiles the kernels for in this process: the LLVM CPU name and
    which of CPU_FLAGS its features enable (the host's, unless NUMBA_CPU_NAME and
    NUMBA_CPU_FEATURES say otherwise)."""
    from numba.core.registry import cpu_target

    _, name, features = cpu_target.target_context.codegen().magic_tuple()
    on = {f[1:] for f in features.split(",") if f.startswith("+")}
    return {"cpu": name, **{f: f in on for f in CPU_FLAGS}}


def bit_for_bit_here(golden: dict, target: dict, versions: dict) -> bool:
    """Whether the golden bits are promised for a process compiling for ``target`` with the
    library ``versions``: the recorded versions, and the recorded target or one of the
    ``targets`` checked to give the same bits.  A golden file without a codegen record
    falls back to the /proc/cpuinfo flags."""
    env = golden["environment"]
    if versions != env["versions"]:
        return False
    if "codegen" not in env:
        return environment()["cpu_flags"] == env["cpu_flags"]
    same = [env["codegen"], *(t["target"] for t in golden.get("targets", []) if t.get("same_bits"))]
    return target in same


def golden_runs() -> dict:
    """Run both golden runs in this process (after ensure_warm) and return their results."""
    import hashlib

    import numpy as np

    from organoid_cli.model.spec import run_id, spec_from_dict
    from organoid_cli.model.warmup import ensure_warm
    from organoid_cli.simulate import simulate

    ensure_warm()
    out = {}
    for name, overrides in RUNS.items():
        spec = spec_from_dict(SPEC, overrides)
        res = simulate(spec)
        h = hashlib.sha256()
        for arr, dtype in ((res.apical, "<f8"), (res.basal, "<f8"), (res.cell_ptr, "<i8"), (res.cell_verts, "<i8")):
            h.update(np.ascontiguousarray(arr, dtype=dtype).tobytes())
        out[name] = {"run_id": run_id(spec), "status": res.status, "steps": int(res.steps),
                     "n_cells": int(len(res.cell_ptr) - 1), "sha256": h.hexdigest(),
                     "energy": float(res.trace["energy"][-1]), "t1": int(res.trace["t1_active"][-1])
                     if "t1_active" in res.trace else None}
    return out


def _fresh_process_runs() -> tuple[dict, dict, dict]:
    """(runs, codegen target, versions) of both golden runs made in a fresh process."""
    proc = subprocess.run([sys.executable, __file__, "--print"], capture_output=True, text=True, cwd=ROOT,
                          timeout=1200)
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads(proc.stdout.strip().splitlines()[-1])
    return doc["runs"], doc["target"], doc["versions"]


@pytest.mark.slow
def test_golden_results():
    """Bit for bit where the codegen target and versions are known to give the recorded
    bits; statistically elsewhere (see the module docstring)."""
    golden = json.loads(GOLDEN.read_text())
    got, target, versions = _fresh_process_runs()
    for name in RUNS:
        assert got[name]["run_id"] == golden["runs"][name]["run_id"], "the golden specs changed: regenerate"
    if bit_for_bit_here(golden, target, versions):
        for name in RUNS:
            want, have = golden["runs"][name], got[name]
            assert have["sha256"] == want["sha256"], (name, have, want)
            assert have["energy"] == pytest.approx(want["energy"], rel=1e-12, abs=0)
            assert (have["steps"], have["n_cells"], have["status"]) == (want["steps"], want["n_cells"], want["status"])
    else:
        want, have = golden["runs"]["passive"], got["passive"]
        assert have["status"] == want["status"] and have["energy"] == pytest.approx(want["energy"], rel=ENERGY_RTOL)
        want, have = golden["runs"]["active"], got["active"]
        assert have["status"] == want["status"] and have["n_cells"] == want["n_cells"]
        assert have["energy"] == pytest.approx(want["energy"], rel=ACTIVE_RTOL)


def test_golden_file_records_its_environment():
    golden = json.loads(GOLDEN.read_text())
    env = golden["environment"]
    assert set(env["cpu_flags"]) == set(CPU_FLAGS) and set(env["versions"]) == {"numpy", "numba", "llvmlite",
                                                                               "python"}
    assert set(env["codegen"]) == {"cpu", *CPU_FLAGS}
    for run in golden["runs"].values():
        assert len(run["sha256"]) == 64 and run["steps"] == 20_000 and run["status"] == "finished"
    for checked in golden["targets"]:  # other targets the runs were made with, and what they gave
        assert set(checked["target"]) == {"cpu", *CPU_FLAGS} and isinstance(checked["same_bits"], bool)
        assert checked["how"] and all(abs(r) < ENERGY_RTOL for r in checked["energy_rel_diff"].values())
        # measured with these kernels: a regenerated file (another kernel) must check its targets again
        same = all(checked["sha256"][name] == golden["runs"][name]["sha256"] for name in RUNS)
        assert same == checked["same_bits"], (checked["target"], "targets measured with other kernels")


def test_a_target_with_the_same_cpuinfo_flags_is_not_promised_the_same_bits():
    """skylake-avx512 has avx2, avx512f and fma, as the recorded CPU, but gave other bits
    (golden.json targets): the promise follows the codegen target, not the flags."""
    golden = json.loads(GOLDEN.read_text())
    env = golden["environment"]
    skx = next(t for t in golden["targets"] if t["target"]["cpu"] == "skylake-avx512")
    assert {f: skx["target"][f] for f in CPU_FLAGS} == env["cpu_flags"] and not skx["same_bits"]
    assert not bit_for_bit_here(golden, skx["target"], env["versions"])
    assert bit_for_bit_here(golden, env["codegen"], env["versions"])


if __name__ == "__main__":
    if "--print" in sys.argv:
        print(json.dumps({"runs": golden_runs(), "target": codegen_target(), "versions": environment()["versions"]}))
    elif "--regenerate" in sys.argv:
        runs = golden_runs()
        GOLDEN.write_text(json.dumps({"environment": environment(), "runs": runs, "targets": [],
                                      "note": "made by: PYTHONPATH=. python tests/simulate/test_golden.py "
                                              "--regenerate (kernels loaded from the warm cache)"},
                                     indent=1, sort_keys=True) + "\n")
        print(f"wrote {GOLDEN}")
    else:
        sys.exit(f"usage: {sys.argv[0]} --regenerate | --print")
