"""Cold compile time of the simulation kernels, per compiled function.

    python bench/compile_time.py [--nc 100] [--integrator lumen_implicit] [--top 15]

Runs, in a child process with an empty ``NUMBA_CACHE_DIR`` (a temporary directory, so
nothing is loaded from the on-disk cache), what the first call of a simulation compiles:
the benchmark shell of ``organoid bench`` with passive and active T1s (k_T1 = 200) and
the force-decided rosettes off, advanced by 50 steps.  Prints the wall time of that first
call and the compile time of each compiled function *exclusive* of the functions it
compiled in turn (Numba's ``numba:compile`` events), largest first.  README
"Performance" gives the figures before and after the kernels were restructured for
compile time (2026-12-21).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import collections, sys, time
from numba.core import event

exclusive = collections.defaultdict(float)
stack = []


class Recorder(event.Listener):
    def on_start(self, ev):
        stack.append([ev.data["dispatcher"].py_func.__qualname__, time.perf_counter(), 0.0])

    def on_end(self, ev):
        name, start, children = stack.pop()
        took = time.perf_counter() - start
        exclusive[name] += took - children
        if stack:
            stack[-1][2] += took


event.register("numba:compile", Recorder())
from organoid_cli.bench import bench_integrator

n_cells, scheme, top = int(sys.argv[1]), sys.argv[2], int(sys.argv[3])
t0 = time.perf_counter()
integ = bench_integrator(n_cells, k_t1=200.0, scheme=scheme, dt=5e-4 if scheme == "lumen_implicit" else 1e-4)
integ.advance(50)
print(f"first call (shell, relaxation kernels and 50 steps): {time.perf_counter() - t0:.1f} s; "
      f"compiling: {sum(exclusive.values()):.1f} s")
for name, took in sorted(exclusive.items(), key=lambda kv: -kv[1])[:top]:
    print(f"{took:8.1f} s  {name}")
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nc", type=int, default=100, help="cells of the benchmark shell (default 100)")
    parser.add_argument("--integrator", default="lumen_implicit", choices=["euler", "lumen_implicit"])
    parser.add_argument("--top", type=int, default=15, help="how many functions to list")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="organoid-compile-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        subprocess.run([sys.executable, "-c", CHILD, str(args.nc), args.integrator, str(args.top)],
                       env=env, check=True)


if __name__ == "__main__":
    main()
