# Supplementary Fig. 5d-g of Rozman, Krajnc & Ziherl: shape variability - the
# distribution of reduced volumes over 300 instances at each of the four Fig. 1d
# (alpha, beta) pairs, k_T1^(0) = 200.
#   organoid sweep configs/paper/suppfig5.yaml -o results/suppfig5 --jobs N   (use workflows/)
#
# What the paper says (Results, Supp. Fig. 5 caption):
# - "we simulate 300 instances at the four pairs of alpha and beta from Fig. 1d":
#   (0.7, 0.5) branched, (1.1, 0.5) budded, (0.5, 1.1) stomatocyte, (1.2, 1.2)
#   spherical; N_c = 300, v_lumen = 100, k_T1^(0) = 200 linear, t_max = 1000.
# - The same 300 instances serve the pair correlations g_5, g_7 of Fig. 2c
#   (branched) and Supp. Fig. 8 (the other three).
# What we chose: replica seeds derived from sweep_seed (replica r has the same seed
# at all four pairs); the initial shell is the same for all instances
# (initial.shell_seed of the base), so the variability comes from the active T1s
# alone. The first 100 branched replicas repeat the k_T1^(0) = 200 replicas of
# fig2a.yaml (same seeds, same physics; stored under a different run name).
# No snapshots (final shapes and traces only: 1200 runs).
# The four pairs form one zipped axis (they vary together, not as a 4 x 4 grid).
#
# Runs: 4 pairs x 300 replicas = 1200.
# Cost (organoid sweep --dry-run, default cost model): 192 core-hours for 1200 runs.

name: suppfig5                    # free label of the sweep (the manifest records it)
base: fig1d_branched.yaml         # N_c = 300, v_lumen = 100, k_T1^(0) = 200 linear, t_max = 1000

set:                              # dotted overrides applied to the base before the axes
  name: suppfig5                  # run label stored in every run file
  model.n_cells: 300              # N_c
  model.v_lumen: 100.0            # the paper's reference lumen volume
  model.lumen_rescaling: false
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0
  protocol.t_max: 1000.0          # with activity: 1000
  activity.profile: linear        # k_T1(t) = k0 (t_max - t)/t_max
  activity.k_t1: 200.0            # k_T1^(0)
  activity.rescale_with_n_cells: false
  output.trace_dt: 1.0            # energy, volumes, T1 counts every time unit
  output.snapshot_dt: null        # final shapes only

axes:
  "model.alpha, model.beta":      # zipped: the four Fig. 1d pairs
    - [0.7, 0.5]                  # branched (Supp. Fig. 5d)
    - [1.1, 0.5]                  # budded (5e)
    - [0.5, 1.1]                  # stomatocyte (5f)
    - [1.2, 1.2]                  # spherical (5g)

replicas: 300                     # instances per pair
sweep_seed: 0                     # replica seeds derive from it
