# Points of the k_T1^(0) = 0 phase diagram at N_c = 300, v_lumen = 100 (the paper's
# Fig. 1e conditions), one in each domain the paper states in "Phase diagram", to check
# the automatic labels against it: (0.4, 0.4) non-physical or self-overlapping
# (alpha + beta < 0.9), (0.7, 0.7) stomatocyte (0.9 < alpha + beta < 1.9, alpha < 1; the
# alpha ~ beta stomatocytes that need t = 2000), (1.3, 0.4) budded (alpha > 1,
# beta < 0.6), (0.9, 1.3) spherical (alpha + beta > 1.9); and two more in the budded
# domain, (1.1, 0.5) (the Fig. 1d budded pair) and (1.2, 0.2), that probe where an
# alpha > beta shell buckles without rearrangements.  The Fig. 1c presets add (1.2, 1.2),
# (0.5, 1.1) and (1.5, 0.3).
#
# Measured (2026-12-13; docs/guide.md "Checked against the paper"): (0.4, 0.4) unstable at
# t = 110; (0.7, 0.7) hybrid (two invaginations, v = 0.736, still evolving);
# (1.3, 0.4) spherical, v = 0.964, eight bumps of 0.04-0.12 R_eq at the disclination
# scars.  Without active T1s the topology stays that of the Thomson shell (3 passive T1s
# in a whole run): the alpha > beta shells facet at their 5-fold scars instead of budding.
# (0.9, 1.3) spherical, v = 0.993; (1.1, 0.5) spherical, v = 0.957, faceted like
# (1.3, 0.4); (1.2, 0.2) one broad dent between the bumps, labelled stomatocyte,
# v = 0.816.
# Runs: 6, each 2.005e7 steps (t_pre 5 plus t_max 2000).
# Cost (organoid sweep --dry-run, default cost model): 1.91 core-hours for 6 runs.
name: grid_k0_nc300
base: ../paper/fig1c_spherical.yaml

set:
  name: grid_k0_nc300             # run label stored in every run file

axes:
  "model.alpha, model.beta": [[0.4, 0.4], [0.7, 0.7], [1.3, 0.4], [0.9, 1.3], [1.1, 0.5], [1.2, 0.2]]
