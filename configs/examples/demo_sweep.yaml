# Demo campaign (`make demo`): a coarse (alpha, beta) phase diagram of small organoids
# with active T1s, sized to finish in a few minutes on a 2-core machine.
#   organoid sweep configs/examples/demo_sweep.yaml -o results/demo   (what make demo runs first; rerun resumes)
#
# What the paper does (Fig. 1f): N_c = 300, v_lumen = 100, k_T1^(0) = 200 decreasing
# linearly to 0 at t_max = 1000, on a fine (alpha, beta) grid (configs/paper/fig1f.yaml,
# 325 runs at N_c = 300). What the demo does instead: the same protocol shape on a 3 x 2 grid
# alpha in {0.5, 0.9, 1.3}, beta in {0.5, 0.9} at N_c = 100 with the Methods lumen
# rescaling (v_lumen(100) = 8.534, chosen so the spherical threshold in alpha + beta is
# the same as at N_c = 300) and the main phase shortened to t_max = 300. Our choice, not
# the paper's: the shapes are therefore less developed than in Fig. 1f (branches in
# particular need the long active phase).
#
# Time stepping: the linearly implicit lumen step at dt = 5e-4
# (protocol.integrator: lumen_implicit; docs/performance.md, MODEL.md "Time-step
# stability"), five times fewer steps than the paper's explicit Euler at 1e-4. Not the
# package default: at N_c = 100 its replica study agrees with Euler at three of the four
# Fig. 1d points and differs in the label mix at (1.1, 0.5)
# (docs/validation/dt_study.md); for a demo that is the right trade.
#
# Where the points fall (measured 2026-12-21, this preset's 3 x 3 predecessor, seed 0):
# (0.9, 0.5) branched, (1.3, 0.5) budded, (0.5, 0.9) hybrid (two invaginations),
# (0.9, 0.9) and (1.3, 0.9) spherical, (0.5, 0.5) non-physical (alpha + beta = 1.0 is
# next to the paper's non-physical domain): four morphologies and a non-physical shape.
# The beta = 1.3 row of the 3 x 3 grid was spherical throughout, so it was dropped.
#
# Rate rescaling (activity.rescale_with_n_cells) is off: k_T1^(0) = 200 at N_c = 100
# means a 3x higher per-junction T1 rate than the paper's 200 at N_c = 300, which
# compensates in part for the shorter active phase.
#
# Runs: 6 (3 alpha x 2 beta, 1 replica each), (5 + 300)/5e-4 = 6.1e5 steps each.
# Cost (organoid sweep --dry-run, default cost model): 0.0243 core-hours for 6 runs.
# Snapshots every 50 (8 shapes per run: t = -5, 0, 50, ..., 300) for a movie later.

name: demo_sweep                  # free label of the sweep (the manifest records it)
base: demo.yaml                   # run spec the grid starts from (path relative to this file)

set:                              # dotted overrides applied to the base before the axes
  name: demo_sweep                # run label stored in every run file
  model.n_cells: 100              # N_c
  model.v_lumen: null             # derived from N_c ...
  model.lumen_rescaling: true     # ... by the Methods rescaling: v_lumen(100) = 8.534
  protocol.integrator: lumen_implicit  # the lumen term implicit (see above)
  protocol.dt: 5.0e-4             # five times the paper's 1e-4, stable with it
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0 (as in every paper run)
  protocol.t_max: 300.0           # main phase (paper: 1000); 6.1e5 steps in all
  activity.profile: linear        # k_T1(t) = k0 (t_max - t)/t_max, as in Fig. 1d, f
  activity.k_t1: 200.0            # k_T1^(0), the paper's value
  activity.rescale_with_n_cells: false
  output.trace_dt: 1.0            # 306 trace rows per run
  output.snapshot_dt: 50.0        # shapes for a movie

axes:                             # the last axis varies fastest
  model.alpha: [0.5, 0.9, 1.3]    # apical tension
  model.beta: [0.5, 0.9]          # basal tension

replicas: 1                       # one run per grid point; its seed derives from sweep_seed (default 0)
