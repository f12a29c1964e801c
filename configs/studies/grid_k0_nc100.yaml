# Coarse (alpha, beta) grid without activity (k_T1^(0) = 0) at N_c = 100 with the
# rescaled lumen: a cheap survey of the k_T1 = 0 phase diagram of a small organoid.
# It is NOT the paper's Fig. 1e (N_c = 300, v_lumen = 100; configs/paper/fig1e.yaml, and the
# domain check configs/studies/grid_k0_nc300.yaml): the Methods rescaling keeps the initial shell
# thickness, not the boundaries.  Measured (2026-12-13, all 22 points): 13 spherical
# (v = 0.974-0.984) down to alpha + beta = 1.5, although the reduced-volume line of
# Eq. (2) (with this grid's V_mid = 43 it is v = 0.49 (alpha + beta), as at N_c = 300)
# asks for v = 0.74 there: without rearrangements the small thick shell stays trapped
# near the sphere.  One stomatocyte at (0.6, 0.9) (v = 0.837), four self-overlapping
# (non-physical) shells at alpha + beta <= 1.2 ((0.3, 0.9), (0.6, 0.3), (0.6, 0.6),
# (0.9, 0.3); 18-815 crossing triangle pairs), and the other four alpha = 0.3 points
# unstable at dt = 1e-4 ((0.3, 0.6) also at 5e-5).  No budded shape.
# t_max = 1000 instead of the paper's 2000 for k_T1 = 0: the organoid radius scales as
# N_c^(1/3), so the overdamped relaxation time (~ R^2) is about (300/100)^(2/3) = 2.1
# times shorter at N_c = 100.
# Grid: alpha, beta in {0.3, 0.6, 0.9, 1.2, 1.5} with alpha + beta <= 2.6.
# Runs: 22, 1.0e7 steps each.
# Cost (organoid sweep --dry-run, default cost model): 1.19 core-hours for 22 runs.
name: grid_k0_nc100
base: ../examples/demo.yaml

set:
  name: grid_k0_nc100             # run label stored in every run file
  model.n_cells: 100
  model.v_lumen: null             # derived from N_c by the Methods rescaling: 8.534
  model.lumen_rescaling: true
  protocol.integrator: euler      # the paper's explicit Euler ...
  protocol.dt: 1.0e-4             # ... at the paper's time step
  protocol.t_pre: 5.0
  protocol.t_max: 1000.0
  activity.profile: none          # k_T1^(0) = 0: passive T1s only
  activity.k_t1: 0.0
  output.trace_dt: 5.0
  output.snapshot_dt: 250.0

axes:
  model.alpha: [0.3, 0.6, 0.9, 1.2, 1.5]
  model.beta: [0.3, 0.6, 0.9, 1.2, 1.5]

constraints:
  - model.alpha + model.beta <= 2.6 + 1e-9   # the paper's diagrams stop at 2.6
