# Supplementary Fig. 4b on the fast path: configs/paper/suppfig4b.yaml (dl = 0.05 ... 0.25 at
# (alpha, beta) = (0.7, 0.5), k_T1^(0) = 200 linear, 3 replicas) with the linearly implicit
# lumen step at dt = 5e-4 instead of the paper's Euler at 1e-4 (docs/performance.md,
# lever 2; validated in docs/validation/dt_study.md). Result: docs/validation/suppfig4b.md.
#   organoid sweep configs/paper/suppfig4b_fast.yaml -o results/suppfig4b_fast --jobs N
#
# Runs: 15, 2.01e6 steps per run.
# Cost (organoid sweep --dry-run, default cost model): 0.49 core-hours for 15 runs.

name: suppfig4b_fast
base: fig1d_branched.yaml

set:
  name: suppfig4b_fast
  output.snapshot_dt: 100.0       # shapes at t = -5, 0, 100, ..., 1000
  protocol.integrator: lumen_implicit
  protocol.dt: 5.0e-4

axes:
  t1.dl: [0.05, 0.1, 0.15, 0.2, 0.25]   # passive threshold delta l

replicas: 3
