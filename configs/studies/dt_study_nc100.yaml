# Time-step study of issue 11 (docs/performance.md, MODEL.md "Time-step stability"):
# the four Fig. 1d points (N_c = 100, the Methods lumen rescaling (v_lumen = 8.534) and rate rescaling, k_T1^(0) = 200 decreasing linearly
# to 0 at t_max = 1000) with 5 replicas, run with the paper's explicit Euler at
# dt = 1e-4 and with the linearly implicit lumen step at dt = 5e-4 (1e-3 ends in a T1 storm). Compare the
# labels and the reduced-volume and energy distributions of the two arms
# (bench/dt_study.py). The seed is the slowest axis, so an interrupted campaign holds
# complete replicas of every point; rerun resumes.
# Runs: 40 (4 points x 2 schemes x 5 seeds).
# Cost (organoid sweep --dry-run, default cost model): 1.31 core-hours for 40 runs.

name: dt_study_nc100
base: ../paper/fig1d_branched.yaml

set:
  name: dt_study_nc100
  output.snapshot_dt: null        # final shape only
  protocol.stop_when_converged: true
  model.n_cells: 100
  model.v_lumen: null
  model.lumen_rescaling: true
  activity.rescale_with_n_cells: true

axes:
  seed: [1, 2, 3, 4, 5]                         # replicas (slowest: complete replicas first)
  "protocol.integrator, protocol.dt": [[lumen_implicit, 5.0e-4], [euler, 1.0e-4]]
  "model.alpha, model.beta": [[0.7, 0.5], [1.1, 0.5], [1.2, 1.2], [0.5, 1.1]]  # Fig. 1d: branched, budded, spherical, stomatocyte
