# Fig. 1f (k_T1^(0) = 200 linear to 0 at t_max = 1000, N_c = 300, v_lumen = 100) with the
# paper's step on the 0.2 grid, refined once to 0.1 where neighbouring labels differ.
#   organoid sweep configs/paper/fig1f_refined.yaml -o results/fig1f_refined --jobs N
#
# Same runs as configs/paper/fig1f.yaml (explicit Euler at dt = 1e-4, the paper's
# protocol), but the grid starts at alpha, beta = 0.1, 0.3, ..., 2.5 (step 0.2,
# alpha + beta <= 2.6: 91 points, the points of fig1e_fast) and is refined to 0.1
# (docs/sweeps.md, refine:). The time-step study (docs/validation/dt_study.md, N_c = 300)
# decides between this preset and the fast one (fig1f_fast.yaml); runs with activity
# never stop early (the activity lasts to t_max). A campaign that does not fit one
# machine continues from its committed catalogs (organoid catalog merge, sweep --done).
#
# Runs: 91 (level 0; the levels added by the refinement depend on the labels).
# Cost (organoid sweep --dry-run, default cost model): 14.6 core-hours for 91 runs at level 0 (refinement adds runs as labels come in).

name: fig1f_refined
base: fig1d_spherical.yaml

set:
  name: fig1f_refined
  model.n_cells: 300
  model.v_lumen: 100.0
  model.lumen_rescaling: false
  protocol.dt: 1.0e-4
  protocol.t_pre: 5.0
  protocol.t_max: 1000.0
  activity.profile: linear
  activity.k_t1: 200.0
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
  resolution: 0.1

replicas: 1
