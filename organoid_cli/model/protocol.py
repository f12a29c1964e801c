"""Protocol functions of time and cell number (Methods, "Volume and active T1 rate rescaling")."""
from __future__ import annotations

import math

from scipy.optimize import brentq

#: Reference point of the rescaling: v_lumen(300) = 100.
REFERENCE_N_CELLS = 300
REFERENCE_V_LUMEN = 100.0

#: Values of the trace column ``phase``: pre-relaxation (t < 0, no activity, no growth)
#: and the main phase.
PHASE_PRE, PHASE_MAIN = 0, 1


def rescaled_lumen_volume(n_cells: float, n_ref: float = REFERENCE_N_CELLS,
                          v_ref: float = REFERENCE_V_LUMEN) -> float:
    """Preferred lumen volume v(N) solving (v + N)^(1/3) - v^(1/3) = (v_ref + n_ref)^(1/3) - v_ref^(1/3).

    Units: cell volumes.  ``n_cells`` may be a total preferred tissue volume (growth).
    Raises ValueError when no positive solution exists (N below about 21: the shell
    cannot be that thick).
    """
    target = (v_ref + n_ref) ** (1 / 3) - v_ref ** (1 / 3)

    def f(v: float) -> float:
        return (v + n_cells) ** (1 / 3) - v ** (1 / 3) - target

    # f decreases monotonically in v; f(0) = N^(1/3) - target.
    if f(0.0) <= 0.0:
        raise ValueError(
            f"no positive rescaled lumen volume for N = {n_cells:g} "
            f"(needs N^(1/3) > {target:.4f}, i.e. N > {target ** 3:.1f})"
        )
    hi = max(1.0, v_ref)
    while f(hi) > 0.0:
        hi *= 2.0
    return float(brentq(f, 0.0, hi, xtol=1e-14, rtol=1e-14, maxiter=500))


def shell_radii(n_cells: int, v_lumen: float) -> tuple[float, float]:
    """Apical and basal radii of the perfect shell: R_in = (3 v/4pi)^(1/3), R_out = (3 (v+N)/4pi)^(1/3)."""
    r_in = (3.0 * v_lumen / (4.0 * math.pi)) ** (1 / 3)
    r_out = (3.0 * (v_lumen + n_cells) / (4.0 * math.pi)) ** (1 / 3)
    return r_in, r_out


def n_junctions(n_cells: int) -> int:
    """Junctions of a closed shell of 3-fold vertices: E = 3 N_c - 6."""
    return 3 * int(n_cells) - 6


def junction_rate_scale(n_cells: int, n_ref: int = REFERENCE_N_CELLS) -> float:
    """Active-rate rescaling E(N_c)/E(300) (Methods): equal per-junction T1 probability."""
    return n_junctions(n_cells) / n_junctions(n_ref)


#: Most active T1s a junction may be asked for per time step on average (k_T1 dt / E).
#: Next-event sampling draws k_T1 dt events per step, so a rate above this makes one
#: step loop over more events than there are junctions (k_T1 = inf: for ever); a real
#: rate is below 1e-3 (k_T1 = 1000 at dt = 1e-4 and N_c = 300 gives 1.1e-4).
MAX_ACTIVE_T1_PER_JUNCTION_STEP = 1.0


def active_rate_per_junction_step(k_t1: float, dt: float, n_junctions_: int) -> float:
    """Expected active T1s per junction and time step: k_T1 dt / E."""
    return k_t1 * dt / max(1, n_junctions_)


def check_active_rate(k_t1: float, dt: float, n_junctions_: int, name: str = "activity.k_t1") -> None:
    """ValueError (one line naming ``name``) unless k_T1 is finite, >= 0 and asks at most
    MAX_ACTIVE_T1_PER_JUNCTION_STEP active T1s per junction and step."""
    import math

    if not (math.isfinite(k_t1) and k_t1 >= 0.0):
        raise ValueError(f"{name}: {k_t1:g} is not a finite rate >= 0")
    per = active_rate_per_junction_step(k_t1, dt, n_junctions_)
    if per > MAX_ACTIVE_T1_PER_JUNCTION_STEP:
        raise ValueError(f"{name}: {k_t1:g} asks {per:.3g} active T1s per junction and time step (k_T1 dt / E, "
                         f"dt = {dt:g}, E = {n_junctions_} junctions); at most "
                         f"{MAX_ACTIVE_T1_PER_JUNCTION_STEP:g}")
