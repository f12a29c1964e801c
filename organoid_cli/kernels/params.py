"""Index tables and option codes of the compiled time loop's parameter and state arrays
(``fpar``, ``ipar``, ``dstate``, ``counts`` of kernels.dynamics.LoopState), shared by the
loop (kernels.dynamics), the rosettes (kernels.rosettes) and the Python front
(organoid_cli.model.dynamics).  Plain integers: Numba folds them as compile-time constants."""
from __future__ import annotations

# float parameters (fpar)
F_ALPHA, F_BETA, F_K_CELL, F_K_LUMEN, F_V_LUMEN, F_DT, F_MAX_STEP, F_RISE_WINDOW = 0, 1, 2, 3, 4, 5, 6, 7
F_DL, F_ROSETTE_TIME, F_SPLIT, F_K0, F_T_MAX, F_REFRACTORY = 8, 9, 10, 11, 12, 13
F_TAU_D, F_TAU_G = 14, 15  # growth (ipar[I_GROWTH] != 0): onset time scale and growth time
# OU line tensions (ipar[I_ACTIVITY] == ACTIVITY_OU): sigma^(0), tau, time between exact OU updates
F_SIGMA0, F_TAU_OU, F_OU_DT = 16, 17, 18
# the per-edge passive trigger (t1.edge_trigger; 0: off): an apical or basal edge shorter than this
F_EDGE = 19
N_FPAR = 20
# integer parameters (ipar)
I_PASSIVE, I_PROFILE, I_SCHEME, I_LENGTH, I_RESOLUTION, I_FLIP_BACK, I_GROWTH, I_ACTIVITY = 0, 1, 2, 3, 4, 5, 6, 7
I_ACTIVE_ON, I_COLLAPSE = 8, 9
N_IPAR = 10
# what a T1 collapses into the rosette (ipar[I_COLLAPSE]): the apical and the basal pair
# (both), or the apical pair only (apical: the Methods' "the two apical vertices ... are
# first moved to the average of their previous positions"; the basal vertices stay where
# they are and only the basal network's connectivity changes)
COLLAPSE_BOTH, COLLAPSE_APICAL = 0, 1
COLLAPSES = {"both": COLLAPSE_BOTH, "apical": COLLAPSE_APICAL}
# which junctions an active T1 event may flip (ipar[I_ACTIVE_ON]): any junction, or only one
# at least dl long (the Methods: "junctions longer than the threshold undergo the transition
# with a probability k_T1 dt / E"; an event on a shorter one is dropped)
ACTIVE_ON_ANY, ACTIVE_ON_LONGER = 0, 1
ACTIVE_ONS = {"any": ACTIVE_ON_ANY, "longer_than_dl": ACTIVE_ON_LONGER}
# activity scheme (ipar[I_ACTIVITY]): active T1 rate k_T1(t), or fluctuating (OU) line tensions sigma(t)
ACTIVITY_RATE, ACTIVITY_OU = 0, 1
ACTIVITY_SCHEMES = {"rate": ACTIVITY_RATE, "ou": ACTIVITY_OU}
# rule against flip-back of fresh junctions (ipar[I_FLIP_BACK])
FLIP_BACK_DECREASED, FLIP_BACK_HYSTERESIS, FLIP_BACK_REFRACTORY = 0, 1, 2
FLIP_BACKS = {"decreased": FLIP_BACK_DECREASED, "hysteresis": FLIP_BACK_HYSTERESIS,
              "refractory": FLIP_BACK_REFRACTORY}
#: prev_len of a fresh junction under the hysteresis rule: exempt until it has once been >= dl
EXEMPT = -1.0
# how a rosette ends (ipar[I_RESOLUTION]): split in the new topology, or as the forces
# decide -- every rosette (forces, forces_fastest) or only those a passive T1 began
# (forces_passive: the active ones split, as the paper's)
RESOLUTION_SPLIT, RESOLUTION_FORCES, RESOLUTION_FORCES_FASTEST, RESOLUTION_FORCES_PASSIVE = 0, 1, 2, 3
RESOLUTIONS = {"split": RESOLUTION_SPLIT, "forces": RESOLUTION_FORCES, "forces_fastest": RESOLUTION_FORCES_FASTEST,
               "forces_passive": RESOLUTION_FORCES_PASSIVE}
#: values of a junction's in_rosette flag: not in a rosette, in one an active T1 began, in
#: one a passive T1 began (every test of the flag is "!= 0" but forces_passive's)
ROSETTE_NONE, ROSETTE_ACTIVE, ROSETTE_PASSIVE = 0, 1, 2
# junction length of the passive threshold (ipar[I_LENGTH]): (l_a + l_b)/2, the midplane
# edge |m_j - m_k|, the apical edge l_a, or min(l_a, l_b)
LENGTH_MEAN, LENGTH_MIDPLANE, LENGTH_APICAL, LENGTH_MIN = 0, 1, 2, 3
LENGTHS = {"mean": LENGTH_MEAN, "midplane": LENGTH_MIDPLANE, "apical": LENGTH_APICAL, "min": LENGTH_MIN}
# time-step schemes (ipar[I_SCHEME]; MODEL.md "Time-step stability")
SCHEME_EULER, SCHEME_LUMEN_IMPLICIT = 0, 1
SCHEMES = {"euler": SCHEME_EULER, "lumen_implicit": SCHEME_LUMEN_IMPLICIT}
# activity profiles: k_T1(t) of the rate scheme, sigma(t) of the OU scheme
PROFILE_NONE, PROFILE_CONSTANT, PROFILE_LINEAR, PROFILE_STEP = 0, 1, 2, 3
PROFILES = {"none": PROFILE_NONE, "constant": PROFILE_CONSTANT, "linear": PROFILE_LINEAR, "step": PROFILE_STEP}
# dynamic state (dstate, float64), kept between calls
D_T, D_ENERGY, D_RISING, D_LAMBDA, D_TAU, D_STEPS, D_T1_RATE = 0, 1, 2, 3, 4, 5, 6
D_GROW_LAMBDA, D_GROW_TAU = 7, 8  # growth onsets: integrated rate since the last onset, next Exp(1) threshold
D_OU_NEXT = 9  # OU line tensions: time of the next exact update (+inf before the main phase drew them)
N_DSTATE = 10
# counters (counts, int64), kept between calls
C_PASSIVE, C_ACTIVE, C_REFUSED, C_N_ROSETTES, C_N_FACES, C_ACTIVE_LOST, C_HELD, C_REVERTED = 0, 1, 2, 3, 4, 5, 6, 7
# growth: cells in the growing list, growth onsets so far, the cell the loop returned for (STEP_DIVIDE),
# divisions done and division attempts refused (the cell waits) -- the last two counted by the Python side
C_N_GROWING, C_ONSETS, C_DIVIDE_CELL, C_DIVISIONS, C_DIVISION_WAITS = 8, 9, 10, 11, 12
# active T1 events dropped because their junction was shorter than dl (ipar[I_ACTIVE_ON] = ACTIVE_ON_LONGER)
C_ACTIVE_SHORT = 13
# full rebuilds of the face batches because a group ran out of dead lanes or a row of room (face_update.refresh_faces)
C_FACE_REBUILDS = 14
N_COUNTS = 15
