# Supplementary Fig. 3 of Rozman, Krajnc & Ziherl: the four Fig. 1d organoids at
# different cell numbers, with lumen volume and active T1 rate rescaled with N_c.
#   organoid sweep configs/paper/suppfig3.yaml -o results/suppfig3 --jobs N
#
# What the paper says (Supp. Fig. 3 caption, Methods "Volume and active T1 rate
# rescaling"):
# - N_c = 100, 200, 300, 400 and 632 at (alpha, beta) = (0.7, 0.5), (1.1, 0.5),
#   (0.5, 1.1) and (1.2, 1.2) (branched, budded, stomatocyte, spherical at N_c = 300).
# - k_T1^(0) = 200 x E(N_c)/E(300), E = 3 N_c - 6 junctions (activity.
#   rescale_with_n_cells), so each junction has the same T1 probability per step.
# - v_lumen(N_c) from (v + N_c)^(1/3) - v^(1/3) = (100 + 300)^(1/3) - 100^(1/3)
#   (model.lumen_rescaling; v_lumen(300) = 100): 8.53, 43.56, 100, 174.25, 403.85
#   for N_c = 100, 200, 300, 400, 632.
# What the paper does not say, and what we chose: the protocol - we take the Fig. 1d
# one (linear profile, t_max = 1000, t_pre = 5, dt = 1e-4; with the rescaled lumen
# the lumen mode allows dt up to ~5e-3 at N_c = 50-100 and more for larger organoids,
# MODEL.md "Time-step stability"); one run per point (seed from sweep_seed), as the
# figure shows single shapes.
# The four pairs form one zipped axis (they vary together, not as a 4 x 4 grid).
#
# Runs: 5 N_c x 4 pairs = 20.
# Cost (organoid sweep --dry-run, default cost model): 3.48 core-hours for 20 runs.

name: suppfig3                    # free label of the sweep (the manifest records it)
base: fig1d_branched.yaml         # k_T1^(0) = 200 linear, t_max = 1000

set:                              # dotted overrides applied to the base before the axes
  name: suppfig3                  # run label stored in every run file
  model.v_lumen: null             # derived from N_c ...
  model.lumen_rescaling: true     # ... by the Methods rescaling (v_lumen(300) = 100)
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0
  protocol.t_max: 1000.0          # the Fig. 1d protocol
  activity.profile: linear        # k_T1(t) = k0 (t_max - t)/t_max
  activity.k_t1: 200.0            # k_T1^(0) at N_c = 300 ...
  activity.rescale_with_n_cells: true   # ... times E(N_c)/E(300) at other N_c
  output.trace_dt: 1.0            # energy, volumes, T1 counts every time unit
  output.snapshot_dt: 100.0       # shapes during the active phase

axes:                             # the last axis varies fastest
  model.n_cells: [100, 200, 300, 400, 632]
  "model.alpha, model.beta":      # zipped: the four Fig. 1d pairs
    - [0.7, 0.5]                  # branched
    - [1.1, 0.5]                  # budded
    - [0.5, 1.1]                  # stomatocyte
    - [1.2, 1.2]                  # spherical

replicas: 1                       # one run per point; its seed derives from sweep_seed (default 0)
