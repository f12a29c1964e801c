# Coarse (alpha, beta) grid without activity (k_T1^(0) = 0) at N_c = 100 with the
# rescaled lumen: the check of the automatic labels against the k_T1 = 0 phase
# boundaries the paper states in "Phase diagram" (spherical above alpha + beta ~ 1.9;
# budded at alpha > ~1, beta < ~0.6; stomatocytes for 0.9 < alpha + beta < 1.9 with
# alpha < ~1; non-physical or self-overlapping below alpha + beta ~ 0.9).
# Why N_c = 100 and not 300: Supp. Fig. 3 shows that with the lumen rescaled by the
# Methods rule the same (alpha, beta) give the same morphology at N_c = 100 ... 632, and
# a 100-cell run costs a third per step. t_max = 1000 instead of the paper's 2000 for
# k_T1 = 0: the organoid radius scales as N_c^(1/3), so the overdamped relaxation time
# (~ R^2) is about (300/100)^(2/3) = 2.1 times shorter at N_c = 100; t = 1000 here
# corresponds to about t = 2000 at N_c = 300.
# Grid: alpha, beta in {0.3, 0.6, 0.9, 1.2, 1.5} with alpha + beta <= 2.6.
# Runs: 22,
# 1.0e7 steps each, about 5 min per run on one core (29 us/step measured at N_c = 100),
# about 1.9 core-hours in all.
name: grid_k0_nc100
base: demo.yaml

set:
  name: grid_k0_nc100             # run label stored in every run file
  model.n_cells: 100
  model.v_lumen: null             # derived from N_c by the Methods rescaling: 8.534
  model.lumen_rescaling: true
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0
  protocol.t_max: 1000.0
  activity.profile: none          # k_T1^(0) = 0: passive T1s only
  activity.k_t1: 0.0
  output.trace_dt: 5.0
  output.snapshot_dt: 250.0

axes:
  model.alpha: [0.3, 0.6, 0.9, 1.2, 1.5]
  model.beta: [0.3, 0.6, 0.9, 1.2, 1.5]

constraints:
  - model.alpha + model.beta <= 2.6 + 1e-9   # the paper's diagrams stop at 2.6
