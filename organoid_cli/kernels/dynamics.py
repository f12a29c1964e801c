"""The compiled time loop: Euler steps + T1 transitions with rosettes (Numba only).

One call advances ``n_steps`` steps without returning to Python.  Each step
(MODEL.md "Dynamics", "T1 transitions"):

0. with the OU activity scheme (``ipar[I_ACTIVITY]``, MODEL.md "OU line-tension
   scheme"), in the main phase: at its first step every junction's line tension is drawn
   from the stationary law N(0, sigma(0)^2); then every ``ou_dt`` (a time, so the
   statistics do not depend on dt) the exact OU transition over ou_dt with sigma at the
   interval's midpoint (``ou_update``), and the energy the rise test compares the next
   step with is corrected by what the new tensions alone change; a junction that a
   rosette leaves (a new junction) draws a fresh tension from N(0, sigma(t)^2); there are
   no active T1s in this scheme (the passive threshold, dl = 0.01 in the paper, makes
   the T1s);
1. energy and exact gradient (``mechanics.energy_gradient``) on the face list, with the OU
   scheme including the line-tension term w_gamma = sum gamma_i (l_a,i + l_b,i) (each
   junction's tension sits on its lateral quad in the batches: ``faces.set_line_tensions``
   after every change of gamma or of the face list);
2. stability checks -- the step is refused, not applied, when the energy or gradient is
   not finite, when a vertex would move more than ``max_step``, or when the energy keeps
   rising: a stable explicit-Euler step never raises the energy of a gradient flow, so
   steps with w > w_prev + 1e-6 |w_prev| are counted in a leaky window of
   ``rise_window`` steps (r <- r (1 - 1/N) + 1 per rise; the step right after a topology
   change is not compared) and the run stops when r > N/4.  The tolerance is well above
   the chatter of the energy at a kink: a fan triangle whose area |m| sits at zero (a face
   folded so that its vertex mean lies on the line of an edge) makes descent overshoot by
   O(dt) and the energy rise by ~1e-8 relative in about a quarter of the steps, which is
   not an instability; an unstable mode grows past 1e-6 within tens of steps.  Then
   r <- r - dt grad w (a collapsed pair moves as one vertex: its partner is copied onto it);
   with the ``lumen_implicit`` scheme the lumen term is linearly implicit instead,
   r <- r - dt (I + 2 K_L dt a a^T)^-1 grad w, a = dV_lumen/dr (Sherman--Morrison, O(V));
   the checks above look at grad w itself, which bounds the step from above;
3. t <- t + dt; rosettes older than ``rosette_time`` are resolved: the pair is split by
   ``split_length`` along the direction from cell L's face centroid to cell R's (L, R:
   the cells that lost a side), perpendicular to the local apico-basal axis (or, with
   the ``forces`` rules, the way the forces open, ``rosettes.rosette_decision``; with
   ``forces_passive`` only for a rosette a passive T1 began, ``in_rosette`` =
   ROSETTE_PASSIVE);
4. passive T1s: every junction not in a rosette with l = (l_a + l_b)/2 < dl (or, with
   the ``midplane`` length, l = |m_j - m_k| with m = (a + b)/2; ``apical``, l = l_a;
   ``min``, l = min(l_a, l_b): ``ipar[I_LENGTH]``) whose length
   decreased over the last step (the rule against flip-flop: a fresh junction that the
   forces open survives, one they close flips back; with the ``hysteresis`` rule a fresh
   junction is moreover exempt until it has once been longer than dl, with the
   ``refractory`` rule for ``refractory_time`` after it formed); a length l >= dl is
   remembered as infinitely long, which decides the next step's "decreased" test the same
   way, and a junction is not measured at all while the vertex moves since it was last
   measured cannot have brought it below dl (the drift bound in ``run_steps``: exact, the
   same T1s to the bit).  With the per-edge trigger
   (``fpar[F_EDGE]`` = t1.edge_trigger > 0) a junction whose apical or basal edge is
   shorter than it starts a T1 whatever l, before the test above; the junction a rosette
   leaves is exempt from it (``edge_exempt``) until both of its edges have once been
   longer than the trigger;
5. active T1s: a Poisson process of total rate k_T1(t) (per unit time) drawn by
   next-event sampling -- the integrated rate is compared with an Exp(1) threshold,
   and each event picks a uniformly random junction, which is the same as a probability
   k_T1 dt / E per junction and step without a random number per junction; with
   ``ipar[I_ACTIVE_ON]`` = ACTIVE_ON_LONGER an event whose junction (not in a rosette) is
   shorter than dl, by the passive threshold's length measure, is dropped
   (``counts[C_ACTIVE_SHORT]``), so that only junctions at least dl long flip actively,
   each with probability k_T1 dt / E, as the Methods state;
6. after every topology change (each T1 start, rosette resolution or revert, force trial)
   the faces it touches are updated in place in the batches
   (``face_update.refresh_faces``: the polygons of its four cells and the lateral faces of
   the junctions at its two vertices, moved between dead lanes); only when a group has no
   dead lane left or a row no room are the batches rebuilt, counted in
   ``counts[C_FACE_REBUILDS]`` (no allocation either way); the plain face list (fptr,
   fidx, fown) is rebuilt once at the end of a call that changed the topology;
7. growth (``ipar[I_GROWTH]``, MODEL.md "Growth and division"): the V0 of every cell in
   the growing list rises by dt/tau_g (to 2 at most; the step that brings it within half
   an increment of 2 sets it to 2), and the energy the rise test compares the next step
   with is corrected by what that rise alone changes (K_cell [(V - V0')^2 - (V - V0)^2]
   at this step's start), so that a growing cell does not look like an instability;
   then, in the main phase (t >= 0), growth onsets: a Poisson process of total rate
   (non-growing cells)/tau_d, drawn by next-event sampling on the run's stream like the active T1s, each onset a uniformly random non-growing
   cell (drawn uniformly over all cells and redrawn while it is growing: exact, about one
   draw per onset) appended to the list with V0 = 1.  The loop costs O(growing cells)
   per step, never O(N_c).  After the step, the first cell of the list with V0 = 2
   whose ``divide_at`` has come is put in ``counts[C_DIVIDE_CELL]`` and the loop returns
   STEP_DIVIDE (not an instability): the division is Python's (dynamics.Integrator).

A T1 on junction e = (j, k, L, R) (``t1.t1_swap``; the rosettes are kernels.rosettes) is refused when L or R has 3
sides or when one of the four cells is in a rosette.  Otherwise the apical pair and the
basal pair move to their midpoints and collapse: ``alias[k] = j`` and the junction's
quad is dropped from the face list, so the four cells share one true 4-fold vertex for
``rosette_time`` and energy and gradient stay exact.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from . import face_update as ku
from . import faces as kf
from . import mechanics as mk
from . import rng
from . import t1 as kt
from .params import (
    ACTIVE_ON_LONGER, ACTIVITY_OU, COLLAPSE_BOTH, I_COLLAPSE, C_ACTIVE, C_ACTIVE_LOST, C_ACTIVE_SHORT, C_DIVIDE_CELL, C_FACE_REBUILDS, C_HELD, C_N_FACES, C_N_GROWING, C_N_ROSETTES, C_ONSETS,
    C_PASSIVE, C_REFUSED, C_REVERTED, D_ENERGY, D_GROW_LAMBDA, D_GROW_TAU, D_LAMBDA, D_RISING,
    D_STEPS, D_T, D_T1_RATE, D_TAU, EXEMPT, FLIP_BACK_HYSTERESIS, FLIP_BACK_REFRACTORY, F_ALPHA,
    F_BETA, F_DL, F_DT, F_K0, F_K_CELL, F_K_LUMEN, F_MAX_STEP, F_REFRACTORY, F_RISE_WINDOW,
    F_ROSETTE_TIME, F_SPLIT, F_TAU_D, F_TAU_G, F_T_MAX, F_V_LUMEN, I_ACTIVE_ON, I_FLIP_BACK, I_GROWTH, I_LENGTH,
    I_PASSIVE, I_PROFILE, I_RESOLUTION, I_SCHEME, LENGTH_APICAL, LENGTH_MEAN, LENGTH_MIDPLANE, PROFILE_CONSTANT,
    PROFILE_LINEAR, F_EDGE,
    PROFILE_NONE, RESOLUTION_FORCES, RESOLUTION_FORCES_FASTEST, RESOLUTION_FORCES_PASSIVE, ROSETTE_ACTIVE,
    ROSETTE_PASSIVE, SCHEME_LUMEN_IMPLICIT, D_OU_NEXT, F_OU_DT, F_SIGMA0, F_TAU_OU, I_ACTIVITY,
)
from .rosettes import (
    DECIDE_HOLD, DECIDE_REVERT, DECIDE_SPLIT, RosetteTrial, resolve_rosette, revert_rosette, rosette_decision,
    start_rosette,
)


@njit(cache=True)
def activity_level(t, profile, amplitude, t_max):
    """The activity profile of the main phase (t >= 0), zero before it (t < 0): the active
    T1 rate k_T1(t) [1/tau_0] of the rate scheme (amplitude k_T1^(0)) or the line-tension
    s.d. sigma(t) [Gamma_l V_cell^(1/3)] of the OU scheme (amplitude sigma^(0)).

    linear: amplitude (t_max - t)/t_max;  step: amplitude for t < t_max/2, then 0;
    constant: amplitude.
    """
    if t < 0.0 or profile == PROFILE_NONE:
        return 0.0
    if profile == PROFILE_CONSTANT:
        return amplitude
    if profile == PROFILE_LINEAR:
        return max(0.0, amplitude * (t_max - t) / t_max) if t_max > 0.0 else 0.0
    return amplitude if t < 0.5 * t_max else 0.0


@njit(cache=True)
def draw_line_tensions(gamma, first, last, sigma, rng_state):
    """gamma[first:last] <- sigma N(0, 1): the stationary law of the OU process at s.d.
    sigma (the start of the main phase, a fresh junction); pairs of normals, in order."""
    e = first
    while e < last:
        z1, z2 = rng.normal_pair(rng_state)
        gamma[e] = sigma * z1
        if e + 1 < last:
            gamma[e + 1] = sigma * z2
        e += 2


@njit(cache=True, fastmath=mk.FASTMATH, error_model="numpy")
def ou_update(gamma, interval, tau, sigma, rng_state, pos, n_verts, junctions):
    """The exact Ornstein--Uhlenbeck transition of every junction's line tension over
    ``interval`` (d gamma = -gamma/tau dt + xi, <xi xi'> = (2 sigma^2/tau) delta):

        gamma <- gamma e^(-interval/tau) + sigma sqrt(1 - e^(-2 interval/tau)) N(0, 1),

    exact in law for any interval at constant sigma (sigma passed at the interval's
    midpoint for a varying profile).  Returns sum_i (gamma_new - gamma_old)(l_a + l_b) at
    ``pos``: what the update alone changes in w_gamma (the rise test compares with it)."""
    decay = np.exp(-interval / tau)
    kick = sigma * np.sqrt(1.0 - decay * decay)
    dw = 0.0
    n = gamma.shape[0]
    e = 0
    while e < n:
        if kick > 0.0:
            z1, z2 = rng.normal_pair(rng_state)
        else:
            z1 = 0.0
            z2 = 0.0
        for q in range(2):
            if e + q >= n:
                break
            g_old = gamma[e + q]
            g = g_old * decay + kick * (z1 if q == 0 else z2)
            gamma[e + q] = g
            la2, lb2 = kt.junction_squared_lengths(pos, n_verts, junctions[e + q, 0], junctions[e + q, 1])
            dw += (g - g_old) * (np.sqrt(la2) + np.sqrt(lb2))
        e += 2
    return dw


class LoopState(NamedTuple):
    """Everything the compiled time loop reads and writes, in one record (built by
    ``dynamics.Integrator``; arrays are shared, not copied).  Adding per-cell or
    per-junction state to the loop is one field here."""

    # tissue (organoid_cli.model.tissue)
    pos: np.ndarray         # (2V, 3) float64: apical rows 0..V-1, basal rows V..2V-1
    n_verts: int            # V
    rings: np.ndarray       # (Nc, MAX_SIDES) int32
    n_sides: np.ndarray     # (Nc,) int32
    junctions: np.ndarray   # (E, 4) int32: (j, k, left, right)
    v0_cell: np.ndarray     # (Nc,) float64 preferred cell volumes
    alias: np.ndarray       # (V,) int32: representative vertex (collapsed partners of rosettes)
    in_rosette: np.ndarray  # (E,) int8: 1 for a junction collapsed in a rosette
    # rosette table and the T1 rule's memory
    cell_ros: np.ndarray    # (Nc,) int32: open rosettes each cell is in
    ros_e: np.ndarray       # (E,) int32: junction of rosette r
    ros_cells: np.ndarray   # (E, 4) int32: (L, R, C, D) of rosette r
    ros_t: np.ndarray       # (E,) float64: time rosette r is due
    prev_len: np.ndarray    # (E,) float64: junction length at the previous step (passive rule)
    free_at: np.ndarray     # (E,) float64: time from which a fresh junction may flip passively (refractory rule)
    edge_exempt: np.ndarray  # (E,) int8: 1 while a fresh junction is exempt from the per-edge trigger
    gamma: np.ndarray       # (E,) float64: line tension of each junction (the OU scheme; zeros otherwise)
    # growth (ipar[I_GROWTH]); the list is short (about N_c tau_g / tau_d cells plus waiting ones)
    grow_cells: np.ndarray  # (Nc,) int32: the growing cells, first counts[C_N_GROWING] entries
    divide_at: np.ndarray   # (Nc,) float64: +inf not growing; -inf growing (offered for division as soon
    #                         as V0 = 2); finite: a waiting cell, offered again from that time
    # face list and its batches (kernels.mechanics)
    fptr: np.ndarray
    fidx: np.ndarray
    fown: np.ndarray
    batches: kf.FaceBatches
    # parameters (F_* and I_* index tables above)
    fpar: np.ndarray        # (N_FPAR,) float64
    ipar: np.ndarray        # (N_IPAR,) int64
    # clock, counters and the random stream, kept between calls
    rng_state: np.ndarray   # xoshiro256** state (kernels.rng)
    dstate: np.ndarray      # (N_DSTATE,) float64: D_* table
    counts: np.ndarray      # (N_COUNTS,) int64: C_* table
    # scratch
    grad: np.ndarray        # (2V, 3) float64
    cell_vol: np.ndarray    # (Nc,) float64
    terms: np.ndarray       # (mechanics.N_TERMS,) float64
    work: np.ndarray        # (4, 3) float64
    trial: RosetteTrial     # scratch of t1.resolution forces


#: share of a junction's margin l - dl that the vertices may move before the passive scan
#: measures it again (run_steps; below 1 against rounding)
RECHECK_SAFETY = 0.99
#: smallest drift counted per step [V_cell^(1/3)]: with the drift rebased below 1, every
#: increment is then at least 4000 ulps of the sum, so the sum never loses a step's move
DRIFT_FLOOR = 1e-12


@njit(cache=True, inline="always")
def _recheck_incident(junctions, recheck, j, k):
    """Have the passive scan measure every junction at vertex j or k (a topology change
    moved them, or gave the junction new ends) at its next pass: O(E), per change."""
    for e in range(junctions.shape[0]):
        a = junctions[e, 0]
        b = junctions[e, 1]
        if a == j or a == k or b == j or b == k:
            recheck[e] = -1.0


@njit(cache=True, inline="always")
def _largest_row2(grad, n_rows):
    """max over the first ``n_rows`` rows r of |grad_r|^2."""
    m = 0.0
    for r in range(n_rows):
        m = max(m, grad[r, 0] * grad[r, 0] + grad[r, 1] * grad[r, 1] + grad[r, 2] * grad[r, 2])
    return m


@njit(cache=True, fastmath=mk.FASTMATH, error_model="numpy")
def run_steps(st, n_steps):
    """Advance the :class:`LoopState` ``st`` by ``n_steps`` steps (see the module
    docstring); returns a mechanics.STEP_* code.

    ``dstate`` carries (t, last energy, leaky rise count, integrated active rate since the
    last event, next Exp(1) threshold, steps applied in this call, leaky T1 count);
    ``counts`` the T1 counters, the number of open rosettes and of faces (and, with growth,
    the growth onset process's (integrated rate, threshold) and the growing list's
    length, the onsets and the cell to divide).  A refused step is not applied; the step
    after which STEP_DIVIDE is returned is applied and counted.  Besides the mechanical
    checks, a T1 storm -- more than one T1 per step averaged over the rise window, the signature of an organoid shaken by an unstable
    mode (a paper run at k_T1 = 200 makes about 0.1 per step) -- stops the run with
    STEP_T1_STORM after the step that crossed the limit.
    """
    pos, n_verts, rings, n_sides, junctions = st.pos, st.n_verts, st.rings, st.n_sides, st.junctions
    v0_cell, alias, in_rosette = st.v0_cell, st.alias, st.in_rosette
    cell_ros, ros_e, ros_cells, ros_t, prev_len = st.cell_ros, st.ros_e, st.ros_cells, st.ros_t, st.prev_len
    free_at, edge_exempt, gamma = st.free_at, st.edge_exempt, st.gamma
    grow_cells, divide_at = st.grow_cells, st.divide_at
    fptr, fidx, fown, batches = st.fptr, st.fidx, st.fown, st.batches
    fpar, ipar, rng_state, dstate, counts = st.fpar, st.ipar, st.rng_state, st.dstate, st.counts
    grad, cell_vol, terms, work, trial = st.grad, st.cell_vol, st.terms, st.work, st.trial
    n_cells = n_sides.shape[0]
    n_junctions = junctions.shape[0]
    alpha = fpar[F_ALPHA]
    beta = fpar[F_BETA]
    k_cell = fpar[F_K_CELL]
    k_lumen = fpar[F_K_LUMEN]
    v_lumen = fpar[F_V_LUMEN]
    dt = fpar[F_DT]
    lim = (fpar[F_MAX_STEP] / dt) ** 2
    leak = 1.0 - 1.0 / fpar[F_RISE_WINDOW]
    rise_limit = 0.25 * fpar[F_RISE_WINDOW]
    dl = fpar[F_DL]
    dl2x4 = 4.0 * dl * dl
    rosette_time = fpar[F_ROSETTE_TIME]
    split = fpar[F_SPLIT]
    passive = ipar[I_PASSIVE] != 0
    profile = ipar[I_PROFILE]
    lumen_implicit = ipar[I_SCHEME] == SCHEME_LUMEN_IMPLICIT
    length_mode = ipar[I_LENGTH]
    edge2 = fpar[F_EDGE] * fpar[F_EDGE]
    edge_on = edge2 > 0.0
    by_forces = ipar[I_RESOLUTION] == RESOLUTION_FORCES or ipar[I_RESOLUTION] == RESOLUTION_FORCES_FASTEST
    passive_by_forces = ipar[I_RESOLUTION] == RESOLUTION_FORCES_PASSIVE
    fastest = ipar[I_RESOLUTION] == RESOLUTION_FORCES_FASTEST
    active_longer = ipar[I_ACTIVE_ON] == ACTIVE_ON_LONGER
    collapse_basal = ipar[I_COLLAPSE] == COLLAPSE_BOTH
    hysteresis = ipar[I_FLIP_BACK] == FLIP_BACK_HYSTERESIS
    refractory = ipar[I_FLIP_BACK] == FLIP_BACK_REFRACTORY
    t_refractory = fpar[F_REFRACTORY]
    fresh = EXEMPT if hysteresis else 0.0
    dl2 = dl * dl
    c_lumen = 2.0 * k_lumen * dt
    k0 = fpar[F_K0]
    t_max = fpar[F_T_MAX]
    t = dstate[D_T]
    w_prev = dstate[D_ENERGY]
    rising = dstate[D_RISING]
    lam = dstate[D_LAMBDA]
    tau = dstate[D_TAU]
    t1_rate = dstate[D_T1_RATE]
    growth = ipar[I_GROWTH] != 0
    ou = ipar[I_ACTIVITY] == ACTIVITY_OU
    sigma0 = fpar[F_SIGMA0]
    tau_ou = fpar[F_TAU_OU]
    ou_dt = fpar[F_OU_DT]
    ou_next = dstate[D_OU_NEXT]
    onset_rate = dt / fpar[F_TAU_D] if growth else 0.0  # integrated onset rate per non-growing cell and step
    dv_grow = dt / fpar[F_TAU_G] if growth else 0.0
    lam_g = dstate[D_GROW_LAMBDA]
    tau_onset = dstate[D_GROW_TAU]
    t1_before = counts[C_PASSIVE] + counts[C_ACTIVE]
    if ou:  # the energy kernel's line-tension term, from gamma (kept between calls)
        kf.set_line_tensions(batches, n_cells, gamma, in_rosette)
    else:
        batches.meta[kf.META_LINE] = 0
    # The passive scan skips a junction until the vertices may have moved enough to bring
    # it within dl: ``drift`` bounds how much any junction length has changed since the
    # call began (twice the largest vertex move, summed over the steps), and ``recheck[e]``
    # is the drift at which e must be measured again (its margin l - dl when last
    # measured, less a safety factor); a topology change re-arms the junctions at the
    # vertices it moved.  Exact: a skipped junction has l >= dl, which the scan would
    # have recorded as prev_len = inf or l >= dl, and any value >= dl decides the
    # "decreased" test of a later l < dl the same (fire) -- the same T1s to the bit.
    # The drift is rebased below 1 and grows by at least DRIFT_FLOOR a step, so rounding
    # never hides a move.  With the per-edge trigger every junction is measured every step
    # (its memory ``edge_exempt`` changes whatever l): the drift is infinite from the start.
    skipping = passive and not edge_on
    drift = 0.0 if skipping else np.inf
    recheck = np.full(n_junctions, -1.0) if passive else np.empty(0)
    status = mk.STEP_OK
    done = 0
    list_stale = False  # the plain face list lags the batches (rebuilt at the end of the call)
    for s in range(n_steps):
        if ou and t >= -0.5 * dt:  # the line tensions of the main phase (zero before it)
            if ou_next == np.inf:  # its start: the stationary law at sigma(0)
                draw_line_tensions(gamma, 0, n_junctions, activity_level(0.0, profile, sigma0, t_max), rng_state)
                kf.set_line_tensions(batches, n_cells, gamma, in_rosette)
                ou_next = t + ou_dt
                w_prev = np.inf
            elif t >= ou_next - 0.5 * dt:
                dw = ou_update(gamma, ou_dt, tau_ou, activity_level(t - 0.5 * ou_dt, profile, sigma0, t_max),
                               rng_state, pos, n_verts, junctions)
                kf.set_line_tensions(batches, n_cells, gamma, in_rosette)
                if w_prev < np.inf:  # compare the next energy with this one at the new tensions
                    w_prev += dw
                ou_next += ou_dt
        w = mk.energy_gradient(pos, n_cells, alpha, beta, k_cell, v0_cell, k_lumen, v_lumen, grad,
                               cell_vol, terms, batches)  # with the line tensions when ou
        gmax = terms[mk.T_FORCE2]
        if w_prev < np.inf:  # not right after a topology change, which may raise the energy
            rising *= leak
            if w > w_prev + 1e-6 * abs(w_prev):
                rising += 1.0
        w_prev = w
        if not (np.isfinite(w) and np.isfinite(gmax)):
            status = mk.STEP_NONFINITE
            break
        if gmax > lim:
            status = mk.STEP_TOO_LARGE
            break
        if rising > rise_limit:
            status = mk.STEP_ENERGY_RISING
            break
        move2 = gmax  # the largest squared length of a row's step direction
        if lumen_implicit:  # grad becomes (I + 2 K_L dt a a^T)^-1 grad
            mk.lumen_volume_gradient(batches, n_verts)
            mk.implicit_lumen_direction(grad, batches.lumen_grad, n_verts, c_lumen)
            if skipping:
                move2 = max(gmax, _largest_row2(grad, n_verts))
        mk.euler_update(pos, grad, dt)
        if skipping:  # a junction's length changes by at most twice the largest vertex move
            drift += max(2.0 * dt * np.sqrt(move2), DRIFT_FLOOR)
            if drift > 1.0:  # rebased, so that every increment stays far above the rounding of the sum
                for e in range(n_junctions):
                    recheck[e] -= drift
                drift = 0.0
        n_ros = counts[C_N_ROSETTES]
        for r in range(n_ros):  # collapsed partners ride on their representative
            e = ros_e[r]
            a = junctions[e, 0]
            b = junctions[e, 1]
            if alias[b] != a:
                a, b = b, a
            for d in range(3):
                pos[b, d] = pos[a, d]
                if collapse_basal:
                    pos[b + n_verts, d] = pos[a + n_verts, d]
        t_step = t  # the active rate of this step is k_T1 at its start
        t += dt
        done += 1
        changed = False
        r = 0
        while r < counts[C_N_ROSETTES]:
            if ros_t[r] <= t + 0.5 * dt:
                changed = True
                decision = DECIDE_SPLIT
                if by_forces or (passive_by_forces and in_rosette[ros_e[r]] == ROSETTE_PASSIVE):
                    decision = rosette_decision(pos, n_verts, rings, n_sides, junctions, alias, in_rosette,
                                                v0_cell, ros_e, ros_cells, r, split, work, fptr, fidx, fown,
                                                batches, grad, cell_vol, terms, fpar, trial, fastest,
                                                2 if collapse_basal else 1)
                    if decision == DECIDE_HOLD:
                        ros_t[r] = t + rosette_time
                        counts[C_HELD] += 1
                        r += 1
                        continue
                    if decision == DECIDE_REVERT:
                        revert_rosette(rings, n_sides, junctions, ros_e, ros_cells, r, trial.cells)
                        counts[C_REVERTED] += 1
                if refractory:  # the junction this rosette leaves may not flip before t + t_refractory
                    free_at[ros_e[r]] = t + t_refractory
                if ou and decision != DECIDE_REVERT:  # a new junction: a fresh tension from the stationary law
                    draw_line_tensions(gamma, ros_e[r], ros_e[r] + 1, activity_level(t, profile, sigma0, t_max),
                                       rng_state)
                if edge_on:  # the junction this rosette leaves: exempt until both edges were once longer
                    edge_exempt[ros_e[r]] = 1
                e = ros_e[r]
                for q in range(4):  # the rosette's row is overwritten by resolve_rosette
                    trial.cells[q] = ros_cells[r, q]
                resolve_rosette(pos, n_verts, rings, n_sides, junctions, alias, in_rosette, cell_ros,
                                ros_e, ros_cells, ros_t, counts, r, split, work, prev_len, fresh, collapse_basal)
                ku.refresh_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal, trial.cells,
                                 junctions[e, 0], junctions[e, 1], fptr, fidx, fown, batches)
                if skipping:
                    _recheck_incident(junctions, recheck, junctions[e, 0], junctions[e, 1])
            else:
                r += 1
        if passive:
            for e in range(n_junctions):
                if drift < recheck[e]:
                    continue  # no vertex has moved enough since e was last measured to bring l below dl
                if in_rosette[e] != 0:
                    continue
                la2 = lb2 = 0.0
                if edge_on or length_mode != LENGTH_MIDPLANE:  # the midplane length needs neither edge
                    la2, lb2 = kt.junction_squared_lengths(pos, n_verts, junctions[e, 0], junctions[e, 1])
                fire = False
                if edge_on:  # the per-edge trigger first: an apical or basal edge shorter than t1.edge_trigger
                    if edge_exempt[e] != 0:
                        if la2 > edge2 and lb2 > edge2:
                            edge_exempt[e] = 0  # both edges have once been longer: armed from now on
                    elif la2 < edge2 or lb2 < edge2:
                        fire = True  # whatever l, and l's memory (prev_len) left as it was
                if not fire:
                    # l by the mode, and whether its squared edges already put it at or above dl
                    if length_mode == LENGTH_MIDPLANE:
                        m2 = kt.junction_midplane_squared_length(pos, n_verts, junctions[e, 0], junctions[e, 1])
                        length = np.sqrt(m2)
                        beyond = m2 >= dl2
                    elif length_mode == LENGTH_MEAN:
                        length = 0.5 * (np.sqrt(la2) + np.sqrt(lb2))
                        beyond = la2 >= dl2x4 or lb2 >= dl2x4  # l_a or l_b >= 2 dl, so l >= dl
                    elif length_mode == LENGTH_APICAL:
                        length = np.sqrt(la2)
                        beyond = la2 >= dl2
                    else:  # LENGTH_MIN
                        length = np.sqrt(min(la2, lb2))
                        beyond = la2 >= dl2 and lb2 >= dl2
                    recheck[e] = drift + RECHECK_SAFETY * (length - dl)  # measured: l < dl again soonest then
                    if beyond:  # no T1 now, and inf decides the next step's "decreased" test the same
                        prev_len[e] = np.inf
                        continue
                    # remembered: l, or inf for any l >= dl (every such value decides the next
                    # "decreased" test alike, and the skipped junctions hold inf too)
                    remembered = length if length < dl else np.inf
                    if prev_len[e] < 0.0:  # hysteresis: fresh and exempt until once >= dl
                        if length >= dl:
                            prev_len[e] = remembered
                        continue
                    if refractory and t < free_at[e]:  # refractory: fresh and exempt for a while
                        prev_len[e] = remembered
                        continue
                    fire = length < dl and length < prev_len[e]
                    prev_len[e] = remembered
                if fire:
                    j = junctions[e, 0]
                    k = junctions[e, 1]
                    if start_rosette(pos, n_verts, rings, n_sides, junctions, n_junctions, alias, in_rosette,
                                     cell_ros, ros_e, ros_cells, ros_t, counts, e,
                                     t + rosette_time, ROSETTE_PASSIVE, collapse_basal) == kt.T1_OK:
                        counts[C_PASSIVE] += 1
                        ku.refresh_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal,
                                         ros_cells[counts[C_N_ROSETTES] - 1], j, k, fptr, fidx, fown, batches)
                        changed = True
                        if skipping:  # also the ones after e in this scan
                            _recheck_incident(junctions, recheck, j, k)
                    else:
                        counts[C_REFUSED] += 1
        rate = activity_level(t_step, profile, k0, t_max) if not ou else 0.0
        if rate > 0.0:
            lam += rate * dt
            while lam >= tau:
                lam -= tau
                tau = rng.exponential(rng_state)
                e = rng.below(rng_state, n_junctions)
                if (active_longer and in_rosette[e] == 0
                        and kt.junction_measure(pos, n_verts, junctions[e, 0], junctions[e, 1], length_mode) < dl):
                    counts[C_ACTIVE_SHORT] += 1  # only junctions at least dl long are active (Methods)
                    continue
                j = junctions[e, 0]
                k = junctions[e, 1]
                if start_rosette(pos, n_verts, rings, n_sides, junctions, n_junctions, alias, in_rosette,
                                 cell_ros, ros_e, ros_cells, ros_t, counts, e, t + rosette_time,
                                 ROSETTE_ACTIVE, collapse_basal) == kt.T1_OK:
                    counts[C_ACTIVE] += 1
                    ku.refresh_faces(n_verts, rings, n_sides, junctions, alias, in_rosette, collapse_basal,
                                     ros_cells[counts[C_N_ROSETTES] - 1], j, k, fptr, fidx, fown, batches)
                    changed = True
                    if skipping:
                        _recheck_incident(junctions, recheck, j, k)
                else:
                    counts[C_ACTIVE_LOST] += 1
        if growth:
            n_grow = counts[C_N_GROWING]
            dw = 0.0  # the energy change the V0 rise alone makes at this step's start positions
            for q in range(n_grow):
                c = grow_cells[q]
                if v0_cell[c] < 2.0:
                    v_old = v0_cell[c]
                    v = v_old + dv_grow
                    if v >= 2.0 - 0.5 * dv_grow:
                        v = 2.0
                    v0_cell[c] = v
                    dw += k_cell * ((cell_vol[c] - v) ** 2 - (cell_vol[c] - v_old) ** 2)
            if w_prev < np.inf:  # compare the next energy with this one at the new V0 (the rise test)
                w_prev += dw
            if t_step >= 0.0 and n_grow < n_cells:  # onsets in the main phase only, as the activity
                lam_g += (n_cells - n_grow) * onset_rate
                while lam_g >= tau_onset:
                    lam_g -= tau_onset
                    tau_onset = rng.exponential(rng_state)
                    if counts[C_N_GROWING] >= n_cells:
                        break
                    c = rng.below(rng_state, n_cells)
                    while divide_at[c] < np.inf:  # uniform over the non-growing cells
                        c = rng.below(rng_state, n_cells)
                    grow_cells[counts[C_N_GROWING]] = c
                    divide_at[c] = -np.inf
                    counts[C_N_GROWING] += 1
                    counts[C_ONSETS] += 1
        t1_now = counts[C_PASSIVE] + counts[C_ACTIVE]
        t1_rate = t1_rate * leak + (t1_now - t1_before)
        t1_before = t1_now
        if changed:  # the batches are up to date (face_update.refresh_faces after each change)
            list_stale = True
            if ou:
                kf.set_line_tensions(batches, n_cells, gamma, in_rosette)
            # the rise test skips the next comparison (a T1 may raise the energy); an
            # organoid that flips on most steps is caught by the T1-storm test below
            w_prev = np.inf
        if t1_rate > fpar[F_RISE_WINDOW]:  # more than one T1 per step, window-averaged
            status = mk.STEP_T1_STORM
            break
        if growth:
            ready = -1
            for q in range(counts[C_N_GROWING]):
                c = grow_cells[q]
                if v0_cell[c] >= 2.0 and divide_at[c] <= t + 0.5 * dt:
                    ready = c
                    break
            if ready >= 0:
                counts[C_DIVIDE_CELL] = ready
                status = mk.STEP_DIVIDE
                break
    if list_stale:
        counts[C_N_FACES] = kf.build_faces(n_verts, rings, n_sides, junctions, n_junctions, alias, in_rosette,
                                           fptr, fidx, fown, collapse_basal)
    counts[C_FACE_REBUILDS] += batches.meta[kf.META_REBUILDS]
    batches.meta[kf.META_REBUILDS] = 0
    dstate[D_T] = t
    dstate[D_ENERGY] = w_prev
    dstate[D_RISING] = rising
    dstate[D_LAMBDA] = lam
    dstate[D_TAU] = tau
    dstate[D_STEPS] = done
    dstate[D_T1_RATE] = t1_rate
    dstate[D_GROW_LAMBDA] = lam_g
    dstate[D_GROW_TAU] = tau_onset
    dstate[D_OU_NEXT] = ou_next
    return status
