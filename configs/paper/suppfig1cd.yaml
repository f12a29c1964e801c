# Supplementary Fig. 1c, d of Rozman, Krajnc & Ziherl: hybrid shapes of a small organoid.
#   organoid sweep configs/paper/suppfig1cd.yaml -o results/suppfig1cd --jobs N
#
# What the paper says (Supp. Fig. 1 caption; Results, "hybrid" shapes):
# - (c) k_T1^(0) = 0, (alpha, beta) = (1.1, 0.4): a hybrid with multiple invaginations,
#   at the boundary between the stomatocyte and the budded domain.
# - (d) k_T1^(0) = 200: (0.7, 0.65), a hybrid with both evaginations and invaginations,
#   and (0.55, 0.7), multiple invaginations, a discocyte-like shape; hybrids appear at
#   alpha ~ beta.
# - All three at N_c = 100 and v_lumen = 100.
# What the paper does not say, and what we chose: the rate is taken as the caption gives
# it, k_T1^(0) = 200, not rescaled to N_c = 100. The lumen in two arms: v_lumen = 100 as
# the caption says, and the Methods rescaling to N_c = 100 (v_lumen = 8.53, as Supp.
# Fig. 3), because with v_lumen = 100 the 100 cells cannot cover the lumen at their
# preferred area and all three runs end spherical (docs/validation/suppfig1cd.md).
# The protocol is that of
# Fig. 1c (k = 0: no activity, t_max = 2000) and Fig. 1d (k = 200: linear profile,
# t_max = 1000), t_pre = 5 and dt = 1e-4. One run per shape (seed from sweep_seed), as
# the figure shows single shapes.
# The three (alpha, beta, k) triples form one zipped axis, the two lumen choices another.
#
# Runs: 3 shapes x 2 lumens = 6.
# Cost (organoid sweep --dry-run, default cost model): 0.429 core-hours for 6 runs.

name: suppfig1cd                  # free label of the sweep (the manifest records it)
base: fig1d_branched.yaml         # (0.7, 0.5), k0 = 200 linear, t_max = 1000

set:                              # dotted overrides applied to the base before the axes
  name: suppfig1cd                # run label stored in every run file
  model.n_cells: 100              # N_c of the caption
  model.v_lumen: 100.0            # v_lumen of the caption (not rescaled)
  model.lumen_rescaling: false
  protocol.dt: 1.0e-4             # the paper's time step
  protocol.t_pre: 5.0             # pre-relaxation at k_T1 = 0
  protocol.t_max: 1000.0          # with activity: 1000
  activity.profile: linear        # k_T1(t) = k0 (t_max - t)/t_max
  activity.rescale_with_n_cells: false
  output.trace_dt: 1.0            # energy, volumes, T1 counts every time unit
  output.snapshot_dt: 100.0       # shapes along the way

axes:
  model.alpha, model.beta, activity.k_t1: [[1.1, 0.4, 0.0], [0.7, 0.65, 200.0], [0.55, 0.7, 200.0]]
  model.v_lumen, model.lumen_rescaling: [[100.0, false], [null, true]]   # the caption's lumen; the rescaled one

replicas: 1                       # one run per shape

overrides:                        # applied in order, after the axes
  - when: activity.k_t1 == 0      # no activity: the Methods protocol of Fig. 1c, e
    set:
      activity.profile: none
      protocol.t_max: 2000.0
