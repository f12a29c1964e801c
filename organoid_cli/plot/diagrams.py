"""Diagrams of the paper from the catalog and the analysed run files.

Kinds (``organoid plot KIND PATH -o FILE --set key=value ...``):

* ``phase-diagram``: morphologies in the (alpha, beta) plane (Fig. 1e, f).
* ``reduced-volume``: v against alpha + beta with the theory line (Fig. 1g); modes
  ``histograms``, ``mean``, ``std`` (Supp. Fig. 5).
* ``energy-activity``: final energy against k_T1^(0), mean +- s.d. over replicas (Fig. 2b).
* ``defect-correlations``: g5(d), g7(d), mean +- s.d. over runs (Fig. 2c, Supp. Fig. 8).
* ``thickness``: modes ``portrait`` (h(c) of one shape, Fig. 3a, b), ``delta-map``
  (Fig. 3c), ``collapse`` (Fig. 3d, e), ``fits`` (Supp. Fig. 10).
* ``vesicle-plane``: shapes in the (v, c0) plane (Supp. Fig. 6a, b).

Selections: options ``alpha``, ``beta``, ``k_t1``, ``n_cells`` pick the runs (floats,
matched to 1e-6).  A kind that needs one value of a column the data holds several of
says so and lists them.  Replicas at one point are summarised: the most frequent label
(ties go to a physical label, then to the order of MORPHOLOGY_COLORS), the mean of
numbers.  Non-physical shapes (self-overlapping or with non-physical cells) are left
out unless ``include_nonphysical`` is true, except in ``phase-diagram`` and
``thickness mode=delta-map`` where they are drawn grey by default.
"""
from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from ..store import SHAPE_STATUSES
from .data import PlotError, load_catalog, require, switch_value
from .style import MORPHOLOGY_COLORS, OKABE_ITO, SYMBOLS, check_output, new_figure, save

# ----------------------------------------------------------------------------- labels

#: units appended to the axis labels (lengths in V_cell^(1/3), energies in Gamma_l V_cell^(2/3))
L_UNIT = r"[$V_{\rm cell}^{1/3}$]"
C_UNIT = r"[$V_{\rm cell}^{-1/3}$]"
K_UNIT = r"[$V_{\rm cell}^{2/3}$]"
E_UNIT = r"[$\Gamma_l\,V_{\rm cell}^{2/3}$]"
RATE_UNIT = r"[$\tau_0^{-1}$]"
KT1 = r"$k_{\rm T1}^{(0)}$"
NC = r"$N_c$"
LABEL_ORDER = list(MORPHOLOGY_COLORS)
NONPHYSICAL = "non-physical"
UNSTABLE = "unstable"  # phase diagram only: runs stopped as unstable (no final shape)
UNKNOWN_COLOR = OKABE_ITO["black"]
K_MARKERS = ("o", "^", "s", "D", "v", "P", "X", "*")
HATCH_ABOVE = 2.6
ATOL = 1e-6


def _fmt(x: Any) -> str:
    try:
        return f"{float(x):g}"
    except (TypeError, ValueError):
        return str(x)


def _label_color(label: str) -> str:
    return MORPHOLOGY_COLORS.get(label, UNKNOWN_COLOR)


def _label_key(label: str) -> tuple:
    return (LABEL_ORDER.index(label) if label in LABEL_ORDER else len(LABEL_ORDER), str(label))


def _mode_label(labels: Iterable) -> str | None:
    """Most frequent label; ties go to a physical label, then to LABEL_ORDER."""
    counts = Counter(lab for lab in labels if isinstance(lab, str) and lab)
    if not counts:
        return None
    best = max(counts.values())
    tied = [lab for lab, n in counts.items() if n == best]
    pool = [lab for lab in tied if lab not in (NONPHYSICAL, UNSTABLE)] or tied
    return min(pool, key=_label_key)


# ---------------------------------------------------------------------------- options


class Options:
    """The ``--set`` options of one kind: unknown keys refused, values parsed here."""

    def __init__(self, kind: str, options: dict | None, allowed: Iterable[str]):
        self.kind = kind
        self.values = dict(options or {})
        self.allowed = sorted(set(allowed))
        for key in self.values:
            if key not in self.allowed:
                raise PlotError(f"{kind}: unknown option '{key}'; allowed: {', '.join(self.allowed)}")

    def has(self, key: str) -> bool:
        return self.values.get(key) is not None

    def float(self, key: str, default: float | None = None) -> float | None:
        value = self.values.get(key)
        if value is None:
            return default
        try:
            out = float(str(value).strip()) if not isinstance(value, (int, float)) else float(value)
        except ValueError:
            raise PlotError(f"{self.kind}: option {key}={value!r} is not a number") from None
        if not np.isfinite(out):
            raise PlotError(f"{self.kind}: option {key}={value!r} is not a finite number")
        return out

    def int(self, key: str, default: int | None = None, minimum: int = 1) -> int | None:
        value = self.float(key, None)
        if value is None:
            return default
        if value != int(value) or value < minimum:
            raise PlotError(f"{self.kind}: option {key}={self.values[key]!r} must be an integer >= {minimum}")
        return int(value)

    def bool(self, key: str, default: bool) -> bool:
        value = self.values.get(key)
        if value is None:
            return default
        flag = switch_value(value)
        if flag is None:
            raise PlotError(f"{self.kind}: option {key}={value!r} must be true or false")
        return flag

    def str(self, key: str, default: str | None = None, choices: Iterable[str] | None = None) -> str | None:
        value = self.values.get(key)
        if value is None:
            return default
        text = str(value).strip()
        if choices is not None and text not in choices:
            raise PlotError(f"{self.kind}: option {key}={value!r}; choose one of {', '.join(choices)}")
        return text

    def points(self, key: str) -> list[tuple[float, float]]:
        """``"a1,b1;a2,b2"`` (or a list of pairs) -> [(a1, b1), (a2, b2)]."""
        value = self.values.get(key)
        if value is None or value == "":
            return []
        if isinstance(value, str):
            items = [p for p in value.replace(" ", "").split(";") if p]
            pairs = [p.split(",") for p in items]
        else:
            pairs = list(value)
        out = []
        for pair in pairs:
            try:
                a, b = (float(x) for x in pair)
            except (TypeError, ValueError):
                raise PlotError(f"{self.kind}: option {key}={value!r}: expected 'alpha,beta;alpha,beta;...'") from None
            out.append((a, b))
        return out


def _mode(opts: Options, modes: dict[str, Iterable[str]], default: str, given: dict | None) -> str:
    """The ``mode`` option; then refuses options the chosen mode does not use."""
    mode = opts.str("mode", default, choices=list(modes))
    allowed = {"mode", *modes[mode]}
    for key in (given or {}):
        if key not in allowed:
            raise PlotError(f"{opts.kind} mode={mode}: unknown option '{key}'; allowed: {', '.join(sorted(allowed))}")
    return mode


def _moded(kind: str, options: dict | None, modes: dict[str, Iterable[str]], default: str, out: Path):
    """(options, mode, "kind mode=M" for messages, checked output) of a kind with modes."""
    opts = Options(kind, options, {"mode", *{k for v in modes.values() for k in v}})
    mode = _mode(opts, modes, default, options)
    return opts, mode, f"{kind} mode={mode}", check_output(out)


# ----------------------------------------------------------------------------- data

SELECT_KEYS = ("alpha", "beta", "k_t1", "n_cells")


def _catalog(path: Path, opts: Options, what: str, default_nonphysical: bool = False,
             statuses: tuple[str, ...] = SHAPE_STATUSES):
    df = load_catalog(path, include_nonphysical=opts.bool("include_nonphysical", default_nonphysical),
                      statuses=statuses)
    if df.empty:
        raise PlotError(f"{what}: no finished physical runs in {path} (include_nonphysical=true keeps the others)")
    return df


def _values(df, key: str) -> list[float]:
    col = df[key].astype(float)
    return sorted({round(float(v), 6) for v in col if np.isfinite(v)})


def _select(df, opts: Options, what: str, keys: Iterable[str] = SELECT_KEYS, single: Iterable[str] = ()):
    """Rows matching the options ``keys``; for each column in ``single`` one value is
    required (an error lists the values when the data holds several)."""
    single = set(single)
    for key in keys:
        if key not in df:
            continue
        want = opts.float(key)
        have = _values(df, key)
        if want is not None:
            df = df[np.isclose(df[key].astype(float), want, rtol=0.0, atol=ATOL)]
            if df.empty:
                raise PlotError(f"{what}: no runs with {key} = {_fmt(want)}; the data has {key} in "
                                f"{{{', '.join(_fmt(v) for v in have)}}}")
        elif key in single and len(have) > 1:
            raise PlotError(f"{what}: the data has several {key} values ({', '.join(_fmt(v) for v in have)}); "
                            f"choose one with --set {key}=VALUE")
    if df.empty:
        raise PlotError(f"{what}: the selection is empty")
    return df.reset_index(drop=True)


def _select_points(df, opts: Options, what: str, key: str = "points"):
    """Rows at the (alpha, beta) points of option ``key`` ("a1,b1;a2,b2"), all when absent."""
    points = opts.points(key)
    if not points:
        return df
    keep = np.zeros(len(df), dtype=bool)
    for a, b in points:
        at = np.asarray(np.isclose(df["alpha"].astype(float), a, rtol=0.0, atol=ATOL)
                        & np.isclose(df["beta"].astype(float), b, rtol=0.0, atol=ATOL))
        if not at.any():
            raise PlotError(f"{what}: option {key}: no runs at (alpha, beta) = ({_fmt(a)}, {_fmt(b)}) "
                            f"in the selection")
        keep |= at
    return df[keep].reset_index(drop=True)


def _with_keys(df):
    """Adds rounded grouping columns _a, _b (alpha, beta), _k (k_t1), _n (n_cells)."""
    df = df.copy()
    df["_a"] = df["alpha"].astype(float).round(6)
    df["_b"] = df["beta"].astype(float).round(6)
    df["_k"] = df["k_t1"].astype(float).round(6)
    df["_n"] = df["n_cells"].astype(int)
    return df


def _v_column(df, what: str) -> str:
    """Reduced volume of the analysed final shape (catalog column 'shape_reduced_volume')."""
    require(df, ["shape_reduced_volume"], what)
    return "shape_reduced_volume"


def _need_physical_check(df, opts: Options, what: str, default: bool = False) -> None:
    """Without include_nonphysical the overlap analysis must be there to leave the
    non-physical shapes out."""
    if not opts.bool("include_nonphysical", default):
        require(df, ["nonphysical"], what)


def _describe(df) -> str:
    """'$N_c$ = 300, $k_{T1}^{(0)}$ = 200' for the rows of ``df``."""
    parts = []
    n = sorted({int(v) for v in df["n_cells"]})
    parts.append(f"{NC} = " + ", ".join(str(v) for v in n))
    k = _values(df, "k_t1")
    parts.append(f"{KT1} = " + ", ".join(_fmt(v) for v in k))
    return ", ".join(parts)


def _cell_arrays(path: str, names: Iterable[str], what: str, group: str = "shape/cells") -> dict[str, np.ndarray]:
    """Datasets /analysis/<group>/<name> of one run file (h5py; a PlotError when absent)."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            out = {}
            for name in names:
                key = f"analysis/{group}/{name}"
                if key not in f:
                    raise PlotError(f"{what} needs /analysis/{group}/{name} of {path}: "
                                    f"run `organoid analyze` on it first")
                out[name] = np.asarray(f[key][()])
            return out
    except OSError as err:
        raise PlotError(f"{path}: cannot read run file ({str(err).splitlines()[0]})") from None


def _point_table(df, value: Callable | None = None):
    """One row per (alpha, beta) point: runs, most frequent label, physical runs and,
    with ``value``, value(rows of the physical runs) (NaN when there are none)."""
    from ..analysis.runs import physical_only

    physical_index = set(physical_only(df).index)
    rows = []
    for (a, b), g in df.groupby(["_a", "_b"], sort=True):
        phys = g[g.index.isin(physical_index)]
        label = _mode_label(g["label"]) if "label" in g else None
        if label is None and len(phys) == 0:
            label = NONPHYSICAL
        rows.append({"alpha": a, "beta": b, "runs": len(g), "physical": len(phys), "label": label,
                     "value": value(phys) if (value is not None and len(phys)) else np.nan})
    return rows


def _n_runs(lo: int, hi: int) -> str:
    """'1 run', '3 runs', '2-100 runs'."""
    return f"{lo} run" + ("" if hi == lo == 1 else "s") if lo == hi else f"{lo}-{hi} runs"


def _panel_grid(n: int, max_cols: int = 3) -> tuple[int, int]:
    """(ncols, nrows) of a grid of n panels: 2 x 2 for four, else rows of max_cols."""
    ncols = 2 if n == 4 else min(max_cols, n)
    return ncols, -(-n // ncols)


def _hide_unused(axes, n: int) -> None:
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)


# ------------------------------------------------------------------------ (a, b) plane


def _grid_step(values: Iterable[float]) -> float:
    v = np.unique(np.round(np.asarray(list(values), dtype=float), 6))
    d = np.diff(v)
    d = d[d > 1e-6]
    return float(d.min()) if d.size else 0.1


def _plane_axes(ax, alphas, betas, hatch_above: float | None, steps: tuple[float, float]):
    """Limits, labels, equal aspect and the hatched alpha + beta > hatch_above region."""
    from matplotlib.patches import Polygon

    sa, sb = steps
    x0, x1 = min(alphas) - 0.6 * sa, max(alphas) + 0.6 * sa
    y0, y1 = min(betas) - 0.6 * sb, max(betas) + 0.6 * sb
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(SYMBOLS["alpha"])
    ax.set_ylabel(SYMBOLS["beta"])
    handle = None
    if hatch_above is not None and x1 + y1 > hatch_above:
        big = 10.0 * (abs(x1) + abs(y1) + abs(hatch_above) + 1.0)
        h = hatch_above
        ax.add_patch(Polygon([(h - big, big), (big, big), (big, h - big)], closed=True, fill=False,
                             hatch="///", edgecolor="#777777", linewidth=0.0, zorder=0))
        ax.plot([h - big, big], [big, h - big], color="#777777", linewidth=0.8, zorder=0.5)
        from matplotlib.patches import Patch

        handle = Patch(facecolor="none", edgecolor="#777777", hatch="///",
                       label=rf"$\alpha+\beta>{_fmt(h)}$: spherical, not shown")
    return handle


def _squares(ax, points, steps, **kw):
    """One PatchCollection of squares (grid cells) centred on ``points`` (data units)."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    sa, sb = steps
    w, h = 0.94 * sa, 0.94 * sb
    patches = [Rectangle((a - w / 2, b - h / 2), w, h) for a, b in points]
    coll = PatchCollection(patches, **kw)
    ax.add_collection(coll)
    return coll


def _square_centers(coll) -> np.ndarray:
    """Centres of the squares of a collection made by _squares (for tests)."""
    return np.array([p.vertices[:4].mean(axis=0) for p in coll.get_paths()])


def _plane_steps(df) -> tuple[float, float]:
    sa, sb = _grid_step(df["_a"]), _grid_step(df["_b"])
    s = min(sa, sb)
    return s, s


def _label_handles(labels: Iterable[str], counts: dict | None = None):
    from matplotlib.patches import Patch

    out = []
    for lab in sorted(set(labels), key=_label_key):
        text = lab if counts is None else f"{lab} ({counts[lab]})"
        if lab == UNSTABLE:
            out.append(Patch(facecolor=_label_color(lab), edgecolor="#8A8A8A", hatch="xxx",
                             label=text.replace(UNSTABLE, "unstable run (no shape)", 1)))
        else:
            out.append(Patch(facecolor=_label_color(lab), edgecolor="none", label=text))
    return out


def _outside_legend(ax, handles, title: str | None = None, **kw):
    if not handles:
        return None
    return ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                     frameon=False, title=title, **kw)


# ------------------------------------------------------------------------ phase diagram

PHASE_OPTIONS = ("k_t1", "n_cells", "hatch_above", "thumbnails", "thumbnail_cut", "include_nonphysical", "unstable")


def phase_diagram(path: Path, out: Path, options: dict) -> Path:
    """Morphologies in the (alpha, beta) plane, one square per point (Fig. 1e, f)."""
    what = "phase-diagram"
    opts = Options(what, options, PHASE_OPTIONS)
    out = check_output(out)
    hatch = opts.float("hatch_above", HATCH_ABOVE)
    thumbs = opts.points("thumbnails")
    thumb_cut = opts.str("thumbnail_cut", "none", choices=("none", "x", "y", "z", "auto"))
    show_unstable = opts.bool("unstable", True)
    df = _catalog(path, opts, what, default_nonphysical=True,
                  statuses=(*SHAPE_STATUSES, "unstable") if show_unstable else SHAPE_STATUSES)
    require(df[df["status"].isin(SHAPE_STATUSES)], ["label"], what)
    df = _with_keys(_select(df, opts, what, keys=("k_t1", "n_cells"), single=("k_t1", "n_cells")))
    df.loc[df["status"] == "unstable", "label"] = UNSTABLE
    unlabelled = int(df["label"].isna().sum())
    df = df[df["label"].notna()]
    if df.empty:
        raise PlotError(f"{what}: no classified runs in the selection: run `organoid classify` on the results first")
    table = _point_table(df)
    steps = _plane_steps(df)
    per_point = max(r["runs"] for r in table)

    has_thumbs = bool(thumbs)
    fig, axes = new_figure(6.4, 4.6 + (1.6 if has_thumbs else 0.0), nrows=2 if has_thumbs else 1,
                           gridspec_kw={"height_ratios": [4.0, 1.3]} if has_thumbs else None,
                           squeeze=False, layout="constrained")
    ax = axes[0, 0]
    hatch_handle = _plane_axes(ax, [r["alpha"] for r in table], [r["beta"] for r in table], hatch, steps)
    counts = Counter(r["label"] for r in table)
    for lab in sorted(counts, key=_label_key):
        pts = [(r["alpha"], r["beta"]) for r in table if r["label"] == lab]
        style = dict(hatch="xxx", edgecolor="#8A8A8A") if lab == UNSTABLE else dict(edgecolor="white")
        coll = _squares(ax, pts, steps, facecolor=_label_color(lab), linewidth=0.3, zorder=2, **style)
        coll.set_label(lab)
        coll.set_gid(f"phase:{lab}")
    handles = _label_handles(counts, counts)
    if hatch_handle is not None:
        handles.append(hatch_handle)
    title = f"Morphologies, {_describe(df)}"
    legend_title = "label (points)"
    if per_point > 1:
        legend_title = f"most frequent label\nof up to {per_point} runs (points)"
    if unlabelled:
        title += f"\n({unlabelled} unclassified runs left out)"
    ax.set_title(title)
    _outside_legend(ax, handles, title=legend_title)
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
            raise PlotError(f"{what}: thumbnail ({_fmt(a)}, {_fmt(b)}): no run at this point")
        rows = rows[rows["status"].isin(SHAPE_STATUSES)]
        if rows.empty:
            raise PlotError(f"{what}: thumbnail ({_fmt(a)}, {_fmt(b)}): the runs at this point stopped as "
                            f"unstable and have no final shape")
        label = _mode_label(rows["label"])
        pick = rows[rows["label"] == label].iloc[0] if label is not None else rows.iloc[0]
        ax.text(a, b, str(i), ha="center", va="center", fontsize=8, fontweight="bold", color="white", zorder=5,
                path_effects=[pe.withStroke(linewidth=2, foreground="black")])
        inset = strip.inset_axes([i / n - 1.0 / n + 0.05 / n, 0.0, 0.9 / n, 1.0])
        draw_shape_thumbnail(inset, pick["path"], cut=cut)
        inset.set_title(f"{i}: ({_fmt(a)}, {_fmt(b)})" + (f"\n{label}" if label else ""), fontsize=7)


# ------------------------------------------------------------------------ reduced volume

RV_MODES = {
    "scatter": ("k_t1", "n_cells", "alpha", "beta", "v_mid", "include_nonphysical"),
    "histograms": ("k_t1", "n_cells", "alpha", "beta", "points", "bins", "include_nonphysical"),
    "mean": ("k_t1", "n_cells", "hatch_above", "include_nonphysical"),
    "std": ("k_t1", "n_cells", "hatch_above", "include_nonphysical"),
}
MAX_PANELS = 16


def reduced_volume(path: Path, out: Path, options: dict) -> Path:
    """Reduced volume v against alpha + beta with the theory line (Fig. 1g; Supp. Fig. 5)."""
    opts, mode, what, out = _moded("reduced-volume", options, RV_MODES, "scatter", out)
    df = _catalog(path, opts, what)
    vcol = _v_column(df, what)
    _need_physical_check(df, opts, what)
    if mode == "scatter":
        require(df, ["label"], what)
        df = _with_keys(_select(df, opts, what))
        return _rv_scatter(df, vcol, opts, out)
    if mode == "histograms":
        require(df, ["label"], what)
        df = _with_keys(_select_points(_select(df, opts, what), opts, what))
        return _rv_histograms(df, vcol, opts, out, what)
    df = _with_keys(_select(df, opts, what, keys=("k_t1", "n_cells"), single=("k_t1", "n_cells")))
    return _rv_map(df, vcol, opts, out, mode)


def _rv_scatter(df, vcol: str, opts: Options, out: Path) -> Path:
    from ..analysis.theory import V_MIDPLANE, reduced_volume_line

    fig, ax = new_figure(7.4, 4.2, layout="constrained")
    x = (df["_a"] + df["_b"]).to_numpy()
    ks = sorted(df["_k"].unique())
    markers = {k: K_MARKERS[i % len(K_MARKERS)] for i, k in enumerate(ks)}
    for lab in sorted(df["label"].dropna().unique(), key=_label_key):
        for k in ks:
            sel = (df["label"] == lab) & (df["_k"] == k)
            if sel.any():
                ax.scatter(x[sel.to_numpy()], df.loc[sel, vcol], s=22, marker=markers[k], color=_label_color(lab),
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
    handles = _label_handles(counts, counts)
    if len(ks) > 1:
        from matplotlib.lines import Line2D

        handles += [Line2D([], [], marker=markers[k], linestyle="none", color="#777777", label=f"{KT1} = {_fmt(k)}")
                    for k in ks]
    handles += line_handles
    _outside_legend(ax, handles, title="label (shapes)")
    ax.set_title(f"Reduced volume, {_describe(df)}, {len(df)} shapes")
    return save(fig, out)


def _rv_histograms(df, vcol: str, opts: Options, out: Path, what: str) -> Path:
    from matplotlib.ticker import MaxNLocator

    groups = [(key, g) for key, g in df.groupby(["_n", "_k", "_a", "_b"], sort=True) if len(g) >= 2]
    if not groups:
        raise PlotError(f"{what}: no (alpha, beta, k_t1) point with at least 2 runs (replicas) in the selection")
    if len(groups) > MAX_PANELS:
        raise PlotError(f"{what}: {len(groups)} points with replicas; select at most {MAX_PANELS} "
                        f"with --set points='a1,b1;a2,b2' (or alpha, beta, k_t1)")
    ncols, nrows = _panel_grid(len(groups), 4)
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
        labels = sorted(g["label"].dropna().unique(), key=_label_key)
        data = [g.loc[g["label"] == lab, vcol].astype(float).to_numpy() for lab in labels]
        ax.hist(data, bins=edges, stacked=True, color=[_label_color(lab) for lab in labels], edgecolor="white",
                linewidth=0.4)
        seen.update(g["label"].dropna())
        ax.axvline(v.mean(), color="black", linewidth=0.8, linestyle="--")
        ax.set_title(rf"$\alpha$ = {_fmt(a)}, $\beta$ = {_fmt(b)}, {KT1} = {_fmt(k)}" + f"\n{NC} = {n}, {len(g)} runs",
                     fontsize=8)
        ax.set_xlabel(SYMBOLS["v"])
        ax.set_ylabel("runs")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.xaxis.set_major_locator(MaxNLocator(4, steps=[1, 2, 5, 10]))
        ax.ticklabel_format(axis="x", useOffset=False)
        ax.tick_params(axis="x", labelsize=7, labelrotation=30)
    _hide_unused(axes, len(groups))
    from matplotlib.lines import Line2D

    handles = _label_handles(seen, seen) + [Line2D([], [], color="black", linestyle="--", label="mean")]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(6, len(handles)), frameon=False,
               title="label (runs)")
    fig.suptitle("Distributions of the reduced volume over replicas")
    return save(fig, out)


def _rv_map(df, vcol: str, opts: Options, out: Path, mode: str) -> Path:
    import matplotlib as mpl

    if mode == "mean":
        table = _point_table(df, lambda g: float(g[vcol].astype(float).mean()))
    else:
        table = _point_table(df, lambda g: float(g[vcol].astype(float).std(ddof=1)) if len(g) > 1 else np.nan)
    steps = _plane_steps(df)
    fig, ax = new_figure(6.4, 4.6, layout="constrained")
    hatch_handle = _plane_axes(ax, [r["alpha"] for r in table], [r["beta"] for r in table],
                               opts.float("hatch_above", HATCH_ABOVE), steps)
    good = [r for r in table if np.isfinite(r["value"])]
    if not good:
        raise PlotError(f"reduced-volume mode={mode}: no point with "
                        + ("a physical run" if mode == "mean" else "2 or more physical runs (replicas)"))
    values = np.array([r["value"] for r in good])
    cmap = mpl.colormaps["viridis"]
    coll = _squares(ax, [(r["alpha"], r["beta"]) for r in good], steps, cmap=cmap, edgecolor="white",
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
        _squares(ax, [(r["alpha"], r["beta"]) for r in single], steps, facecolor="none", edgecolor="#777777",
                 linewidth=0.8, zorder=2)
        handles.append(Patch(facecolor="none", edgecolor="#777777", label="one run (no s.d.)"))
    runs = [r["physical"] for r in good]
    ax.set_title(f"{name.capitalize() if mode == 'std' else 'Mean $v$'} over "
                 f"{_n_runs(min(runs), max(runs))}, {_describe(df)}")
    _map_legend(ax, steps, nonphys, handles, hatch_handle)
    return save(fig, out)


def _map_legend(ax, steps, nonphysical_rows, handles: list, hatch_handle) -> None:
    """Grey squares at the points without a physical run, then the legend of a map
    (``handles`` + non-physical + hatched region) under the axes."""
    from matplotlib.patches import Patch

    handles = list(handles)
    if nonphysical_rows:
        _squares(ax, [(r["alpha"], r["beta"]) for r in nonphysical_rows], steps,
                 facecolor=MORPHOLOGY_COLORS[NONPHYSICAL], edgecolor="white", linewidth=0.3, zorder=2)
        handles.append(Patch(facecolor=MORPHOLOGY_COLORS[NONPHYSICAL], label=NONPHYSICAL))
    if hatch_handle is not None:
        handles.append(hatch_handle)
    if handles:
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=len(handles),
                  frameon=False, fontsize=7)


# ------------------------------------------------------------------------ energy


ENERGY_OPTIONS = ("alpha", "beta", "n_cells", "include_nonphysical")


def energy_activity(path: Path, out: Path, options: dict) -> Path:
    """Final energy against k_T1^(0), mean +- s.d. over replicas (Fig. 2b)."""
    what = "energy-activity"
    opts = Options(what, options, ENERGY_OPTIONS)
    out = check_output(out)
    df = _catalog(path, opts, what)
    require(df, ["energy"], what)
    _need_physical_check(df, opts, what)
    df = _select(df, opts, what, keys=("alpha", "beta", "n_cells"), single=("n_cells",))
    df = _with_keys(df)
    points = sorted(set(zip(df["_a"], df["_b"])))
    if len(points) > 1:
        listing = "; ".join(f"{_fmt(a)},{_fmt(b)}" for a, b in points[:12]) + ("; ..." if len(points) > 12 else "")
        raise PlotError(f"{what}: the data has several (alpha, beta) points ({listing}); "
                        f"choose one with --set alpha=A --set beta=B")
    df = df[np.isfinite(df["energy"].astype(float))]
    if df.empty:
        raise PlotError(f"{what}: no final energies in the selection")
    a, b = points[0]
    profiles = sorted({str(p) for p, k in zip(df["profile"], df["_k"]) if k > 0 and isinstance(p, str)}) or ["none"]
    fig, ax = new_figure(5.2, 3.8, layout="constrained")
    colors = [OKABE_ITO["blue"], OKABE_ITO["vermillion"], OKABE_ITO["green"], OKABE_ITO["purple"]]
    nmin, nmax = 10 ** 9, 0
    for i, prof in enumerate(profiles):
        rows = df[(df["_k"] == 0) | (df["profile"] == prof)]
        ks, mean, sd = [], [], []
        for k, g in rows.groupby("_k", sort=True):
            e = g["energy"].astype(float).to_numpy()
            ks.append(k)
            mean.append(e.mean())
            sd.append(e.std(ddof=1) if len(e) > 1 else 0.0)
            nmin, nmax = min(nmin, len(e)), max(nmax, len(e))
        label = f"{prof} profile" if len(profiles) > 1 else "mean ± s.d."
        ax.errorbar(ks, mean, yerr=sd, marker="o", markersize=5, capsize=3, linewidth=1.2,
                    color=colors[i % len(colors)], label=label)
    ax.set_xlabel(f"{SYMBOLS['k_t1']} {RATE_UNIT}")
    ax.set_ylabel(f"{SYMBOLS['energy']} {E_UNIT}")
    ax.set_title(rf"$\alpha$ = {_fmt(a)}, $\beta$ = {_fmt(b)}, {NC} = {int(df['_n'].iloc[0])}" + "\n"
                 f"mean ± s.d. over {_n_runs(nmin, nmax)} per {KT1}")
    ax.legend(loc="best", frameon=False)
    ax.margins(x=0.06)
    return save(fig, out)


# ------------------------------------------------------------------------ correlations

CORR_OPTIONS = ("alpha", "beta", "k_t1", "n_cells", "points", "d_max", "include_nonphysical")


def defect_correlations(path: Path, out: Path, options: dict) -> Path:
    """Pair correlations g5(d), g7(d) of pentagons and heptagons (Fig. 2c, Supp. Fig. 8)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import MaxNLocator

    what = "defect-correlations"
    opts = Options(what, options, CORR_OPTIONS)
    out = check_output(out)
    df = _catalog(path, opts, what)
    _need_physical_check(df, opts, what)
    df = _with_keys(_select_points(_select(df, opts, what, single=("n_cells",)), opts, what))
    groups = [(key, g) for key, g in df.groupby(["_k", "_a", "_b"], sort=True)]
    if len(groups) > MAX_PANELS:
        raise PlotError(f"{what}: {len(groups)} (alpha, beta, k_t1) points; select at most {MAX_PANELS} "
                        f"with --set points='a1,b1;a2,b2' (or alpha, beta, k_t1)")
    curves = []
    for key, g in groups:
        g5, g7, d = [], [], None
        for p in g["path"]:
            arr = _cell_arrays(p, ("d", "g5", "g7"), what, group="shape/correlations")
            d = arr["d"]
            g5.append(arr["g5"])
            g7.append(arr["g7"])
        curves.append((key, g, d, np.array(g5, dtype=float), np.array(g7, dtype=float)))
    d_max = opts.int("d_max", None, minimum=1)
    if d_max is None:
        nz = [int(d[np.flatnonzero((c5.mean(0) > 0) | (c7.mean(0) > 0))].max()) for _, _, d, c5, c7 in curves
              if ((c5.mean(0) > 0) | (c7.mean(0) > 0)).any()]
        d_max = max(nz) + 1 if nz else 10
    ncols, nrows = _panel_grid(len(curves))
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
        label = _mode_label(g["label"]) if "label" in g else None
        ax.set_title(rf"$\alpha$ = {_fmt(a)}, $\beta$ = {_fmt(b)}, {KT1} = {_fmt(k)}" + "\n"
                     + (f"{label}, " if label else "") + f"{len(g)} run" + ("s" if len(g) != 1 else ""), fontsize=8)
        ax.grid(alpha=0.25, linewidth=0.5)
    _hide_unused(axes, len(curves))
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


# ------------------------------------------------------------------------ thickness

THICKNESS_MODES = {
    "portrait": ("run", "alpha", "beta", "k_t1", "n_cells", "include_nonphysical"),
    "delta-map": ("k_t1", "n_cells", "hatch_above", "include_nonphysical"),
    "collapse": ("k_t1", "n_cells", "tension_max", "include_nonphysical"),
    "fits": ("k_t1", "n_cells", "tension_max", "include_nonphysical"),
}


def thickness(path: Path, out: Path, options: dict) -> Path:
    """Thickness-curvature coupling: portrait, delta map, collapse, fits (Fig. 3, Supp. Fig. 10)."""
    opts, mode, what, out = _moded("thickness", options, THICKNESS_MODES, "portrait", out)
    if mode == "portrait":
        return _portrait(Path(path), opts, out, what)
    df = _catalog(path, opts, what, default_nonphysical=(mode == "delta-map"))
    if mode == "delta-map":
        require(df, ["delta"], what)
        df = _with_keys(_select(df, opts, what, keys=("k_t1", "n_cells"), single=("k_t1", "n_cells")))
        return _delta_map(df, opts, out, what)
    _need_physical_check(df, opts, what)
    df = _with_keys(_select(df, opts, what, keys=("k_t1", "n_cells"), single=("k_t1", "n_cells")))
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
        df = _catalog(path, opts, what)
        if opts.has("run"):
            rid = opts.str("run")
            rows = df[df["run_id"].astype(str).str.startswith(rid)]
            if rows.empty:
                raise PlotError(f"{what}: no finished run with id {rid!r} in {path}")
        else:
            rows = _select(df, opts, what)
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
    cells = _cell_arrays(run_path, ("height", "curvature"), what)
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
    ax.set_title((f"{label}, " if label else "") + rf"$\alpha$ = {_fmt(model['alpha'])}, "
                 rf"$\beta$ = {_fmt(model['beta'])}, {NC} = {model['n_cells']}, {KT1} = {_fmt(k)}"
                 + (rf"; $\delta$ = {delta:.3f}" if delta is not None else ""))
    return save(fig, out)


def _delta_map(df, opts: Options, out: Path, what: str) -> Path:
    from matplotlib.colors import TwoSlopeNorm

    table = _point_table(df, lambda g: float(np.nanmean(g["delta"].astype(float))) if g["delta"].notna().any()
                         else np.nan)
    steps = _plane_steps(df)
    fig, ax = new_figure(6.4, 4.6, layout="constrained")
    hatch_handle = _plane_axes(ax, [r["alpha"] for r in table], [r["beta"] for r in table],
                               opts.float("hatch_above", HATCH_ABOVE), steps)
    good = [r for r in table if np.isfinite(r["value"])]
    if good:
        values = np.array([r["value"] for r in good])
        m = max(float(np.abs(values).max()), 1e-6)
        coll = _squares(ax, [(r["alpha"], r["beta"]) for r in good], steps, cmap="RdBu_r",
                        norm=TwoSlopeNorm(vcenter=0.0, vmin=-m, vmax=m), edgecolor="white", linewidth=0.3, zorder=2)
        coll.set_array(values)
        fig.colorbar(coll, ax=ax, label=SYMBOLS["delta"], shrink=0.85)
    bad = [r for r in table if not np.isfinite(r["value"])]
    per_point = max([r["physical"] for r in good] or [0])
    ax.set_title(rf"Thickness modulation $\delta$, {_describe(df)}"
                 + (f"\n(mean over up to {per_point} runs per point)" if per_point > 1 else ""))
    _map_legend(ax, steps, bad, [], hatch_handle)
    return save(fig, out)


def _collapse(df, opts: Options, out: Path, what: str) -> Path:
    from matplotlib.colors import Normalize

    from ..analysis.theory import FIT_TENSION_MAX, LAMBDA1, LAMBDA2, flat_height, slope_line

    tmax = opts.float("tension_max", FIT_TENSION_MAX)
    df = df[(df["_a"] + df["_b"]) < tmax - 1e-9]
    if df.empty:
        raise PlotError(f"{what}: no shapes with alpha + beta < {_fmt(tmax)} in the selection")
    hs, cs, diff, xs, ys = [], [], [], [], []
    for a, b, p in zip(df["_a"], df["_b"], df["path"]):
        cells = _cell_arrays(p, ("height", "curvature"), what)
        h, c = cells["height"].astype(float), cells["curvature"].astype(float)
        hs.append(h)
        cs.append(c)
        diff.append(np.full(h.shape, a - b))
        xs.append(slope_line(a, b) * c)
        ys.append(h - flat_height(a + b))
    h, c, dd, x, y = (np.concatenate(v) for v in (hs, cs, diff, xs, ys))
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
    ax1.set_xlabel(f"{SYMBOLS['c']} {C_UNIT}")
    ax1.set_ylabel(f"{SYMBOLS['h']} {L_UNIT}")
    ax1.set_title(f"{h.size} cells of {len(df)} shapes with " + rf"$\alpha+\beta<{_fmt(tmax)}$")
    ax2.set_xlabel(r"$[\lambda_1+(\alpha-\beta)\lambda_2]\,c$" + f" {L_UNIT}")
    ax2.set_ylabel(r"$h - (2^{1/3}/3^{1/6})(\alpha+\beta)^{2/3}$" + f" {L_UNIT}")
    ax2.set_title(rf"rescaled, $\lambda_1$ = {LAMBDA1:g}, $\lambda_2$ = {LAMBDA2:g}")
    fig.colorbar(sc, ax=[ax1, ax2], label=SYMBOLS["differential"], shrink=0.9)
    fig.suptitle(f"Thickness-curvature collapse, {_describe(df)}")
    return save(fig, out)


def _fits(df, opts: Options, out: Path, what: str) -> Path:
    from matplotlib.lines import Line2D

    from ..analysis.theory import FIT_TENSION_MAX, LAMBDA1, LAMBDA2, flat_height, slope_line

    tmax = opts.float("tension_max", FIT_TENSION_MAX)
    df = df[np.isfinite(df["fit_n"].astype(float)) & np.isfinite(df["fit_k"].astype(float))]
    if df.empty:
        raise PlotError(f"{what}: no shapes with h(c) fits in the selection: run `organoid analyze` on the results")
    s = (df["_a"] + df["_b"]).to_numpy()
    dif = (df["_a"] - df["_b"]).to_numpy()
    inside = s < tmax - 1e-9
    labels = df["label"].fillna("unclassified").to_numpy() if "label" in df else np.array(["shape"] * len(df))
    colors = np.array([_label_color(lab) if lab in MORPHOLOGY_COLORS else "#444444" for lab in labels])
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
                         label=rf"$k = \lambda_1+(\alpha-\beta)\lambda_2$ ($\lambda_1$ = {LAMBDA1:g}, "
                               rf"$\lambda_2$ = {LAMBDA2:g})")
    ax1.set_xlabel(SYMBOLS["tension"])
    ax1.set_ylabel(f"intercept $n$ {L_UNIT}")
    ax2.set_xlabel(SYMBOLS["differential"])
    ax2.set_ylabel(f"slope $k$ {K_UNIT}")
    ax1.set_title(r"intercept $n$ of the fits $h = n + k c$")
    ax2.set_title(r"slope $k$ of the fits $h = n + k c$")
    present = [lab for lab in dict.fromkeys(sorted(set(labels), key=_label_key))]
    handles = [Line2D([], [], marker="o", linestyle="none", color=_label_color(lab) if lab in MORPHOLOGY_COLORS
                      else "#444444", markeredgecolor="black", markeredgewidth=0.3, label=lab) for lab in present]
    handles += [Line2D([], [], marker="o", linestyle="none", color="#777777", label=rf"$\alpha+\beta<{_fmt(tmax)}$"),
                Line2D([], [], marker="o", linestyle="none", markerfacecolor="none", markeredgecolor="#777777",
                       label=rf"$\alpha+\beta\geq{_fmt(tmax)}$ (hollow)"), n_line, k_line]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(4, len(handles)), frameon=False)
    fig.suptitle(f"Straight-line fits of h(c), {_describe(df)}, {len(df)} shapes")
    return save(fig, out)


# ------------------------------------------------------------------------ vesicle plane

VESICLE_OPTIONS = ("k_t1", "n_cells", "include_nonphysical")


def vesicle_plane(path: Path, out: Path, options: dict) -> Path:
    """Shapes in the (v, c0) plane of the spontaneous-curvature vesicles (Supp. Fig. 6a, b)."""
    from matplotlib.ticker import MaxNLocator

    from ..analysis.theory import spontaneous_curvature

    what = "vesicle-plane"
    opts = Options(what, options, VESICLE_OPTIONS)
    out = check_output(out)
    df = _catalog(path, opts, what)
    vcol = _v_column(df, what)
    require(df, ["label"], what)
    df = _with_keys(_select(df, opts, what, keys=("k_t1", "n_cells"), single=("n_cells",)))
    ks = sorted(df["_k"].unique())
    if len(ks) > 4:
        raise PlotError(f"{what}: {len(ks)} k_t1 values ({', '.join(_fmt(k) for k in ks)}); choose one with "
                        f"--set k_t1=VALUE")
    fig, axes = new_figure(4.2 * len(ks) + 1.6, 3.9, ncols=len(ks), squeeze=False, sharex=True, sharey=True,
                           layout="constrained")
    seen = Counter()
    for ax, k in zip(axes.flat, ks):
        rows = df[df["_k"] == k]
        c0 = spontaneous_curvature(rows["_a"].to_numpy(), rows["_b"].to_numpy())
        v = rows[vcol].to_numpy(float)
        for lab in sorted(rows["label"].dropna().unique(), key=_label_key):
            sel = (rows["label"] == lab).to_numpy()
            ax.scatter(v[sel], c0[sel], s=22, marker="s", color=_label_color(lab), edgecolors="black",
                       linewidths=0.3, alpha=0.9, zorder=3)
        seen.update(rows["label"].dropna())
        ax.axhline(0.0, color="#999999", linewidth=0.6, zorder=1)
        ax.xaxis.set_major_locator(MaxNLocator(5, steps=[1, 2, 5, 10]))
        ax.set_xlabel(SYMBOLS["v"])
        ax.set_title(f"{KT1} = {_fmt(k)}, {len(rows)} shapes")
    axes[0, 0].set_ylabel(f"{SYMBOLS['c0']} {C_UNIT}")
    fig.legend(handles=_label_handles(seen, seen), loc="outside right upper", frameon=False, title="label (shapes)")
    fig.suptitle(f"Shapes in the $(v, c_0)$ plane, {NC} = {int(df['_n'].iloc[0])}\n"
                 r"$c_0 = 2(\alpha+\beta)^{1/3}(\alpha-\beta)$")
    return save(fig, out)


KINDS = {
    "phase-diagram": phase_diagram,
    "reduced-volume": reduced_volume,
    "energy-activity": energy_activity,
    "defect-correlations": defect_correlations,
    "thickness": thickness,
    "vesicle-plane": vesicle_plane,
}
