# Supplementary Fig. 4a of Rozman, Krajnc & Ziherl: the four Fig. 1d organoids with a
# soft lumen-volume constraint.
#   organoid sweep configs/paper/suppfig4a.yaml -o results/suppfig4a --jobs N
#
# What the paper says (Supp. Fig. 4a caption; Results, after Supp. Fig. 3):
# - K_lumen = 100, 1, 0.1, 0.01 and 0.001 for four sets of alpha and beta; the
#   preferred lumen volume is 100, and the actual one is given under each shape.
# - If K_lumen is small compared with alpha and beta (0.001, say), the actual and the
#   preferred lumen volumes differ considerably and the organoids lack clear features,
#   more or less round.
# What the paper does not say, and what we chose: the four sets - we take the Fig. 1d
# pairs, (0.7, 0.5), (1.1, 0.5), (0.5, 1.1), (1.2, 1.2), as Supp. Fig. 3 does - and the
# protocol, that of Fig. 1d (k_T1^(0) = 200, linear profile, t_max = 1000, t_pre = 5,
# dt = 1e-4). K_lumen = 100 is the default (Methods), so its four runs are the Fig. 1d
# shapes made again under this sweep's name. One run per point (seed from sweep_seed),
# as the figure shows single shapes. The catalog's v_lumen is the actual final lumen
# volume.
#
# Runs: 4 pairs x 5 moduli = 20.
# Cost (organoid sweep --dry-run, default cost model): 3.2 core-hours for 20 runs.

name: suppfig4a                   # free label of the sweep (the manifest records it)
base: fig1d_branched.yaml         # k_T1^(0) = 200 linear, t_max = 1000

set:                              # dotted overrides applied to the base before the axes
  name: suppfig4a                 # run label stored in every run file
  model.n_cells: 300              # N_c
  model.v_lumen: 100.0            # the preferred lumen volume of the caption
  model.lumen_rescaling: false
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0
  protocol.t_max: 1000.0          # the Fig. 1d protocol
  activity.profile: linear        # k_T1(t) = k0 (t_max - t)/t_max
  activity.k_t1: 200.0            # k_T1^(0)
  activity.rescale_with_n_cells: false
  output.trace_dt: 1.0            # energy, volumes, T1 counts every time unit
  output.snapshot_dt: 100.0       # shapes during the active phase

axes:                             # the last axis varies fastest
  "model.alpha, model.beta":      # zipped: the four Fig. 1d pairs
    - [0.7, 0.5]                  # branched
    - [1.1, 0.5]                  # budded
    - [0.5, 1.1]                  # stomatocyte
    - [1.2, 1.2]                  # spherical
  model.k_lumen: [100.0, 1.0, 0.1, 0.01, 0.001]   # K_lumen of the caption

replicas: 1                       # one run per point; its seed derives from sweep_seed (default 0)
