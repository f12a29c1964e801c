# The T1-rule experiments of issue 12 (phase-diagram fidelity): every candidate rule
# at the points where the paper states a morphology.
#   organoid sweep configs/studies/t1_rules.yaml -o results/t1_rules --jobs N
#
# Points (N_c = 300, v_lumen = 100):
# - k_T1^(0) = 0 (t_max = 2000, Fig. 1c, e and the Results' domain rules):
#   spherical (1.2, 1.2), (0.9, 1.3); stomatocyte (0.5, 1.1), (0.7, 0.7), (0.7, 0.5);
#   budded (1.5, 0.3), (1.3, 0.4), (1.1, 0.5), (1.2, 0.2);
# - k_T1^(0) = 200 linear (t_max = 1000, Fig. 1d, f): branched (0.7, 0.5), budded
#   (1.1, 0.5), spherical (1.2, 1.2), stomatocyte (0.5, 1.1), and the budded corner
#   (1.5, 0.3) where the default rules end in a flip-flop storm.
# Rule variants (one axis, zipped): the default (t1.flip_back decreased, t1.resolution
# split, the exact dual shell), the rosette ended by the forces, the hysteresis rule,
# and a noisy start (initial.position_noise 0.02).
# What we chose: one run per point and variant (one seed from sweep_seed; at k_T1 = 0 the mechanics is
# deterministic); the paper's explicit Euler at dt = 1e-4 (the defaults); early stop on.
#
# Runs: 14 points x 4 variants = 56.
# Cost (organoid sweep --dry-run, default cost model): 14.7 core-hours for 56 runs.

name: t1_rules
base: ../paper/fig1d_branched.yaml

set:
  name: t1_rules
  output.snapshot_dt: 100.0

axes:
  "model.alpha, model.beta, activity.profile, activity.k_t1, protocol.t_max":
    - [1.2, 1.2, none, 0.0, 2000.0]
    - [0.9, 1.3, none, 0.0, 2000.0]
    - [0.5, 1.1, none, 0.0, 2000.0]
    - [0.7, 0.7, none, 0.0, 2000.0]
    - [0.7, 0.5, none, 0.0, 2000.0]
    - [1.5, 0.3, none, 0.0, 2000.0]
    - [1.3, 0.4, none, 0.0, 2000.0]
    - [1.1, 0.5, none, 0.0, 2000.0]
    - [1.2, 0.2, none, 0.0, 2000.0]
    - [0.7, 0.5, linear, 200.0, 1000.0]
    - [1.1, 0.5, linear, 200.0, 1000.0]
    - [1.2, 1.2, linear, 200.0, 1000.0]
    - [0.5, 1.1, linear, 200.0, 1000.0]
    - [1.5, 0.3, linear, 200.0, 1000.0]
  "t1.flip_back, t1.resolution, initial.position_noise":
    - [decreased, split, 0.0]
    - [decreased, forces, 0.0]
    - [hysteresis, split, 0.0]
    - [decreased, split, 0.02]
