# Fig. 2e-g of Rozman, Krajnc & Ziherl: the (alpha, beta) = (0.7, 0.5) organoid with
# a step-like profile of the active T1 rate instead of the linear decrease.
#   organoid sweep configs/paper/fig2e.yaml -o results/fig2e --jobs N
#
# What the paper says (Results, "Active cell rearrangements"; Fig. 2e-g, Supp. Fig. 7):
# - "an initial period with a constant T1 rate k_T1 = k_T1^(0) > 0 of duration
#   t = 500 is followed by an equally long period with no T1 transitions": our
#   activity.profile step (k0 for t < t_max/2, then 0) with t_max = 1000.
# - Fig. 2f and g show k_T1^(0) = 50 (not branched) and 200 (branched); branches form
#   soon after the start of the active period (Supp. Fig. 7: t = 0, 250, 500, ...).
# - N_c = 300, v_lumen = 100 as in Fig. 2a.
# What we chose: the same rates as Fig. 2a without 0 (k0 = 50 ... 250; the k = 0 run
# is the same with either profile and is in fig2a.yaml), one run each (seed from
# sweep_seed; the paper shows single shapes). Snapshots every 50 so that Supp. Fig. 7's
# sequence (t = 250, 500, ...) can be drawn from the k0 = 200 run.
#
# Runs: 5.
# Cost (organoid sweep --dry-run, default cost model): 0.8 core-hours for 5 runs.

name: fig2e                       # free label of the sweep (the manifest records it)
base: fig1d_branched.yaml         # N_c = 300, v_lumen = 100, (0.7, 0.5), t_max = 1000

set:                              # dotted overrides applied to the base before the axes
  name: fig2e                     # run label stored in every run file
  model.n_cells: 300              # N_c
  model.alpha: 0.7                # apical tension (the Fig. 1d branched pair)
  model.beta: 0.5                 # basal tension
  model.v_lumen: 100.0            # the paper's reference lumen volume
  model.lumen_rescaling: false
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0
  protocol.t_max: 1000.0          # 500 active + 500 passive
  activity.profile: step          # k0 for t < t_max/2 = 500, then 0
  activity.rescale_with_n_cells: false
  output.trace_dt: 1.0            # energy, volumes, T1 counts every time unit
  output.snapshot_dt: 50.0        # the Supp. Fig. 7 sequence

axes:
  activity.k_t1: [50.0, 100.0, 150.0, 200.0, 250.0]   # k_T1^(0) during the active half

replicas: 1                       # one run per rate; its seed derives from sweep_seed (default 0)
