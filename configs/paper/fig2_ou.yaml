# Fig. 2h-m of Rozman, Krajnc & Ziherl as a sweep: the fluctuating line-tension (OU) scheme
# at the branched pair (0.7, 0.5) over the activity sigma^(0), with both temporal profiles,
# to find where branching sets in for either (the paper shows 0.15 / 0.35 linear and
# 0.15 / 0.25 step; configs/paper/fig2i, fig2j, fig2l, fig2m.yaml are those four single runs).
#   organoid sweep configs/paper/fig2_ou.yaml -o results/fig2_ou --jobs N
#   organoid analyze results/fig2_ou && organoid classify results/fig2_ou
#   organoid plot energy-activity results/fig2_ou -o results/fig2_ou/energy_activity.png
#
# What the paper says: branched morphologies form in both variants "provided that the
# activity parameter sigma^(0) is large enough" (Figs. 2j and m); not at 0.15.
# What we chose: sigma^(0) = 0.05, 0.15, 0.25, 0.35 for the linear and the step profile
# (everything else as fig2j.yaml: N_c = 300, v_lumen = 100, t_max = 1000, dl = 0.01,
# exact OU updates every 1e-3), one run each; the seed derives from sweep_seed.
#
# Runs: 2 profiles x 4 sigma = 8.
# Cost (organoid sweep --dry-run, default cost model): 1.28 core-hours for 8 runs.

name: fig2_ou                     # free label of the sweep (the manifest records it)
base: fig2j.yaml                  # OU scheme, N_c = 300, (0.7, 0.5), t_max = 1000, dl = 0.01

set:                              # dotted overrides applied to the base before the axes
  name: fig2_ou                   # run label stored in every run file

axes:
  activity.profile: [linear, step]             # sigma(t): linear to 0 at t_max, or sigma0 then 0 at t_max/2
  activity.sigma: [0.05, 0.15, 0.25, 0.35]     # sigma^(0) [Gamma_l V_cell^(1/3)]

replicas: 1                       # one run per point; its seed derives from sweep_seed (default 0)
