"""Time the Numba step against a plain hand-written C version of the same step.

    python bench/compare_c.py [--nc 300] [--steps 2000] [--repeats 9]

Builds bench/reference_step.c with the system C compiler (gcc -O2, and -O3
-march=native) into a temporary directory, runs it and the Numba kernel alternately on
the same relaxed shell, checks that one step of both gives the same positions, and
prints median microseconds per step.  Needs gcc; prints the reason and exits 2 otherwise.
"""
from __future__ import annotations

import argparse
import ctypes
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from organoid_cli.bench import BENCH_ALPHA, BENCH_BETA, BENCH_DT, bench_integrator

HERE = Path(__file__).resolve().parent


def build(flags: list[str], out_dir: Path) -> ctypes.CDLL:
    lib = out_dir / f"libref{abs(hash(tuple(flags)))}.so"
    subprocess.run(["gcc", *flags, "-shared", "-fPIC", "-o", str(lib), str(HERE / "reference_step.c"), "-lm"],
                   check=True)
    dll = ctypes.CDLL(str(lib))
    dll.reference_steps.restype = ctypes.c_double
    return dll


def c_runner(dll, tissue, v_lumen):
    b = {k: np.ascontiguousarray(v, dtype=np.int32) for k, v in tissue.buffers().items()
         if k in ("fptr", "fidx", "fown")}
    n_faces = b["fptr"].shape[0] - 1
    scratch = dict(grad=np.zeros_like(tissue.pos), cell_vol=np.zeros(tissue.n_cells), fc=np.zeros((n_faces, 3)),
                   fs=np.zeros((n_faces, 3)), fd=np.zeros((n_faces, 3)), fa=np.zeros(n_faces),
                   fu=np.zeros((b["fidx"].shape[0], 3)))
    P = lambda a: a.ctypes.data_as(ctypes.c_void_p)  # noqa: E731
    D = ctypes.c_double

    def run(pos, n_steps):
        return dll.reference_steps(P(pos), pos.shape[0], P(b["fptr"]), P(b["fidx"]), n_faces, P(b["fown"]),
                                   tissue.n_cells, D(BENCH_ALPHA), D(BENCH_BETA), D(100.0), P(tissue.v0_cell),
                                   D(100.0), D(v_lumen), D(BENCH_DT), n_steps, P(scratch["grad"]),
                                   P(scratch["cell_vol"]), P(scratch["fc"]), P(scratch["fs"]), P(scratch["fd"]),
                                   P(scratch["fa"]), P(scratch["fu"]))
    return run


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nc", type=int, default=300)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args()
    if shutil.which("gcc") is None:
        print("compare_c: gcc not found", file=sys.stderr)
        return 2
    integ = bench_integrator(args.nc)  # no T1s: the C reference has none
    tissue, v_lumen = integ.tissue, integ.mechanics.v_lumen
    integ.advance(2000)  # relax, as organoid bench does
    with tempfile.TemporaryDirectory() as tmp:
        variants = {"C gcc -O2": build(["-O2"], Path(tmp)),
                    "C gcc -O3 -march=native": build(["-O3", "-march=native"], Path(tmp))}
        runners = {name: c_runner(dll, tissue, v_lumen) for name, dll in variants.items()}
        start = tissue.pos.copy()
        for name, run in runners.items():  # same physics: one step from the same state
            x = start.copy()
            run(x, 1)
            tissue.pos[:] = start
            integ.advance(1)
            err = np.abs(x - tissue.pos).max()
            tissue.pos[:] = start
            if err > 1e-12:
                print(f"compare_c: {name} disagrees with the Numba kernel after one step ({err:.3g})", file=sys.stderr)
                return 1
        times = {name: [] for name in ["numba", *runners]}
        pos_c = {name: start.copy() for name in runners}
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            integ.advance(args.steps)
            times["numba"].append(time.perf_counter() - t0)
            for name, run in runners.items():
                t0 = time.perf_counter()
                run(pos_c[name], args.steps)
                times[name].append(time.perf_counter() - t0)
    print(f"Nc = {args.nc}, {args.steps} steps x {args.repeats} repeats (median; best)")
    for name, ts in times.items():
        med = float(np.median(ts)) / args.steps
        print(f"  {name:<26} {med * 1e6:8.1f} us/step  {1 / med:10,.0f} steps/s   best {min(ts) / args.steps * 1e6:.1f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
