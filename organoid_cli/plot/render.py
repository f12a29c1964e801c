"""3D renders of organoid shapes on matplotlib axes, and the kinds ``shape`` and
``gallery`` (the movie is movie.py; the geometry of the drawn faces is mesh3d.py).

Kinds (``organoid plot KIND PATH -o FILE [--set key=value ...]``):

``shape``
    One run (PATH a run file, or a results directory with ``run=RUN_ID_PREFIX``): the
    basal (outer) faces, each cell's ring over its basal vertices, shaded by a Lambert
    factor of the face normal (light from the upper left of the viewer), orthographic,
    equal aspect, axes off.  Options: ``color`` = sides (the paper's polygon colours:
    pentagons yellow, hexagons white, heptagons brown) | height (per-cell height of
    /analysis/shape/cells, with a colour bar; ``hmin``, ``hmax`` fix its range, by
    default the run's min and max); ``cut`` = none | x | y | z | auto (cutaway: the
    cells whose centre lies on the positive side of the organoid's centre along that
    axis are removed; auto cuts along the middle principal axis of the cell centres, so
    the cut passes through the axis of a cup and along a pear; the kept cells' apical faces (the lumen surface) and their
    lateral faces towards removed cells (the wall) are drawn too, as in the paper's
    Fig. 3a, b); ``elev``, ``azim`` (degrees; defaults depend on the cut so that the cut
    faces the camera); ``title`` = on | off | any other text (default on: alpha, beta,
    k_T1^(0), N_c, v and the label when classified).
``gallery``
    A grid of renders of a results directory (Supp. Figs. 2, 3): ``runs`` =
    comma-separated run-id (or file-name) prefixes in the order wanted, or by default all
    finished runs sorted by (alpha, beta, k_t1, n_cells); ``max`` (default 24),
    ``columns`` (default min(n, 6)), ``color`` (height: one colour range for all panels),
    ``hmin``, ``hmax``, ``cut``, ``elev``, ``azim``, ``title`` (off: no panel titles; other
    text: a figure title above them), ``include_nonphysical`` (off: the default list leaves out
    self-overlapping and non-physical shapes; runs named in ``runs`` are always shown).

Faces whose normal points away from the camera are culled (the drawn surface is closed
and consistently oriented, also in the cutaway), and the rest are drawn back to front
(mplot3d's painter's algorithm on the face centroids).

:func:`draw_shape_thumbnail` draws a small render on any existing Axes: a 3D Axes gets
the mplot3d render, a 2D Axes an orthographic projection of the same view drawn with a
PolyCollection back to front.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .data import PlotError, load_catalog, need_run_files, read_final_run, run_files_of
from .mesh3d import AMBIENT, CUTS, Faces, drawn_faces, facing_camera, limits_of, shaded_rgba, view_angles, view_vectors
from .options import Options
from .style import OTHER_SIDES_COLOR, SIDE_COLORS, SYMBOLS, check_output, fmt, new_figure, save

# --------------------------------------------------------------------------------------
# options
# --------------------------------------------------------------------------------------

COLORS = ("sides", "height")
#: colour map of the cell height (colour-blind safe, monotonic lightness)
HEIGHT_CMAP = "viridis"
#: zoom of the 3D box: the limits are the cube around the shape's bounding sphere
ZOOM = 1.6

#: the view options of every render kind (shape, gallery, movie)
VIEW_KEYS = ("elev", "azim", "cut", "title")
HEIGHT_KEYS = ("hmin", "hmax")
SHAPE_KEYS = ("run", "color", *HEIGHT_KEYS, *VIEW_KEYS)
GALLERY_KEYS = ("runs", "max", "columns", "color", "include_nonphysical", *HEIGHT_KEYS, *VIEW_KEYS)


def view_options(opts: Options) -> dict[str, Any]:
    """cut (default none), elev and azim (None: the default of the cut, also for 'auto')
    and title (True, False or the text of the title) of a render kind."""
    return {"elev": opts.float("elev", auto=True), "azim": opts.float("azim", auto=True),
            "cut": opts.str("cut", "none", choices=CUTS), "title": opts.title("title", True)}


def _colour_options(opts: Options) -> dict[str, Any]:
    return {"color": opts.str("color", "sides", choices=COLORS), "hmin": opts.float("hmin", auto=True),
            "hmax": opts.float("hmax", auto=True)}


# --------------------------------------------------------------------------------------
# runs
# --------------------------------------------------------------------------------------


def resolve_run(path: str | Path, prefix: str | None) -> Path:
    """The run file meant by PATH (a run file) or PATH + a run-id / file-name prefix (a
    results directory or a directory of run files)."""
    from ..store import StoreError, read_attrs

    path = Path(path)
    if path.is_file():
        return path
    files = run_files_of(path)
    if prefix is None:
        if len(files) == 1:
            return files[0]
        raise PlotError(f"{path} holds {len(files)} runs: choose one with --set run=RUN_ID_PREFIX")
    hits = [f for f in files if f.stem.startswith(prefix)]
    if not hits:  # loose files named otherwise: match their run ids
        for f in files:
            try:
                if str(read_attrs(f)["run_id"]).startswith(prefix):
                    hits.append(f)
            except StoreError:
                continue
    if not hits:
        raise PlotError(f"{path}: no run matches run={prefix}")
    if len(hits) > 1:
        raise PlotError(f"{path}: run={prefix} matches {len(hits)} runs; give a longer prefix")
    return hits[0]


def run_with_snapshots(path: str | Path, prefix: str | None, what: str) -> dict:
    """The read_final_run dict of the run meant by PATH and ``run=`` (:func:`resolve_run`)
    for a kind that draws its /snapshots; PlotError when the run has none."""
    need_run_files(path, what)
    run_path = resolve_run(path, prefix)
    run = read_final_run(run_path)
    if not run["snapshots"]:
        raise PlotError(f"{run_path}: the run has no snapshots: set output.snapshot_dt")
    return run


def _shape_of(run_or_shape: dict) -> dict:
    return run_or_shape["final"] if "final" in run_or_shape else run_or_shape


def _stored_reduced_volume(run: dict) -> float | None:
    """v of /analysis/shape, else the last /trace/reduced_volume, else None."""
    shape = run.get("analysis", {}).get("shape", {})
    if "reduced_volume" in shape:
        return float(shape["reduced_volume"])
    rv = run.get("trace", {}).get("reduced_volume")
    if rv is not None and len(rv):
        return float(rv[-1])
    return None


def _label(run: dict) -> str | None:
    label = run.get("analysis", {}).get("classification", {}).get("label")
    return str(label) if label else None


def run_title(run: dict, short: bool = False, t: float | None = None, n_cells: int | None = None) -> str:
    """alpha, beta, k_T1^(0) (sigma^(0) and its profile with the OU scheme), N_c, v (and t)
    of a run, with its label when classified;
    N_c is ``n_cells`` when given (a snapshot's, in a growing run), else the final shape's."""
    spec = run.get("spec", {})
    model, activity = spec.get("model", {}), spec.get("activity", {})
    if n_cells is None:
        n_cells = len(run["final"]["cell_ptr"]) - 1 if run.get("final") else model.get("n_cells")
    sep = ", " if not short else "  "
    parts = [rf"$\alpha$ = {fmt(model.get('alpha'), '.4g')}", rf"$\beta$ = {fmt(model.get('beta'), '.4g')}",
             (rf"$\sigma^{{(0)}}$ = {fmt(activity.get('sigma', 0.0), '.4g')} ({activity.get('profile')})"
              if activity.get("scheme") == "ou" else
              rf"$k_{{\rm T1}}^{{(0)}}$ = {fmt(activity.get('k_t1', 0.0), '.4g')}"), rf"$N_c$ = {n_cells}"]
    v = _stored_reduced_volume(run) if t is None else None
    line2 = []
    if v is not None:
        line2.append(rf"$v$ = {v:.3f}")
    if t is not None:
        line2.append(rf"$t$ = {t:g}")
    label = _label(run) if t is None else None
    if label:
        line2.append(label)
    if short:
        return sep.join(parts[:2]) + "\n" + sep.join(parts[2:]) + ("\n" + sep.join(line2) if line2 else "")
    return sep.join(parts) + ("\n" + sep.join(line2) if line2 else "")


# --------------------------------------------------------------------------------------
# colours
# --------------------------------------------------------------------------------------


def side_colors(n_sides: np.ndarray) -> np.ndarray:
    """RGB of each cell by its number of sides (style.SIDE_COLORS, else OTHER_SIDES_COLOR)."""
    from matplotlib.colors import to_rgb

    table = {n: to_rgb(c) for n, c in SIDE_COLORS.items()}
    other = to_rgb(OTHER_SIDES_COLOR)
    return np.array([table.get(int(n), other) for n in n_sides]).reshape(-1, 3)


def cell_heights_of(run: dict, path: Any, what: str) -> np.ndarray:
    """/analysis/shape/cells/height, or a PlotError saying to run `organoid analyze`."""
    cells = run.get("analysis", {}).get("shape", {}).get("cells", {})
    if "height" not in cells:
        raise PlotError(f"{what} color=height needs /analysis/shape/cells/height of {path}: "
                        "run `organoid analyze` first")
    h = np.asarray(cells["height"], dtype=np.float64)
    if h.size != len(run["final"]["cell_ptr"]) - 1:
        raise PlotError(f"{path}: /analysis/shape/cells/height does not match the final shape: rerun `organoid analyze`")
    return h


def height_norm(heights: list[np.ndarray], hmin: float | None = None, hmax: float | None = None):
    """Colour range of the heights: their min and max unless given."""
    from matplotlib.colors import Normalize

    allh = np.concatenate([np.asarray(h)[np.isfinite(h)] for h in heights]) if heights else np.array([])
    lo = hmin if hmin is not None else (float(allh.min()) if allh.size else 0.0)
    hi = hmax if hmax is not None else (float(allh.max()) if allh.size else 1.0)
    if hi < lo:
        raise PlotError(f"height range hmin={lo:g} > hmax={hi:g}")
    if hi - lo < 1e-9:
        lo, hi = lo - 0.05, hi + 0.05
    return Normalize(lo, hi)


def height_colors(h: np.ndarray, norm) -> np.ndarray:
    import matplotlib

    return np.asarray(matplotlib.colormaps[HEIGHT_CMAP](norm(h)))[:, :3]


# --------------------------------------------------------------------------------------
# drawing
# --------------------------------------------------------------------------------------


def edge_width(n_cells: int, panel_inches: float) -> float:
    """Cell outlines thin enough not to swamp small cells."""
    return float(np.clip(0.9 * panel_inches / math.sqrt(max(n_cells, 1)), 0.08, 0.6))


def setup_3d(ax, center: np.ndarray, half: float, elev: float, azim: float) -> None:
    """Equal-aspect orthographic 3D axes without decorations, looking from (elev, azim)."""
    ax.set_proj_type("ortho")
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] - half, center[2] + half)
    ax.set_box_aspect((1, 1, 1), zoom=ZOOM)
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()


def draw_faces_3d(ax, faces: Faces, cell_rgb: np.ndarray, elev: float, azim: float, linewidth: float,
                  ambient: float = AMBIENT["sides"]):
    """Add the visible faces to a 3D axes as one Poly3DCollection; returns it."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    sel = facing_camera(faces, elev, azim)
    polys = [p for p, s in zip(faces.polys, sel) if s]
    coll = Poly3DCollection(polys, facecolors=shaded_rgba(faces, cell_rgb, elev, azim, sel, ambient),
                            edgecolors=(0.15, 0.15, 0.15, 0.8), linewidths=linewidth, zsort="average")
    ax.add_collection3d(coll)
    return coll


def draw_faces_2d(ax, faces: Faces, cell_rgb: np.ndarray, elev: float, azim: float, linewidth: float,
                  limits: tuple[np.ndarray, float] | None = None, ambient: float = AMBIENT["sides"]):
    """Orthographic projection of the visible faces on a 2D axes, drawn back to front
    (painter's algorithm on the mean depth of each face); returns the PolyCollection."""
    from matplotlib.collections import PolyCollection

    d, right, up = view_vectors(elev, azim)
    sel = np.flatnonzero(facing_camera(faces, elev, azim))
    depth = np.array([faces.polys[i].mean(axis=0) @ d for i in sel])
    order = sel[np.argsort(depth, kind="stable")]  # far (small d . x) first
    rgba = shaded_rgba(faces, cell_rgb, elev, azim, order, ambient)
    proj = [np.column_stack([faces.polys[i] @ right, faces.polys[i] @ up]) for i in order]
    coll = PolyCollection(proj, facecolors=rgba, edgecolors=(0.15, 0.15, 0.15, 0.8), linewidths=linewidth)
    ax.add_collection(coll)
    center, half = limits if limits is not None else limits_of(faces.points)
    cx, cy = center @ right, center @ up
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)
    ax.set_aspect("equal")
    ax.set_axis_off()
    return coll


def draw_shape(ax, run_or_shape: dict, color: str = "sides", cut: str = "none", elev: float | None = None,
               azim: float | None = None, heights: np.ndarray | None = None, norm=None,
               limits: tuple[np.ndarray, float] | None = None, linewidth: float | None = None):
    """Draw one shape (a read_run dict or a dict of the four shape arrays) on ``ax`` (3D
    or 2D).  color="height" needs ``heights`` (per cell) and optionally ``norm``."""
    shape = _shape_of(run_or_shape)
    elev, azim = view_angles(cut, elev, azim)
    faces = drawn_faces(shape, cut)
    n_sides = np.diff(np.asarray(shape["cell_ptr"]))
    if color == "height":
        if heights is None:
            raise PlotError("color=height needs the cell heights")
        cell_rgb = height_colors(heights, norm or height_norm([heights]))
    else:
        cell_rgb = side_colors(n_sides)
    if linewidth is None:
        bbox = ax.get_position().transformed(ax.figure.transFigure).transformed(ax.figure.dpi_scale_trans.inverted())
        linewidth = edge_width(n_sides.size, min(bbox.width, bbox.height))
    limits = limits or limits_of(faces.points)
    if getattr(ax, "name", "") == "3d":
        setup_3d(ax, *limits, elev, azim)
        return draw_faces_3d(ax, faces, cell_rgb, elev, azim, linewidth, AMBIENT[color])
    return draw_faces_2d(ax, faces, cell_rgb, elev, azim, linewidth, limits, AMBIENT[color])


def draw_shape_thumbnail(ax, run_path, color: str = "sides", cut: str = "none", elev: float | None = None,
                         azim: float | None = None, linewidth: float | None = None):
    """A small render of a run's final shape on an existing Axes.

    ``run_path``: a run file (or an already read ``read_run`` dict).  A 3D Axes
    (projection="3d") gets the mplot3d render; any other Axes an orthographic 2D
    projection of the same view (PolyCollection, faces back to front), with equal aspect
    and the axis turned off.  Colours by sides unless color="height" (then the run must
    be analysed).  Returns the collection drawn."""
    run = run_path if isinstance(run_path, dict) else read_final_run(run_path)
    heights = cell_heights_of(run, run.get("path"), "thumbnail") if color == "height" else None
    return draw_shape(ax, run, color=color, cut=cut, elev=elev, azim=azim, heights=heights,
                      linewidth=linewidth)


def sides_legend(fig, n_sides_list: list[np.ndarray], loc: str = "lower center", **kw) -> None:
    """Legend of the side colours present in the shapes (number of sides of each cell);
    ``loc`` "outside lower center" for a figure with a constrained layout."""
    from matplotlib.patches import Patch

    present = sorted(set(np.concatenate([np.asarray(n) for n in n_sides_list]).tolist()))
    names = {3: "triangles", 4: "quadrilaterals", 5: "pentagons", 6: "hexagons", 7: "heptagons", 8: "octagons"}
    handles = [Patch(facecolor=SIDE_COLORS[n], edgecolor="0.3", linewidth=0.6, label=names.get(n, f"{n}-gons"))
               for n in present if n in SIDE_COLORS]
    if any(n not in SIDE_COLORS for n in present):
        handles.append(Patch(facecolor=OTHER_SIDES_COLOR, edgecolor="0.3", linewidth=0.6, label="other"))
    fig.legend(handles=handles, loc=loc, ncol=len(handles), frameon=False,
               handlelength=1.2, columnspacing=1.0, **kw)


def _height_colorbar(fig, norm, axes, **kw):
    import matplotlib
    from matplotlib.cm import ScalarMappable

    sm = ScalarMappable(norm=norm, cmap=matplotlib.colormaps[HEIGHT_CMAP])
    return fig.colorbar(sm, ax=axes, label=SYMBOLS["h"], **kw)


# --------------------------------------------------------------------------------------
# kinds
# --------------------------------------------------------------------------------------


def plot_shape(path: Path, out: Path, options: dict) -> Path:
    """3D render of one run, cells coloured by sides or height, optionally cut away (Fig. 1c, d; 3a, b)."""
    given = Options("shape", options, SHAPE_KEYS)
    opts = {"run": given.text("run"), **_colour_options(given), **view_options(given)}
    check_output(out)
    need_run_files(path, "shape")
    run_path = resolve_run(path, opts["run"])
    run = read_final_run(run_path)
    heights = cell_heights_of(run, run_path, "shape") if opts["color"] == "height" else None
    fig, ax = new_figure(5.4 if heights is not None else 5.0, 5.0, subplot_kw={"projection": "3d"})
    try:
        fig.subplots_adjust(left=0.0, right=1.0 if heights is None else 0.86, bottom=0.06, top=0.9)
        norm = height_norm([heights], opts["hmin"], opts["hmax"]) if heights is not None else None
        draw_shape(ax, run, opts["color"], opts["cut"], opts["elev"], opts["azim"], heights, norm)
        if heights is not None:
            _height_colorbar(fig, norm, ax, shrink=0.6, pad=0.0)
        else:
            sides_legend(fig, [np.diff(run["final"]["cell_ptr"])])
        if opts["title"]:
            ax.set_title(opts["title"] if isinstance(opts["title"], str) else run_title(run), fontsize=9)
    except BaseException:
        import matplotlib.pyplot as plt

        plt.close(fig)
        raise
    return save(fig, out)


def _gallery_rows(path: Path, opts: dict):
    explicit = opts["runs"] is not None
    df = load_catalog(path, include_nonphysical=opts["include_nonphysical"] or explicit)
    if explicit:
        prefixes = [p.strip() for p in opts["runs"].split(",") if p.strip()]
        if not prefixes:
            raise PlotError("gallery: runs= is empty")
        stems = df["path"].map(lambda p: Path(p).stem if isinstance(p, str) else "")
        rows = []
        for prefix in prefixes:
            hit = df[df["run_id"].astype(str).str.startswith(prefix) | stems.str.startswith(prefix)]
            if hit.empty:
                raise PlotError(f"gallery: no finished run of {path} matches {prefix}")
            if len(hit) > 1:
                raise PlotError(f"gallery: {prefix} matches {len(hit)} runs of {path}; give a longer prefix")
            rows.append(hit.iloc[0])
        return rows, len(rows)
    keys = [k for k in ("alpha", "beta", "k_t1", "n_cells", "replica", "run_id") if k in df]
    df = df.sort_values(keys, kind="stable").reset_index(drop=True)
    return [df.iloc[i] for i in range(min(len(df), opts["max"]))], len(df)


def plot_gallery(path: Path, out: Path, options: dict) -> Path:
    """A grid of 3D renders of several runs (Supp. Figs. 2, 3)."""
    import matplotlib.pyplot as plt

    given = Options("gallery", options, GALLERY_KEYS)
    opts = {"runs": given.text("runs"), "max": given.int("max", 24, minimum=1),
            "columns": given.int("columns", None, minimum=1),
            "include_nonphysical": given.bool("include_nonphysical", False),
            **_colour_options(given), **view_options(given)}
    check_output(out)
    need_run_files(path, "gallery")
    rows, total = _gallery_rows(Path(path), opts)
    runs = [read_final_run(row["path"]) for row in rows]
    heights = None
    if opts["color"] == "height":
        heights = [cell_heights_of(run, row["path"], "gallery") for run, row in zip(runs, rows)]
    n = len(runs)
    cols = min(n, opts["columns"] or 6)
    nrows = math.ceil(n / cols)
    panel = 2.3
    fig, axes = new_figure(cols * panel + (0.7 if heights else 0.0), nrows * (panel + 0.45) + 0.5,
                           nrows=nrows, ncols=cols, subplot_kw={"projection": "3d"}, squeeze=False)
    try:
        fig.subplots_adjust(left=0.0, right=1.0 if heights is None else 0.9, bottom=0.5 / (nrows * (panel + 0.45) + 0.5),
                            top=1.0 - 0.3 / (nrows * (panel + 0.45) + 0.5), wspace=0.0, hspace=0.25)
        norm = height_norm(heights, opts["hmin"], opts["hmax"]) if heights else None
        flat = axes.ravel()
        for i, run in enumerate(runs):
            draw_shape(flat[i], run, opts["color"], opts["cut"], opts["elev"], opts["azim"],
                       heights[i] if heights else None, norm)
            if opts["title"]:
                flat[i].set_title(run_title(run, short=True), fontsize=6.5, pad=0)
        for ax in flat[n:]:
            ax.set_axis_off()
        if heights:
            _height_colorbar(fig, norm, list(flat), shrink=0.5, pad=0.01)
        else:
            sides_legend(fig, [np.diff(r["final"]["cell_ptr"]) for r in runs], fontsize=8)
        if isinstance(opts["title"], str):
            fig.suptitle(opts["title"])
        elif total > n:
            fig.suptitle(f"first {n} of {total} runs (--set max=N)", fontsize=8)
    except BaseException:
        plt.close(fig)
        raise
    return save(fig, out)


KINDS = {"shape": plot_shape, "gallery": plot_gallery}
