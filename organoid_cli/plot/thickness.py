"""Kind ``thickness``: the coupling of cell height h and mean curvature c (Fig. 3;
Supp. Fig. 10).  Modes: ``portrait`` (h(c) of one shape with its straight-line fit),
``delta-map`` (the thickness modulation delta over the (alpha, beta) plane),
``collapse`` (all h(c) points, and rescaled by the theory of analysis.theory) and
``fits`` (the fitted intercepts n and slopes k against the theory lines)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..store import SHAPE_STATUSES
from .data import PlotError, need_run_files, require
from .options import Options, moded
from .plane import HATCH_ABOVE, map_legend, plane_axes, plane_steps, squares
from .selection import analysis_arrays, catalog_rows, describe, need_physical_check, point_table, select, with_keys
from .style import (C_UNIT, K_UNIT, KT1, L_UNIT, MORPHOLOGY_COLORS, NC, OKABE_ITO, SYMBOLS, fmt, label_color, label_key,
                    new_figure, save)

THICKNESS_MODES = {
    "portrait": ("run", "alpha", "beta", "k_t1", "n_cells", "dt", "include_nonphysical"),
    "delta-map": ("k_t1", "n_cells", "dt", "hatch_above", "include_nonphysical"),
    "collapse": ("k_t1", "n_cells", "dt", "tension_max", "include_nonphysical"),
    "fits": ("k_t1", "n_cells", "dt", "tension_max", "include_nonphysical"),
}


def plot_thickness(path: Path, out: Path, options: dict) -> Path:
    """Thickness-curvature coupling: portrait, delta map, collapse, fits (Fig. 3, Supp. Fig. 10)."""
    opts, mode, what, out = moded("thickness", options, THICKNESS_MODES, "portrait", out)
    if mode in ("portrait", "collapse"):
        need_run_files(path, what)  # per-cell h and c
    if mode == "portrait":
        return _portrait(Path(path), opts, out, what)
    df = catalog_rows(path, opts, what, default_nonphysical=(mode == "delta-map"))
    if mode == "delta-map":
        require(df, ["delta"], what)
        df = with_keys(select(df, opts, what, keys=("k_t1", "n_cells"), single=("k_t1", "n_cells")))
        return _delta_map(df, opts, out, what)
    need_physical_check(df, opts, what)
    df = with_keys(select(df, opts, what, keys=("k_t1", "n_cells"), single=("k_t1", "n_cells")))
    if mode == "collapse":
        return _collapse(df, opts, out, what)
    require(df, ["fit_n", "fit_k"], what)
    return _fits(df, opts, out, what)


def _portrait(path: Path, opts: Options, out: Path, what: str) -> Path:
    from ..store import StoreError, read_summary

    if path.is_file():
        if any(opts.has(k) for k in ("run", "alpha", "beta", "k_t1", "n_cells")):
            raise PlotError(f"{what}: PATH is a run file; options run, alpha, beta, k_t1, n_cells select a run "
                            f"of a results directory")
        run_path = str(path)
    else:
        df = catalog_rows(path, opts, what)
        if opts.has("run"):
            rid = opts.str("run")
            rows = df[df["run_id"].astype(str).str.startswith(rid)]
            if rows.empty:
                raise PlotError(f"{what}: no finished run with id {rid!r} in {path}")
        else:
            rows = select(df, opts, what)
        if len(rows) > 1:
            ids = ", ".join(str(r) for r in rows["run_id"][:8]) + (", ..." if len(rows) > 8 else "")
            raise PlotError(f"{what}: {len(rows)} runs match ({ids}); choose one with --set run=RUN_ID "
                            f"(or alpha, beta, k_t1)")
        run_path = rows["path"].iloc[0]
    try:
        summary = read_summary(run_path)
    except StoreError as err:
        raise PlotError(str(err)) from None
    if summary["status"] not in SHAPE_STATUSES:
        raise PlotError(f"{what}: {run_path} has status {summary['status']}, not finished")
    cells = analysis_arrays(run_path, ("height", "curvature"), what)
    shape = summary["analysis"].get("shape", {})
    label = summary["analysis"].get("classification", {}).get("label")
    model = summary["spec"]["model"]
    k = summary["spec"].get("activity", {}).get("k_t1", 0.0)
    h, c = cells["height"].astype(float), cells["curvature"].astype(float)
    fig, ax = new_figure(5.4, 4.0, layout="constrained")
    sc = ax.scatter(c, h, c=h, cmap="viridis", s=14, edgecolors="black", linewidths=0.2, zorder=3)
    fig.colorbar(sc, ax=ax, label=f"{SYMBOLS['h']} {L_UNIT}")
    if np.isfinite(shape.get("fit_n", np.nan)) and np.isfinite(shape.get("fit_k", np.nan)):
        xs = np.linspace(np.nanmin(c), np.nanmax(c), 50)
        ax.plot(xs, shape["fit_n"] + shape["fit_k"] * xs, color="black", linestyle="--", linewidth=1.0, zorder=2,
                label=f"fit $h = n + k c$: $n$ = {shape['fit_n']:.3f}, $k$ = {shape['fit_k']:.3f}")
        ax.legend(loc="best", frameon=False, fontsize=7)
    ax.set_xlabel(f"{SYMBOLS['c']} {C_UNIT}")
    ax.set_ylabel(f"{SYMBOLS['h']} {L_UNIT}")
    delta = shape.get("delta")
    ax.set_title((f"{label}, " if label else "") + rf"$\alpha$ = {fmt(model['alpha'])}, "
                 rf"$\beta$ = {fmt(model['beta'])}, {NC} = {model['n_cells']}, {KT1} = {fmt(k)}"
                 + (rf"; $\delta$ = {delta:.3f}" if delta is not None else ""))
    return save(fig, out)


def _delta_map(df, opts: Options, out: Path, what: str) -> Path:
    from matplotlib.colors import TwoSlopeNorm

    table = point_table(df, lambda g: float(np.nanmean(g["delta"].astype(float))) if g["delta"].notna().any()
                        else np.nan)
    steps = plane_steps(df)
    fig, ax = new_figure(6.4, 4.6, layout="constrained")
    hatch_handle = plane_axes(ax, [r["alpha"] for r in table], [r["beta"] for r in table],
                              opts.float("hatch_above", HATCH_ABOVE), steps)
    good = [r for r in table if np.isfinite(r["value"])]
    if good:
        values = np.array([r["value"] for r in good])
        m = max(float(np.abs(values).max()), 1e-6)
        coll = squares(ax, [(r["alpha"], r["beta"]) for r in good], steps, cmap="RdBu_r",
                       norm=TwoSlopeNorm(vcenter=0.0, vmin=-m, vmax=m), edgecolor="white", linewidth=0.3, zorder=2)
        coll.set_array(values)
        fig.colorbar(coll, ax=ax, label=SYMBOLS["delta"], shrink=0.85)
    bad = [r for r in table if not np.isfinite(r["value"])]
    per_point = max([r["physical"] for r in good] or [0])
    ax.set_title(rf"Thickness modulation $\delta$, {describe(df)}"
                 + (f"\n(mean over up to {per_point} runs per point)" if per_point > 1 else ""))
    map_legend(ax, steps, bad, [], hatch_handle)
    return save(fig, out)


def _collapse(df, opts: Options, out: Path, what: str) -> Path:
    from matplotlib.colors import Normalize

    from ..analysis.theory import FIT_TENSION_MAX, LAMBDA1, LAMBDA2, flat_height, slope_line

    tmax = opts.float("tension_max", FIT_TENSION_MAX)
    df = df[(df["_a"] + df["_b"]) < tmax - 1e-9]
    if df.empty:
        raise PlotError(f"{what}: no shapes with alpha + beta < {fmt(tmax)} in the selection")
    hs, cs, diff, xs, ys, curved = [], [], [], [], [], []
    labels = df["label"] if "label" in df.columns else [""] * len(df)
    for a, b, p, lab in zip(df["_a"], df["_b"], df["path"], labels):
        cells = analysis_arrays(p, ("height", "curvature"), what)
        h, c = cells["height"].astype(float), cells["curvature"].astype(float)
        hs.append(h)
        cs.append(c)
        diff.append(np.full(h.shape, a - b))
        xs.append(slope_line(a, b) * c)
        ys.append(h - flat_height(a + b))
        curved.append(np.full(h.shape, lab != "spherical"))
    h, c, dd, x, y, curved = (np.concatenate(v) for v in (hs, cs, diff, xs, ys, curved))
    fig, (ax1, ax2) = new_figure(9.6, 4.0, ncols=2, layout="constrained")
    lo, hi = float(dd.min()), float(dd.max())
    if hi - lo < 1e-9:
        lo, hi = lo - 0.05, hi + 0.05
    norm = Normalize(vmin=lo, vmax=hi)
    order = np.random.default_rng(0).permutation(h.size)  # no colour drawn systematically on top
    size = 4 if h.size > 5000 else 8
    kw = dict(c=dd[order], cmap="viridis", norm=norm, s=size, linewidths=0, alpha=0.7, rasterized=True)
    sc = ax1.scatter(c[order], h[order], **kw)
    ax2.scatter(x[order], y[order], **kw)
    lim = np.array([min(x.min(), y.min()), max(x.max(), y.max())])
    ax2.plot(lim, lim, color="black", linewidth=1.0, label="identity")
    ax2.legend(loc="upper left", frameon=False)
    ax2.text(0.98, 0.02, _collapse_summary(x, y, curved), transform=ax2.transAxes,
             ha="right", va="bottom", fontsize=7)
    ax1.set_xlabel(f"{SYMBOLS['c']} {C_UNIT}")
    ax1.set_ylabel(f"{SYMBOLS['h']} {L_UNIT}")
    ax1.set_title(f"{h.size} cells of {len(df)} shapes with " + rf"$\alpha+\beta<{fmt(tmax)}$")
    ax2.set_xlabel(r"$[\lambda_1+(\alpha-\beta)\lambda_2]\,c$" + f" {L_UNIT}")
    ax2.set_ylabel(r"$h - (2^{1/3}/3^{1/6})(\alpha+\beta)^{2/3}$" + f" {L_UNIT}")
    ax2.set_title(rf"rescaled, $\lambda_1$ = {LAMBDA1:g}, $\lambda_2$ = {LAMBDA2:g}")
    fig.colorbar(sc, ax=[ax1, ax2], label=SYMBOLS["differential"], shrink=0.9)
    fig.suptitle(f"Thickness-curvature collapse, {describe(df)}")
    return save(fig, out)


def _collapse_summary(x, y, curved) -> str:
    """The text box of the rescaled panel: the fit line, correlation and rms distance from
    the identity (analysis.theory.collapse_statistics) over all cells, and over the cells
    of the non-spherical shapes."""
    from ..analysis.theory import collapse_statistics

    lines = []
    for name, keep in (("all", np.ones(x.shape, dtype=bool)), ("non-spherical", curved)):
        try:
            st = collapse_statistics(x[keep], y[keep])
        except ValueError:
            continue
        lines.append(f"{name} ({st['n']} cells): y = {st['slope']:.3f} x {st['offset']:+.3f}, "
                     f"r = {st['correlation']:.2f}, rms {st['rms']:.3f}")
    return "\n".join(lines)


def _fits(df, opts: Options, out: Path, what: str) -> Path:
    from matplotlib.lines import Line2D

    from ..analysis.theory import FIT_TENSION_MAX, LAMBDA1, LAMBDA2, fit_slope_law, flat_height, slope_line

    tmax = opts.float("tension_max", FIT_TENSION_MAX)
    df = df[np.isfinite(df["fit_n"].astype(float)) & np.isfinite(df["fit_k"].astype(float))]
    if df.empty:
        raise PlotError(f"{what}: no shapes with h(c) fits in the selection: run `organoid analyze` on the results")
    s = (df["_a"] + df["_b"]).to_numpy()
    dif = (df["_a"] - df["_b"]).to_numpy()
    inside = s < tmax - 1e-9
    labels = df["label"].fillna("unclassified").to_numpy() if "label" in df else np.array(["shape"] * len(df))
    colors = np.array([label_color(lab) if lab in MORPHOLOGY_COLORS else "#444444" for lab in labels])
    fig, (ax1, ax2) = new_figure(9.6, 4.3, ncols=2, layout="constrained")
    for ax, xv, yv in ((ax1, s, df["fit_n"].to_numpy(float)), (ax2, dif, df["fit_k"].to_numpy(float))):
        ax.scatter(xv[inside], yv[inside], s=20, c=list(colors[inside]), edgecolors="black", linewidths=0.3, zorder=3)
        ax.scatter(xv[~inside], yv[~inside], s=20, facecolors="none", edgecolors=list(colors[~inside]),
                   linewidths=1.0, zorder=3)
    lo = max(0.02, float(s.min()) - 0.15)
    hi = max(float(s.max()) + 0.1, tmax)
    x_in = np.linspace(lo, min(tmax, hi), 100)
    (n_line,) = ax1.plot(x_in, flat_height(x_in), color=OKABE_ITO["vermillion"], linewidth=1.4, zorder=2,
                         label=r"$n = (2^{1/3}/3^{1/6})(\alpha+\beta)^{2/3}$")
    if hi > tmax:
        x_out = np.linspace(tmax, hi, 30)
        ax1.plot(x_out, flat_height(x_out), color=OKABE_ITO["vermillion"], linewidth=1.4, linestyle="--", zorder=2)
    d = np.linspace(float(dif.min()) - 0.1, float(dif.max()) + 0.1, 50)
    (k_line,) = ax2.plot(d, slope_line(d, 0.0), color=OKABE_ITO["blue"], linewidth=1.4, zorder=2,
                         label=rf"paper: $k = \lambda_1+(\alpha-\beta)\lambda_2$ ($\lambda_1$ = {LAMBDA1:g}, "
                               rf"$\lambda_2$ = {LAMBDA2:g})")
    lines = [n_line, k_line]
    fitted = inside & (labels != "spherical")  # the paper's fit: non-spherical shapes below tension_max
    if np.unique(dif[fitted]).size >= 2:
        law = fit_slope_law(dif[fitted], df["fit_k"].to_numpy(float)[fitted])
        (ours,) = ax2.plot(d, slope_line(d, 0.0, law["lambda1"], law["lambda2"]), color="black", linewidth=1.0,
                           linestyle="--", zorder=2,
                           label=rf"ours ({law['n']} non-spherical, $\alpha+\beta<{fmt(tmax)}$): "
                                 rf"$\lambda_1$ = {law['lambda1']:.3f} $\pm$ {law['se1']:.3f}, "
                                 rf"$\lambda_2$ = {law['lambda2']:.3f} $\pm$ {law['se2']:.3f}")
        lines.append(ours)
    ax1.set_xlabel(SYMBOLS["tension"])
    ax1.set_ylabel(f"intercept $n$ {L_UNIT}")
    ax2.set_xlabel(SYMBOLS["differential"])
    ax2.set_ylabel(f"slope $k$ {K_UNIT}")
    ax1.set_title(r"intercept $n$ of the fits $h = n + k c$")
    ax2.set_title(r"slope $k$ of the fits $h = n + k c$")
    present = [lab for lab in dict.fromkeys(sorted(set(labels), key=label_key))]
    handles = [Line2D([], [], marker="o", linestyle="none", color=label_color(lab) if lab in MORPHOLOGY_COLORS
                      else "#444444", markeredgecolor="black", markeredgewidth=0.3, label=lab) for lab in present]
    handles += [Line2D([], [], marker="o", linestyle="none", color="#777777", label=rf"$\alpha+\beta<{fmt(tmax)}$"),
                Line2D([], [], marker="o", linestyle="none", markerfacecolor="none", markeredgecolor="#777777",
                       label=rf"$\alpha+\beta\geq{fmt(tmax)}$ (hollow)"), *lines]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(4, len(handles)), frameon=False)
    fig.suptitle(f"Straight-line fits of h(c), {describe(df)}, {len(df)} shapes")
    return save(fig, out)


KINDS = {"thickness": plot_thickness}
