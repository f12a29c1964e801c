# Fig. 1f of Rozman, Krajnc & Ziherl on a 2-core workstation: the active phase diagram
# (k_T1^(0) = 200 linear to 0 at t_max = 1000, N_c = 300, v_lumen = 100) on the 0.2 grid
# of fig1e_fast, with the fast time step, refined to 0.1 at the label boundaries.
#   organoid sweep configs/paper/fig1f_fast.yaml -o results/fig1f_fast --jobs 2
#
# Same runs as fig1f.yaml (the paper's protocol) except
# - protocol.integrator: lumen_implicit at dt = 5e-4, five times fewer steps than Euler
#   at 1e-4; docs/validation/dt_study.md ("N_c = 300") says whether it agrees with Euler
#   at k_T1^(0) = 200, and docs/validation/fig1f.md says which step the committed
#   diagram used;
# - protocol.unstable_retries: 2 -- a run that stops unstable is rerun at 2.5e-4, then
#   1.25e-4 (the larger step's failures are not counted as the model's);
# - the 0.2 grid (91 points), refined once to 0.1, instead of the 0.1 grid.
# Runs: 91 at level 0 (0.2 grid), plus the points the refinement adds.
# Cost (organoid sweep --dry-run, default cost model): 2.97 core-hours for 91 runs at level 0 (refinement adds runs as labels come in).
# A campaign that does not fit one machine continues from its committed catalog (sweep
# --done CATALOG.csv, docs/sweeps.md "Campaigns that span machines").

name: fig1f_fast
base: fig1d_spherical.yaml

set:
  name: fig1f_fast
  model.n_cells: 300
  model.v_lumen: 100.0
  model.lumen_rescaling: false
  protocol.dt: 5.0e-4
  protocol.integrator: lumen_implicit
  protocol.unstable_retries: 2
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
