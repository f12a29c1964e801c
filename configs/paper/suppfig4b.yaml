# Supplementary Fig. 4b of Rozman, Krajnc & Ziherl: the (alpha, beta) = (0.7, 0.5)
# organoid at different thresholds dl of the passive T1s (issue 12, item 3).
#   organoid sweep configs/paper/suppfig4b.yaml -o results/suppfig4b --jobs N
#
# What the paper says: N_c = 300, v_lumen = 100, alpha = 0.7, beta = 0.5, k_T1^(0) = 200
# (linear, t_max = 1000); "Branches only develop at sufficiently large dl" (caption), and
# the Results: "the results do not depend significantly on this choice" of dl = 0.15.
# What we chose: dl = 0.05, 0.1, 0.15, 0.2, 0.25, 3 replicas each (seeds from
# sweep_seed, the same three at every dl), everything else as configs/paper/fig1d_branched.yaml
# (the default T1 rules; set t1.* below to test another rule).
#
# Runs: 5 dl x 3 replicas = 15.
# Cost (organoid sweep --dry-run, default cost model): 2.4 core-hours for 15 runs.

name: suppfig4b
base: fig1d_branched.yaml

set:
  name: suppfig4b
  output.snapshot_dt: 100.0       # shapes at t = -5, 0, 100, ..., 1000

axes:
  t1.dl: [0.05, 0.1, 0.15, 0.2, 0.25]   # passive threshold delta l

replicas: 3
