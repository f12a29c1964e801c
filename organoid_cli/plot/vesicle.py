"""Kind ``vesicle-plane``: the shapes in the (v, c0) plane of the spontaneous-curvature
vesicle model, c0 = 2 (alpha + beta)^(1/3) (alpha - beta), by label, one panel per
k_T1^(0) (Supp. Fig. 6a, b)."""
from __future__ import annotations

from collections import Counter
from pathlib import Path

from .data import PlotError, require
from .options import Options
from .selection import catalog_rows, select, v_column, with_keys
from .style import C_UNIT, KT1, NC, SYMBOLS, check_output, fmt, label_color, label_handles, label_key, new_figure, save

VESICLE_OPTIONS = ("k_t1", "n_cells", "dt", "include_nonphysical")


def plot_vesicle_plane(path: Path, out: Path, options: dict) -> Path:
    """Shapes in the (v, c0) plane of the spontaneous-curvature vesicles (Supp. Fig. 6a, b)."""
    from matplotlib.ticker import MaxNLocator

    from ..analysis.theory import spontaneous_curvature

    what = "vesicle-plane"
    opts = Options(what, options, VESICLE_OPTIONS)
    out = check_output(out)
    df = catalog_rows(path, opts, what)
    vcol = v_column(df, what)
    require(df, ["label"], what)
    df = with_keys(select(df, opts, what, keys=("k_t1", "n_cells"), single=("n_cells",), pools=False))
    ks = sorted(df["_k"].unique())
    if len(ks) > 4:
        raise PlotError(f"{what}: {len(ks)} k_t1 values ({', '.join(fmt(k) for k in ks)}); choose one with "
                        f"--set k_t1=VALUE")
    fig, axes = new_figure(4.2 * len(ks) + 1.6, 3.9, ncols=len(ks), squeeze=False, sharex=True, sharey=True,
                           layout="constrained")
    seen = Counter()
    for ax, k in zip(axes.flat, ks):
        rows = df[df["_k"] == k]
        c0 = spontaneous_curvature(rows["_a"].to_numpy(), rows["_b"].to_numpy())
        v = rows[vcol].to_numpy(float)
        for lab in sorted(rows["label"].dropna().unique(), key=label_key):
            sel = (rows["label"] == lab).to_numpy()
            ax.scatter(v[sel], c0[sel], s=22, marker="s", color=label_color(lab), edgecolors="black",
                       linewidths=0.3, alpha=0.9, zorder=3)
        seen.update(rows["label"].dropna())
        ax.axhline(0.0, color="#999999", linewidth=0.6, zorder=1)
        ax.xaxis.set_major_locator(MaxNLocator(5, steps=[1, 2, 5, 10]))
        ax.set_xlabel(SYMBOLS["v"])
        ax.set_title(f"{KT1} = {fmt(k)}, {len(rows)} shapes")
    axes[0, 0].set_ylabel(f"{SYMBOLS['c0']} {C_UNIT}")
    fig.legend(handles=label_handles(seen, seen), loc="outside right center", frameon=False, title="label (shapes)")
    fig.suptitle(f"Shapes in the $(v, c_0)$ plane, {NC} = {int(df['_n'].iloc[0])}\n"
                 r"$c_0 = 2(\alpha+\beta)^{1/3}(\alpha-\beta)$")
    return save(fig, out)


KINDS = {"vesicle-plane": plot_vesicle_plane}
