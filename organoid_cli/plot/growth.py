"""Kind ``growth``: the reduced volume against the cell number of growing organoids
(Fig. 4a), one curve per (alpha, beta, k_T1^(0)): at each N_c the mean over the
replicas with a band of +-1 s.d., from each run file's trace (columns ``n_cells`` and
``reduced_volume``, the midplane reduced volume of the trace rows).

A run's value at a cell count is its last main-phase trace row with that N_c (the
shape just before the next division, the most relaxed one at that count); the mean and
s.d. at a count are over the replicas whose trace has a row at it (two divisions within
one trace_dt leave a count out of a trace), the s.d. (ddof = 1) only where 2 or more do.
Runs without growth (catalog column ``growth``) are left out; none left is a PlotError.
Options: ``alpha``, ``beta``, ``k_t1``, ``points``, ``include_nonphysical`` (with the
overlap analysis, runs whose final shape is non-physical are left out by default;
without it every run counts)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..store import PHASE_MAIN
from .data import PlotError, need_run_files, read_run_file
from .options import Options
from .selection import catalog_rows, select, select_points, with_keys
from .style import KT1, NC, OKABE_ITO, SYMBOLS, check_output, fmt, n_runs, new_figure, outside_legend, save

GROWTH_OPTIONS = ("alpha", "beta", "k_t1", "dt", "points", "include_nonphysical")
#: curve colours, in the order of the (alpha, beta, k) groups
COLORS = (OKABE_ITO["sky"], OKABE_ITO["green"], OKABE_ITO["orange"], OKABE_ITO["vermillion"], OKABE_ITO["blue"],
          OKABE_ITO["purple"], OKABE_ITO["yellow"], OKABE_ITO["black"])


def reduced_volume_by_count(trace: dict) -> dict[int, float]:
    """N_c -> reduced volume of the last main-phase trace row with that N_c."""
    phase = np.asarray(trace["phase"])
    n = np.asarray(trace["n_cells"])[phase == PHASE_MAIN]
    v = np.asarray(trace["reduced_volume"], dtype=float)[phase == PHASE_MAIN]
    return {int(c): float(v[i]) for i, c in enumerate(n)}  # later rows overwrite earlier ones


def growth_curve(traces: list[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(counts, mean, s.d., runs per count) over the traces of the replicas of one point."""
    per_run = [reduced_volume_by_count(t) for t in traces]
    counts = np.array(sorted(set().union(*per_run)), dtype=np.int64)
    mean, sd, runs = [], [], []
    for c in counts:
        v = np.array([r[c] for r in per_run if c in r])
        mean.append(v.mean())
        sd.append(v.std(ddof=1) if v.size > 1 else np.nan)
        runs.append(v.size)
    return counts, np.array(mean), np.array(sd), np.array(runs)


def _read_trace(path: str, what: str) -> dict:
    trace = read_run_file(path)["trace"]
    if "n_cells" not in trace or "reduced_volume" not in trace:
        raise PlotError(f"{what}: {path} has no trace column n_cells (a run file from before growth was built)")
    return trace


def plot_growth(path: Path, out: Path, options: dict) -> Path:
    """Reduced volume against cell number of growing runs, mean +- s.d. over replicas (Fig. 4a)."""
    what = "growth"
    opts = Options(what, options, GROWTH_OPTIONS)
    out = check_output(out)
    need_run_files(path, what)  # the traces
    df = catalog_rows(path, opts, what)
    grows = df["growth"].fillna(False).astype(bool) if "growth" in df else None
    if grows is None or not grows.any():
        raise PlotError(f"{what}: no growing runs in {path} (growth.enabled: true; Fig. 4 presets "
                        f"configs/paper/fig4*.yaml)")
    df = select_points(select(df[grows.to_numpy()].reset_index(drop=True), opts, what,
                              keys=("alpha", "beta", "k_t1")), opts, what)
    df = with_keys(df)
    fig, ax = new_figure(6.6, 4.2, layout="constrained")
    handles, nmin, nmax = [], 10 ** 9, 0
    for i, ((a, b, k), g) in enumerate(df.groupby(["_a", "_b", "_k"], sort=True)):
        counts, mean, sd, runs = growth_curve([_read_trace(p, what) for p in g["path"]])
        color = COLORS[i % len(COLORS)]
        label = rf"$\alpha$ = {fmt(a)}, $\beta$ = {fmt(b)}" + (f", {KT1} = {fmt(k)}" if k > 0 else "") \
            + f" ({len(g)} run{'s' if len(g) > 1 else ''})"
        (h,) = ax.plot(counts, mean, color=color, linewidth=1.4, label=label, zorder=3)
        ax.fill_between(counts, mean - sd, mean + sd, color=color, alpha=0.25, linewidth=0, zorder=2)
        handles.append(h)
        nmin, nmax = min(nmin, len(g)), max(nmax, len(g))
    ax.set_xlabel(f"cell number {NC}")
    ax.set_ylabel(SYMBOLS["v"])
    ax.set_title(f"Growing organoids: mean ± s.d. over {n_runs(nmin, nmax)} per point")
    outside_legend(ax, handles, title=r"($\alpha$, $\beta$)")
    return save(fig, out)


KINDS = {"growth": plot_growth}
