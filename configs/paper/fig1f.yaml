# Fig. 1f of Rozman, Krajnc & Ziherl (raw data: Supplementary Figs. 1b and 2):
# phase diagram of organoid shapes in the (alpha, beta) plane with active T1
# transitions, k_T1^(0) = 200 decreasing linearly to 0 at t_max = 1000,
# N_c = 300, v_lumen = 100.
#   organoid sweep configs/paper/fig1f.yaml -o results/fig1f --jobs N   (or workflows/)
#
# What the paper says:
# - N_c = 300, v_lumen = 100, k_T1(t) = k_T1^(0) (t_max - t)/t_max with
#   k_T1^(0) = 200 and t_max = 1000 the total simulation time (Results).
# - Spherical, budded, stomatocyte and, new with activity, branched shapes (at
#   alpha, beta somewhat below 1); hybrids at alpha ~ beta, 1 < alpha + beta < 2;
#   alpha + beta > 2.6 hatched as spherical and not shown (Supp. Fig. 1b).
# - 1328 shapes over Figs. 1e and f, i.e. 664 per diagram, after discarding
#   self-overlapping shapes (Methods).
#
# What the paper does not say, and what we chose: the same grid as fig1e.yaml
# (alpha, beta = 0.1 ... 2.5 step 0.1, alpha + beta <= 2.6 with a 1e-9 tolerance
# for the rounding of the sum): 325 points, fewer than the paper's 664 shapes per
# diagram; the paper's grid is not stated. One run per point (seed from sweep_seed).
# With activity the shape is stochastic: Supp. Fig. 5a, b give mean and s.d. of the
# reduced volume over 35 runs; set `replicas: 35` for that (35 x the cost); replica 0 keeps its seed, so the existing runs are reused.
# Snapshots every 100 (t = -5, 0, 100, ..., 1000): branches form early (Supp. Fig. 7).
#
# Runs: 325.
# Cost (organoid sweep --dry-run, default cost model): 52 core-hours for 325 runs.

name: fig1f                       # free label of the sweep (the manifest records it)
base: fig1d_spherical.yaml        # N_c = 300, v_lumen = 100, k_T1^(0) = 200 linear, t_max = 1000

set:                              # dotted overrides applied to the base before the axes
  name: fig1f                     # run label stored in every run file
  model.n_cells: 300              # N_c
  model.v_lumen: 100.0            # the paper's reference lumen volume
  model.lumen_rescaling: false
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0
  protocol.t_max: 1000.0          # with activity: 1000 (Results, Methods)
  activity.profile: linear        # k_T1(t) = k0 (t_max - t)/t_max
  activity.k_t1: 200.0            # k_T1^(0)
  activity.rescale_with_n_cells: false  # no-op at N_c = 300 anyway
  output.trace_dt: 1.0            # energy, volumes, T1 counts every time unit
  output.snapshot_dt: 100.0       # shapes during the active phase

axes:                             # the last axis varies fastest
  model.alpha: {start: 0.1, stop: 2.5, step: 0.1}   # apical tension, 25 values
  model.beta: {start: 0.1, stop: 2.5, step: 0.1}    # basal tension, 25 values

constraints:                      # 625 grid points -> 325 kept
  - model.alpha + model.beta <= 2.6 + 1e-9          # hatched (spherical) region left out

replicas: 1                       # one run per point; its seed derives from sweep_seed (default 0)
sweep_seed: 0                     # replica r has seed replica_seed(sweep_seed, r)
