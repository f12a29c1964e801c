"""The state of a running simulation and its advance in compiled chunks.

:class:`Integrator` owns everything the compiled loop (``kernels.dynamics.run_steps``)
reads and writes between calls -- the tissue, the rosette table, the previous junction
lengths, the random stream, the clock and the T1 counters -- so that Python only calls
``advance(n)`` for thousands of steps at a time (docs/DESIGN.md "Hot path rules").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kernels import dynamics as kd
from .kernels import mechanics as mk
from .kernels import params as kp
from .kernels import rng
from .kernels import rosettes as kr
from .rearrange import junction_lengths

STEP_MESSAGES = {
    mk.STEP_NONFINITE: "the energy or the gradient became non-finite",
    mk.STEP_TOO_LARGE: "a vertex would move more than max_step in one step",
    mk.STEP_ENERGY_RISING: "the energy kept rising (over a quarter of the rise window)",
    mk.STEP_T1_STORM: "a T1 storm (more than one T1 per step over the rise window)",
}


@dataclass(frozen=True)
class Mechanics:
    """Parameters of the energy (MODEL.md "Energy")."""

    alpha: float
    beta: float
    k_cell: float = 100.0
    k_lumen: float = 100.0
    v_lumen: float = 100.0


@dataclass(frozen=True)
class T1Rule:
    """Threshold T1 scheme (MODEL.md "T1 transitions")."""

    passive: bool = True
    dl: float = 0.15
    rosette_time: float = 2e-3
    split_length: float = 5e-4
    length: str = "mean"  # mean: (l_a + l_b)/2; midplane: |m_j - m_k|, m = (a + b)/2
    resolution: str = "split"  # split: new junction; forces / forces_fastest: the way the forces open, or hold
    flip_back: str = "decreased"  # decreased: l decreased over the last step; hysteresis: also exempt until
    # once >= dl; refractory: also exempt for refractory_time after it formed
    refractory_time: float = 0.1  # [tau_0], the refractory rule only
    profile: str = "none"  # none | constant | linear | step
    k0: float = 0.0  # k_T1^(0), already rescaled with N_c if asked [1/tau_0]
    t_max: float = 0.0  # length of the main phase, for the linear and step profiles

    def activity_over(self, t: float) -> bool:
        """True when k_T1 is zero from time t to the end of the run (the profile cannot rise again)."""
        if self.profile == "none" or self.k0 <= 0.0:
            return True
        if self.profile == "linear":
            return t >= self.t_max
        if self.profile == "step":
            return t >= 0.5 * self.t_max
        return False  # constant

    def describe(self) -> str:
        measure = ("l = (l_a + l_b)/2" if self.length == "mean"
                   else "l = |m_j - m_k| (midplane vertices m = (a + b)/2)")
        exempt = {"hysteresis": ", a fresh junction exempt until it has once been >= dl",
                  "refractory": f", a fresh junction exempt for {self.refractory_time:g} after it formed"}.get(
            self.flip_back, "")
        passive = (f"passive T1 when {measure} < {self.dl:g} and l decreased over the last step{exempt}"
                   if self.passive else "no passive T1s")
        if self.resolution == "split":
            end = (f"then split by {self.split_length:g} along the L -> R face-centroid direction perpendicular "
                   f"to the apico-basal axis")
        else:
            choice = ("the way with the more negative opening rate dw/ds is taken if that rate is negative"
                      if self.resolution == "forces_fastest" else
                      "the new way is taken if its opening rate dw/ds is negative, else the old way (reverting "
                      "the T1) if its rate is")
            end = (f"then the forces decide: the pair is split by {self.split_length:g} in the new and in the old "
                   f"topology (trial); {choice}; else the rosette is held for another {self.rosette_time:g}")
        return (f"threshold scheme: {passive}; active T1s as a Poisson process of rate k_T1(t) "
                f"(profile {self.profile}, k0 = {self.k0:g}, next-event sampling, uniform junction); "
                f"refused if a cell losing a side has 3 sides or a cell is in a rosette; rosette "
                f"(merged 4-fold vertex) for {self.rosette_time:g}, {end}")


class Integrator:
    """Overdamped dynamics with T1 transitions of one tissue (in place).

    ``scheme``: "euler" (explicit Euler, the paper's) or "lumen_implicit" (the lumen
    volume term linearly implicit, the rest explicit; kernels.dynamics).
    """

    def __init__(self, tissue, mechanics: Mechanics, rule: T1Rule, dt: float, seed: int,
                 t0: float = 0.0, max_step: float = 0.5, rise_window: int = 100, scheme: str = "euler"):
        self.tissue = tissue
        self.mechanics = mechanics
        self.rule = rule
        self.dt = dt
        b = tissue.buffers()
        self.buf = b
        n_e = tissue.n_junctions
        self.cell_ros = np.zeros(tissue.n_cells, dtype=np.int32)
        self.ros_e = np.zeros(n_e, dtype=np.int32)
        self.ros_cells = np.zeros((n_e, 4), dtype=np.int32)
        self.ros_t = np.zeros(n_e)
        self.prev_len = junction_lengths(tissue, rule.length)
        self.free_at = np.full(n_e, -np.inf)  # refractory rule: no junction of the start is fresh
        self.work = np.zeros((4, 3))
        self.trial = kr.new_rosette_trial(tissue.rings, tissue.n_sides, tissue.junctions)
        self.rng_state = rng.new_state(seed)
        self.fpar = np.zeros(kp.N_FPAR)
        self.fpar[[kp.F_ALPHA, kp.F_BETA, kp.F_K_CELL, kp.F_K_LUMEN, kp.F_V_LUMEN]] = (
            mechanics.alpha, mechanics.beta, mechanics.k_cell, mechanics.k_lumen, mechanics.v_lumen)
        self.fpar[[kp.F_DT, kp.F_MAX_STEP, kp.F_RISE_WINDOW]] = dt, max_step, rise_window
        self.fpar[[kp.F_DL, kp.F_ROSETTE_TIME, kp.F_SPLIT, kp.F_K0, kp.F_T_MAX, kp.F_REFRACTORY]] = (
            rule.dl, rule.rosette_time, rule.split_length, rule.k0, rule.t_max, rule.refractory_time)
        self.ipar = np.array([int(rule.passive), kp.PROFILES[rule.profile], kp.SCHEMES[scheme],
                              kp.LENGTHS[rule.length], kp.RESOLUTIONS[rule.resolution],
                              kp.FLIP_BACKS[rule.flip_back]], dtype=np.int64)
        self.dstate = np.zeros(kp.N_DSTATE)
        self.dstate[kp.D_T] = t0
        self.dstate[kp.D_ENERGY] = np.inf
        self.dstate[kp.D_TAU] = rng.exponential(self.rng_state)
        self.counts = np.zeros(kp.N_COUNTS, dtype=np.int64)
        self.counts[kp.C_N_FACES] = b["n_faces"]

    @property
    def t(self) -> float:
        return float(self.dstate[kp.D_T])

    @property
    def n_rosettes(self) -> int:
        return int(self.counts[kp.C_N_ROSETTES])

    def loop_state(self) -> kd.LoopState:
        """The :class:`kernels.dynamics.LoopState` of this integrator (its arrays, not copies)."""
        tis, b = self.tissue, self.buf
        return kd.LoopState(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.v0_cell, tis.alias,
                            tis.in_rosette, self.cell_ros, self.ros_e, self.ros_cells, self.ros_t, self.prev_len,
                            self.free_at, b["fptr"], b["fidx"], b["fown"], b["batches"], self.fpar, self.ipar, self.rng_state,
                            self.dstate, self.counts, b["grad"], b["cell_vol"], b["terms"], self.work, self.trial)

    def advance(self, n_steps: int) -> tuple[int, int]:
        """Run up to ``n_steps`` steps; returns (STEP_* code, steps applied)."""
        code = kd.run_steps(self.loop_state(), int(n_steps))
        self.buf["n_faces"] = int(self.counts[kp.C_N_FACES])
        return int(code), int(self.dstate[kp.D_STEPS])

    def resolved_csr(self):
        """(apical, basal, cell_ptr, cell_verts) of the current shape with every open rosette
        split, computed on copies: the run itself is not touched (for snapshots)."""
        from .tissue import Tissue

        tis = self.tissue
        if not self.n_rosettes:
            return tis.to_csr()
        copy = Tissue(tis.pos.copy(), tis.rings.copy(), tis.n_sides.copy(), tis.junctions.copy(),
                      tis.v0_cell.copy(), tis.alias.copy(), tis.in_rosette.copy())
        kr.resolve_all(copy.pos, copy.n_verts, copy.rings, copy.n_sides, copy.junctions, copy.alias,
                       copy.in_rosette, self.cell_ros.copy(), self.ros_e.copy(), self.ros_cells.copy(),
                       self.ros_t.copy(), self.counts.copy(), self.rule.split_length, np.zeros((4, 3)),
                       self.prev_len.copy())
        return copy.to_csr()

    def resolve_rosettes(self) -> None:
        """Split every open rosette now (used at the end of a run) and rebuild the faces."""
        tis = self.tissue
        if self.n_rosettes:
            kr.resolve_all(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.alias,
                           tis.in_rosette, self.cell_ros, self.ros_e, self.ros_cells, self.ros_t,
                           self.counts, self.rule.split_length, self.work, self.prev_len)
            tis.topology_changed()
            self.buf = tis.buffers()
            self.counts[kp.C_N_FACES] = self.buf["n_faces"]

    def t1_counts(self) -> dict[str, int]:
        c = self.counts
        return {"t1_passive": int(c[kp.C_PASSIVE]), "t1_active": int(c[kp.C_ACTIVE]),
                "t1_refused": int(c[kp.C_REFUSED]), "t1_active_lost": int(c[kp.C_ACTIVE_LOST]),
                "n_rosettes": int(c[kp.C_N_ROSETTES]), "t1_held": int(c[kp.C_HELD]),
                "t1_reverted": int(c[kp.C_REVERTED])}
