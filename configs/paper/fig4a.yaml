# Fig. 4a of Rozman, Krajnc & Ziherl: reduced volume against cell number of organoids growing
# from 100 to 300 cells without active T1s, at the four Fig. 1d (alpha, beta) pairs, several
# instances per pair (mean and spread over instances at each N_c).
#   organoid sweep configs/paper/fig4a.yaml -o results/fig4a --jobs N
#   organoid plot growth results/fig4a -o results/fig4a/growth.png
#
# What the paper says (Methods, "growing organoids"): N_c from 100 to 300, tau_d = 2000,
# tau_g = 1, v_lumen rescaled with the total preferred volume, k_T1^(0) = 0; 25 instances
# per pair.
# What we chose:
# - 10 replicas per pair, not 25: without activity the instances differ only by the growth
#   onsets and division planes (the seed; the start shell is the same), and 10 give the mean
#   curve to s.d./sqrt(10) ~ 0.3 s.d. and the s.d. itself to about 25 %, which shows
#   whether the curves separate. `replicas: 25` (edit it below) gives the paper's count
#   at 2.5x the cost.
# - t_max = 3000: long enough to reach 300 cells (N_c(t) ~ 100 e^(t/2000) reaches 300 at
#   t ~ 2200, s.d. ~ 160 over instances); the target stop (growth.target_n_cells = 300)
#   ends each run, so the unused time costs nothing.
# - Snapshots every 100 (shapes along the growth, for the labels at the end); the trace
#   every 1 time unit records n_cells and reduced_volume, which the plot reads.
# - Replica seeds derive from sweep_seed (replica r has the same seed at all four pairs).
#
# Runs: 4 pairs x 10 replicas = 40.
# Cost (organoid sweep --dry-run, default cost model): 6.38 core-hours for 40 runs.

name: fig4a                       # free label of the sweep (the manifest records it)
base: fig4e_growth_only.yaml      # N_c 100 -> 300, tau_d = 2000, tau_g = 1, lumen rescaled, k_T1 = 0

set:                              # dotted overrides applied to the base before the axes
  name: fig4a                     # run label stored in every run file
  model.n_cells: 100              # initial N_c
  model.lumen_rescaling: true     # v_lumen from sum V0 after each division (Methods)
  model.v_lumen: null
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0, no growth
  protocol.t_max: 3000.0          # ample; the target stop ends the run (see above)
  activity.profile: none          # k_T1^(0) = 0: passive T1s only
  activity.k_t1: 0.0
  activity.rescale_with_n_cells: false
  growth.enabled: true
  growth.tau_d: 2000.0
  growth.tau_g: 1.0
  growth.target_n_cells: 300
  output.trace_dt: 1.0            # n_cells, reduced_volume every time unit
  output.snapshot_dt: 100.0

axes:
  "model.alpha, model.beta":      # zipped: the four Fig. 1d pairs
    - [1.2, 1.2]                  # spherical (Fig. 4b)
    - [1.1, 0.5]                  # budded (4c)
    - [0.5, 1.1]                  # stomatocyte (4d)
    - [0.7, 0.5]                  # branched point without activity (4e)

replicas: 10                      # instances per pair (the paper: 25; see above)
sweep_seed: 0                     # replica seeds derive from it
