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

from .model.dynamics import Growth, Integrator, Mechanics, T1Rule
from .model.protocol import rescaled_lumen_volume
from .model.tissue import Tissue

BENCH_ALPHA = 1.2
BENCH_BETA = 1.2
BENCH_DT = 1e-4


def bench_tissue(n_cells: int, seed: int = 0, face_centre: str = "vertex_mean") -> tuple[Tissue, float]:
    """Initial shell of ``n_cells`` (v_lumen = 100, rescaled below 100 cells) with the fan
    centre ``face_centre`` (model.face_centre); returns (tissue, v_lumen)."""
    from .model.initial import spherical_shell
    from .model.rearrange import resolve_short_junctions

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


def relax(integ: Integrator, steps: int) -> None:
    """Advance the benchmark integrator ``steps`` steps before timing it; RuntimeError if
    the shell goes unstable meanwhile."""
    code, _ = integ.advance(steps)
    if code != 0:
        raise RuntimeError(f"benchmark shell at Nc = {integ.tissue.n_cells} went unstable while relaxing")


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
    from .model.warmup import ensure_warm

    ensure_warm()  # kernels compiled in this process would run 1.5x slower (organoid_cli.model.warmup)
    activities = [(0.0, 0.0)] + ([(k_t1, 0.0)] if k_t1 > 0 else []) + ([(0.0, ou_sigma)] if ou_sigma > 0 else [])
    configs = []
    growths = [0.0] + ([growth_tau_d] if growth_tau_d > 0 else [])
    for n, (k, sig), g in ((n, a, g) for n in n_cells for a in activities for g in growths):
        integ = bench_integrator(n, k, scheme=scheme, dt=dt, growth_tau_d=g, ou_sigma=sig, ou_dt=ou_dt,
                                 face_centre=face_centre)
        t0 = time.perf_counter()
        integ.advance(1)
        first_call = time.perf_counter() - t0
        relax(integ, relax_steps)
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
        n_rebuilds = t1["face_rebuilds"] - c["t1_start"]["face_rebuilds"]  # the face batches' slack ran out
        rows.append(dict(n_cells=c["n_cells"], k_t1=c["k_t1"], n_vertices=integ.tissue.pos.shape[0],
                         n_junctions=integ.tissue.n_junctions, steps=steps, repeats=repeats,
                         scheme=scheme, dt=dt, compile_s=c["compile_s"], steps_per_s=steps / med,
                         time_per_s=steps / med * dt, us_per_step=med / steps * 1e6,
                         best_us_per_step=min(times) / steps * 1e6,
                         t1_per_1000_steps=1000.0 * n_t1 / (steps * repeats),
                         face_rebuilds_per_1000_steps=1000.0 * n_rebuilds / (steps * repeats),
                         growth_tau_d=c["growth_tau_d"],
                         ou_sigma=c["ou_sigma"], ou_dt=ou_dt if c["ou_sigma"] > 0 else 0.0,
                         divisions=integ.growth_counts()["divisions"] - c["div_start"],
                         n_cells_end=integ.tissue.n_cells, face_centre=face_centre))
    return rows


def simulate_spec(n_cells: int, steps: int, k_t1: float = 0.0, scheme: str = "euler", dt: float = BENCH_DT,
                  relax_steps: int = 2000) -> dict:
    """The run spec (a dict for ``RunSpec``) whose ``simulate()`` matches a benchmark row:
    the benchmark's shell and tensions, ``relax_steps`` of pre-relaxation, then ``steps``
    main-phase steps with passive T1s off (k_t1 = 0) or passive T1s and a constant active
    rate k_t1, no early stop, a trace row every 1000 steps, no snapshots."""
    v_lumen = 100.0 if n_cells >= 100 else None
    activity = dict(profile="constant", k_t1=k_t1) if k_t1 > 0 else dict(profile="none", k_t1=0.0)
    return dict(name=f"bench-simulate-{n_cells}", seed=0,
                model=dict(n_cells=n_cells, alpha=BENCH_ALPHA, beta=BENCH_BETA, v_lumen=v_lumen,
                           lumen_rescaling=v_lumen is None),
                protocol=dict(dt=dt, integrator=scheme, t_pre=relax_steps * dt, t_max=steps * dt,
                              stop_when_converged=False),
                t1=dict(passive=k_t1 > 0), activity=activity,
                output=dict(trace_dt=1000 * dt, snapshot_dt=None))


def simulate_rate(n_cells: int, steps: int, k_t1: float = 0.0, scheme: str = "euler", dt: float = BENCH_DT,
                  relax_steps: int = 2000) -> dict:
    """Steps/s of the whole ``simulate()`` path (``organoid bench --simulate``): the run of
    :func:`simulate_spec`, timed as ``organoid run`` reports it (all steps over the wall
    time of ``simulate``: initial shell, pre-relaxation, trace rows and the main phase).
    Timed before any benchmark integrator is built, so that the row shows what a fresh
    process running a spec gets.  Untimed first: the Thomson points of the shell
    (computed or read from their cache, as any run after the first one on a machine
    finds them) and a tiny run of the same kind (32 cells, 10 steps), which loads the
    kernels in simulate's own order -- so the row excludes the one-off load (about 1 s)
    but keeps whatever that order does to the step."""
    from .model.initial import thomson_points
    from .simulate import simulate
    from .model.spec import RunSpec

    spec = RunSpec.model_validate(simulate_spec(n_cells, steps, k_t1, scheme, dt, relax_steps))
    thomson_points(n_cells, seed=spec.initial.shell_seed, n_starts=spec.initial.thomson_starts,
                   n_hops=spec.initial.thomson_hops)
    simulate(RunSpec.model_validate(simulate_spec(32, 10, k_t1, scheme, dt, relax_steps=10)))
    result = simulate(spec)
    if result.status == "unstable":
        raise RuntimeError(f"the simulate() benchmark at Nc = {n_cells} went unstable: {result.message}")
    n_t1 = sum(int(result.trace[c][-1]) for c in ("t1_active", "t1_passive") if len(result.trace.get(c, ())))
    return dict(n_cells=n_cells, k_t1=k_t1, scheme=scheme, dt=dt, steps=int(result.steps), wall_s=result.wall_s,
                steps_per_s=result.steps / result.wall_s, us_per_step=result.wall_s / result.steps * 1e6,
                t1_per_1000_steps=1000.0 * n_t1 / max(result.steps, 1))


def simulate_table(rows: list[dict]) -> str:
    """The rows of :func:`simulate_rate` as the lines ``organoid bench --simulate`` prints
    under the benchmark table."""
    lines = ["whole simulate() path (organoid run's steps/s: all steps over the wall time, shell and "
             "pre-relaxation included)"]
    for r in rows:
        lines.append(f"{r['n_cells']:>6}  {r['k_t1']:>6g}  {'-':>11}  {r['scheme']:>14}  {r['dt']:>7.1e}  "
                     f"{r['steps']:>8}  {r['steps_per_s']:>16,.0f}  {r['us_per_step']:>9.2f}  "
                     f"{r['steps_per_s'] * r['dt']:>8.2f}  {r['t1_per_1000_steps']:>13.2f}")
    return "\n".join(lines)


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


#: the passes ``organoid bench --profile`` times on their own (:func:`profile_step`)
PROFILE_PASSES = ("step", "energy_gradient", "volumes", "gather", "row_sums", "euler_update")


def _profile_calls(n_cells: int) -> tuple[dict, Integrator]:
    """The benchmark integrator at ``n_cells`` (relaxed as in :func:`run_benchmarks`) and,
    per pass of :data:`PROFILE_PASSES`, a function of n that runs it n times."""
    from .kernels import params as kp
    from .kernels import profile as kprof

    integ = bench_integrator(n_cells)
    relax(integ, 2000)
    st = integ.loop_state()
    fp, fb, nc = st.fpar, st.batches, st.n_sides.shape[0]
    energy_args = (st.pos, nc, fp[kp.F_ALPHA], fp[kp.F_BETA], fp[kp.F_K_CELL], st.v0_cell, fp[kp.F_K_LUMEN],
                   fp[kp.F_V_LUMEN], st.grad, st.cell_vol, st.terms, fb)
    scratch = st.pos.copy()  # the update alone runs on a copy, with a tiny step
    calls = {
        "step": integ.advance,
        "energy_gradient": lambda n: kprof.energy_gradient_loop(n, *energy_args),
        "volumes": lambda n: kprof.face_volumes_loop(n, st.pos, nc, fb, st.cell_vol),
        "gather": lambda n: kprof.gather_loop(n, st.pos, fb),
        "row_sums": lambda n: kprof.row_sums_loop(n, st.grad, fb),
        "euler_update": lambda n: kprof.euler_update_loop(n, scratch, st.grad, 1e-12),
    }
    return calls, integ


def _compile_profile_loops() -> None:
    """Compile (or load) the timing loops of kernels.profile on a small shell: run in a
    child process by :func:`profile_step`, so that the measuring process only loads them
    (a process that compiled its kernels runs them slower, organoid_cli.model.warmup)."""
    calls, _ = _profile_calls(32)
    for call in calls.values():
        call(1)


def profile_step(n_cells: list[int], steps: int = 2000, repeats: int = 7) -> list[dict]:
    """Where the time of one step goes (``organoid bench --profile``), one row per cell number.

    On the relaxed benchmark shell (explicit Euler, dt = 1e-4, no T1s) every pass of
    :data:`PROFILE_PASSES` -- the whole step, ``energy_gradient``, its first pass
    ``face_volumes`` (gather, geometry, volume sums), the gather alone, the per-row
    reduction ``row_sums`` and the Euler update -- runs ``steps`` times in a compiled loop
    (kernels.profile), ``repeats`` rounds in turn; each row has the median us per call of
    each, and the passes that are not timed alone, by difference: ``geometry`` = volumes -
    gather, ``gradient_pass`` (coefficients, fan-triangle gradients, areas) =
    energy_gradient - volumes - row_sums, ``rest`` (checks, bookkeeping of the loop) =
    step - energy_gradient - euler_update.  The timing loops are compiled in a child
    process first (:func:`_compile_profile_loops`).
    """
    import subprocess
    import sys

    from .model.warmup import ensure_warm

    ensure_warm()
    child = subprocess.run([sys.executable, "-m", "organoid_cli.bench", "--compile-profile-loops"],
                           capture_output=True, text=True)
    if child.returncode != 0:
        tail = (child.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"compiling the profile loops failed: {tail}")
    rows = []
    for n in n_cells:
        calls, integ = _profile_calls(n)
        for call in calls.values():
            call(2)
        times: dict[str, list[float]] = {name: [] for name in calls}
        for _ in range(repeats):
            for name, call in calls.items():
                t0 = time.perf_counter()
                call(steps)
                times[name].append((time.perf_counter() - t0) / steps * 1e6)
        m = {name: float(np.median(v)) for name, v in times.items()}
        fb = integ.buf["batches"]
        rows.append(dict(n_cells=n, steps=steps, repeats=repeats, slots=int(fb.meta[1]), faces=int(fb.meta[2]),
                         rows=int(integ.tissue.pos.shape[0]), **{f"{k}_us": v for k, v in m.items()},
                         geometry_us=m["volumes"] - m["gather"],
                         gradient_pass_us=m["energy_gradient"] - m["volumes"] - m["row_sums"],
                         rest_us=m["step"] - m["energy_gradient"] - m["euler_update"]))
    return rows


def profile_table(rows: list[dict]) -> str:
    """The rows of :func:`profile_step` as the text ``organoid bench --profile`` prints:
    per cell number, each pass's median us per step and its share of the whole step."""
    parts = (("gather", "gather_us"), ("geometry", "geometry_us"), ("gradient pass", "gradient_pass_us"),
             ("row sums", "row_sums_us"), ("Euler update", "euler_update_us"), ("rest of the step", "rest_us"))
    lines = []
    for r in rows:
        lines.append(f"Nc = {r['n_cells']}: {r['slots']} slots, {r['faces']} faces, {r['rows']} rows; "
                     f"median of {r['repeats']} x {r['steps']} calls per pass")
        lines.append(f"  {'pass':<18}{'us/step':>9}{'share':>8}")
        for name, key in parts:
            lines.append(f"  {name:<18}{r[key]:>9.2f}{100 * r[key] / r['step_us']:>7.0f}%")
        lines.append(f"  {'whole step':<18}{r['step_us']:>9.2f}  (energy_gradient {r['energy_gradient_us']:.2f}, "
                     f"face_volumes {r['volumes_us']:.2f})")
    return "\n".join(lines)


if __name__ == "__main__":
    import sys

    if sys.argv[1:] == ["--compile-profile-loops"]:
        _compile_profile_loops()
