"""Kind ``defect-correlations``: the topological pair correlations g5(d), g7(d) of
pentagons and heptagons (/analysis/shape/correlations of each run), mean and s.d. over
the runs of each (alpha, beta, k_T1^(0)) point, one panel per point (Fig. 2c; Supp.
Fig. 8)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .data import PlotError
from .options import Options
from .selection import analysis_arrays, catalog_rows, mode_label, need_physical_check, select, select_points, with_keys
from .style import KT1, MAX_PANELS, NC, OKABE_ITO, SYMBOLS, check_output, fmt, hide_unused, new_figure, panel_grid, save

CORR_OPTIONS = ("alpha", "beta", "k_t1", "n_cells", "points", "d_max", "include_nonphysical")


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
    df = with_keys(select_points(select(df, opts, what, single=("n_cells",)), opts, what))
    groups = [(key, g) for key, g in df.groupby(["_k", "_a", "_b"], sort=True)]
    if len(groups) > MAX_PANELS:
        raise PlotError(f"{what}: {len(groups)} (alpha, beta, k_t1) points; select at most {MAX_PANELS} "
                        f"with --set points='a1,b1;a2,b2' (or alpha, beta, k_t1)")
    curves = []
    for key, g in groups:
        g5, g7, d = [], [], None
        for p in g["path"]:
            arr = analysis_arrays(p, ("d", "g5", "g7"), what, group="shape/correlations")
            d = arr["d"]
            g5.append(arr["g5"])
            g7.append(arr["g7"])
        curves.append((key, g, d, np.array(g5, dtype=float), np.array(g7, dtype=float)))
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


KINDS = {"defect-correlations": plot_defect_correlations}
