"""Run one spec: initial shell -> pre-relaxation -> main phase -> result object."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .model.energy import ENERGY_COLUMNS, ENERGY_TERMS, tissue_energy
from .model.geometry import SIDE_CLASSES, polygon_counts, reduced_volume, tissue_midplane_area_volume
from .model.protocol import PHASE_MAIN, PHASE_PRE


@dataclass
class SimulationResult:
    """Everything one run produced.  Positions in V_cell^(1/3), time in tau_0."""

    status: str  # "finished" | "converged" | "unstable" (store.SHAPE_STATUSES: those with a result shape)
    message: str
    apical: np.ndarray  # (V, 3) final apical vertices
    basal: np.ndarray  # (V, 3) final basal vertices
    cell_ptr: np.ndarray  # (Nc + 1,) int64
    cell_verts: np.ndarray  # (sum of sides,) int64, rings CCW seen from outside
    trace: dict[str, np.ndarray]  # equal-length 1D arrays, "t" first
    snapshots: list[dict] = field(default_factory=list)  # each: t, apical, basal, cell_ptr, cell_verts;
    # empty when simulate() streamed them to a snapshot_sink (store.RunWriter)
    steps: int = 0
    wall_s: float = 0.0
    rules: dict[str, str] = field(default_factory=dict)

    def summary(self) -> str:
        """One line: status, final energy and reduced volume (from the trace), wall time, speed."""
        trace = self.trace or {}

        def last(name: str) -> str:
            col = trace.get(name)
            return f"{float(col[-1]):.6g}" if col is not None and len(col) else "n/a"

        rate = self.steps / self.wall_s if self.wall_s > 0 else float("nan")
        return (f"{self.status}: energy {last('energy')}, reduced volume {last('reduced_volume')}, "
                f"wall {self.wall_s:.1f} s, {self.steps} steps, {rate:,.0f} steps/s")


TRACE_COLUMNS = (
    "t", "phase", "energy", "force_max", *ENERGY_COLUMNS, "v_lumen", "cell_volume_mean", "cell_volume_std",
    "reduced_volume",
    "k_t1", "sigma", "gamma_sd", "t1_passive", "t1_active", "t1_refused", "t1_active_lost", "t1_active_short",
    "n_rosettes", "t1_held", "t1_reverted", "face_rebuilds",
    "n_cells", *[f"cells_n{n}" for n in SIDE_CLASSES], "cells_n13plus",
)
INT_COLUMNS = ("phase", "t1_passive", "t1_active", "t1_refused", "t1_active_lost", "t1_active_short", "n_rosettes",
               "t1_held",
               "t1_reverted", "face_rebuilds", "n_cells",
               *[f"cells_n{n}" for n in SIDE_CLASSES], "cells_n13plus")


#: Cell-steps of one compiled chunk at most (about 0.4 s at the measured 0.19 us per
#: cell-step): the loop returns to Python at least this often, for progress and Ctrl-C,
#: whatever output.trace_dt and snapshot_dt ask.
CHUNK_CELL_STEPS = 2_000_000
#: Bounds on the steps of one chunk (the lower one keeps the per-call overhead small).
CHUNK_STEPS_MIN, CHUNK_STEPS_MAX = 100, 20_000


def chunk_steps(n_cells: int) -> int:
    """Most time steps of one compiled call at ``n_cells`` cells (see CHUNK_CELL_STEPS).
    The results do not depend on it: the loop state carries across calls."""
    return int(min(CHUNK_STEPS_MAX, max(CHUNK_STEPS_MIN, CHUNK_CELL_STEPS // max(1, n_cells))))


def unstable_hint(code: int, dt: float, integrator: str) -> str:
    """What an instability stop (kernels.mechanics.STEP_*) most likely means, for the run message."""
    from .kernels import mechanics as mk

    if code == mk.STEP_T1_STORM:
        return (f"the T1 guard fired (flip-flops or a mode shaking the shell; at dt = {dt:g} the limit is "
                f"{1.0 / dt:g} T1s per unit time): see the T1 rules and activity.k_t1, or lower protocol.dt")
    if code == mk.STEP_NONFINITE:
        return ("the numbers overflowed: look for an extreme model parameter (alpha, beta, k_cell, k_lumen, "
                "v_lumen) or activity amplitude first; a far too large protocol.dt does it too")
    if code == mk.STEP_ENERGY_RISING:
        return ("the energy rose on most steps: passive T1s far above the active ones (rates at the end) are "
                "junctions flipping back and forth (see t1.flip_back); else the activity (activity.k_t1 or "
                f"sigma) or growth may pump it faster than it relaxes, or dt = {dt:g} makes the step oscillate "
                "(then lower protocol.dt); protocol.rise_window sets the test")
    limit = ("explicit Euler needs dt < 2/lambda_max; protocol.integrator lumen_implicit lifts the lumen "
             "mode's limit" if integrator == "euler" else
             "the lumen mode is implicit, the cell-volume and tension modes are not")
    return (f"dt = {dt:g} is likely too large for this organoid ({limit}): lower protocol.dt, or raise "
            f"protocol.max_step if the forces are meant to be this strong")


#: Trace rows (at most; ten intervals) over which an unstable run's message gives its recent T1 rates.
RATE_ROWS = 11


def recent_t1_rates(columns: dict[str, np.ndarray]) -> str:
    """The T1 rates of the last trace rows, for the message of an unstable run.

    Parameters
    ----------
    columns : dict of arrays
        Trace columns of the last rows (:meth:`_Recorder.columns`), with ``t`` and the
        cumulative counts ``t1_passive`` and ``t1_active``.

    Returns
    -------
    str
        "P passive and A active T1s per unit time over t = t0 ... t1", the rates being
        count differences over the time span (1/tau_0), or "" when the rows span no time.
        Passive T1s far above the active ones are junctions flipping back and forth
        (the churn that precedes the energy-rise and storm stops in docs/validation/fig1f.md).
    """
    t = columns["t"]
    if len(t) < 2 or not t[-1] > t[0]:
        return ""
    span = float(t[-1] - t[0])
    passive = float(columns["t1_passive"][-1] - columns["t1_passive"][0]) / span
    active = float(columns["t1_active"][-1] - columns["t1_active"][0]) / span
    start, end = float(t[0]) + 0.0, float(t[-1]) + 0.0  # + 0.0 turns -0.0 into 0.0
    return f"{passive:.4g} passive and {active:.4g} active T1s per unit time over t = {start:.6g} ... {end:.6g}"


def initial_noise(seed: int, shape) -> np.ndarray:
    """Standard normal draws of the initial-shell noise of a run with this seed.

    numpy's PCG64 on the seed sequence (seed, 1): independent of the run's xoshiro
    stream (which drives the active T1s) and of the Thomson starts (``shell_seed``)."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), 1]))).standard_normal(shape)


def initial_tissue(spec):
    """Initial shell of a spec as a Tissue: the dual shell, moved by ``initial.position_noise``
    times :func:`initial_noise` if asked, then its short junctions flipped.

    Returns (tissue, number of junctions flipped).
    """
    from .model.initial import spherical_shell
    from .model.tissue import Tissue, check_invariants
    from .model.rearrange import resolve_short_junctions

    m = spec.model
    apical, basal, cell_ptr, cell_verts = spherical_shell(
        m.n_cells, v_lumen=m.resolved_v_lumen(), seed=spec.initial.shell_seed,
        n_starts=spec.initial.thomson_starts, n_hops=spec.initial.thomson_hops)
    tissue = Tissue.from_csr(apical, basal, cell_ptr, cell_verts, v0_cell=m.v0_cell, face_centre=m.face_centre)
    if spec.initial.position_noise > 0:
        tissue.pos += spec.initial.position_noise * initial_noise(spec.seed, tissue.pos.shape)
    flips = resolve_short_junctions(tissue, spec.initial.min_junction) if spec.initial.min_junction > 0 else 0
    check_invariants(tissue)
    return tissue, flips


def t1_rule(spec):
    """The T1 rule of a spec (rates already rescaled with N_c when asked)."""
    from .model.dynamics import T1Rule

    act = spec.activity
    return T1Rule(passive=spec.t1.passive, dl=spec.t1.dl, rosette_time=spec.t1.rosette_time,
                  split_length=spec.t1.split_length, length=spec.t1.length, edge_trigger=spec.t1.edge_trigger,
                  resolution=spec.t1.resolution, flip_back=spec.t1.flip_back, active_on=spec.t1.active_on,
                  collapse=spec.t1.collapse,
                  refractory_time=spec.t1.refractory_time, profile=act.profile,
                  k0=act.k_t1 * act.rate_scale(spec.model.n_cells),
                  t_max=act.duration if act.duration is not None else spec.protocol.t_max,
                  activity=act.scheme, sigma0=act.sigma, tau_ou=act.tau, ou_dt=act.ou_dt)


def growth_rule(spec):
    """The dynamics.Growth of a spec, or None when growth is off."""
    from .model.dynamics import Growth

    g, act = spec.growth, spec.activity
    if not g.enabled:
        return None
    return Growth(tau_d=g.tau_d, tau_g=g.tau_g, target_n_cells=g.target_n_cells,
                  rescale_lumen=spec.model.lumen_rescaling,
                  k_t1=act.k_t1 if act.rescale_with_n_cells else None)


def model_rules(spec, flips: int) -> dict[str, str]:
    """The rule choices in force, recorded in every output (MODEL.md)."""
    return {
        "energy": ("sum alpha*A_a + beta*A_b + sum_junctions A_l + K_cell*sum (V-V0)^2 + K_lumen*(V_l-v_l)^2 (no 1/2)"
                   + (" + sum_junctions gamma_i (l_a,i + l_b,i) (OU line tensions)"
                      if spec.activity.scheme == "ou" else "")),
        "faces": ("fan of triangles around the vertex mean (mean moves with the vertices)"
                  if spec.model.face_centre == "vertex_mean" else
                  "fan of triangles around the perimeter-weighted centre sum_i l_i (p_i + p_{i+1}) / (2L) "
                  "(moves with the vertices; exact gradient through it)"),
        "lumen_volume": "volume enclosed by the apical surface",
        "integrator": ("explicit Euler r <- r - dt grad w, mobility 1" if spec.protocol.integrator == "euler" else
                       "linearly implicit lumen term: r <- r - dt (I + 2 K_lumen dt a a^T)^-1 grad w, "
                       "a = dV_lumen/dr (Sherman-Morrison), the rest explicit Euler, mobility 1"),
        "protocol": "pre-relaxation (t in [-t_pre, 0], k_T1 = 0) then main phase t in [0, t_max]",
        "initial_shell": (f"dual of the lowest Thomson minimum of {spec.initial.thomson_starts} seeded starts"
                          + (f" and {spec.initial.thomson_hops} basin hops" if spec.initial.thomson_hops else "")
                          + "; "
                          f"{flips} junction(s) shorter than {spec.initial.min_junction} flipped"
                          + (f"; every vertex coordinate moved by N(0, {spec.initial.position_noise:g}^2) "
                             f"(PCG64, seed sequence (seed, 1)) before that" if spec.initial.position_noise > 0 else "")),
        "lumen_rescaling": "Methods Eq. (rescale)" if spec.model.lumen_rescaling else "off",
        "t1": t1_rule(spec).describe(),
        "t1_rate_rescaling": ("k_T1 -> k_T1 E(N_c)/E(300)" + (" (current E, after each division)"
                                                               if spec.growth.enabled else "")
                              if spec.activity.rescale_with_n_cells else "off"),
        "growth": growth_rule(spec).describe() if spec.growth.enabled else "off (N_c fixed)",
        "final_rosettes": "rosettes still open at the end are resolved before the final shape is stored",
        "random": "xoshiro256** seeded by splitmix64(seed)",
        "convergence": (f"stop early (status converged) at a multiple of "
                        f"{convergence_rows(spec) * spec.output.trace_dt:g} "
                        f"of the main phase when, over the window since the last one, k_T1 = 0, no T1, no open "
                        f"rosette, |dw| <= {spec.protocol.converge_energy:g} |w| and no vertex moved more than "
                        f"{spec.protocol.converge_displacement:g}"
                        if stops_early(spec) else
                        "off (a growing run stops at its target N_c or at t_max)" if spec.growth.enabled else
                        "off (run to t_max)"),
        "instability": (f"stop when energy/gradient non-finite, dt*|grad| > {spec.protocol.max_step}, "
                        f"energy rising in over 1/4 of a {spec.protocol.rise_window}-step window, or a T1 storm "
                        f"(more than one T1 per step averaged over that window)"
                        + (f"; an unstable run is rerun from its start at half the step, up to "
                           f"{spec.protocol.unstable_retries} time(s)" if spec.protocol.unstable_retries else "")),
    }


def stops_early(spec) -> bool:
    """Whether the main phase may end early with status converged: protocol.stop_when_converged,
    except in a growing run (it ends at its target N_c or at t_max)."""
    return spec.protocol.stop_when_converged and not spec.growth.enabled


def convergence_rows(spec) -> int:
    """Trace rows per convergence window: protocol.converge_window rounded up to a whole
    number of output.trace_dt (at least one)."""
    import math

    return max(1, math.ceil(spec.protocol.converge_window / spec.output.trace_dt - 1e-9))


def converged(trace: dict[str, np.ndarray], window_rows: int, energy_tol: float, displacement: float,
              displacement_tol: float, activity_over) -> bool:
    """Convergence test on the trace so far (``protocol.stop_when_converged``).

    True when the last ``window_rows`` + 1 rows are all in the main phase and over that
    window (t - W, t]: the activity is over from t - W on (``activity_over(t)``, the T1
    rule's), no T1 happened and no rosette is open at t, the energy changed by at most
    ``energy_tol`` |w(t)|, and no vertex moved farther than ``displacement_tol``
    [V_cell^(1/3)] (``displacement``: the largest vertex displacement over the window).
    The largest vertex force is no test: at a kink of the energy (a fan triangle of zero
    area) a resting shape keeps a force of a few 1e-2 that only makes it chatter by
    dt |F| per step.  ``trace``: column name -> array, as :meth:`_Recorder.columns`.
    """
    t = trace["t"]
    if t.size <= window_rows or np.any(trace["phase"][-1 - window_rows:] != PHASE_MAIN):
        return False
    first, last = -1 - window_rows, -1
    if not activity_over(float(t[first])) or trace["n_rosettes"][last] != 0:
        return False
    t1 = trace["t1_passive"] + trace["t1_active"]
    if t1[last] != t1[first]:
        return False
    w = trace["energy"]
    return bool(abs(w[last] - w[first]) <= energy_tol * abs(w[last]) and displacement <= displacement_tol)


class _Recorder:
    """Collects trace rows and snapshots; energy terms come from the kernel's output."""

    def __init__(self, spec, snapshot_sink=None):
        self.spec = spec
        self.rows: list[tuple] = []
        self.snapshots: list[dict] = []
        self.sink = snapshot_sink

    def trace(self, t: float, phase: int, integrator, replace_last: bool = False) -> float:
        m = self.spec.model
        tissue = integrator.tissue  # the current one: a division replaces it
        rule = integrator.rule
        ou = rule.activity == "ou"
        w, terms, _ = tissue_energy(tissue, m.alpha, m.beta, m.k_cell, m.k_lumen, integrator.mechanics.v_lumen,
                                    line_tension=integrator.gamma if ou else None)
        vols = terms["cell_volumes"]
        c = integrator.t1_counts()
        if replace_last and self.rows:
            self.rows.pop()
        census = polygon_counts(tissue.n_sides)
        self.rows.append((t, phase, w, terms["force_max"], *[terms[term.name] for term in ENERGY_TERMS],
                          terms["v_lumen"],
                          float(vols.mean()), float(vols.std()), reduced_volume(*tissue_midplane_area_volume(tissue)),
                          0.0 if ou else rule.level(t), rule.level(t) if ou else 0.0,
                          float(integrator.gamma[tissue.in_rosette == 0].std()) if ou else 0.0,
                          c["t1_passive"], c["t1_active"], c["t1_refused"], c["t1_active_lost"], c["t1_active_short"],
                          c["n_rosettes"], c["t1_held"], c["t1_reverted"], c["face_rebuilds"], tissue.n_cells,
                          *census.values()))
        return w

    def snapshot(self, t: float, integrator) -> None:
        a, b, ptr, verts = integrator.resolved_csr()
        if self.sink is not None:
            self.sink.snapshot(t, a, b, ptr, verts)
        else:
            self.snapshots.append(dict(t=t, apical=a, basal=b, cell_ptr=ptr, cell_verts=verts))

    def columns(self, last: int) -> dict[str, np.ndarray]:
        """The last ``last`` rows (all, if fewer) as float arrays by column name (the convergence
        test; the T1 rates of an unstable run's message)."""
        arr = np.asarray(self.rows[-last:], dtype=np.float64).reshape(-1, len(TRACE_COLUMNS))
        return {name: arr[:, i] for i, name in enumerate(TRACE_COLUMNS)}

    def table(self) -> dict[str, np.ndarray]:
        arr = np.asarray(self.rows, dtype=np.float64).reshape(-1, len(TRACE_COLUMNS))
        out = {name: arr[:, i].copy() for i, name in enumerate(TRACE_COLUMNS)}
        for name in INT_COLUMNS:
            out[name] = out[name].astype(np.int64)
        out["phase"] = out["phase"].astype(np.int8)
        return out


def simulate(spec, progress=None, snapshot_sink=None) -> SimulationResult:
    """Run one spec (:func:`simulate_at_dt`), rerun at half the step while it stops unstable.

    ``snapshot_sink``: where the snapshots go as they are taken (an object with
    ``snapshot(t, apical, basal, cell_ptr, cell_verts)`` and ``restart()``, e.g.
    :class:`organoid_cli.store.RunWriter`, which writes them to the run file at once);
    without one they are kept in the result's ``snapshots``.

    With ``protocol.unstable_retries`` = n > 0 a run that stops with status "unstable"
    is rerun from its start at dt/2, dt/4, ... up to n times; the first attempt that
    does not stop unstable (or the last one) is the result.  Each attempt is the
    deterministic run of the spec at its dt, so the result depends only on the spec.
    The result's ``rules`` name the step it was computed with (``dt_used``) and each
    earlier attempt's stop (``retries``); its ``steps`` and ``wall_s`` count every
    attempt, and its message ends with the retries.  The stored spec is the one asked
    for (its protocol.dt is the first attempt's).
    """
    import time

    from .model.warmup import ensure_warm

    ensure_warm()  # compile in a helper process: kernels compiled here would run 1.5x slower
    t_start = time.perf_counter()
    retries: list[str] = []
    steps = 0
    for attempt in range(spec.protocol.unstable_retries + 1):
        dt = spec.protocol.dt / 2 ** attempt
        run_spec = spec if attempt == 0 else with_dt(spec, dt)
        if attempt and snapshot_sink is not None:
            snapshot_sink.restart()  # the snapshots of the unstable attempt are not the result's
        result = simulate_at_dt(run_spec, progress, snapshot_sink)
        steps += result.steps
        if result.status != "unstable" or attempt == spec.protocol.unstable_retries:
            break
        retries.append(f"dt = {dt:g}: {result.message} ({result.steps} steps)")
    result.steps = steps
    result.wall_s = time.perf_counter() - t_start
    result.rules["dt_used"] = f"{dt:g}"
    if spec.protocol.unstable_retries:
        result.rules["retries"] = "; ".join(retries) if retries else "none"
    if retries:
        note = f"after {len(retries)} unstable attempt(s) at dt = " + ", ".join(
            f"{spec.protocol.dt / 2 ** k:g}" for k in range(len(retries))) + f"; this one at dt = {dt:g}"
        result.message = f"{result.message} ({note})" if result.message else note
    return result


def with_dt(spec, dt: float):
    """The spec with protocol.dt replaced (a halved step keeps every time a whole number of steps)."""
    return spec.model_copy(update={"protocol": spec.protocol.model_copy(update={"dt": dt})})


def simulate_at_dt(spec, progress=None, snapshot_sink=None) -> SimulationResult:
    """Run one spec at its protocol.dt: initial shell -> pre-relaxation (k_T1 = 0) -> main phase.

    ``progress(t_done, t_total)`` is called after every compiled chunk (at most
    :func:`chunk_steps` steps, so also between trace rows far apart).  The run stops
    with status "unstable" (message naming dt) when the energy or the positions stop
    being finite, a vertex would move more than ``protocol.max_step`` in one step, or
    the energy keeps rising (``protocol.rise_window``).  With
    ``protocol.stop_when_converged`` the main phase ends early with status "converged"
    at the first multiple of ``protocol.converge_window`` where :func:`converged` holds.  T1 transitions follow the
    spec's ``t1`` and ``activity`` blocks (kernels/dynamics.py).
    """
    import time

    from .model.dynamics import STEP_MESSAGES, TARGET_REACHED, Integrator, Mechanics
    from .kernels import params as kp
    from .kernels.params import D_T
    t_start = time.perf_counter()
    m, p, o = spec.model, spec.protocol, spec.output
    tissue, flips = initial_tissue(spec)
    dt = p.dt
    integ = Integrator(tissue, Mechanics(m.alpha, m.beta, m.k_cell, m.k_lumen, m.resolved_v_lumen()),
                       t1_rule(spec), dt, spec.seed, t0=-p.t_pre, max_step=p.max_step,
                       rise_window=p.rise_window, scheme=p.integrator, growth=growth_rule(spec))
    rec = _Recorder(spec, snapshot_sink)
    trace_steps = max(1, int(round(o.trace_dt / dt)))
    snap_steps = max(1, int(round(o.snapshot_dt / dt))) if o.snapshot_dt else 0
    phases = [(PHASE_PRE, -p.t_pre, int(round(p.t_pre / dt))), (PHASE_MAIN, 0.0, int(round(p.t_max / dt)))]
    total_steps = sum(n for _, _, n in phases)
    status, message, done, stop = "finished", "", 0, False
    window_rows = convergence_rows(spec)
    window_steps = window_rows * trace_steps
    window_start_pos = None  # positions at the start of the current convergence window
    rec.trace(phases[0][1], PHASE_PRE, integ)
    if snap_steps:
        rec.snapshot(phases[0][1], integ)
    for phase, t0, n_phase in phases:
        k = 0
        integ.dstate[D_T] = t0  # exact phase start, free of accumulated rounding
        while k < n_phase:
            nxt = min(n_phase, (k // trace_steps + 1) * trace_steps)
            if snap_steps:
                nxt = min(nxt, (k // snap_steps + 1) * snap_steps)
            nxt = min(nxt, k + chunk_steps(integ.tissue.n_cells))
            code, applied = integ.advance(nxt - k)
            k += applied
            done += applied
            t = t0 + k * dt
            integ.dstate[D_T] = t
            if code == TARGET_REACHED:
                message = (f"reached N_c = {integ.tissue.n_cells} (growth.target_n_cells) at t = {t:.6g} "
                           f"after {int(integ.counts[kp.C_DIVISIONS])} divisions")
                integ.resolve_rosettes()
                rec.trace(t, phase, integ)
                if snap_steps:
                    rec.snapshot(t, integ)
                stop = True
                break
            if code != 0:
                status = "unstable"
                message = f"unstable at t = {t:.6g}: {STEP_MESSAGES[code]}; {unstable_hint(code, dt, p.integrator)}"
                had_rosettes = integ.n_rosettes > 0
                integ.resolve_rosettes()
                if applied or had_rosettes:  # the stored final state is the last trace row
                    rec.trace(t, phase, integ, replace_last=not applied)
                rates = recent_t1_rates(rec.columns(RATE_ROWS))
                if rates:
                    message = f"{message} ({rates})"
                break
            if k == n_phase and phase == PHASE_MAIN:
                integ.resolve_rosettes()
            if k % trace_steps == 0 or k == n_phase:
                rec.trace(t, phase, integ)
                if stops_early(spec) and phase == PHASE_MAIN and k % window_steps == 0 and k < n_phase:
                    moved = (np.inf if window_start_pos is None
                             else float(np.sqrt(((integ.tissue.pos - window_start_pos) ** 2).sum(axis=1).max())))
                    window_start_pos = integ.tissue.pos.copy()
                    if converged(rec.columns(window_rows + 1), window_rows, p.converge_energy, moved,
                                 p.converge_displacement, integ.rule.activity_over):
                        status = "converged"
                        message = (f"converged at t = {t:.6g} of {p.t_max:g}: over the last "
                                   f"{window_rows * o.trace_dt:g} "
                                   f"no activity, no T1, an energy change of {p.converge_energy:g} relative at "
                                   f"most and no vertex moved more than {moved:.3g}")
                        if snap_steps:
                            rec.snapshot(t, integ)
                        break
            if snap_steps and (k % snap_steps == 0 or k == n_phase):
                rec.snapshot(t, integ)
            if progress is not None:
                progress(done * dt, total_steps * dt)
        if status != "finished" or stop:
            break
    apical, basal, cell_ptr, cell_verts = integ.tissue.to_csr()
    return SimulationResult(
        status=status, message=message, apical=apical, basal=basal, cell_ptr=cell_ptr,
        cell_verts=cell_verts, trace=rec.table(), snapshots=rec.snapshots, steps=done,
        wall_s=time.perf_counter() - t_start, rules=model_rules(spec, flips))
