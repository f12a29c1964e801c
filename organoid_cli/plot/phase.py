"""Kind ``phase-diagram``: morphologies in the (alpha, beta) plane (Fig. 1e, f; Supp.
Fig. 1), one square per point coloured by its most frequent label over replicas,
non-physical shapes grey and runs stopped as unstable light grey and cross-hatched,
with optional thumbnails of chosen shapes under the diagram."""
from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from ..store import SHAPE_STATUSES
from .data import PlotError, need_run_files, require
from .mesh3d import CUTS
from .options import Options
from .plane import HATCH_ABOVE, plane_axes, plane_steps, squares
from .selection import ATOL, catalog_rows, describe, mode_label, point_table, select, with_keys
from .style import (UNSTABLE, check_output, fmt, label_color, label_handles, label_key, new_figure, outside_legend,
                    save, square_style)

PHASE_OPTIONS = ("k_t1", "n_cells", "dt", "hatch_above", "thumbnails", "thumbnail_cut", "include_nonphysical", "unstable")


def plot_phase_diagram(path: Path, out: Path, options: dict) -> Path:
    """Morphologies in the (alpha, beta) plane, one square per point (Fig. 1e, f)."""
    what = "phase-diagram"
    opts = Options(what, options, PHASE_OPTIONS)
    out = check_output(out)
    hatch = opts.float("hatch_above", HATCH_ABOVE)
    thumbs = opts.points("thumbnails")
    thumb_cut = opts.str("thumbnail_cut", "none", choices=CUTS)
    show_unstable = opts.bool("unstable", True)
    if thumbs:
        need_run_files(path, f"{what} with thumbnails")
    df = catalog_rows(path, opts, what, default_nonphysical=True,
                      statuses=(*SHAPE_STATUSES, "unstable") if show_unstable else SHAPE_STATUSES)
    require(df[df["status"].isin(SHAPE_STATUSES)], ["label"], what)
    df = with_keys(select(df, opts, what, keys=("k_t1", "n_cells"), single=("k_t1", "n_cells"), pools=False))
    df.loc[df["status"] == "unstable", "label"] = UNSTABLE
    unlabelled = int(df["label"].isna().sum())
    df = df[df["label"].notna()]
    if df.empty:
        raise PlotError(f"{what}: no classified runs in the selection: run `organoid classify` on the results first")
    table = point_table(df)
    steps = plane_steps(df)
    per_point = max(r["runs"] for r in table)

    has_thumbs = bool(thumbs)
    fig, axes = new_figure(6.4, 4.6 + (1.6 if has_thumbs else 0.0), nrows=2 if has_thumbs else 1,
                           gridspec_kw={"height_ratios": [4.0, 1.3]} if has_thumbs else None,
                           squeeze=False, layout="constrained")
    ax = axes[0, 0]
    hatch_handle = plane_axes(ax, [r["alpha"] for r in table], [r["beta"] for r in table], hatch, steps)
    counts = Counter(r["label"] for r in table)
    for lab in sorted(counts, key=label_key):
        pts = [(r["alpha"], r["beta"]) for r in table if r["label"] == lab]
        coll = squares(ax, pts, steps, facecolor=label_color(lab), linewidth=0.3, zorder=2, **square_style(lab))
        coll.set_label(lab)
        coll.set_gid(f"phase:{lab}")
    handles = label_handles(counts, counts)
    if hatch_handle is not None:
        handles.append(hatch_handle)
    title = f"Morphologies, {describe(df)}"
    legend_title = "label (points)"
    if per_point > 1:
        legend_title = f"most frequent label\nof up to {per_point} runs (points)"
    if unlabelled:
        title += f"\n({unlabelled} unclassified runs left out)"
    ax.set_title(title)
    outside_legend(ax, handles, title=legend_title)
    if has_thumbs:
        _thumbnails(fig, ax, axes[1, 0], df, table, thumbs, what, thumb_cut)
    return save(fig, out)


def _thumbnails(fig, ax, strip, df, table, thumbs, what: str, cut: str = "none") -> None:
    """Small views (render.draw_shape_thumbnail, cut away with ``cut``) of the runs at
    ``thumbs`` under the diagram, numbered on it."""
    import matplotlib.patheffects as pe

    from .render import draw_shape_thumbnail

    strip.axis("off")
    n = len(thumbs)
    for i, (a, b) in enumerate(thumbs, start=1):
        rows = df[np.isclose(df["_a"], a, atol=ATOL) & np.isclose(df["_b"], b, atol=ATOL)]
        if rows.empty:
            raise PlotError(f"{what}: thumbnail ({fmt(a)}, {fmt(b)}): no run at this point")
        rows = rows[rows["status"].isin(SHAPE_STATUSES)]
        if rows.empty:
            raise PlotError(f"{what}: thumbnail ({fmt(a)}, {fmt(b)}): the runs at this point stopped as "
                            f"unstable and have no final shape")
        label = mode_label(rows["label"])
        pick = rows[rows["label"] == label].iloc[0] if label is not None else rows.iloc[0]
        ax.text(a, b, str(i), ha="center", va="center", fontsize=8, fontweight="bold", color="white", zorder=5,
                path_effects=[pe.withStroke(linewidth=2, foreground="black")])
        inset = strip.inset_axes([i / n - 1.0 / n + 0.05 / n, 0.0, 0.9 / n, 1.0])
        draw_shape_thumbnail(inset, pick["path"], cut=cut)
        inset.set_title(f"{i}: ({fmt(a)}, {fmt(b)})" + (f"\n{label}" if label else ""), fontsize=7)


KINDS = {"phase-diagram": plot_phase_diagram}
