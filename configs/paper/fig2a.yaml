# Fig. 2a, b of Rozman, Krajnc & Ziherl: the (alpha, beta) = (0.7, 0.5) organoid
# (branched at k_T1^(0) = 200) at increasing initial active T1 rates.
#   organoid sweep configs/fig2a.yaml -o results/fig2a --jobs N   (or workflows/)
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
#   branched pair of configs/suppfig5.yaml (Supp. Figs. 5d-g and 8 use 300 too).
# - Snapshots every 100 (t = -5, 0, 100, ..., t_max).
#
# Runs: 5 rates x 100 replicas + 1 (k_T1^(0) = 0) = 501.
# (Costs below: the kernel of 2026-12-13. Since 2026-12-15 a step is 1.7-1.8x faster,
#  about 0.19 us per cell-step: README "Performance".)
# Cost (measured on this machine: ~0.35 us per cell per step, N_c = 300: 105 us/step
# with two runs sharing the 2 cores, T1s on): active runs (5 + 1000)/1e-4 = 1.005e7
# steps -> 17.6 min = 0.293 core-hours each; the k = 0 run 2.005e7 steps -> 35 min.
# 500 x 0.293 + 0.585 -> about 147 core-hours (74 h on 2 cores; ~1.5 h on 100 cores).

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
