"""Kind ``defect-correlations``: the topological pair correlations g5(d), g7(d) of
pentagons and heptagons (/analysis/shape/correlations of each run, as the catalog's
columns g5, g7: campaign.catalog.profile_text), mean and s.d. over the runs of each
(alpha, beta, k_T1^(0)) point, one panel per point (Fig. 2c; Supp. Fig. 8).  Drawn
from the catalog alone, so a catalog CSV will do."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .data import PlotError, require
from .options import Options
from .selection import catalog_rows, mode_label, need_physical_check, select, select_points, with_keys
from .style import KT1, MAX_PANELS, NC, OKABE_ITO, SYMBOLS, check_output, fmt, hide_unused, new_figure, panel_grid, save

CORR_OPTIONS = ("alpha", "beta", "k_t1", "n_cells", "dt", "points", "d_max", "include_nonphysical")


def plot_defect_correlations(path: Path, out: Path, options: dict) -> Path:
    """Pair correlations g5(d), g7(d) of pentagons and heptagons (Fig. 2c, Supp. Fig. 8)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import MaxNLocator

    what = "defect-correlations"
    opts = Options(what, options, CORR_OPTIONS)
    out = check_output(out)
    df = catalog_rows(path, opts, what)
    need_physical_check(df, opts, what)
    require(df, ["g5", "g7"], what)
    df = with_keys(select_points(select(df, opts, what, single=("n_cells",)), opts, what))
    groups = [(key, g) for key, g in df.groupby(["_k", "_a", "_b"], sort=True)]
    if len(groups) > MAX_PANELS:
        raise PlotError(f"{what}: {len(groups)} (alpha, beta, k_t1) points; select at most {MAX_PANELS} "
                        f"with --set points='a1,b1;a2,b2' (or alpha, beta, k_t1)")
    curves = []
    for key, g in groups:
        g5, g7 = _profiles(g["g5"], what), _profiles(g["g7"], what)
        n = max(g5.shape[1], g7.shape[1])
        g5, g7 = (np.pad(c, ((0, 0), (0, n - c.shape[1]))) for c in (g5, g7))
        curves.append((key, g, np.arange(n), g5, g7))
    d_max = opts.int("d_max", None, minimum=1)
    if d_max is None:
        nz = [int(d[np.flatnonzero((c5.mean(0) > 0) | (c7.mean(0) > 0))].max()) for _, _, d, c5, c7 in curves
              if ((c5.mean(0) > 0) | (c7.mean(0) > 0)).any()]
        d_max = max(nz) + 1 if nz else 10
    ncols, nrows = panel_grid(len(curves))
    fig, axes = new_figure(3.3 * ncols + 0.3, 2.7 * nrows + 0.6, nrows=nrows, ncols=ncols, squeeze=False,
                           sharex=True, sharey=True, layout="constrained")
    styles = {5: (OKABE_ITO["orange"], "o", r"$g_5$ (pentagons)"), 7: (OKABE_ITO["blue"], "s", r"$g_7$ (heptagons)")}
    for ax, ((k, a, b), g, d, c5, c7) in zip(axes.flat, curves):
        keep = (d >= 1) & (d <= d_max)
        for n_sides, c in ((5, c5), (7, c7)):
            color, marker, _ = styles[n_sides]
            m, s = c.mean(axis=0)[keep], c.std(axis=0)[keep]
            ax.fill_between(d[keep], m - s, m + s, color=color, alpha=0.25, linewidth=0)
            ax.plot(d[keep], m, color=color, marker=marker, markersize=3.5, linewidth=1.0)
        label = mode_label(g["label"]) if "label" in g else None
        ax.set_title(rf"$\alpha$ = {fmt(a)}, $\beta$ = {fmt(b)}, {KT1} = {fmt(k)}" + "\n"
                     + (f"{label}, " if label else "") + f"{len(g)} run" + ("s" if len(g) != 1 else ""), fontsize=8)
        ax.grid(alpha=0.25, linewidth=0.5)
    hide_unused(axes, len(curves))
    for j in range(ncols):
        bottom = axes[min(nrows - 1, (len(curves) - 1 - j) // ncols), j] if j < len(curves) else None
        if bottom is not None:
            bottom.set_xlabel(SYMBOLS["d"])
            bottom.xaxis.set_tick_params(labelbottom=True)
    for ax in axes.flat:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    for ax in axes[:, 0]:
        ax.set_ylabel(r"pair correlation $g_\gamma(d)$")
    handles = [Line2D([], [], color=c, marker=mk, markersize=4, label=lab) for c, mk, lab in styles.values()]
    handles.append(Patch(facecolor="#999999", alpha=0.35, label="± s.d. over runs"))
    fig.legend(handles=handles, loc="outside lower center", ncol=3, frameon=False)
    fig.suptitle(f"Topological pair correlations of defects, {NC} = {int(df['_n'].iloc[0])}")
    return save(fig, out)


def _profiles(cells, what: str) -> np.ndarray:
    """(runs, d) array of the profile cells (catalog.parse_profile) of one point's runs,
    padded with zeros to the longest; PlotError for an empty or unreadable cell."""
    from ..campaign.catalog import parse_profile

    rows = []
    for cell in cells:
        try:
            values = parse_profile(cell)
        except ValueError:
            values = None
        if values is None:
            raise PlotError(f"{what} needs g5 and g7 of every analysed run: run `organoid analyze` on the results "
                            f"first (a catalog from before the g5, g7 columns: rebuild it with organoid catalog)")
        rows.append(values)
    n = max(len(r) for r in rows)
    return np.array([np.pad(r, (0, n - len(r))) for r in rows], dtype=float)


KINDS = {"defect-correlations": plot_defect_correlations}
