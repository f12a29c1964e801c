"""Step-rate benchmark of the compiled time loop (``organoid bench``).

Measures the full explicit-Euler step (energy + exact gradient + stability check +
update) on a relaxed shell: the initial shell of Nc cells with the paper's lumen
v_lumen = 100 (the rescaled lumen below Nc = 100, where dt = 1e-4 is unstable with
v_lumen = 100; MODEL.md "Time-step stability"), relaxed for ``relax_steps`` at alpha = beta = 1.2, then
``repeats`` timed calls of ``steps`` steps each.  Reported: the median rate and the
time of the first call (compilation, or loading the on-disk kernel cache).
"""
from __future__ import annotations

import time

import numpy as np

from .kernels import mechanics as mk
from .protocol import rescaled_lumen_volume
from .tissue import Tissue

BENCH_ALPHA = 1.2
BENCH_BETA = 1.2
BENCH_DT = 1e-4


def bench_tissue(n_cells: int, seed: int = 0) -> tuple[Tissue, float]:
    """Initial shell of ``n_cells`` (v_lumen = 100, rescaled below 100 cells); returns (tissue, v_lumen)."""
    from .initial import spherical_shell
    from .topology import resolve_short_junctions

    v_lumen = 100.0 if n_cells >= 100 else rescaled_lumen_volume(n_cells)
    tissue = Tissue.from_csr(*spherical_shell(n_cells, v_lumen=v_lumen, seed=seed))
    resolve_short_junctions(tissue, 0.05)
    return tissue, v_lumen


def _steps(tissue: Tissue, v_lumen: float, n_steps: int) -> int:
    b = tissue.buffers()
    state = np.array([0.0, np.inf, 0.0])
    return mk.euler_steps(tissue.pos, tissue.n_cells, b["fptr"], b["fidx"], b["fown"], BENCH_ALPHA,
                          BENCH_BETA, 100.0, tissue.v0_cell, 100.0, v_lumen, BENCH_DT, n_steps, 0.5, 100,
                          b["grad"], b["cell_vol"], b["fgeo"], b["fu"], b["terms"], state)


def benchmark_step_rate(n_cells: int, steps: int = 2000, repeats: int = 7,
                        relax_steps: int = 2000) -> dict:
    """Median steps/s of the full time step at ``n_cells`` (one thread)."""
    tissue, v_lumen = bench_tissue(n_cells)
    t0 = time.perf_counter()
    _steps(tissue, v_lumen, 1)
    first_call = time.perf_counter() - t0
    code = _steps(tissue, v_lumen, relax_steps)
    if code != mk.STEP_OK:
        raise RuntimeError(f"benchmark shell at Nc = {n_cells} went unstable while relaxing")
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _steps(tissue, v_lumen, steps)
        times.append(time.perf_counter() - t0)
    med = float(np.median(times))
    return dict(n_cells=n_cells, n_vertices=tissue.pos.shape[0], n_junctions=tissue.n_junctions,
                steps=steps, repeats=repeats, compile_s=first_call, steps_per_s=steps / med,
                us_per_step=med / steps * 1e6, best_us_per_step=min(times) / steps * 1e6)


def run_benchmarks(n_cells: list[int], steps: int = 2000, repeats: int = 7) -> list[dict]:
    """One :func:`benchmark_step_rate` row per cell number."""
    return [benchmark_step_rate(n, steps=steps, repeats=repeats) for n in n_cells]
