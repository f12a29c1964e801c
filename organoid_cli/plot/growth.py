"""Kind ``growth``: the reduced volume against the cell number of growing organoids
(Fig. 4a), one curve per (alpha, beta, k_T1^(0)): at each N_c the mean over the
replicas with a band of +-1 s.d., from each run file's trace (columns ``n_cells`` and
``reduced_volume``, the midplane reduced volume of the trace rows).

A run's value at a cell count is its last main-phase trace row with that N_c
(analysis.growth.reduced_volume_by_count); the mean and s.d. at a count are over the
replicas whose trace has a row at it, the s.d. (ddof = 1) only where 2 or more do.
Runs without growth (catalog column ``growth``) are left out; none left is a PlotError.
The values come from the run files' traces; without them (a catalog CSV) from the
catalog column ``v_by_n_cells`` (campaign.catalog.GROWTH_COLUMN, 6 significant digits).
Options: ``alpha``, ``beta``, ``k_t1``, ``points``, ``include_nonphysical`` (with the
overlap analysis, runs whose final shape is non-physical are left out by default;
without it every run counts)."""
from __future__ import annotations

from pathlib import Path

from ..analysis.growth import counts_of_profile, growth_curve, reduced_volume_by_count
from ..campaign.catalog import GROWTH_COLUMN, parse_profile
from .data import PlotError, need_run_files, read_run_file
from .options import Options
from .selection import catalog_rows, select, select_points, with_keys
from .style import KT1, NC, OKABE_ITO, SYMBOLS, check_output, fmt, n_runs, new_figure, outside_legend, save

GROWTH_OPTIONS = ("alpha", "beta", "k_t1", "dt", "points", "include_nonphysical")
#: curve colours, in the order of the (alpha, beta, k) groups
COLORS = (OKABE_ITO["sky"], OKABE_ITO["green"], OKABE_ITO["orange"], OKABE_ITO["vermillion"], OKABE_ITO["blue"],
          OKABE_ITO["purple"], OKABE_ITO["yellow"], OKABE_ITO["black"])


def _read_counts(path: str, what: str) -> dict[int, float]:
    trace = read_run_file(path)["trace"]
    if "n_cells" not in trace or "reduced_volume" not in trace:
        raise PlotError(f"{what}: {path} has no trace column n_cells (a run file from before growth was built)")
    return reduced_volume_by_count(trace)


def _profile_counts(cell, what: str) -> dict[int, float]:
    try:
        profile = parse_profile(cell)
    except ValueError:
        profile = None
    if profile is None:
        raise PlotError(f"{what}: a growing run's {GROWTH_COLUMN} cell is empty or unreadable (rebuild the "
                        f"catalog with organoid catalog build)")
    return counts_of_profile(profile)


def _has_profiles(df) -> bool:
    return GROWTH_COLUMN in df and df[GROWTH_COLUMN].map(lambda c: isinstance(c, str) and bool(c.strip())).all()


def plot_growth(path: Path, out: Path, options: dict) -> Path:
    """Reduced volume against cell number of growing runs, mean +- s.d. over replicas (Fig. 4a)."""
    what = "growth"
    opts = Options(what, options, GROWTH_OPTIONS)
    out = check_output(out)
    df = catalog_rows(path, opts, what)
    grows = df["growth"].fillna(False).astype(bool) if "growth" in df else None
    if grows is None or not grows.any():
        raise PlotError(f"{what}: no growing runs in {path} (growth.enabled: true; Fig. 4 presets "
                        f"configs/paper/fig4*.yaml)")
    df = select_points(select(df[grows.to_numpy()].reset_index(drop=True), opts, what,
                              keys=("alpha", "beta", "k_t1")), opts, what)
    df = with_keys(df)
    # the traces of the run files where they are (every digit), else the catalog's v(N_c)
    from_catalog = df["path"].isna().any() and _has_profiles(df)
    if not from_catalog:
        need_run_files(path, what)
    fig, ax = new_figure(6.6, 4.2, layout="constrained")
    handles, nmin, nmax = [], 10 ** 9, 0
    for i, ((a, b, k), g) in enumerate(df.groupby(["_a", "_b", "_k"], sort=True)):
        per_run = ([_profile_counts(c, what) for c in g[GROWTH_COLUMN]] if from_catalog
                   else [_read_counts(p, what) for p in g["path"]])
        counts, mean, sd, runs = growth_curve(per_run)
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
