# Smoke sweep: the smallest campaign that exercises the whole pipeline end to end
# (expansion, parallel runs, T1s, run files, manifest, catalog). Not a paper figure.
# The test suite runs it; by hand:
#   organoid sweep configs/examples/smoke.yaml -o results/smoke --jobs 2
#
# What: a 2 x 2 grid in (alpha, beta) of small organoids, N_c = 100 with the Methods
# lumen rescaling (v_lumen(100) = 8.534), short runs with active T1s switched on
# (k_T1^(0) = 100, linear profile) so that passive and active T1s, rosettes and their
# resolution all happen within a few seconds.
#
# Runs: 4 (2 alpha x 2 beta, 1 replica each).
# Cost (organoid sweep --dry-run, default cost model): 0.00566 core-hours for 4 runs.
#
# Everything the smoke depends on is set here explicitly (not inherited silently from
# demo.yaml), so editing the demo run does not change what the smoke tests.

name: smoke                       # free label of the sweep (the manifest records it)
base: demo.yaml                   # run spec the grid starts from (path relative to this file)

set:                              # dotted overrides applied to the base before the axes
  name: smoke                     # run label stored in every run file
  model.n_cells: 100              # N_c
  model.v_lumen: null             # derived from N_c ...
  model.lumen_rescaling: true     # ... by the Methods rescaling: v_lumen(100) = 8.534
  protocol.integrator: euler      # the paper's explicit Euler ...
  protocol.dt: 1.0e-4             # ... at the paper's time step
  protocol.t_pre: 1.0             # short pre-relaxation at k_T1 = 0
  protocol.t_max: 10.0            # short main phase: 110k steps in all
  activity.profile: linear        # k_T1(t) = k0 (t_max - t)/t_max
  activity.k_t1: 100.0            # k_T1^(0): about 1 active T1 per 100 steps at the start
  activity.rescale_with_n_cells: false
  output.trace_dt: 0.5            # 22 trace rows per run
  output.snapshot_dt: 5.0         # 2 stored shapes of the main phase per run

axes:                             # the last axis varies fastest
  model.alpha: [0.7, 1.2]         # apical tension
  model.beta: [0.5, 1.2]          # basal tension

replicas: 1                       # one run per grid point; its seed derives from sweep_seed (default 0)
