"""Kind ``size-series``: the same (alpha, beta) pairs at several cell numbers (Supp.
Fig. 3), drawn from the catalog alone.

Two panels over the cell number N_c:

- top, the morphology: one row per (alpha, beta) pair, one square per N_c, coloured by
  the most frequent label of its replicas (selection.mode_label; the non-physical and
  the unstable runs count as labels, as in the phase diagram), with "m/n" = runs with
  that label / runs at the point;
- bottom, the reduced volume v of the final shapes (catalog column
  ``shape_reduced_volume``), mean +- s.d. (ddof = 1, where 2 or more runs) over the
  physical runs of each point, one line per pair in the colour of its most frequent label
  over all its runs.

The paper's claim, "the same morphology at every N_c", reads off the top panel as a row
of one colour.  Options: ``k_t1`` (one initial rate, as the spec gives it before the
N_c rescaling), ``points`` ("a1,b1;a2,b2": the pairs to show), ``dt``,
``include_nonphysical`` (keeps the self-overlapping shapes in the v panel too).
"""
from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from ..analysis.runs import physical_only
from ..store import SHAPE_STATUSES
from .data import PlotError, require
from .options import Options
from .plane import squares
from .selection import catalog_rows, mode_label, select, select_points, with_keys
from .style import (NC, SYMBOLS, UNSTABLE, check_output, fmt, label_color, label_handles, n_runs,
                    new_figure, outside_legend, save, square_style)

SIZE_OPTIONS = ("k_t1", "points", "dt", "include_nonphysical")
#: markers of the pairs in the v panel, in the order of the pairs (the line has the colour
#: of the pair's most frequent label over all its runs)
PAIR_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def size_table(df, include_nonphysical: bool = False) -> list[dict]:
    """One row per (alpha, beta, N_c) of ``df`` (with the keys of selection.with_keys):
    runs, the most frequent label and how many runs have it, and mean and s.d. of the
    reduced volume over the physical runs (``include_nonphysical``: over all finished
    runs); NaN where there are none (s.d. NaN below 2 runs)."""
    rows = []
    for (a, b, n), g in df.groupby(["_a", "_b", "_n"], sort=True):
        label = mode_label(g["label"])
        shapes = physical_only(g[g["status"].isin(SHAPE_STATUSES)], include_nonphysical)
        v = shapes["shape_reduced_volume"].astype(float).to_numpy()
        v = v[np.isfinite(v)]
        rows.append({"alpha": a, "beta": b, "n_cells": int(n), "runs": len(g), "label": label,
                     "with_label": int((g["label"] == label).sum()) if label is not None else 0,
                     "v_mean": float(v.mean()) if len(v) else np.nan,
                     "v_sd": float(v.std(ddof=1)) if len(v) > 1 else np.nan, "v_runs": len(v)})
    return rows


def plot_size_series(path: Path, out: Path, options: dict) -> Path:
    """Morphology and reduced volume of (alpha, beta) pairs against N_c (Supp. Fig. 3)."""
    what = "size-series"
    opts = Options(what, options, SIZE_OPTIONS)
    out = check_output(out)
    keep_bad = opts.bool("include_nonphysical", False)
    df = catalog_rows(path, opts, what, default_nonphysical=True, statuses=(*SHAPE_STATUSES, "unstable"))
    require(df[df["status"].isin(SHAPE_STATUSES)], ["label", "shape_reduced_volume"], what)
    df = select(df, opts, what, keys=("k_t1",), single=("k_t1",))
    df = with_keys(select_points(df, opts, what))
    df.loc[df["status"] == "unstable", "label"] = UNSTABLE
    df = df[df["label"].notna()]
    if df.empty:
        raise PlotError(f"{what}: no classified runs in the selection: run `organoid classify` on the results first")
    sizes = sorted(set(df["_n"]))
    if len(sizes) < 2:
        raise PlotError(f"{what}: the data has one cell number ({sizes[0]}); the figure needs runs at several "
                        f"N_c (configs/paper/suppfig3.yaml)")
    table = size_table(df, keep_bad)
    pairs = sorted({(r["alpha"], r["beta"]) for r in table}, reverse=True)
    col = {n: i for i, n in enumerate(sizes)}
    fig, (top, bottom) = new_figure(6.8, 2.2 + 0.45 * len(pairs) + 3.0, nrows=2, sharex=False,
                                    gridspec_kw={"height_ratios": [0.45 * len(pairs) + 0.6, 3.0]},
                                    layout="constrained")
    def at(r):  # the square of a table row: column N_c, row its pair
        return col[r["n_cells"]], pairs.index((r["alpha"], r["beta"]))

    counts = Counter(r["label"] for r in table)
    for lab in counts:  # one collection per label, as in the phase diagram
        squares(top, [at(r) for r in table if r["label"] == lab], (1.0, 1.0), facecolor=label_color(lab),
                linewidth=0.5, **square_style(lab))
    for r in table:
        top.text(*at(r), f"{r['with_label']}/{r['runs']}", ha="center", va="center", fontsize=7)
    top.set_xlim(-0.5, len(sizes) - 0.5)
    top.set_ylim(len(pairs) - 0.5, -0.5)
    top.set_xticks(range(len(sizes)), [str(n) for n in sizes])
    top.set_yticks(range(len(pairs)), [f"({fmt(a)}, {fmt(b)})" for a, b in pairs])
    top.set_ylabel(r"($\alpha$, $\beta$)")
    top.set_title(f"Most frequent label of {n_runs(min(r['runs'] for r in table), max(r['runs'] for r in table))}"
                  f" per point (runs with it / runs)")
    top.tick_params(length=0)
    for side in top.spines.values():
        side.set_visible(False)
    outside_legend(top, label_handles(counts, counts), title="label (points)")
    handles = []
    for i, (a, b) in enumerate(pairs):
        overall = mode_label(df.loc[(df["_a"] == a) & (df["_b"] == b), "label"])
        rows = [r for r in table if (r["alpha"], r["beta"]) == (a, b) and np.isfinite(r["v_mean"])]
        if not rows:
            continue
        sd = [r["v_sd"] if np.isfinite(r["v_sd"]) else 0.0 for r in rows]
        handles.append(bottom.errorbar([r["n_cells"] for r in rows], [r["v_mean"] for r in rows], yerr=sd,
                                       marker=PAIR_MARKERS[i % len(PAIR_MARKERS)], markersize=5, capsize=3,
                                       linewidth=1.2, color=label_color(overall),
                                       label=f"({fmt(a)}, {fmt(b)}): {overall}"))
    bottom.set_xscale("log")
    bottom.set_xticks(sizes, [str(n) for n in sizes])
    bottom.minorticks_off()
    bottom.set_xlabel(f"cell number {NC}")
    bottom.set_ylabel(SYMBOLS["v"])
    bottom.set_title("mean ± s.d. over the " + ("finished" if keep_bad else "physical") + " runs of each point")
    if handles:
        outside_legend(bottom, handles, title=r"($\alpha$, $\beta$)")
    return save(fig, out)


KINDS = {"size-series": plot_size_series}
