"""The state of a running simulation and its advance in compiled chunks.

:class:`Integrator` owns everything the compiled loop (``kernels.dynamics.run_steps``)
reads and writes between calls -- the tissue, the rosette table, the previous junction
lengths, the random stream, the clock and the T1 counters -- so that Python only calls
``advance(n)`` for thousands of steps at a time (docs/DESIGN.md "Hot path rules").
With growth, it also owns the growing list and divides the cells the loop returns for
(:meth:`Integrator.divide`).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..kernels import dynamics as kd
from ..kernels import mechanics as mk
from ..kernels import params as kp
from ..kernels import rng
from ..kernels import rosettes as kr
from .rearrange import junction_lengths

STEP_MESSAGES = {
    mk.STEP_NONFINITE: "the energy or the gradient became non-finite",
    mk.STEP_TOO_LARGE: "a vertex would move more than max_step in one step",
    mk.STEP_ENERGY_RISING: "the energy kept rising (over a quarter of the rise window)",
    mk.STEP_T1_STORM: "a T1 storm (more than one T1 per step over the rise window)",
}

#: advance() code (Python only, never the kernel's): the growth target N_c was reached by a division
TARGET_REACHED = 100


@dataclass(frozen=True)
class Growth:
    """Cell growth and division (MODEL.md "Growth and division").

    tau_d: onset time scale (rate 1/tau_d per non-growing cell); tau_g: V0 rises at
    1/tau_g from 1 to 2; target_n_cells: advance() stops (TARGET_REACHED) when a division
    brings N_c to it; rescale_lumen: after each division v_lumen = rescaled_lumen_volume(sum
    V0); k_t1: the unrescaled k_T1^(0) when the active rate follows E(N_c)/E(300) (None: the
    rule's k0 is kept).
    """

    tau_d: float = 2000.0
    tau_g: float = 1.0
    target_n_cells: int = 300
    rescale_lumen: bool = False
    k_t1: float | None = None

    def describe(self) -> str:
        return (f"each non-growing cell starts growing as a Poisson process of rate 1/tau_d = 1/{self.tau_d:g} "
                f"(main phase only; next-event sampling over the total rate, uniform non-growing cell); a "
                f"growing cell's V0 rises at 1/tau_g = 1/{self.tau_g:g} to 2, then it divides (mitotic plane "
                f"joining the midpoints of a random pair of opposite sides, odd n: either nearest pairing "
                f"with probability 1/2; both daughters V0 = 1); a cell in or next to a rosette, or whose "
                f"division would exceed the ring capacity, waits and is retried after each rosette_time; "
                + ("v_lumen rescaled with N_c -> sum V0 after each division; " if self.rescale_lumen else
                   "v_lumen fixed; ")
                + ("k_T1 -> k_T1^(0) E(N_c)/E(300) after each division; " if self.k_t1 is not None else "")
                + f"stop at N_c = {self.target_n_cells}")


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
    length: str = "mean"  # mean: (l_a + l_b)/2; midplane: |m_j - m_k|, m = (a + b)/2; apical: l_a;
    # min: min(l_a, l_b)
    edge_trigger: float = 0.0  # > 0: also a T1 when l_a or l_b < edge_trigger (the fresh junction exempt until
    # both its edges were once longer); 0: off
    resolution: str = "split"  # split: new junction; forces / forces_fastest: the way the forces open, or hold;
    # forces_passive: forces for the rosettes of passive T1s, split for the active ones
    flip_back: str = "decreased"  # decreased: l decreased over the last step; hysteresis: also exempt until
    # once >= dl; refractory: also exempt for refractory_time after it formed
    refractory_time: float = 0.1  # [tau_0], the refractory rule only
    active_on: str = "any"  # any: an active event flips its junction whatever its length; longer_than_dl:
    # an event on a junction shorter than dl is dropped (the Methods' "junctions longer than the threshold")
    collapse: str = "both"  # both: a T1 merges the apical and the basal pair; apical: the apical pair only
    # (the Methods' "the two apical vertices ... are first moved to the average"), the basal pair stays put
    profile: str = "none"  # none | constant | linear | step: k_T1(t) (rate scheme) or sigma(t) (OU scheme)
    k0: float = 0.0  # k_T1^(0), already rescaled with N_c if asked [1/tau_0]
    t_max: float = 0.0  # T of the linear and step profiles (activity.duration, else protocol.t_max)
    activity: str = "rate"  # rate: active T1s at k_T1(t); ou: fluctuating line tensions of s.d. sigma(t)
    sigma0: float = 0.0  # sigma^(0) of the OU scheme [Gamma_l V_cell^(1/3)]
    tau_ou: float = 1.0  # OU correlation time tau [tau_0]
    ou_dt: float = 1e-3  # time between exact OU updates [tau_0]

    @property
    def amplitude(self) -> float:
        """The profile's value at t = 0: k_T1^(0) (rate scheme) or sigma^(0) (OU scheme)."""
        return self.sigma0 if self.activity == "ou" else self.k0

    def level(self, t: float) -> float:
        """k_T1(t) (rate scheme) or sigma(t) (OU scheme): kernels.dynamics.activity_level."""
        return float(kd.activity_level(t, kp.PROFILES[self.profile], self.amplitude, self.t_max))

    def activity_over(self, t: float) -> bool:
        """True when the activity (k_T1, or sigma of the OU scheme) is zero from time t to the
        end of the run (the profile cannot rise again)."""
        if self.profile == "none" or self.amplitude <= 0.0:
            return True
        if self.profile == "linear":
            return t >= self.t_max
        if self.profile == "step":
            return t >= 0.5 * self.t_max
        return False  # constant

    def describe(self) -> str:
        measure = {"mean": "l = (l_a + l_b)/2", "midplane": "l = |m_j - m_k| (midplane vertices m = (a + b)/2)",
                   "apical": "l = l_a (the apical edge)", "min": "l = min(l_a, l_b)"}[self.length]
        exempt = {"hysteresis": ", a fresh junction exempt until it has once been >= dl",
                  "refractory": f", a fresh junction exempt for {self.refractory_time:g} after it formed"}.get(
            self.flip_back, "")
        edge = (f"; also a passive T1 when the apical or basal edge l_a or l_b < {self.edge_trigger:g}, the "
                f"junction a rosette leaves exempt until both its edges have once been longer"
                if self.edge_trigger > 0 else "")
        passive = (f"passive T1 when {measure} < {self.dl:g} and l decreased over the last step{exempt}{edge}"
                   if self.passive else "no passive T1s")
        split_end = (f"split by {self.split_length:g} along the L -> R face-centroid direction perpendicular "
                     f"to the apico-basal axis")
        choice = ("the way with the more negative opening rate dw/ds is taken if that rate is negative"
                  if self.resolution == "forces_fastest" else
                  "the new way is taken if its opening rate dw/ds is negative, else the old way (reverting "
                  "the T1) if its rate is")
        forces_end = (f"the forces decide: the pair is split by {self.split_length:g} in the new and in the old "
                      f"topology (trial); {choice}; else the rosette is held for another {self.rosette_time:g}")
        if self.resolution == "split":
            end = f"then {split_end}"
        elif self.resolution == "forces_passive":
            end = f"then, for a rosette an active T1 began, {split_end}; for one a passive T1 began {forces_end}"
        else:
            end = f"then {forces_end}"
        if self.activity == "ou":
            activity = (f"no active T1s; fluctuating line tensions w_gamma = sum_i gamma_i (l_a,i + l_b,i), each "
                        f"gamma_i an Ornstein-Uhlenbeck process of tau = {self.tau_ou:g} and long-time s.d. "
                        f"sigma(t) (profile {self.profile}, sigma0 = {self.sigma0:g}), drawn from N(0, sigma(0)^2) "
                        f"at t = 0, then the exact transition every {self.ou_dt:g} (sigma at the interval's "
                        f"midpoint); a junction a rosette leaves draws gamma from N(0, sigma(t)^2)")
        else:
            on = ("uniform junction" if self.active_on == "any" else
                  f"uniform junction, an event on a junction with l < {self.dl:g} dropped")
            activity = (f"active T1s as a Poisson process of rate k_T1(t) (profile {self.profile}, "
                        f"k0 = {self.k0:g}, next-event sampling, {on})")
        merged = ("the apical and the basal pair each merged at its midpoint" if self.collapse == "both" else
                  "the apical pair merged at its midpoint, the basal pair left where it is (only the basal "
                  "network reconnected; the junction's lateral face the triangle (a_j, b_k, b_j)), and only the "
                  "apical pair split at the end")
        return (f"threshold scheme: {passive}; {activity}; "
                f"refused if a cell losing a side has 3 sides or a cell is in a rosette; rosette "
                f"(merged 4-fold vertex: {merged}) for {self.rosette_time:g}, {end}")


class Integrator:
    """Overdamped dynamics with T1 transitions of one tissue (in place).

    ``scheme``: "euler" (explicit Euler, the paper's) or "lumen_implicit" (the lumen
    volume term linearly implicit, the rest explicit; kernels.dynamics).
    Raises ValueError for an active rate the next-event sampling cannot draw in bounded
    time (protocol.check_active_rate: at most one active T1 per junction and step).
    """

    def __init__(self, tissue, mechanics: Mechanics, rule: T1Rule, dt: float, seed: int,
                 t0: float = 0.0, max_step: float = 0.5, rise_window: int = 100, scheme: str = "euler",
                 growth: Growth | None = None):
        from .protocol import check_active_rate

        check_active_rate(rule.k0 if rule.activity == "rate" else 0.0, dt, tissue.n_junctions, "k_T1")
        if rule.collapse != "both" and rule.activity != "rate":
            raise ValueError(f"t1.collapse '{rule.collapse}' needs the rate scheme (the OU line tensions assume "
                             f"both pairs collapsed)")
        if tissue.collapse != rule.collapse:  # what the tissue's rosettes merge is the rule's
            if np.any(tissue.in_rosette != 0):
                raise ValueError("the tissue has open rosettes of another collapse rule")
            tissue.collapse = rule.collapse
            tissue.topology_changed()
        self.tissue = tissue
        self.growth = growth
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
        self.edge_exempt = np.zeros(n_e, dtype=np.int8)  # per-edge trigger: every junction of the start armed
        self.gamma = np.zeros(n_e)  # OU line tensions: zero until the main phase draws them
        self.grow_cells = np.zeros(tissue.n_cells, dtype=np.int32)
        self.divide_at = np.full(tissue.n_cells, np.inf)  # nobody grows at the start
        self.work = np.zeros((4, 3))
        self.trial = kr.new_rosette_trial(tissue.rings, tissue.n_sides, tissue.junctions)
        self.rng_state = rng.new_state(seed)
        self.fpar = np.zeros(kp.N_FPAR)
        self.fpar[[kp.F_ALPHA, kp.F_BETA, kp.F_K_CELL, kp.F_K_LUMEN, kp.F_V_LUMEN]] = (
            mechanics.alpha, mechanics.beta, mechanics.k_cell, mechanics.k_lumen, mechanics.v_lumen)
        self.fpar[[kp.F_DT, kp.F_MAX_STEP, kp.F_RISE_WINDOW]] = dt, max_step, rise_window
        self.fpar[[kp.F_DL, kp.F_ROSETTE_TIME, kp.F_SPLIT, kp.F_K0, kp.F_T_MAX, kp.F_REFRACTORY]] = (
            rule.dl, rule.rosette_time, rule.split_length, rule.k0, rule.t_max, rule.refractory_time)
        self.fpar[[kp.F_SIGMA0, kp.F_TAU_OU, kp.F_OU_DT]] = rule.sigma0, rule.tau_ou, rule.ou_dt
        self.fpar[kp.F_EDGE] = rule.edge_trigger
        self.ipar = np.array([int(rule.passive), kp.PROFILES[rule.profile], kp.SCHEMES[scheme],
                              kp.LENGTHS[rule.length], kp.RESOLUTIONS[rule.resolution],
                              kp.FLIP_BACKS[rule.flip_back], int(growth is not None),
                              kp.ACTIVITY_SCHEMES[rule.activity], kp.ACTIVE_ONS[rule.active_on],
                              kp.COLLAPSES[rule.collapse]], dtype=np.int64)
        self.dstate = np.zeros(kp.N_DSTATE)
        self.dstate[kp.D_T] = t0
        self.dstate[kp.D_ENERGY] = np.inf
        self.dstate[kp.D_OU_NEXT] = np.inf  # the OU tensions are drawn at the main phase's first step
        self.dstate[kp.D_TAU] = rng.exponential(self.rng_state)
        if growth is not None:  # drawn after the T1 threshold, and only with growth: other runs keep their stream
            self.fpar[[kp.F_TAU_D, kp.F_TAU_G]] = growth.tau_d, growth.tau_g
            self.dstate[kp.D_GROW_TAU] = rng.exponential(self.rng_state)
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
                            self.free_at, self.edge_exempt, self.gamma, self.grow_cells, self.divide_at, b["fptr"], b["fidx"], b["fown"],
                            b["batches"], self.fpar, self.ipar, self.rng_state,
                            self.dstate, self.counts, b["grad"], b["cell_vol"], b["terms"], self.work, self.trial)

    @property
    def n_growing(self) -> int:
        return int(self.counts[kp.C_N_GROWING])

    def growing_cells(self) -> np.ndarray:
        """The growing cells (a copy of the list, in the loop's order; waiting cells included)."""
        return self.grow_cells[: self.n_growing].copy()

    def advance(self, n_steps: int) -> tuple[int, int]:
        """Run up to ``n_steps`` steps; returns (STEP_* code, steps applied).

        With growth, the compiled loop returns STEP_DIVIDE after a step in which a cell is
        ready; every ready cell is then divided (:meth:`divide`) and the loop goes on, so
        the divisions happen right after the same steps however the run is chunked.
        TARGET_REACHED (with the steps applied so far) when a division brought N_c to the
        growth target."""
        n_steps = int(n_steps)
        done = 0
        while True:
            code = int(kd.run_steps(self.loop_state(), n_steps - done))
            self.buf["n_faces"] = int(self.counts[kp.C_N_FACES])
            done += int(self.dstate[kp.D_STEPS])
            if code != mk.STEP_DIVIDE:
                break
            self.divide_ready()
            if self.tissue.n_cells >= self.growth.target_n_cells:
                code = TARGET_REACHED
                break
            if done >= n_steps:
                code = mk.STEP_OK
                break
        self.dstate[kp.D_STEPS] = done
        return code, done

    def divide_ready(self) -> int:
        """Divide every growing cell whose V0 is 2 and whose ``divide_at`` has come, in the
        order of the growing list (the loop returned for the first of them); stops when the
        growth target is reached.  Returns the number of divisions."""
        n = 0
        t = self.t
        while self.tissue.n_cells < self.growth.target_n_cells:
            cells = self.growing_cells()
            ready = [int(c) for c in cells
                     if self.tissue.v0_cell[c] >= 2.0 and self.divide_at[c] <= t + 0.5 * self.dt]
            if not ready:
                break
            if self.divide(ready[0]) == 0:
                n += 1
        return n

    def divide(self, c: int) -> int:
        """Divide cell c now (division.divide_cell); returns a division.DIVISION_* code.

        The mitotic plane: ``division.opposite_sides`` with two uniforms drawn from the run's
        stream (so reruns are bit-identical).  The tissue is replaced by the divided copy and
        every per-junction and per-cell array is carried across with the DivisionMap: the
        previous lengths, refractory times and the rosette table (its junction rows) by
        junction identity; the two halves of each cut junction and the new junction
        between the daughters are fresh junctions (previous length 0, or the hysteresis
        mark; refractory until t + refractory_time; with the OU scheme a line tension
        drawn from N(0, sigma(t)^2), the others keep theirs); the cell arrays get a row for
        daughter B; neither daughter grows (both V0 = 1).  Buffers and the rosette-trial
        scratch are rebuilt for the new sizes (a division is rare: a few hundred per run,
        each far cheaper than the ~10^5 steps between them), and the next step's energy is
        not compared with this one's (the energy jumps at a division: the rise guard must
        not count it).

        A refused division (division_refusal: the cell or a neighbour in a rosette, or a
        cell at the ring capacity) leaves everything as it is except the two uniforms
        drawn: the cell keeps V0 = 2 and waits -- its ``divide_at`` becomes t +
        rosette_time, so the loop returns for it again one rosette time later (when that
        rosette has resolved or been held), with fresh sides drawn.

        After a division, with ``growth.rescale_lumen`` the preferred lumen volume becomes
        rescaled_lumen_volume(sum of V0), the rescaling equation with N_c replaced by the
        total preferred tissue volume.  Updating it at divisions only (not every step) is
        enough because tau_g << tau_d: sum V0 exceeds N_c only by the growth of the cells
        growing at that moment, about N_c tau_g / tau_d (0.05 at N_c = 100) cell volumes
        on average and at most one per growing cell for at most tau_g, while N_c itself
        moves by one per division, about every tau_d / N_c (7-20) time units; the lumen
        therefore lags the continuous rule by less than one cell's worth, for about tau_g.
        With ``growth.k_t1`` set the active rate becomes k_T1^(0) E(N_c)/E(300) with the
        current junction count E.
        """
        from .division import DIVISION_OK, divide_cell, opposite_sides
        from .protocol import REFERENCE_N_CELLS, n_junctions, rescaled_lumen_volume

        tis = self.tissue
        c = int(c)
        u = (rng.uniform(self.rng_state), rng.uniform(self.rng_state))
        i, j = opposite_sides(int(tis.n_sides[c]), u)
        res = divide_cell(tis, c, i, j)
        if not isinstance(res, tuple):
            self.divide_at[c] = self.t + self.rule.rosette_time
            self.counts[kp.C_DIVISION_WAITS] += 1
            return int(res)
        new, dmap = res
        keep = dmap.junction_map >= 0
        rows = dmap.junction_map[keep]
        fresh_rows = np.concatenate([dmap.halves.ravel(), [dmap.new_junction]])
        n_e = new.n_junctions
        t = self.t
        rule = self.rule

        def per_junction(old, fill):
            out = np.empty((n_e,) + old.shape[1:], dtype=old.dtype)
            out[rows] = old[keep]
            out[fresh_rows] = fill
            return out

        self.prev_len = per_junction(self.prev_len, kp.EXEMPT if rule.flip_back == "hysteresis" else 0.0)
        self.free_at = per_junction(self.free_at, t + rule.refractory_time if rule.flip_back == "refractory"
                                    else -np.inf)
        self.edge_exempt = per_junction(self.edge_exempt, 1)  # the daughters' fresh junctions: exempt
        self.gamma = per_junction(self.gamma, 0.0)
        self._fresh_line_tensions(np.sort(fresh_rows))
        n_ros = self.n_rosettes
        ros_e = np.zeros(n_e, dtype=np.int32)
        ros_e[:n_ros] = dmap.junction_map[self.ros_e[:n_ros]]
        if np.any(ros_e[:n_ros] < 0):
            raise RuntimeError("a division cut a junction of an open rosette (division_refusal should refuse it)")
        ros_cells = np.zeros((n_e, 4), dtype=np.int32)
        ros_cells[:n_ros] = self.ros_cells[:n_ros]
        ros_t = np.zeros(n_e)
        ros_t[:n_ros] = self.ros_t[:n_ros]
        self.ros_e, self.ros_cells, self.ros_t = ros_e, ros_cells, ros_t
        self.cell_ros = np.append(self.cell_ros, 0).astype(np.int32)
        listed = [int(x) for x in self.growing_cells() if x != c]
        self.grow_cells = np.zeros(new.n_cells, dtype=np.int32)
        self.grow_cells[: len(listed)] = listed
        self.counts[kp.C_N_GROWING] = len(listed)
        self.divide_at = np.append(self.divide_at, np.inf)
        self.divide_at[c] = np.inf
        self.tissue = new
        slack = self.buf["batches"].size_slack.copy()  # the dead lanes the run's topology changes needed
        self.buf = new.buffers()
        if not np.array_equal(self.buf["batches"].size_slack, slack):
            self.buf["batches"].size_slack[:] = slack
            new.topology_changed()
            self.buf = new.buffers()
        self.counts[kp.C_N_FACES] = self.buf["n_faces"]
        self.trial = kr.new_rosette_trial(new.rings, new.n_sides, new.junctions)
        self.dstate[kp.D_ENERGY] = np.inf  # the energy jumps at a division: no rise comparison
        self.counts[kp.C_DIVISIONS] += 1
        g = self.growth
        if g is not None and g.rescale_lumen:
            v = rescaled_lumen_volume(float(new.v0_cell.sum()))
            self.fpar[kp.F_V_LUMEN] = v
            self.mechanics = replace(self.mechanics, v_lumen=v)
        if g is not None and g.k_t1 is not None:
            k0 = g.k_t1 * new.n_junctions / n_junctions(REFERENCE_N_CELLS)
            self.fpar[kp.F_K0] = k0
            self.rule = replace(rule, k0=k0)
        return DIVISION_OK

    def _fresh_line_tensions(self, junctions) -> None:
        """OU scheme, once its tensions are drawn: each of ``junctions`` (new junctions, in
        this order) draws its tension from N(0, sigma(t)^2), as the loop does for the
        junction a rosette leaves.  Nothing otherwise."""
        if self.rule.activity != "ou" or self.dstate[kp.D_OU_NEXT] == np.inf:
            return
        sigma = self.rule.level(self.t)
        for e in junctions:
            kd.draw_line_tensions(self.gamma, int(e), int(e) + 1, sigma, self.rng_state)

    def resolved_csr(self):
        """(apical, basal, cell_ptr, cell_verts) of the current shape with every open rosette
        split, computed on copies: the run itself is not touched (for snapshots)."""
        from .tissue import Tissue

        tis = self.tissue
        if not self.n_rosettes:
            return tis.to_csr()
        copy = Tissue(tis.pos.copy(), tis.rings.copy(), tis.n_sides.copy(), tis.junctions.copy(),
                      tis.v0_cell.copy(), tis.alias.copy(), tis.in_rosette.copy(), tis.face_centre, tis.collapse)
        kr.resolve_all(copy.pos, copy.n_verts, copy.rings, copy.n_sides, copy.junctions, copy.alias,
                       copy.in_rosette, self.cell_ros.copy(), self.ros_e.copy(), self.ros_cells.copy(),
                       self.ros_t.copy(), self.counts.copy(), self.rule.split_length, np.zeros((4, 3)),
                       self.prev_len.copy(), tis.collapses_basal)
        return copy.to_csr()

    def resolve_rosettes(self) -> None:
        """Split every open rosette now (used at the end of a run) and rebuild the faces."""
        tis = self.tissue
        fresh = self.ros_e[: self.n_rosettes].copy()
        if self.n_rosettes:
            kr.resolve_all(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.alias,
                           tis.in_rosette, self.cell_ros, self.ros_e, self.ros_cells, self.ros_t,
                           self.counts, self.rule.split_length, self.work, self.prev_len,
                           tis.collapses_basal)
            self._fresh_line_tensions(fresh)
            tis.topology_changed()
            self.buf = tis.buffers()
            self.counts[kp.C_N_FACES] = self.buf["n_faces"]

    def t1_counts(self) -> dict[str, int]:
        c = self.counts
        return {"t1_passive": int(c[kp.C_PASSIVE]), "t1_active": int(c[kp.C_ACTIVE]),
                "t1_refused": int(c[kp.C_REFUSED]), "t1_active_lost": int(c[kp.C_ACTIVE_LOST]),
                "n_rosettes": int(c[kp.C_N_ROSETTES]), "t1_held": int(c[kp.C_HELD]),
                "t1_reverted": int(c[kp.C_REVERTED]), "t1_active_short": int(c[kp.C_ACTIVE_SHORT]),
                "face_rebuilds": int(c[kp.C_FACE_REBUILDS])}

    def growth_counts(self) -> dict[str, int]:
        c = self.counts
        return {"n_cells": self.tissue.n_cells, "n_growing": int(c[kp.C_N_GROWING]),
                "growth_onsets": int(c[kp.C_ONSETS]), "divisions": int(c[kp.C_DIVISIONS]),
                "division_waits": int(c[kp.C_DIVISION_WAITS])}
