"""Step-rate benchmark of the compiled time loop (``organoid bench``).

Measures the full time step -- energy + exact gradient + stability checks + update, and
with T1s the passive detection, active events, rosettes and face-list rebuilds -- on a
relaxed shell: the initial shell of Nc cells with the paper's lumen v_lumen = 100 (the
rescaled lumen below Nc = 100, where dt = 1e-4 is unstable with v_lumen = 100;
MODEL.md "Time-step stability"), relaxed for ``relax_steps`` at alpha = beta = 1.2,
then ``repeats`` timed calls of ``steps`` steps each.  Reported: the median rate and
the time of the first call (compilation, or loading the on-disk kernel cache).
With ``scheme="lumen_implicit"`` (and a larger ``dt``) the same step with the lumen
term linearly implicit; the rate in simulated time per second (steps/s x dt) compares
the schemes.  With ``growth_tau_d`` > 0 every configuration is also timed with growth on
(dynamics.Growth: onsets at rate 1/tau_d per non-growing cell, tau_g = 1, no target): the
timed calls include the divisions (Python, ``Integrator.divide``), so a small tau_d
(e.g. 20 at Nc = 100: a few divisions per benchmark) shows their cost amortised, the
paper's 2000 the loop's own overhead.  With ``ou_sigma`` > 0 every configuration is
also timed with the OU line-tension scheme (constant sigma = ou_sigma, exact updates
every ``ou_dt``, passive T1s at the scheme's dl = 0.01, no active T1s): the line-tension
term, the OU updates and the T1s they cause.
"""
from __future__ import annotations

import time

import numpy as np

from .dynamics import Growth, Integrator, Mechanics, T1Rule
from .protocol import rescaled_lumen_volume
from .tissue import Tissue

BENCH_ALPHA = 1.2
BENCH_BETA = 1.2
BENCH_DT = 1e-4


def bench_tissue(n_cells: int, seed: int = 0, face_centre: str = "vertex_mean") -> tuple[Tissue, float]:
    """Initial shell of ``n_cells`` (v_lumen = 100, rescaled below 100 cells) with the fan
    centre ``face_centre`` (model.face_centre); returns (tissue, v_lumen)."""
    from .initial import spherical_shell
    from .rearrange import resolve_short_junctions

    v_lumen = 100.0 if n_cells >= 100 else rescaled_lumen_volume(n_cells)
    tissue = Tissue.from_csr(*spherical_shell(n_cells, v_lumen=v_lumen, seed=seed), face_centre=face_centre)
    resolve_short_junctions(tissue, 0.05)
    return tissue, v_lumen


def bench_integrator(n_cells: int, k_t1: float = 0.0, seed: int = 0, scheme: str = "euler",
                     dt: float = BENCH_DT, growth_tau_d: float = 0.0, ou_sigma: float = 0.0,
                     ou_dt: float = 1e-3, face_centre: str = "vertex_mean") -> Integrator:
    """Integrator of the benchmark: no T1s at all when k_t1 = 0 and ou_sigma = 0; passive
    T1s and a constant active rate k_t1 when k_t1 > 0; the OU scheme at constant sigma =
    ou_sigma (updates every ou_dt, passive T1s at dl = 0.01) when ou_sigma > 0; time step
    ``dt`` with ``scheme`` (dynamics.Integrator); growth at ``growth_tau_d`` (tau_g = 1,
    no target) when it is > 0; the faces' fan centre ``face_centre``."""
    tissue, v_lumen = bench_tissue(n_cells, seed, face_centre)
    if ou_sigma > 0:
        rule = T1Rule(passive=True, dl=0.01, profile="constant", activity="ou", sigma0=ou_sigma, ou_dt=ou_dt)
    elif k_t1 > 0:
        rule = T1Rule(passive=True, profile="constant", k0=k_t1)
    else:
        rule = T1Rule(passive=False, profile="none")
    growth = Growth(tau_d=growth_tau_d, tau_g=1.0, target_n_cells=10**9) if growth_tau_d > 0 else None
    return Integrator(tissue, Mechanics(BENCH_ALPHA, BENCH_BETA, v_lumen=v_lumen), rule, dt, seed, scheme=scheme,
                      growth=growth)


def run_benchmarks(n_cells: list[int], steps: int = 2000, repeats: int = 7, k_t1: float = 0.0,
                   relax_steps: int = 2000, scheme: str = "euler", dt: float = BENCH_DT,
                   growth_tau_d: float = 0.0, ou_sigma: float = 0.0, ou_dt: float = 1e-3,
                   face_centre: str = "vertex_mean") -> list[dict]:
    """Median steps/s of the full time step (one thread), one row per cell number -- and,
    when k_t1 > 0, a second row per cell number with T1s at rate k_t1; when ou_sigma > 0,
    a row with the OU scheme at sigma = ou_sigma (``ou_sigma`` in the row, 0 without);
    when growth_tau_d > 0, each of those again with growth (``growth_tau_d`` in the row,
    0 without).  Every configuration uses the fan centre ``face_centre``
    (model.face_centre; ``face_centre`` in each row).

    All configurations are built and relaxed first, then timed in interleaved rounds
    (each round times every configuration once), so that a noisy, shared machine slows
    them alike and the rows stay comparable with each other.
    """
    from .warmup import ensure_warm

    ensure_warm()  # kernels compiled in this process would run 1.5x slower (organoid_cli.warmup)
    activities = [(0.0, 0.0)] + ([(k_t1, 0.0)] if k_t1 > 0 else []) + ([(0.0, ou_sigma)] if ou_sigma > 0 else [])
    configs = []
    growths = [0.0] + ([growth_tau_d] if growth_tau_d > 0 else [])
    for n, (k, sig), g in ((n, a, g) for n in n_cells for a in activities for g in growths):
        integ = bench_integrator(n, k, scheme=scheme, dt=dt, growth_tau_d=g, ou_sigma=sig, ou_dt=ou_dt,
                                 face_centre=face_centre)
        t0 = time.perf_counter()
        integ.advance(1)
        first_call = time.perf_counter() - t0
        code, _ = integ.advance(relax_steps)
        if code != 0:
            raise RuntimeError(f"benchmark shell at Nc = {n} went unstable while relaxing")
        configs.append(dict(integ=integ, n_cells=n, k_t1=k, ou_sigma=sig, compile_s=first_call, times=[],
                            t1_start=integ.t1_counts(), growth_tau_d=g,
                            div_start=integ.growth_counts()["divisions"]))
    for _ in range(repeats):
        for c in configs:
            t0 = time.perf_counter()
            c["integ"].advance(steps)
            c["times"].append(time.perf_counter() - t0)
    rows = []
    for c in configs:
        integ, times = c["integ"], c["times"]
        med = float(np.median(times))
        t1 = integ.t1_counts()
        n_t1 = (t1["t1_active"] + t1["t1_passive"]) - (c["t1_start"]["t1_active"] + c["t1_start"]["t1_passive"])
        rows.append(dict(n_cells=c["n_cells"], k_t1=c["k_t1"], n_vertices=integ.tissue.pos.shape[0],
                         n_junctions=integ.tissue.n_junctions, steps=steps, repeats=repeats,
                         scheme=scheme, dt=dt, compile_s=c["compile_s"], steps_per_s=steps / med,
                         time_per_s=steps / med * dt, us_per_step=med / steps * 1e6,
                         best_us_per_step=min(times) / steps * 1e6,
                         t1_per_1000_steps=1000.0 * n_t1 / (steps * repeats), growth_tau_d=c["growth_tau_d"],
                         ou_sigma=c["ou_sigma"], ou_dt=ou_dt if c["ou_sigma"] > 0 else 0.0,
                         divisions=integ.growth_counts()["divisions"] - c["div_start"],
                         n_cells_end=integ.tissue.n_cells, face_centre=face_centre))
    return rows


def bench_table(rows: list[dict]) -> str:
    """The rows of :func:`run_benchmarks` as the text table ``organoid bench`` prints."""
    header = (f"{'Nc':>6}  {'k_T1':>6}  {'OU sigma':>11}  {'scheme':>14}  {'dt':>7}  {'steps':>8}  {'steps/s (median)':>16}  "
              f"{'us/step':>9}  {'tau_0/s':>8}  {'T1/1000 steps':>13}  {'compile s':>9}  {'growth tau_d':>12}  "
              f"{'divisions':>9}  {'Nc end':>6}")
    lines = [header, "-" * len(header)]
    for r in rows:
        dt = r.get("dt", 1e-4)
        ou = f"{r['ou_sigma']:g}/{r['ou_dt']:g}" if r.get("ou_sigma") else "-"
        scheme = r.get("scheme", "euler") + ("+perimeter" if r.get("face_centre") == "perimeter" else "")
        lines.append(f"{r['n_cells']:>6}  {r.get('k_t1', 0.0):>6g}  {ou:>11}  {scheme:>14}  {dt:>7.1e}  "
                     f"{r['steps']:>8}  {r['steps_per_s']:>16,.0f}  {r['us_per_step']:>9.2f}  "
                     f"{r.get('time_per_s', r['steps_per_s'] * dt):>8.2f}  {r.get('t1_per_1000_steps', 0.0):>13.2f}  "
                     f"{r['compile_s']:>9.2f}  {(format(r['growth_tau_d'], 'g') if r.get('growth_tau_d') else '-'):>12}  "
                     f"{r.get('divisions', 0):>9}  {r.get('n_cells_end', r['n_cells']):>6}")
    return "\n".join(lines)
