"""Kind ``cell-shape``: the shape of pentagonal, hexagonal and heptagonal cells (Supp.
Fig. 9; the numbers behind Fig. 2d's cell portraits).  Four panels, each the mean and
s.d. over the n-sided cells (n = 5, 6, 7) of the selected shapes: the basal-to-apical
area ratio A_b / A_a (a), the alignment |r_a . r_b| of the long axes of the apical and
basal sides (b), and the anisometries kappa of the basal (c) and apical (d) sides.  One
series per (alpha, beta, k_T1^(0)) point.  Drawn from the catalog columns of
analysis.shape.cell_shape_by_sidedness (per shape: mean and population s.d. per class),
pooled over a point's shapes exactly (analysis.shape.pooled_mean_sd), so the error bars
are the s.d. over cells, as in the paper's figure of one organoid."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .data import PlotError, require
from .options import Options
from .selection import catalog_rows, mode_label, need_physical_check, select, select_points, with_keys
from .style import KT1, NC, OKABE_ITO, check_output, fmt, new_figure, save

CELL_SHAPE_OPTIONS = ("alpha", "beta", "k_t1", "n_cells", "dt", "points", "include_nonphysical")
#: most series (points) on one figure
MAX_SERIES = 6
#: (quantity, y label) of the four panels, Supp. Fig. 9a-d
PANELS = (("area_ratio", r"$A_b / A_a$"), ("axis_alignment", r"$|\hat{r}_a \cdot \hat{r}_b|$"),
          ("kappa_basal", r"basal anisometry $\kappa_b$"), ("kappa_apical", r"apical anisometry $\kappa_a$"))
#: mean |cos| of the angle between two independent, uniformly random directions in a plane
RANDOM_ALIGNMENT = 2.0 / math.pi


def plot_cell_shape(path: Path, out: Path, options: dict) -> Path:
    """Cell shape by sidedness: A_b/A_a, |r_a . r_b|, kappa_b, kappa_a of 5-, 6-, 7-sided
    cells, mean +- s.d. over the cells of each point's shapes (Supp. Fig. 9)."""
    from ..analysis.shape import SIDEDNESS_CLASSES, SIDEDNESS_QUANTITIES, pooled_mean_sd

    what = "cell-shape"
    opts = Options(what, options, CELL_SHAPE_OPTIONS)
    out = check_output(out)
    df = catalog_rows(path, opts, what)
    need_physical_check(df, opts, what)
    columns = [f"{q}_n{n}_{s}" for q in SIDEDNESS_QUANTITIES for n in SIDEDNESS_CLASSES for s in ("mean", "sd")]
    require(df, [f"n{n}" for n in SIDEDNESS_CLASSES] + columns, what)
    df = with_keys(select_points(select(df, opts, what, single=("n_cells",)), opts, what))
    groups = [(key, g) for key, g in df.groupby(["_k", "_a", "_b"], sort=True)]
    if len(groups) > MAX_SERIES:
        raise PlotError(f"{what}: {len(groups)} (alpha, beta, k_t1) points; select at most {MAX_SERIES} "
                        f"with --set points='a1,b1;a2,b2' (or alpha, beta, k_t1)")
    n_cells = []  # five- to seven-sided cells of each series
    for (k, a, b), g in groups:
        counts = g[[f"n{n}" for n in SIDEDNESS_CLASSES]].astype(float).to_numpy()
        n_cells.append(int(counts.sum()))
        means = g[[f"{q}_n{n}_mean" for q in SIDEDNESS_QUANTITIES for n in SIDEDNESS_CLASSES]].astype(float)
        if (np.isnan(means.to_numpy()) & (np.tile(counts, len(SIDEDNESS_QUANTITIES)) > 0)).any():
            raise PlotError(f"{what} needs the cell-shape columns of every analysed run at ({fmt(a)}, {fmt(b)}); "
                            f"some rows were analysed by an older version: run `organoid analyze` on the "
                            f"results again")
    fig, axes = new_figure(7.4, 6.2, nrows=2, ncols=2, sharex=True, layout="constrained")
    colors = [OKABE_ITO[c] for c in ("vermillion", "blue", "green", "orange", "purple", "sky")]
    markers = "osD^vP"
    classes = np.asarray(SIDEDNESS_CLASSES, dtype=float)
    width = 0.5 / max(1, len(groups))
    for i, ((k, a, b), g) in enumerate(groups):
        shift = (i - (len(groups) - 1) / 2.0) * width
        for ax, (q, _) in zip(axes.flat, PANELS):
            stats = [pooled_mean_sd(g[f"n{n}"].astype(float), g[f"{q}_n{n}_mean"].astype(float),
                                    g[f"{q}_n{n}_sd"].astype(float)) for n in SIDEDNESS_CLASSES]
            mean = np.array([s[0] for s in stats])
            sd = np.array([s[1] for s in stats])
            ax.errorbar(classes + shift, mean, yerr=sd, fmt=markers[i % len(markers)], markersize=6, capsize=3,
                        linewidth=1.2, color=colors[i % len(colors)])
        label = mode_label(g["label"]) if "label" in g else None
        axes.flat[0].plot([], [], markers[i % len(markers)], color=colors[i % len(colors)],
                          label=rf"$\alpha$ = {fmt(a)}, $\beta$ = {fmt(b)}, {KT1} = {fmt(k)}"
                                + (f", {label}" if label else "")
                                + f": {len(g)} shape{'s' if len(g) != 1 else ''}, {n_cells[i]} five- to seven-sided cells")
    axes[0, 0].axhline(1.0, color="#999999", linewidth=0.8, zorder=0)
    axes[0, 1].axhline(RANDOM_ALIGNMENT, color="#999999", linestyle=":", linewidth=1.0, zorder=0,
                       label=r"random in-plane axes ($2/\pi$)")
    axes[0, 1].legend(loc="lower right", frameon=False, fontsize=7)
    for ax, (q, ylabel), letter in zip(axes.flat, PANELS, "abcd"):
        ax.set_ylabel(ylabel)
        ax.set_title(f"({letter})", loc="left", fontsize=9)
        ax.grid(alpha=0.25, linewidth=0.5)
    for ax in axes[1]:
        ax.set_xticks(classes, [f"{int(n)}-sided" for n in classes])
        ax.set_xlim(classes[0] - 0.6, classes[-1] + 0.6)
    fig.legend(*axes.flat[0].get_legend_handles_labels(), loc="outside lower center", ncol=1, frameon=False,
               fontsize=8)
    fig.suptitle(f"Cell shape by sidedness, {NC} = {int(df['_n'].iloc[0])}: mean ± s.d. over cells")
    return save(fig, out)


KINDS = {"cell-shape": plot_cell_shape}
