# Fig. 1e (k_T1^(0) = 0, N_c = 300, v_lumen = 100) on a 2-core workstation: the refined
# sweep of configs/paper/fig1e_refined.yaml with the faster, non-default time stepping.
#   organoid sweep configs/paper/fig1e_fast.yaml -o results/fig1e_fast --jobs 2
#
# Same runs as fig1e_refined.yaml (the paper's protocol, the early stop), except
# - protocol.integrator: lumen_implicit at dt = 5e-4 (docs/performance.md, lever 2):
#   the lumen volume term taken implicitly, five times fewer steps. The dt study
#   (docs/validation/dt_study.md) found the same morphologies as Euler at 1e-4 at
#   N_c = 300 (two replicas per Fig. 1d point) but one difference at N_c = 100, so Euler
#   at dt = 1e-4 stays the default and the reference (fig1e.yaml, fig1e_refined.yaml);
#   this preset is the cheap look at the whole diagram.
# - refinement down to 0.1 (one level below the 0.2 start), not 0.05.
#
# Runs: 91 at level 0 (0.2 grid), plus the points the refinement adds.
# Cost (organoid sweep --dry-run, default cost model): 5.85 core-hours for 91 runs at level 0 (refinement adds runs as labels come in).

name: fig1e_fast
base: fig1c_spherical.yaml

set:
  name: fig1e_fast
  model.n_cells: 300
  model.v_lumen: 100.0
  model.lumen_rescaling: false
  protocol.dt: 5.0e-4
  protocol.integrator: lumen_implicit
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
  resolution: 0.1

replicas: 1
