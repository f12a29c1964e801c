# Fig. 1d of Rozman, Krajnc & Ziherl: budded shape with active T1 transitions,
# k_T1^(0) = 200 decreasing linearly to 0 at t_max = 1000, N_c = 300, v_lumen = 100.
# Units (MODEL.md): lengths V_cell^(1/3), energies Gamma_l V_cell^(2/3), time tau_0 = 1/(Gamma_l mu).
# Cost (the cost model of organoid sweep --dry-run): 9.6 min (0.16 core-hours).

name: fig1d_budded         # free label, stored in the run file
seed: 0                   # seed of every random draw of the run

model:                    # mechanical parameters (MODEL.md "Energy")
  n_cells: 300            # number of cells N_c
  alpha: 1.1              # apical tension Gamma_a / Gamma_l
  beta: 0.5               # basal tension Gamma_b / Gamma_l
  v_lumen: 100.0          # preferred lumen volume in cell volumes (the paper's reference value)
  lumen_rescaling: false  # keep v_lumen as given (at N_c = 300 the rescaling gives 100 anyway)
  k_cell: 100.0           # cell-volume modulus: K_cell (V_cell - V0)^2, no factor 1/2
  k_lumen: 100.0          # lumen-volume modulus: K_lumen (V_lumen - v_lumen)^2, no factor 1/2
  v0_cell: 1.0            # preferred cell volume V0 (the volume unit)

protocol:                 # time integration (MODEL.md "Dynamics")
  dt: 1.0e-4              # explicit-Euler time step (the paper's)
  t_pre: 5.0              # pre-relaxation at k_T1 = 0 before the main phase
  t_max: 1000.0           # length of the main phase (with activity: 1000, Methods)
  max_step: 0.5           # a vertex moving farther than this in one step marks the run unstable
  rise_window: 100        # unstable when the energy rose in over a quarter of this many recent steps
  stop_when_converged: true  # end early once nothing is left to happen (docs/guide.md "Model conventions"; never before activity ends)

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
  profile: linear        # none | constant | linear (k0 (t_max - t)/t_max) | step (k0, then 0 at t_max/2)
  k_t1: 200.0           # k_T1^(0) [1/tau_0]
  rescale_with_n_cells: false  # k_T1 -> k_T1 E(N_c)/E(300) (Methods; no-op at N_c = 300)

output:                   # what is recorded
  trace_dt: 1.0           # time between rows of /trace (energy, volumes, ...)
  snapshot_dt: 50.0       # time between stored shapes in /snapshots (null: none)
