"""Run one spec: initial shell -> pre-relaxation -> main phase -> result object."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class SimulationResult:
    """Everything one run produced.  Positions in V_cell^(1/3), time in tau_0."""

    status: str  # "finished" | "unstable"
    message: str
    apical: np.ndarray  # (V, 3) final apical vertices
    basal: np.ndarray  # (V, 3) final basal vertices
    cell_ptr: np.ndarray  # (Nc + 1,) int64
    cell_verts: np.ndarray  # (sum of sides,) int64, rings CCW seen from outside
    trace: dict[str, np.ndarray]  # equal-length 1D arrays, "t" first
    snapshots: list[dict] = field(default_factory=list)  # each: t, apical, basal, cell_ptr, cell_verts
    steps: int = 0
    wall_s: float = 0.0
    rules: dict[str, str] = field(default_factory=dict)


TRACE_COLUMNS = (
    "t", "phase", "energy", "e_apical", "e_basal", "e_lateral", "e_cell_volume",
    "e_lumen_volume", "v_lumen", "cell_volume_mean", "cell_volume_std", "reduced_volume",
)
PHASE_PRE, PHASE_MAIN = 0, 1


def reduced_volume(tissue) -> float:
    """Reduced volume of the midplane, v = 6 sqrt(pi) V / A^(3/2) (MODEL.md "Observables")."""
    from .kernels import mechanics as mk

    area, vol = mk.midplane_area_volume(tissue.pos, tissue.n_verts, tissue.rings, tissue.n_sides)
    return float(6.0 * np.sqrt(np.pi) * vol / area ** 1.5)


def initial_tissue(spec):
    """Initial shell of a spec as a Tissue, with short dual junctions flipped.

    Returns (tissue, number of junctions flipped).
    """
    from .initial import spherical_shell
    from .tissue import Tissue, check_invariants
    from .topology import resolve_short_junctions

    m = spec.model
    apical, basal, cell_ptr, cell_verts = spherical_shell(
        m.n_cells, v_lumen=m.resolved_v_lumen(), seed=spec.initial.shell_seed,
        n_starts=spec.initial.thomson_starts)
    tissue = Tissue.from_csr(apical, basal, cell_ptr, cell_verts, v0_cell=m.v0_cell)
    flips = resolve_short_junctions(tissue, spec.initial.min_junction) if spec.initial.min_junction > 0 else 0
    check_invariants(tissue)
    return tissue, flips


def model_rules(spec, flips: int) -> dict[str, str]:
    """The rule choices in force, recorded in every output (MODEL.md)."""
    return {
        "energy": "sum alpha*A_a + beta*A_b + sum_junctions A_l + K_cell*sum (V-V0)^2 + K_lumen*(V_l-v_l)^2 (no 1/2)",
        "faces": "fan of triangles around the vertex mean (mean moves with the vertices)",
        "lumen_volume": "volume enclosed by the apical surface",
        "integrator": "explicit Euler r <- r - dt grad w, mobility 1",
        "protocol": "pre-relaxation (t in [-t_pre, 0], k_T1 = 0) then main phase t in [0, t_max]",
        "initial_shell": (f"dual of the lowest Thomson minimum of {spec.initial.thomson_starts} seeded starts; "
                          f"{flips} junction(s) shorter than {spec.initial.min_junction} flipped"),
        "lumen_rescaling": "Methods Eq. (rescale)" if spec.model.lumen_rescaling else "off",
        "instability": (f"stop when energy/gradient non-finite, dt*|grad| > {spec.protocol.max_step}, "
                        f"or energy rising in over 1/4 of a {spec.protocol.rise_window}-step window"),
    }


class _Recorder:
    """Collects trace rows and snapshots; energy terms come from the kernel's output."""

    def __init__(self, tissue, spec):
        self.tissue = tissue
        self.spec = spec
        self.rows: list[tuple] = []
        self.snapshots: list[dict] = []

    def trace(self, t: float, phase: int) -> float:
        from .energy import tissue_energy

        m = self.spec.model
        w, terms, _ = tissue_energy(self.tissue, m.alpha, m.beta, m.k_cell, m.k_lumen, m.resolved_v_lumen())
        vols = terms["cell_volumes"]
        self.rows.append((t, phase, w, terms["apical"], terms["basal"], terms["lateral"],
                          terms["cell_volume"], terms["lumen_volume"], terms["v_lumen"],
                          float(vols.mean()), float(vols.std()), reduced_volume(self.tissue)))
        return w

    def snapshot(self, t: float) -> None:
        a, b, ptr, verts = self.tissue.to_csr()
        self.snapshots.append(dict(t=t, apical=a, basal=b, cell_ptr=ptr, cell_verts=verts))

    def table(self) -> dict[str, np.ndarray]:
        arr = np.asarray(self.rows, dtype=np.float64).reshape(-1, len(TRACE_COLUMNS))
        out = {name: arr[:, i].copy() for i, name in enumerate(TRACE_COLUMNS)}
        out["phase"] = out["phase"].astype(np.int8)
        return out


def simulate(spec, progress=None) -> SimulationResult:
    """Run one spec: initial shell -> pre-relaxation (k_T1 = 0) -> main phase.

    ``progress(t_done, t_total)`` is called after every compiled chunk.  The run stops
    with status "unstable" (message naming dt) when the energy or the positions stop
    being finite or a vertex would move more than ``protocol.max_step`` in one step.
    """
    import time

    from .kernels import mechanics as mk

    t_start = time.perf_counter()
    m, p, o = spec.model, spec.protocol, spec.output
    v_lumen = m.resolved_v_lumen()
    tissue, flips = initial_tissue(spec)
    rec = _Recorder(tissue, spec)
    buf = tissue.buffers()
    dt = p.dt
    trace_steps = max(1, int(round(o.trace_dt / dt)))
    snap_steps = max(1, int(round(o.snapshot_dt / dt))) if o.snapshot_dt else 0
    phases = [(PHASE_PRE, -p.t_pre, int(round(p.t_pre / dt))), (PHASE_MAIN, 0.0, int(round(p.t_max / dt)))]
    total_steps = sum(n for _, _, n in phases)
    status, message, done = "finished", "", 0
    state = np.array([0.0, np.inf, 0.0])
    reasons = {
        mk.STEP_NONFINITE: "the energy or the gradient became non-finite",
        mk.STEP_TOO_LARGE: f"a vertex would move more than max_step = {p.max_step:g} in one step",
        mk.STEP_ENERGY_RISING: f"the energy kept rising (over a quarter of a {p.rise_window}-step window)",
    }
    rec.trace(phases[0][1], PHASE_PRE)
    if snap_steps:
        rec.snapshot(phases[0][1])
    for phase, t0, n_phase in phases:
        k = 0
        while k < n_phase:
            nxt = min(n_phase, (k // trace_steps + 1) * trace_steps)
            if snap_steps:
                nxt = min(nxt, (k // snap_steps + 1) * snap_steps)
            code = mk.euler_steps(tissue.pos, tissue.n_cells, buf["fptr"], buf["fidx"], buf["fown"],
                                  m.alpha, m.beta, m.k_cell, tissue.v0_cell, m.k_lumen, v_lumen,
                                  dt, nxt - k, p.max_step, p.rise_window, buf["grad"], buf["cell_vol"],
                                  buf["fgeo"], buf["fu"], buf["terms"], state)
            applied = int(state[mk.S_STEPS])
            k += applied
            done += applied
            t = t0 + k * dt
            if code != mk.STEP_OK:
                status = "unstable"
                message = (f"unstable at t = {t:.6g}: {reasons[code]}; dt = {dt:g} is too large for "
                           f"this organoid (explicit Euler needs dt < 2/lambda_max): lower protocol.dt")
                if applied:
                    rec.trace(t, phase)
                break
            if k % trace_steps == 0 or k == n_phase:
                rec.trace(t, phase)
            if snap_steps and (k % snap_steps == 0 or k == n_phase):
                rec.snapshot(t)
            if progress is not None:
                progress(done * dt, total_steps * dt)
        if status != "finished":
            break
    apical, basal, cell_ptr, cell_verts = tissue.to_csr()
    return SimulationResult(
        status=status, message=message, apical=apical, basal=basal, cell_ptr=cell_ptr,
        cell_verts=cell_verts, trace=rec.table(), snapshots=rec.snapshots, steps=done,
        wall_s=time.perf_counter() - t_start, rules=model_rules(spec, flips))
