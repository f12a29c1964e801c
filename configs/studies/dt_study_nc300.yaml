# Time-step study of issue 11 (docs/performance.md, MODEL.md "Time-step stability"):
# the four Fig. 1d points (N_c = 300, v_lumen = 100, k_T1^(0) = 200 decreasing linearly
# to 0 at t_max = 1000) with 5 replicas, run with the paper's explicit Euler at
# dt = 1e-4 and with the linearly implicit lumen step at dt = 5e-4 (1e-3 ends in a T1 storm). Compare the
# labels and the reduced-volume and energy distributions of the two arms
# (bench/dt_study.py). The seed is the slowest axis, so an interrupted campaign holds
# complete replicas of every point; rerun resumes.
# Runs: 40 (4 points x 2 schemes x 5 seeds).
# Cost (organoid sweep --dry-run, default cost model): 3.85 core-hours for 40 runs.

name: dt_study_nc300
base: ../paper/fig1d_branched.yaml

set:
  name: dt_study_nc300
  output.snapshot_dt: null        # final shape only
  protocol.stop_when_converged: true

axes:
  seed: [1, 2, 3, 4, 5]                         # replicas (slowest: complete replicas first)
  "protocol.integrator, protocol.dt": [[lumen_implicit, 5.0e-4], [euler, 1.0e-4]]
  "model.alpha, model.beta": [[0.7, 0.5], [1.1, 0.5], [1.2, 1.2], [0.5, 1.1]]  # Fig. 1d: branched, budded, spherical, stomatocyte
