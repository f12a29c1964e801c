"""The reduced volume of a growing organoid as a function of its cell number (Fig. 4a).

A run's value at a cell count N_c is that of its last main-phase trace row with that
N_c: the shape just before the next division, the most relaxed one at that count. Two
divisions within one ``output.trace_dt`` leave a count out of a trace.
"""
from __future__ import annotations

import numpy as np

from ..store import PHASE_MAIN


def reduced_volume_by_count(trace: dict) -> dict[int, float]:
    """N_c -> reduced volume of the last main-phase trace row with that N_c.

    Parameters
    ----------
    trace : dict
        Trace columns of a run file (``phase``, ``n_cells``, ``reduced_volume``: the
        midplane reduced volume v = 6 sqrt(pi) V / A^(3/2), dimensionless).

    Returns
    -------
    dict
        Cell count -> v of the last main-phase row with that count.
    """
    phase = np.asarray(trace["phase"])
    n = np.asarray(trace["n_cells"])[phase == PHASE_MAIN]
    v = np.asarray(trace["reduced_volume"], dtype=float)[phase == PHASE_MAIN]
    return {int(c): float(v[i]) for i, c in enumerate(n)}  # later rows overwrite earlier ones


def growth_profile(trace: dict) -> np.ndarray:
    """v(N_c) as an array indexed by N_c, NaN at counts the trace has no row at.

    Parameters
    ----------
    trace : dict
        As for :func:`reduced_volume_by_count`.

    Returns
    -------
    numpy.ndarray
        float64 array of length max(N_c) + 1; entry N_c is v at that count (NaN where
        the run never had that count in its main phase, e.g. below its start).
    """
    by_count = reduced_volume_by_count(trace)
    out = np.full(max(by_count, default=-1) + 1, np.nan)
    for count, v in by_count.items():
        out[count] = v
    return out


def counts_of_profile(profile: np.ndarray) -> dict[int, float]:
    """The inverse of :func:`growth_profile`: N_c -> v at the finite entries."""
    profile = np.asarray(profile, dtype=float)
    return {int(c): float(profile[c]) for c in np.flatnonzero(np.isfinite(profile))}


def growth_curve(per_run: list[dict[int, float]]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mean and spread over replicas of v(N_c).

    Parameters
    ----------
    per_run : list of dict
        One :func:`reduced_volume_by_count` mapping per replica of one point.

    Returns
    -------
    counts, mean, sd, runs : numpy.ndarray
        The cell counts any replica has, the mean of v over the replicas that have the
        count, its s.d. (ddof = 1; NaN where only one replica has it) and that number
        of replicas.
    """
    counts = np.array(sorted(set().union(*per_run)), dtype=np.int64)
    mean, sd, runs = [], [], []
    for c in counts:
        v = np.array([r[c] for r in per_run if c in r])
        mean.append(v.mean())
        sd.append(v.std(ddof=1) if v.size > 1 else np.nan)
        runs.append(v.size)
    return counts, np.array(mean), np.array(sd), np.array(runs)
