# Fig. 1e (k_T1^(0) = 0, N_c = 300, v_lumen = 100) the cheap way: a coarse grid refined
# where the labels change, and runs that stop once nothing is left to happen.
#   organoid sweep configs/paper/fig1e_refined.yaml -o results/fig1e_refined --jobs N
#
# Same runs as configs/paper/fig1e.yaml (every point is a fig1e run, the same protocol), but
# - the grid starts at alpha, beta = 0.1, 0.3, ..., 2.5 (step 0.2, alpha + beta <= 2.6:
#   91 points) and is refined twice (docs/sweeps.md, refine:) down to 0.05 wherever
#   neighbouring labels differ;
# - protocol.stop_when_converged: a run ends once, over 50 time units, no T1 happened,
#   the energy changed by at most 1e-7 relative and no vertex moved more than 1e-3
#   (docs/guide.md "Model conventions"; measured on fig1c_budded: stops at t = 400 with the
#   energy of the full run to 2e-9 and the same label; the alpha ~ beta stomatocytes
#   never pass the test and run to t = 2000).
#
# Runs: 91 (level 0; the levels added by the refinement depend on the labels).
# Cost (organoid sweep --dry-run, default cost model): 29 core-hours for 91 runs at level 0 (refinement adds runs as labels come in).

name: fig1e_refined
base: fig1c_spherical.yaml

set:
  name: fig1e_refined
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
  model.alpha: {start: 0.1, stop: 2.5, step: 0.2}
  model.beta: {start: 0.1, stop: 2.5, step: 0.2}

constraints:
  - model.alpha + model.beta <= 2.6 + 1e-9

refine:
  axes: [model.alpha, model.beta]
  resolution: 0.05

replicas: 1
