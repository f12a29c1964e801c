# Fig. 2m of Rozman, Krajnc & Ziherl: the (alpha, beta) = (0.7, 0.5) organoid with the
# fluctuating line-tension scheme of junctional activity instead of the active T1 rate:
# Ornstein-Uhlenbeck tensions on every junction, sigma(t) step from sigma^(0) = 0.25.
# The paper: branched (sigma^(0) large enough).
#   organoid run configs/paper/fig2m.yaml -o results/fig2m.h5
# Units (MODEL.md): lengths V_cell^(1/3), energies Gamma_l V_cell^(2/3), time tau_0 = 1/(Gamma_l mu),
# line tensions Gamma_l V_cell^(1/3).
#
# What the paper says (Results, "Active cell rearrangements"; Methods, "T1 transitions"):
# - w_gamma = sum_junctions gamma_i(t) (l_a,i + l_b,i); d gamma_i/dt = -gamma_i/tau + xi_i,
#   <xi_i(t) xi_j(t')> = (2 sigma^2/tau) delta_ij delta(t - t'), tau = 1;
# - sigma linear from sigma^(0) to 0 (Fig. 2h-j), or step: sigma^(0), then an equally long
#   period at 0 (Fig. 2k-m); T1s only when a junction is shorter than 0.01;
# - N_c = 300, v_lumen = 100, t_max = 1000 (the protocol of Fig. 1d / 2a).
# What we chose (MODEL.md "OU line-tension scheme"): the exact OU transition every
# activity.ou_dt = 1e-3 (tau/1000; a time, so the statistics do not depend on dt),
# tensions drawn from the stationary law N(0, sigma(0)^2) at t = 0 and for each junction
# a T1 creates (at sigma(t)); the passive rule as in the rate scheme ("l decreased over
# the last step") with dl = 0.01; no active T1s.
# Cost (the cost model of organoid sweep --dry-run): 9.6 min (0.16 core-hours).

name: fig2m              # free label, stored in the run file
seed: 0                   # seed of every random draw of the run (the line tensions)

model:                    # mechanical parameters (MODEL.md "Energy")
  n_cells: 300            # number of cells N_c
  alpha: 0.7              # apical tension Gamma_a / Gamma_l
  beta: 0.5               # basal tension Gamma_b / Gamma_l
  v_lumen: 100.0          # preferred lumen volume in cell volumes (the paper's reference value)
  lumen_rescaling: false  # keep v_lumen as given
  k_cell: 100.0           # cell-volume modulus: K_cell (V_cell - V0)^2, no factor 1/2
  k_lumen: 100.0          # lumen-volume modulus: K_lumen (V_lumen - v_lumen)^2, no factor 1/2
  v0_cell: 1.0            # preferred cell volume V0 (the volume unit)

protocol:                 # time integration (MODEL.md "Dynamics")
  dt: 1.0e-4              # explicit-Euler time step (the paper's)
  t_pre: 5.0              # pre-relaxation without activity before the main phase
  t_max: 1000.0           # length of the main phase
  max_step: 0.5           # a vertex moving farther than this in one step marks the run unstable
  rise_window: 100        # unstable when the energy rose in over a quarter of this many recent steps
  stop_when_converged: true  # end early once the activity is over and nothing moves (never before)

initial:                  # initial spherical shell (MODEL.md "Initial shell")
  shell_seed: 0           # seed of the Thomson multi-starts
  thomson_starts: 8       # seeded Thomson (Coulomb) starts; the lowest energy wins
  min_junction: 0.05      # shell junctions shorter than this are flipped (T1) before the run

t1:                       # T1 transitions (MODEL.md "T1 transitions")
  passive: true           # T1 when l = (l_apical + l_basal)/2 < dl and l decreased over the last step
  dl: 0.01                # the OU scheme's threshold (Methods: "falls under 0.01")
  rosette_time: 2.0e-3    # a T1 leaves a four-way rosette (merged vertex) for this long
  split_length: 5.0e-4    # then splits it into a fresh junction of this length

activity:                 # junctional activity of the main phase
  scheme: ou              # fluctuating (Ornstein-Uhlenbeck) line tensions, no active T1 rate
  profile: step           # sigma(t): sigma0 for t < t_max/2, then 0
  sigma: 0.25             # sigma^(0), the long-time s.d. of the tensions at t = 0 [Gamma_l V_cell^(1/3)]
  tau: 1.0                # OU correlation time tau [tau_0] (the paper's)
  ou_dt: 1.0e-3           # time between exact OU updates [tau_0]

output:                   # what is recorded
  trace_dt: 1.0           # time between rows of /trace (energy, sigma, s.d. of the tensions, T1 counts, ...)
  snapshot_dt: 50.0       # time between stored shapes in /snapshots (null: none)
