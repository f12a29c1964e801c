# Demo campaign (`make demo`): a coarse (alpha, beta) phase diagram of small organoids
# with active T1s, sized to finish in about 10 minutes on a 2-core laptop.
#   make demo   (= organoid sweep configs/demo_sweep.yaml -o results/demo; rerun resumes)
#
# What the paper does (Fig. 1f): N_c = 300, v_lumen = 100, k_T1^(0) = 200 decreasing
# linearly to 0 at t_max = 1000, on a fine (alpha, beta) grid (configs/fig1f.yaml,
# ~95 core-hours). What the demo does instead: the same protocol shape on a 3 x 3 grid
# alpha, beta in {0.5, 0.9, 1.3} at N_c = 100 with the Methods lumen rescaling
# (v_lumen(100) = 8.534, chosen so the spherical threshold in alpha + beta is the same
# as at N_c = 300) and the main phase shortened to t_max = 300. Our choice, not the
# paper's: the shapes are therefore less developed than in Fig. 1f (branches in
# particular need the long active phase). Where the points fall in the paper's
# Fig. 1f: (1.3, 0.9), (0.9, 1.3), (1.3, 1.3), alpha + beta >= 2.2, spherical;
# (1.3, 0.5) budded (alpha > 1, beta < 0.6); (0.9, 0.5) and (0.5, 0.9),
# alpha + beta = 1.4, branched / stomatocyte side; (0.9, 0.9) and (0.5, 1.3),
# alpha + beta = 1.8, near the hybrid / stomatocyte region.
# The corner (0.5, 0.5), alpha + beta = 1.0, is close to the paper's non-physical
# domain (alpha + beta below about 0.9, somewhat larger with activity): an anomalous
# shape or an "unstable" run there would be the model, not the pipeline.
#
# Rate rescaling (activity.rescale_with_n_cells) is off: k_T1^(0) = 200 at N_c = 100
# means a 3x higher per-junction T1 rate than the paper's 200 at N_c = 300, which
# compensates in part for the shorter active phase.
#
# Runs: 9 (3 alpha x 3 beta, 1 replica each).
# (Costs below: the kernel of 2026-12-13. Since 2026-12-15 a step is 1.7-1.8x faster,
#  about 0.19 us per cell-step: README "Performance".)
# Cost: N_c = 100 runs at about 30-35 us/step (measured 31 us with T1s on this
# machine; 0.35 us/cell/step rule), (5 + 300)/1e-4 = 3.05e6 steps -> 1.5-1.8 min per
# run; 9 runs on 2 workers = 5 rounds -> about 8-9 min of simulation plus kernel
# compilation (~10 s, once). Total about 0.27 core-hours.
# Snapshots every 50 (8 shapes per run: t = -5, 0, 50, ..., 300) for a movie later.

name: demo_sweep                  # free label of the sweep (the manifest records it)
base: demo.yaml                   # run spec the grid starts from (path relative to this file)

set:                              # dotted overrides applied to the base before the axes
  name: demo_sweep                # run label stored in every run file
  model.n_cells: 100              # N_c
  model.v_lumen: null             # derived from N_c ...
  model.lumen_rescaling: true     # ... by the Methods rescaling: v_lumen(100) = 8.534
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0 (as in every paper run)
  protocol.t_max: 300.0           # main phase (paper: 1000); 3.05e6 steps in all
  activity.profile: linear        # k_T1(t) = k0 (t_max - t)/t_max, as in Fig. 1d, f
  activity.k_t1: 200.0            # k_T1^(0), the paper's value
  activity.rescale_with_n_cells: false
  output.trace_dt: 1.0            # 306 trace rows per run
  output.snapshot_dt: 50.0        # shapes for a movie

axes:                             # the last axis varies fastest
  model.alpha: [0.5, 0.9, 1.3]    # apical tension
  model.beta: [0.5, 0.9, 1.3]     # basal tension

replicas: 1                       # one run per grid point; its seed derives from sweep_seed (default 0)
