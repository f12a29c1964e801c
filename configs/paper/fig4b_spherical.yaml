# Fig. 4b: the spherical point (1.2, 1.2) grown from 100 to 300 cells without activity;
# the paper: the shape stays spherical.
# Rozman, Krajnc & Ziherl, "growing organoids" (Methods; issue 14).
# Units (MODEL.md): lengths V_cell^(1/3), energies Gamma_l V_cell^(2/3), time tau_0 = 1/(Gamma_l mu).
#
# What the paper says: start at N_c = 100, each cell starts growing at rate 1/tau_d,
# tau_d = 2000, its preferred volume rises at 1/tau_g, tau_g = 1, until it has doubled,
# then it divides; stop at 300 cells; v_lumen follows the Methods rescaling with N_c
# replaced by the total preferred volume; k_T1^(0) = 0 (passive T1s only).
# What we chose: t_max = 3000 (not stated: the run ends at the target, expected at
# t = 2000 ln 3 ~ 2200 with a s.d. of about 2000 sqrt(1/100 - 1/300) ~ 160 from the
# Poisson onsets, so 3000 is a margin of about 4.8 s.d.; should it be hit, the run ends
# below 300 cells at t_max, status finished); v_lumen rescaled at each division, not
# each step (MODEL.md "Growth and division"); seed 0, the shell of fig1d; snapshots
# every 50.
# Cost (the cost model of organoid sweep --dry-run): 9.6 min (0.159 core-hours).

name: fig4b_spherical       # free label, stored in the run file
seed: 0                   # seed of every random draw of the run (growth onsets, divisions)

model:                    # mechanical parameters (MODEL.md "Energy")
  n_cells: 100            # initial number of cells N_c (grows to growth.target_n_cells)
  alpha: 1.2              # apical tension Gamma_a / Gamma_l
  beta: 1.2               # basal tension Gamma_b / Gamma_l
  v_lumen: null           # derived: the Methods rescaling, 8.534 at N_c = 100 ...
  lumen_rescaling: true   # ... and after each division from the total preferred volume sum V0 (100 at 300)
  k_cell: 100.0           # cell-volume modulus: K_cell (V_cell - V0)^2, no factor 1/2
  k_lumen: 100.0          # lumen-volume modulus: K_lumen (V_lumen - v_lumen)^2, no factor 1/2
  v0_cell: 1.0            # preferred cell volume V0 (the volume unit; a growing cell's rises to 2)

protocol:                 # time integration (MODEL.md "Dynamics")
  dt: 1.0e-4              # explicit-Euler time step (the paper's)
  t_pre: 5.0              # pre-relaxation at k_T1 = 0, no growth, before the main phase
  t_max: 3000.0           # long enough to reach 300 cells (expected at t ~ 2200, s.d. ~ 160); the target stop ends the run
  max_step: 0.5           # a vertex moving farther than this in one step marks the run unstable
  rise_window: 100        # unstable when the energy rose in over a quarter of this many recent steps (corrected for the V0 rise)
  stop_when_converged: true  # ignored with growth on (a growing run never stops early)

initial:                  # initial spherical shell (MODEL.md "Initial shell")
  shell_seed: 0           # seed of the Thomson multi-starts
  thomson_starts: 8       # seeded Thomson (Coulomb) starts; the lowest energy wins
  min_junction: 0.05      # shell junctions shorter than this are flipped (T1) before the run

t1:                       # threshold T1 scheme (MODEL.md "T1 transitions")
  passive: true           # passive T1 when l = (l_apical + l_basal)/2 < dl and l decreased over the last step
  dl: 0.15                # passive threshold delta l (the paper's)
  rosette_time: 2.0e-3    # a T1 leaves a four-way rosette (merged vertex) for this long
  split_length: 5.0e-4    # then splits it into a fresh junction of this length

activity:                 # active T1 rate k_T1(t) of the main phase
  profile: none          # k_T1^(0) = 0: passive T1s only
  k_t1: 0.0
  rescale_with_n_cells: false  # no activity to rescale

growth:                   # cell growth and division (MODEL.md "Growth and division")
  enabled: true           # a non-growing cell starts growing at rate 1/tau_d; V0 rises to 2, then it divides
  tau_d: 2000.0           # mean waiting time before growth (Methods)
  tau_g: 1.0              # V0 rises at 1/tau_g (Methods)
  target_n_cells: 300     # the run stops (status finished) at the division that brings N_c to 300

output:                   # what is recorded
  trace_dt: 1.0           # time between rows of /trace (energy, volumes, n_cells, ...)
  snapshot_dt: 50.0       # time between stored shapes in /snapshots (null: none); each has its own topology
