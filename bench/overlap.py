"""Wall time of the self-overlap check (organoid_cli.analysis.overlap.check_shape).

    python bench/overlap.py [--nc 100 300 632] [--repeats 21] [--relax-steps 2000]

Shapes: the benchmark shell of ``organoid bench`` (initial shell, v_lumen = 100,
alpha = beta = 1.2; organoid_cli.bench) relaxed for ``relax_steps`` Euler steps, so the
faces are non-planar like a simulated final shape.  Prints, per cell number, the time of
the first call (Numba compilation, or loading the on-disk kernel cache; say which) and
the median of ``repeats`` further calls, with the median split into its parts: mesh and
triangle soup (Tissue.from_csr, face list, fan centroids), pair search + triangle tests
(kernels.overlap.find_pairs), and the per-cell checks.
"""
from __future__ import annotations

import argparse
import time

import numpy as np


def relaxed_shape(n_cells: int, relax_steps: int):
    from organoid_cli.bench import bench_integrator

    integ = bench_integrator(n_cells)
    code, _ = integ.advance(relax_steps)
    if code != 0:
        raise RuntimeError(f"benchmark shell at Nc = {n_cells} went unstable while relaxing")
    return integ.tissue.to_csr()


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nc", type=int, nargs="+", default=[100, 300, 632])
    ap.add_argument("--repeats", type=int, default=21)
    ap.add_argument("--relax-steps", type=int, default=2000)
    args = ap.parse_args(argv)

    from organoid_cli.analysis import overlap as ov
    from organoid_cli.kernels import overlap as ko

    shapes = {n: relaxed_shape(n, args.relax_steps) for n in args.nc}
    print(f"{'Nc':>5} {'triangles':>9} {'first call s':>12} {'median ms':>10} {'soup ms':>8} {'pairs ms':>9} "
          f"{'cells ms':>9}  result")
    for i, n in enumerate(args.nc):
        shape = shapes[n]
        t0 = time.perf_counter()
        res = ov.check_shape(*shape)
        first = time.perf_counter() - t0
        if i == 0:
            hits = sum(sum(k.stats.cache_hits.values()) for k in (ko.build_soup, ko.find_pairs))
            how = "loaded from the Numba cache" if hits else "compiled"
        total, soup_t, pair_t, cell_t = [], [], [], []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            ov.check_shape(*shape)
            total.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            s = ov.triangle_soup(*shape)
            t1 = time.perf_counter()
            ov.soup_intersections(s, ov.EPS_REL, True)
            t2 = time.perf_counter()
            ov.nonphysical_flags(s, ov.MIN_VOLUME, ov.EPS_REL)
            t3 = time.perf_counter()
            soup_t.append(t1 - t0)
            pair_t.append(t2 - t1)
            cell_t.append(t3 - t2)
        ms = lambda x: 1e3 * float(np.median(x))  # noqa: E731
        print(f"{n:>5} {s.tris.shape[0]:>9} {first:>12.3f} {ms(total):>10.2f} {ms(soup_t):>8.2f} {ms(pair_t):>9.2f} "
              f"{ms(cell_t):>9.2f}  overlap={res['self_overlap']} nonphysical={res['nonphysical']}")
    print(f"first call of the first row: kernels {how} (later rows reuse them)")


if __name__ == "__main__":
    main()
