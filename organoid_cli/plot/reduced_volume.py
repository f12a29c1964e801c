"""Kind ``reduced-volume``: the reduced volume v of the analysed shapes (Fig. 1g; Supp.
Fig. 5).  Modes: ``scatter`` (v against alpha + beta by label and k_T1^(0), with the
theory line of analysis.theory.reduced_volume_line per N_c), ``histograms`` (v over the
replicas of each point), ``mean`` and ``std`` (maps over the (alpha, beta) plane)."""
from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from .data import PlotError, require
from .options import Options, moded
from .plane import HATCH_ABOVE, map_legend, plane_axes, plane_steps, squares
from .selection import (catalog_rows, describe, need_physical_check, point_table, select, select_points, v_column,
                        with_keys)
from .style import (KT1, MAX_PANELS, NC, SYMBOLS, fmt, hide_unused, label_color, label_handles, label_key, n_runs,
                    new_figure, outside_legend, panel_grid, save)

#: marker of each k_T1^(0) in the scatter
K_MARKERS = ("o", "^", "s", "D", "v", "P", "X", "*")

RV_MODES = {
    "scatter": ("k_t1", "n_cells", "dt", "alpha", "beta", "v_mid", "include_nonphysical"),
    "histograms": ("k_t1", "n_cells", "dt", "alpha", "beta", "points", "bins", "include_nonphysical"),
    "mean": ("k_t1", "n_cells", "dt", "hatch_above", "include_nonphysical"),
    "std": ("k_t1", "n_cells", "dt", "hatch_above", "include_nonphysical"),
}


def plot_reduced_volume(path: Path, out: Path, options: dict) -> Path:
    """Reduced volume v against alpha + beta with the theory line (Fig. 1g; Supp. Fig. 5)."""
    opts, mode, what, out = moded("reduced-volume", options, RV_MODES, "scatter", out)
    df = catalog_rows(path, opts, what)
    vcol = v_column(df, what)
    need_physical_check(df, opts, what)
    if mode == "scatter":
        require(df, ["label"], what)
        df = with_keys(select(df, opts, what))
        return _rv_scatter(df, vcol, opts, out)
    if mode == "histograms":
        require(df, ["label"], what)
        df = with_keys(select_points(select(df, opts, what), opts, what))
        return _rv_histograms(df, vcol, opts, out, what)
    df = with_keys(select(df, opts, what, keys=("k_t1", "n_cells"), single=("k_t1", "n_cells")))
    return _rv_map(df, vcol, opts, out, mode)


def _rv_scatter(df, vcol: str, opts: Options, out: Path) -> Path:
    from ..analysis.theory import V_MIDPLANE, reduced_volume_line

    fig, ax = new_figure(7.4, 4.2, layout="constrained")
    x = (df["_a"] + df["_b"]).to_numpy()
    ks = sorted(df["_k"].unique())
    markers = {k: K_MARKERS[i % len(K_MARKERS)] for i, k in enumerate(ks)}
    for lab in sorted(df["label"].dropna().unique(), key=label_key):
        for k in ks:
            sel = (df["label"] == lab) & (df["_k"] == k)
            if sel.any():
                ax.scatter(x[sel.to_numpy()], df.loc[sel, vcol], s=22, marker=markers[k], color=label_color(lab),
                           edgecolors="black", linewidths=0.3, alpha=0.85, zorder=3)
    xs = np.linspace(0.0, max(float(np.nanmax(x)) * 1.05, 0.1), 200)
    line_handles = []
    v_mid_opt = opts.values.get("v_mid")
    for i, n in enumerate(sorted(df["_n"].unique())):
        if v_mid_opt is not None and str(v_mid_opt) != "data":
            v_mid, src = opts.float("v_mid"), "given"
        elif n == 300 and v_mid_opt is None:
            v_mid, src = V_MIDPLANE, "paper"
        else:
            rows = df[df["_n"] == n]
            nonsph = rows[rows["label"] != "spherical"]
            use = nonsph if len(nonsph) else rows
            if "midplane_volume" not in use or use["midplane_volume"].isna().all():
                require(use, ["midplane_volume"], "reduced-volume theory line")
            v_mid, src = float(np.nanmedian(use["midplane_volume"])), "median of the shapes"
        line = reduced_volume_line(xs, n, v_mid)
        keep = line <= 1.0
        (h,) = ax.plot(xs[keep], line[keep], color="black", linestyle=["-", "--", ":", "-."][i % 4], linewidth=1.2,
                       zorder=2, label=rf"Eq. (2), {NC} = {n}, $V_{{\rm mid}}$ = {v_mid:.0f} ({src})")
        line_handles.append(h)
    ax.axhline(1.0, color="#999999", linewidth=0.6, linestyle=":", zorder=1)
    ax.set_xlabel(SYMBOLS["tension"])
    ax.set_ylabel(SYMBOLS["v"])
    ax.set_xlim(0.0, xs[-1])
    counts = Counter(df["label"].dropna())
    handles = label_handles(counts, counts)
    if len(ks) > 1:
        from matplotlib.lines import Line2D

        handles += [Line2D([], [], marker=markers[k], linestyle="none", color="#777777", label=f"{KT1} = {fmt(k)}")
                    for k in ks]
    handles += line_handles
    outside_legend(ax, handles, title="label (shapes)")
    ax.set_title(f"Reduced volume, {describe(df)}, {len(df)} shapes")
    return save(fig, out)


def _rv_histograms(df, vcol: str, opts: Options, out: Path, what: str) -> Path:
    from matplotlib.ticker import MaxNLocator

    groups = [(key, g) for key, g in df.groupby(["_n", "_k", "_a", "_b"], sort=True) if len(g) >= 2]
    if not groups:
        raise PlotError(f"{what}: no (alpha, beta, k_t1) point with at least 2 runs (replicas) in the selection")
    if len(groups) > MAX_PANELS:
        raise PlotError(f"{what}: {len(groups)} points with replicas; select at most {MAX_PANELS} "
                        f"with --set points='a1,b1;a2,b2' (or alpha, beta, k_t1)")
    ncols, nrows = panel_grid(len(groups), 4)
    fig, axes = new_figure(2.6 * ncols + 1.4, 2.3 * nrows + 0.5, nrows=nrows, ncols=ncols, squeeze=False,
                           layout="constrained")
    bins_opt = opts.int("bins")
    seen = Counter()
    for ax, ((n, k, a, b), g) in zip(axes.flat, groups):
        v = g[vcol].astype(float).to_numpy()
        bins = bins_opt or int(np.clip(np.sqrt(len(v)) * 1.5, 5, 40))
        lo, hi = float(v.min()), float(v.max())
        if hi - lo < 1e-9:
            lo, hi = lo - 0.005, hi + 0.005
        edges = np.linspace(lo, hi, bins + 1)
        labels = sorted(g["label"].dropna().unique(), key=label_key)
        data = [g.loc[g["label"] == lab, vcol].astype(float).to_numpy() for lab in labels]
        ax.hist(data, bins=edges, stacked=True, color=[label_color(lab) for lab in labels], edgecolor="white",
                linewidth=0.4)
        seen.update(g["label"].dropna())
        ax.axvline(v.mean(), color="black", linewidth=0.8, linestyle="--")
        ax.set_title(rf"$\alpha$ = {fmt(a)}, $\beta$ = {fmt(b)}, {KT1} = {fmt(k)}" + f"\n{NC} = {n}, {len(g)} runs",
                     fontsize=8)
        ax.set_xlabel(SYMBOLS["v"])
        ax.set_ylabel("runs")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.xaxis.set_major_locator(MaxNLocator(4, steps=[1, 2, 5, 10]))
        ax.ticklabel_format(axis="x", useOffset=False)
        ax.tick_params(axis="x", labelsize=7, labelrotation=30)
    hide_unused(axes, len(groups))
    from matplotlib.lines import Line2D

    handles = label_handles(seen, seen) + [Line2D([], [], color="black", linestyle="--", label="mean")]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(6, len(handles)), frameon=False,
               title="label (runs)")
    fig.suptitle("Distributions of the reduced volume over replicas")
    return save(fig, out)


def _rv_map(df, vcol: str, opts: Options, out: Path, mode: str) -> Path:
    import matplotlib as mpl

    if mode == "mean":
        table = point_table(df, lambda g: float(g[vcol].astype(float).mean()))
    else:
        table = point_table(df, lambda g: float(g[vcol].astype(float).std(ddof=1)) if len(g) > 1 else np.nan)
    steps = plane_steps(df)
    fig, ax = new_figure(6.4, 4.6, layout="constrained")
    hatch_handle = plane_axes(ax, [r["alpha"] for r in table], [r["beta"] for r in table],
                              opts.float("hatch_above", HATCH_ABOVE), steps)
    good = [r for r in table if np.isfinite(r["value"])]
    if not good:
        raise PlotError(f"reduced-volume mode={mode}: no point with "
                        + ("a physical run" if mode == "mean" else "2 or more physical runs (replicas)"))
    values = np.array([r["value"] for r in good])
    cmap = mpl.colormaps["viridis"]
    coll = squares(ax, [(r["alpha"], r["beta"]) for r in good], steps, cmap=cmap, edgecolor="white",
                   linewidth=0.3, zorder=2)
    coll.set_array(values)
    lo, hi = float(values.min()), float(values.max())
    if hi - lo < 1e-12:
        lo, hi = lo - 1e-3, hi + 1e-3
    coll.set_clim(lo, hi)
    name = r"mean $v$" if mode == "mean" else r"s.d. of $v$"
    fig.colorbar(coll, ax=ax, label=f"{name} over runs", shrink=0.85)
    handles = []
    rest = [r for r in table if not np.isfinite(r["value"])]
    from matplotlib.patches import Patch

    single = [r for r in rest if r["physical"] == 1]
    nonphys = [r for r in rest if r["physical"] == 0]
    if single:
        squares(ax, [(r["alpha"], r["beta"]) for r in single], steps, facecolor="none", edgecolor="#777777",
                linewidth=0.8, zorder=2)
        handles.append(Patch(facecolor="none", edgecolor="#777777", label="one run (no s.d.)"))
    runs = [r["physical"] for r in good]
    ax.set_title(f"{name.capitalize() if mode == 'std' else 'Mean $v$'} over "
                 f"{n_runs(min(runs), max(runs))}, {describe(df)}")
    map_legend(ax, steps, nonphys, handles, hatch_handle)
    return save(fig, out)


KINDS = {"reduced-volume": plot_reduced_volume}
