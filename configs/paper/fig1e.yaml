# Fig. 1e of Rozman, Krajnc & Ziherl (raw data: Supplementary Fig. 1a): phase diagram
# of organoid shapes in the (alpha, beta) plane without active T1 transitions,
# k_T1^(0) = 0, N_c = 300, v_lumen = 100.
#   organoid sweep configs/paper/fig1e.yaml -o results/fig1e --jobs N   (or workflows/)
#
# What the paper says:
# - N_c = 300, v_lumen = 100, k_T1^(0) = 0 (only passive T1s), run until t = 2000
#   ("twice as long as in organoids with junctional activity", Methods, because the
#   stomatocytes at alpha ~ beta need the time).
# - Spherical above alpha + beta ~ 1.9; shapes with alpha + beta > 2.6 are drawn as a
#   hatched, spherical region and "not shown for clarity" (Supp. Fig. 1a caption).
# - Self-overlapping / non-physical shapes (small alpha or beta) are discarded in
#   post-processing (Methods); that is analysis, not part of this sweep.
# - 1328 shapes over Figs. 1e and f, i.e. 664 per diagram (Results, Fig. 1g).
#
# What the paper does not say, and what we chose:
# - The grid. Not stated. We take alpha, beta = 0.1, 0.2, ..., 2.5 (step 0.1) with
#   alpha + beta <= 2.6, i.e. the triangle below the hatched region: 325 points.
#   That is fewer than the paper's 664 shapes per diagram (which are what is left
#   after discarding non-physical shapes, so the paper's grid was finer or wider,
#   e.g. a 0.05 step, or had several runs per point); halve the step for a denser
#   diagram (step 0.05 with the same constraint: 1324 points, 4x the cost).
#   Whether the paper simulated alpha + beta > 2.6 at all is not clear ("not shown");
#   we do not, since the caption calls all of them spherical.
# - The constraint carries a 1e-9 tolerance so that points on the line
#   alpha + beta = 2.6 are kept whatever the floating-point rounding of the sum.
# - One run per point (seed from sweep_seed). Without active T1s the run is deterministic (the
#   paper says so of k_T1^(0) = 0 in Fig. 2b; here the seed draws nothing and the
#   shell is fixed by initial.shell_seed), so replicas would only repeat the same
#   computation under different seeds.
# - Snapshots every 500 (t = -5, 0, 500, ..., 2000) to check that shapes settled.
#
# Runs: 325.
# Cost (organoid sweep --dry-run, default cost model): 103 core-hours for 325 runs.

name: fig1e                       # free label of the sweep (the manifest records it)
base: fig1c_spherical.yaml        # N_c = 300, v_lumen = 100, k_T1 = 0, t_max = 2000

set:                              # dotted overrides applied to the base before the axes
  name: fig1e                     # run label stored in every run file
  model.n_cells: 300              # N_c
  model.v_lumen: 100.0            # the paper's reference lumen volume
  model.lumen_rescaling: false
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0
  protocol.t_max: 2000.0          # no activity: t = 2000 (Methods)
  activity.profile: none          # k_T1^(0) = 0: passive T1s only
  activity.k_t1: 0.0
  activity.rescale_with_n_cells: false
  output.trace_dt: 1.0            # energy, volumes, T1 counts every time unit
  output.snapshot_dt: 500.0       # a few shapes per run

axes:                             # the last axis varies fastest
  model.alpha: {start: 0.1, stop: 2.5, step: 0.1}   # apical tension, 25 values
  model.beta: {start: 0.1, stop: 2.5, step: 0.1}    # basal tension, 25 values

constraints:                      # 625 grid points -> 325 kept
  - model.alpha + model.beta <= 2.6 + 1e-9          # hatched (spherical) region left out

replicas: 1                       # one run per point; its seed derives from sweep_seed (default 0)
