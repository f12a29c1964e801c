"""What the OU line-tension scheme costs per step at N_c = 300, and where (issue 15).

    python bench/ou_cost.py [--rounds 15] [--steps 1000] [--sigma 0.35]

Four integrators on the same relaxed benchmark shell (organoid_cli.bench: alpha = 1.2,
beta = 1.2, v_lumen = 100, explicit Euler at dt = 1e-4), timed in interleaved rounds so a
noisy machine slows them alike; prints the median us/step of each and its ratio to the
first:

* plain: no T1 machinery at all (the `organoid bench` row without T1s);
* passive: the passive T1 check every step at dl = 0.01 (the OU scheme's threshold),
  which on this shell finds no junction short enough;
* ou, no T1s: the OU scheme (exact updates every 1e-3, the line-tension term in the energy
  kernel) with the passive T1s off -- the cost of the scheme itself;
* ou: the OU scheme as the presets run it, passive T1s at dl = 0.01 included (its T1s
  rebuild the face list, as every T1 of either scheme does).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from organoid_cli.bench import BENCH_ALPHA, BENCH_BETA, bench_tissue
from organoid_cli.model.dynamics import Integrator, Mechanics, T1Rule


def integrators(sigma: float, n_cells: int = 300) -> dict[str, Integrator]:
    def make(rule: T1Rule) -> Integrator:
        tissue, v_lumen = bench_tissue(n_cells)
        return Integrator(tissue, Mechanics(BENCH_ALPHA, BENCH_BETA, v_lumen=v_lumen), rule, 1e-4, 0)

    ou = dict(dl=0.01, profile="constant", activity="ou", sigma0=sigma, ou_dt=1e-3)
    return {"plain": make(T1Rule(passive=False, profile="none")),
            "passive dl = 0.01": make(T1Rule(passive=True, dl=0.01, profile="none")),
            "ou, no T1s": make(T1Rule(passive=False, **ou)),
            "ou": make(T1Rule(passive=True, **ou))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--sigma", type=float, default=0.35)
    args = parser.parse_args()
    runs = integrators(args.sigma)
    t1_start = {}
    for name, integ in runs.items():
        integ.advance(2000)  # compile and relax
        c = integ.t1_counts()
        t1_start[name] = c["t1_passive"] + c["t1_active"]
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(args.rounds):
        for name, integ in runs.items():
            t0 = time.perf_counter()
            integ.advance(args.steps)
            times[name].append(time.perf_counter() - t0)
    plain = float(np.median(times["plain"]))
    print(f"N_c = 300, sigma = {args.sigma:g}, medians of {args.rounds} interleaved rounds of {args.steps} steps")
    print(f"{'configuration':20s} {'us/step':>9s} {'ratio':>7s} {'T1s/1000 steps':>15s}")
    for name, integ in runs.items():
        med = float(np.median(times[name]))
        c = integ.t1_counts()
        t1 = 1000.0 * (c["t1_passive"] + c["t1_active"] - t1_start[name]) / (args.rounds * args.steps)
        print(f"{name:20s} {med / args.steps * 1e6:9.1f} {med / plain:7.3f} {t1:15.2f}")


if __name__ == "__main__":
    main()
