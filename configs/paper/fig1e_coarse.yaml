# Fig. 1e (k_T1^(0) = 0, N_c = 300, v_lumen = 100) with the default time stepping (explicit
# Euler at the paper's dt = 1e-4) on the coarsest grid that fits one session of a 2-core
# workstation: alpha, beta = 0.1, 0.5, ..., 2.5 (step 0.4, alpha + beta <= 2.6: 28 points),
# refined once, to 0.2, where neighbouring labels differ.
#   organoid sweep configs/paper/fig1e_coarse.yaml -o results/fig1e_coarse --jobs 2
#
# Same runs as configs/paper/fig1e_refined.yaml (the paper's protocol, the early stop); only the
# start grid and the resolution differ. Its level 0 is a subset of the 0.2 grid of
# configs/paper/fig1e_fast.yaml, so the two time-stepping schemes can be compared point by point
# (docs/validation/fig1e_coarse.md).
#
# Runs: 28 at level 0, plus the points the refinement adds (53 with the labels of
# 2026-12-22).
# Cost (organoid sweep --dry-run, default cost model): 8.91 core-hours for 28 runs at level 0 (refinement adds runs as labels come in).

name: fig1e_coarse
base: fig1c_spherical.yaml

set:
  name: fig1e_coarse
  model.n_cells: 300
  model.v_lumen: 100.0
  model.lumen_rescaling: false
  protocol.dt: 1.0e-4
  protocol.t_pre: 5.0
  protocol.t_max: 2000.0
  protocol.stop_when_converged: true
  activity.profile: none
  activity.k_t1: 0.0
  activity.rescale_with_n_cells: false
  output.trace_dt: 1.0
  output.snapshot_dt: 500.0

axes:
  model.alpha: {start: 0.1, stop: 2.5, step: 0.4}
  model.beta: {start: 0.1, stop: 2.5, step: 0.4}

constraints:
  - model.alpha + model.beta <= 2.6 + 1e-9

refine:
  axes: [model.alpha, model.beta]
  resolution: 0.2

replicas: 1
