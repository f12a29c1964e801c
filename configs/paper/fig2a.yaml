# Fig. 2a, b of Rozman, Krajnc & Ziherl: the (alpha, beta) = (0.7, 0.5) organoid
# (branched at k_T1^(0) = 200) at increasing initial active T1 rates.
#   organoid sweep configs/paper/fig2a.yaml -o results/fig2a --jobs N   (or workflows/)
#
# What the paper says:
# - Fig. 2a: N_c = 300, v_lumen = 100, alpha = 0.7, beta = 0.5, shapes at
#   k_T1^(0) = 0, 50, 100, 150, 200 and 250 (linear profile, t_max = 1000, Results).
# - Fig. 2b: energy of the final shapes vs k_T1^(0); "error bars represent the
#   standard deviation of energies over 100 instances; at k_T1^(0) = 0 the
#   mechanics is completely deterministic and the width of the error bar vanishes".
# - Runs without activity go to t = 2000 (Methods).
# What we chose:
# - 100 replicas per k_T1^(0) > 0, seeds derived from sweep_seed (replica r gets
#   the same seed at every k, so the k dependence is compared on common seeds).
# - k_T1^(0) = 0 is run once (constraint below: its replicas would be identical),
#   with profile none and t_max = 2000 (override below), as in Fig. 1c/e.
# - Fig. 2c (pentagon / heptagon distances at k_T1^(0) = 200) averages over 300
#   instances: the first 100 are these; the same point with 300 replicas is the
#   branched pair of configs/paper/suppfig5.yaml (Supp. Figs. 5d-g and 8 use 300 too).
# - Snapshots every 100 (t = -5, 0, 100, ..., t_max).
#
# Runs: 5 rates x 100 replicas + 1 (k_T1^(0) = 0) = 501.
# Cost (organoid sweep --dry-run, default cost model): 80.3 core-hours for 501 runs.

name: fig2a                       # free label of the sweep (the manifest records it)
base: fig1d_branched.yaml         # N_c = 300, v_lumen = 100, (0.7, 0.5), k0 = 200 linear, t_max = 1000

set:                              # dotted overrides applied to the base before the axes
  name: fig2a                     # run label stored in every run file
  model.n_cells: 300              # N_c
  model.alpha: 0.7                # apical tension (the Fig. 1d branched pair)
  model.beta: 0.5                 # basal tension
  model.v_lumen: 100.0            # the paper's reference lumen volume
  model.lumen_rescaling: false
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0
  protocol.t_max: 1000.0          # with activity: 1000
  activity.profile: linear        # k_T1(t) = k0 (t_max - t)/t_max
  activity.rescale_with_n_cells: false
  output.trace_dt: 1.0            # energy (Fig. 2b), volumes, T1 counts every time unit
  output.snapshot_dt: 100.0       # shapes during the active phase

axes:
  activity.k_t1: [0.0, 50.0, 100.0, 150.0, 200.0, 250.0]   # k_T1^(0) of Fig. 2a

replicas: 100                     # instances per rate (Fig. 2b error bars)
sweep_seed: 0                     # replica seeds derive from it

constraints:
  - activity.k_t1 > 0 or replica == 0      # the deterministic k = 0 point once

overrides:                        # applied in order, after the axes
  - when: activity.k_t1 == 0      # no activity: the Methods protocol of Fig. 1c, e
    set:
      activity.profile: none
      protocol.t_max: 2000.0
