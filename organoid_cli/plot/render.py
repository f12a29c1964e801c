"""3D renders of organoid shapes: single shapes, galleries and movies (matplotlib).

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
``movie``
    The run's /snapshots as a GIF (pillow) or MP4 (ffmpeg on PATH), frames drawn as
    ``shape`` with the time in the title and a camera fixed over all frames.  Options:
    ``fps`` (default 5), ``color`` (sides only), ``cut``, ``elev``, ``azim``, ``title``,
    ``run``.

Faces whose normal points away from the camera are culled (the drawn surface is closed
and consistently oriented, also in the cutaway), and the rest are drawn back to front
(mplot3d's painter's algorithm on the face centroids).

:func:`draw_shape_thumbnail` draws a small render on any existing Axes: a 3D Axes gets
the mplot3d render, a 2D Axes an orthographic projection of the same view drawn with a
PolyCollection back to front.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .data import PlotError, switch_value

# --------------------------------------------------------------------------------------
# options
# --------------------------------------------------------------------------------------

CUTS = ("none", "x", "y", "z", "auto")
COLORS = ("sides", "height")
#: default (elev, azim) per cut: the camera on the side of the removed half
DEFAULT_VIEW = {"none": (20.0, -60.0), "x": (15.0, 15.0), "y": (15.0, 75.0), "z": (75.0, -60.0),
                "auto": (15.0, 75.0)}
MOVIE_FORMATS = (".gif", ".mp4")
#: colour map of the cell height (colour-blind safe, monotonic lightness)
HEIGHT_CMAP = "viridis"
#: share of the light that does not depend on the face normal, per colour mode (keeps
#: shaded yellow from reading as brown, and the height colour code readable)
AMBIENT = {"sides": 0.45, "height": 0.65}
#: zoom of the 3D box: the limits are the cube around the shape's bounding sphere
ZOOM = 1.6


def _choice(*values: str) -> Callable[[str, Any], str]:
    def parse(key: str, value: Any) -> str:
        text = str(value).strip().lower()
        if text not in values:
            raise PlotError(f"option {key}={value!r}: choose one of {', '.join(values)}")
        return text
    return parse


def _number(kind: type, low: float | None = None) -> Callable[[str, Any], Any]:
    def parse(key: str, value: Any) -> Any:
        try:
            out = kind(float(value)) if kind is int and float(value).is_integer() else kind(value)
        except (TypeError, ValueError):
            raise PlotError(f"option {key}={value!r}: expected {'an integer' if kind is int else 'a number'}") from None
        if isinstance(out, float) and not math.isfinite(out):
            raise PlotError(f"option {key}={value!r}: expected a finite number")
        if low is not None and out < low:
            raise PlotError(f"option {key}={value!r}: must be >= {low:g}")
        return out
    return parse


def _flag(key: str, value: Any) -> bool:
    flag = switch_value(value)
    if flag is None:
        raise PlotError(f"option {key}={value!r}: expected on or off")
    return flag


def _title(key: str, value: Any) -> bool | str:
    """on/off, or any other text as the title itself."""
    flag = switch_value(value)
    return str(value).strip() if flag is None else flag


def _text(key: str, value: Any) -> str:
    text = str(value).strip()
    if not text:
        raise PlotError(f"option {key}: empty value")
    return text


def _optional_number(key: str, value: Any) -> float | None:
    if value is None or str(value).strip().lower() in ("", "auto", "none"):
        return None
    return _number(float)(key, value)


VIEW_OPTIONS = {"elev": (_optional_number, None), "azim": (_optional_number, None),
                "cut": (_choice(*CUTS), "none"), "title": (_title, True)}
HEIGHT_OPTIONS = {"hmin": (_optional_number, None), "hmax": (_optional_number, None)}
SHAPE_OPTIONS = {"run": (_text, None), "color": (_choice(*COLORS), "sides"), **HEIGHT_OPTIONS, **VIEW_OPTIONS}
GALLERY_OPTIONS = {"runs": (_text, None), "max": (_number(int, 1), 24), "columns": (_number(int, 1), None),
                   "color": (_choice(*COLORS), "sides"), "include_nonphysical": (_flag, False),
                   **HEIGHT_OPTIONS, **VIEW_OPTIONS}
MOVIE_OPTIONS = {"run": (_text, None), "fps": (_number(float, 0.1), 5.0), "color": (_text, "sides"), **VIEW_OPTIONS}


def parse_options(options: dict | None, allowed: dict, kind: str) -> dict[str, Any]:
    """Validated options of a kind (strings from ``--set`` parsed; defaults filled in).
    Unknown keys -> PlotError naming the allowed ones."""
    options = dict(options or {})
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise PlotError(f"{kind}: unknown option{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}; "
                        f"allowed: {', '.join(sorted(allowed))}")
    out = {}
    for key, (parse, default) in allowed.items():
        out[key] = parse(key, options[key]) if key in options and options[key] is not None else default
    return out


# --------------------------------------------------------------------------------------
# runs
# --------------------------------------------------------------------------------------


def _read(path: str | Path) -> dict:
    from .data import read_final_run

    return read_final_run(path)


def resolve_run(path: str | Path, prefix: str | None) -> Path:
    """The run file meant by PATH (a run file) or PATH + a run-id / file-name prefix (a
    results directory or a directory of run files)."""
    from ..store import StoreError, read_attrs
    from .data import run_files_of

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


def _shape_of(run_or_shape: dict) -> dict:
    return run_or_shape["final"] if "final" in run_or_shape else run_or_shape


def _fmt(x: Any) -> str:
    try:
        return f"{float(x):.4g}"
    except (TypeError, ValueError):
        return str(x)


def _reduced_volume(run: dict) -> float | None:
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


def run_title(run: dict, short: bool = False, t: float | None = None) -> str:
    """alpha, beta, k_T1^(0), N_c, v (and t) of a run, with its label when classified."""
    spec = run.get("spec", {})
    model, activity = spec.get("model", {}), spec.get("activity", {})
    n_cells = len(run["final"]["cell_ptr"]) - 1 if run.get("final") else model.get("n_cells")
    sep = ", " if not short else "  "
    parts = [rf"$\alpha$ = {_fmt(model.get('alpha'))}", rf"$\beta$ = {_fmt(model.get('beta'))}",
             rf"$k_{{\rm T1}}^{{(0)}}$ = {_fmt(activity.get('k_t1', 0.0))}", rf"$N_c$ = {n_cells}"]
    v = _reduced_volume(run) if t is None else None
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
# geometry: the faces to draw
# --------------------------------------------------------------------------------------


@dataclass
class Faces:
    """Polygons to draw, each with an outward unit normal (towards the viewer side that
    shows it) and the cell it belongs to; kind 0 basal, 1 apical, 2 lateral."""

    polys: list
    normals: np.ndarray
    cell: np.ndarray
    kind: np.ndarray
    points: np.ndarray  # all basal vertices (for the limits)


def _newell(poly: np.ndarray) -> np.ndarray:
    n = np.cross(poly, np.roll(poly, -1, axis=0)).sum(axis=0)
    norm = np.linalg.norm(n)
    return n / norm if norm > 0 else n


def cell_centers(shape: dict) -> np.ndarray:
    """Midpoint of the apical and basal face centroids of every cell."""
    from ..analysis.shape import face_centroids_areas

    ca = face_centroids_areas(shape["apical"], shape["cell_ptr"], shape["cell_verts"])[0]
    cb = face_centroids_areas(shape["basal"], shape["cell_ptr"], shape["cell_verts"])[0]
    return 0.5 * (ca + cb)


def principal_frame(shape: dict) -> np.ndarray:
    """(3, 3) rotation whose columns are the principal axes of the cell centres, by
    decreasing variance (x: longest, y: middle, z: shortest).  Cutting along the middle
    axis keeps the longest and the shortest in the cut plane, so the cut passes through
    the axis of a cup (oblate: shortest) and along a pear or a finger (prolate: longest)."""
    centers = cell_centers(shape)
    centered = centers - centers.mean(axis=0)
    w, v = np.linalg.eigh(centered.T @ centered)
    frame = v[:, np.argsort(w)[::-1]]
    if np.linalg.det(frame) < 0:
        frame[:, 2] = -frame[:, 2]
    return frame


def build_faces(shape: dict, cut: str = "none") -> Faces:
    """Basal faces of all cells; with a cut, those of the kept cells plus their apical
    faces (normal towards the lumen) and their lateral faces towards removed cells.
    ``cut="auto"`` first turns the shape into its principal frame (:func:`principal_frame`)
    and cuts along the middle axis."""
    from ..analysis.shape import face_centroids_areas

    a = np.asarray(shape["apical"], dtype=np.float64)
    b = np.asarray(shape["basal"], dtype=np.float64)
    ptr = np.asarray(shape["cell_ptr"], dtype=np.int64)
    verts = np.asarray(shape["cell_verts"], dtype=np.int64)
    nc = ptr.size - 1
    rings = [verts[ptr[c]:ptr[c + 1]] for c in range(nc)]
    _, _, nb = face_centroids_areas(b, ptr, verts)
    keep = np.ones(nc, dtype=bool)
    if cut == "auto":  # turn the shape into its principal frame, then cut along y
        frame = principal_frame(shape)
        a, b = a @ frame, b @ frame
        shape = {**shape, "apical": a, "basal": b}
        _, _, nb = face_centroids_areas(b, ptr, verts)
        cut = "y"
    if cut != "none":
        axis = "xyz".index(cut)
        centers = cell_centers(shape)
        keep = centers[:, axis] <= centers[:, axis].mean()
    polys, normals, cells, kinds = [], [], [], []
    for c in np.flatnonzero(keep):
        polys.append(b[rings[c]])
        normals.append(nb[c])
        cells.append(c)
        kinds.append(0)
    if cut != "none":
        _, _, na = face_centroids_areas(a, ptr, verts)
        for c in np.flatnonzero(keep):
            polys.append(a[rings[c][::-1]])
            normals.append(-na[c])
            cells.append(c)
            kinds.append(1)
        owner = {}
        for c, ring in enumerate(rings):
            for j, k in zip(ring, np.roll(ring, -1)):
                owner[(int(j), int(k))] = c
        for c in np.flatnonzero(keep):
            ring = rings[c]
            for j, k in zip(ring, np.roll(ring, -1)):
                other = owner.get((int(k), int(j)))
                if other is None or keep[other]:
                    continue
                quad = np.array([a[j], a[k], b[k], b[j]])  # outward from cell c (towards `other`)
                polys.append(quad)
                normals.append(_newell(quad))
                cells.append(c)
                kinds.append(2)
    return Faces(polys, np.nan_to_num(np.array(normals).reshape(-1, 3)), np.array(cells, dtype=np.int64),
                 np.array(kinds, dtype=np.int64), b)


def limits_of(points: list[np.ndarray] | np.ndarray) -> tuple[np.ndarray, float]:
    """(centre, radius) of a sphere around all points: the half side of the equal-aspect
    cube drawn, so every view of the shape fits the same box."""
    pts = np.vstack(points) if isinstance(points, list) else np.asarray(points)
    center = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    return center, 1.02 * float(np.max(np.linalg.norm(pts - center, axis=1))) + 1e-9


def view_vectors(elev: float, azim: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(towards the camera, screen right, screen up) of mplot3d's view (elev, azim), in
    data coordinates of an equal-aspect box."""
    e, z = math.radians(elev), math.radians(azim)
    d = np.array([math.cos(e) * math.cos(z), math.cos(e) * math.sin(z), math.sin(e)])
    right = np.array([-math.sin(z), math.cos(z), 0.0])
    up = np.cross(d, right)
    return d, right, up


def lambert(normals: np.ndarray, elev: float, azim: float, ambient: float = AMBIENT["sides"]) -> np.ndarray:
    """Shade factor in [ambient, 1] of each face: light from the upper left of the viewer."""
    d, right, up = view_vectors(elev, azim)
    light = d + 0.35 * up - 0.25 * right
    light /= np.linalg.norm(light)
    return ambient + (1.0 - ambient) * np.clip(normals @ light, 0.0, 1.0)


# --------------------------------------------------------------------------------------
# colours
# --------------------------------------------------------------------------------------


def side_colors(n_sides: np.ndarray) -> np.ndarray:
    """RGB of each cell by its number of sides (style.SIDE_COLORS, else OTHER_SIDES_COLOR)."""
    from matplotlib.colors import to_rgb

    from .style import OTHER_SIDES_COLOR, SIDE_COLORS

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


def _visible(faces: Faces, elev: float, azim: float) -> np.ndarray:
    d, _, _ = view_vectors(elev, azim)
    return faces.normals @ d > -0.05


def _face_rgba(faces: Faces, cell_rgb: np.ndarray, elev: float, azim: float, sel: np.ndarray,
               ambient: float) -> np.ndarray:
    shade = lambert(faces.normals[sel], elev, azim, ambient)
    rgb = cell_rgb[faces.cell[sel]] * shade[:, None]
    return np.column_stack([rgb, np.ones(len(rgb))])


def _edge_width(n_cells: int, panel_inches: float) -> float:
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

    sel = _visible(faces, elev, azim)
    polys = [p for p, s in zip(faces.polys, sel) if s]
    coll = Poly3DCollection(polys, facecolors=_face_rgba(faces, cell_rgb, elev, azim, sel, ambient),
                            edgecolors=(0.15, 0.15, 0.15, 0.8), linewidths=linewidth, zsort="average")
    ax.add_collection3d(coll)
    return coll


def draw_faces_2d(ax, faces: Faces, cell_rgb: np.ndarray, elev: float, azim: float, linewidth: float,
                  limits: tuple[np.ndarray, float] | None = None, ambient: float = AMBIENT["sides"]):
    """Orthographic projection of the visible faces on a 2D axes, drawn back to front
    (painter's algorithm on the mean depth of each face); returns the PolyCollection."""
    from matplotlib.collections import PolyCollection

    d, right, up = view_vectors(elev, azim)
    sel = np.flatnonzero(_visible(faces, elev, azim))
    depth = np.array([faces.polys[i].mean(axis=0) @ d for i in sel])
    order = sel[np.argsort(depth, kind="stable")]  # far (small d . x) first
    rgba = _face_rgba(faces, cell_rgb, elev, azim, order, ambient)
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


def _view(cut: str, elev: float | None, azim: float | None) -> tuple[float, float]:
    e0, a0 = DEFAULT_VIEW[cut]
    return (e0 if elev is None else float(elev)), (a0 if azim is None else float(azim))


def draw_shape(ax, run_or_shape: dict, color: str = "sides", cut: str = "none", elev: float | None = None,
               azim: float | None = None, heights: np.ndarray | None = None, norm=None,
               limits: tuple[np.ndarray, float] | None = None, linewidth: float | None = None):
    """Draw one shape (a read_run dict or a dict of the four shape arrays) on ``ax`` (3D
    or 2D).  color="height" needs ``heights`` (per cell) and optionally ``norm``."""
    shape = _shape_of(run_or_shape)
    elev, azim = _view(cut, elev, azim)
    faces = build_faces(shape, cut)
    n_sides = np.diff(np.asarray(shape["cell_ptr"]))
    if color == "height":
        if heights is None:
            raise PlotError("color=height needs the cell heights")
        cell_rgb = height_colors(heights, norm or height_norm([heights]))
    else:
        cell_rgb = side_colors(n_sides)
    if linewidth is None:
        bbox = ax.get_position().transformed(ax.figure.transFigure).transformed(ax.figure.dpi_scale_trans.inverted())
        linewidth = _edge_width(n_sides.size, min(bbox.width, bbox.height))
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
    run = run_path if isinstance(run_path, dict) else _read(run_path)
    heights = cell_heights_of(run, run.get("path"), "thumbnail") if color == "height" else None
    return draw_shape(ax, run, color=color, cut=cut, elev=elev, azim=azim, heights=heights,
                      linewidth=linewidth)


def _sides_legend(fig, n_sides_list: list[np.ndarray], **kw) -> None:
    from matplotlib.patches import Patch

    from .style import OTHER_SIDES_COLOR, SIDE_COLORS

    present = sorted(set(np.concatenate([np.asarray(n) for n in n_sides_list]).tolist()))
    names = {3: "triangles", 4: "quadrilaterals", 5: "pentagons", 6: "hexagons", 7: "heptagons", 8: "octagons"}
    handles = [Patch(facecolor=SIDE_COLORS[n], edgecolor="0.3", linewidth=0.6, label=names.get(n, f"{n}-gons"))
               for n in present if n in SIDE_COLORS]
    if any(n not in SIDE_COLORS for n in present):
        handles.append(Patch(facecolor=OTHER_SIDES_COLOR, edgecolor="0.3", linewidth=0.6, label="other"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False,
               handlelength=1.2, columnspacing=1.0, **kw)


def _height_colorbar(fig, norm, axes, **kw):
    import matplotlib
    from matplotlib.cm import ScalarMappable

    from .style import SYMBOLS

    sm = ScalarMappable(norm=norm, cmap=matplotlib.colormaps[HEIGHT_CMAP])
    return fig.colorbar(sm, ax=axes, label=SYMBOLS["h"], **kw)


# --------------------------------------------------------------------------------------
# kinds
# --------------------------------------------------------------------------------------


def plot_shape(path: Path, out: Path, options: dict) -> Path:
    """3D render of one run, cells coloured by sides or height, optionally cut away (Fig. 1c, d; 3a, b)."""
    from .style import check_output, new_figure, save

    opts = parse_options(options, SHAPE_OPTIONS, "shape")
    check_output(out)
    run_path = resolve_run(path, opts["run"])
    run = _read(run_path)
    heights = cell_heights_of(run, run_path, "shape") if opts["color"] == "height" else None
    fig, ax = new_figure(5.4 if heights is not None else 5.0, 5.0, subplot_kw={"projection": "3d"})
    try:
        fig.subplots_adjust(left=0.0, right=1.0 if heights is None else 0.86, bottom=0.06, top=0.9)
        norm = height_norm([heights], opts["hmin"], opts["hmax"]) if heights is not None else None
        draw_shape(ax, run, opts["color"], opts["cut"], opts["elev"], opts["azim"], heights, norm)
        if heights is not None:
            _height_colorbar(fig, norm, ax, shrink=0.6, pad=0.0)
        else:
            _sides_legend(fig, [np.diff(run["final"]["cell_ptr"])])
        if opts["title"]:
            ax.set_title(opts["title"] if isinstance(opts["title"], str) else run_title(run), fontsize=9)
    except BaseException:
        import matplotlib.pyplot as plt

        plt.close(fig)
        raise
    return save(fig, out)


def _gallery_rows(path: Path, opts: dict):
    from .data import load_catalog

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

    from .style import check_output, new_figure, save

    opts = parse_options(options, GALLERY_OPTIONS, "gallery")
    check_output(out)
    rows, total = _gallery_rows(Path(path), opts)
    runs = [_read(row["path"]) for row in rows]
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
            _sides_legend(fig, [np.diff(r["final"]["cell_ptr"]) for r in runs], fontsize=8)
        if isinstance(opts["title"], str):
            fig.suptitle(opts["title"])
        elif total > n:
            fig.suptitle(f"first {n} of {total} runs (--set max=N)", fontsize=8)
    except BaseException:
        plt.close(fig)
        raise
    return save(fig, out)


def _check_movie_output(out: Path) -> tuple[Path, str | None]:
    from .style import check_output

    out = check_output(out, MOVIE_FORMATS, "a movie")
    suffix = out.suffix.lower()
    ffmpeg = None
    if suffix == ".mp4":
        ffmpeg = find_ffmpeg()
        if ffmpeg is None:
            raise PlotError("MP4 needs ffmpeg (on PATH, or pip install 'organoid[movies]'); write .gif")
    return out, ffmpeg


def find_ffmpeg() -> str | None:
    """An ffmpeg executable: the one on PATH, else the binary of the imageio-ffmpeg
    package (the ``movies`` extra), else None."""
    import shutil

    found = shutil.which("ffmpeg")
    if found:
        return found
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:
        return None


def plot_movie(path: Path, out: Path, options: dict) -> Path:
    """The run's snapshots as a GIF or MP4 movie (Supp. Movies 1-3).

    Written to a
    temporary name and renamed."""
    import matplotlib
    import matplotlib.pyplot as plt
    from matplotlib import animation

    from ..store import temp_path_for
    from .style import new_figure

    opts = parse_options(options, MOVIE_OPTIONS, "movie")
    if opts["color"].lower() != "sides":
        raise PlotError(f"movie: color={opts['color']} is not available (cell heights are stored for /final only); "
                        "use color=sides")
    out, ffmpeg = _check_movie_output(out)
    run_path = resolve_run(path, opts["run"])
    run = _read(run_path)
    snaps = run["snapshots"]
    if not snaps:
        raise PlotError(f"{run_path}: the run has no snapshots: set output.snapshot_dt")
    cut = opts["cut"]
    if cut == "auto":  # one frame for the whole movie: the final snapshot's
        frame = principal_frame(snaps[-1])
        snaps = [{**sn, "apical": np.asarray(sn["apical"]) @ frame, "basal": np.asarray(sn["basal"]) @ frame}
                 for sn in snaps]
        cut = "y"
    elev, azim = _view(cut, opts["elev"], opts["azim"])
    limits = limits_of([np.asarray(s["basal"]) for s in snaps])
    fig, ax = new_figure(5.0, 5.0, subplot_kw={"projection": "3d"})
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.06, top=0.9)
    tmp = temp_path_for(out)
    tmp = tmp.with_name(tmp.name + out.suffix)
    try:
        if ffmpeg:
            writer = animation.FFMpegWriter(fps=opts["fps"], codec="libx264",
                                            extra_args=["-pix_fmt", "yuv420p"])
        else:
            writer = animation.PillowWriter(fps=opts["fps"])
        _sides_legend(fig, [np.diff(s["cell_ptr"]) for s in snaps])
        setup_3d(ax, *limits, elev, azim)
        lw = _edge_width(len(snaps[0]["cell_ptr"]) - 1, 5.0)
        coll = None
        rc = {"animation.ffmpeg_path": ffmpeg} if ffmpeg else {}
        with matplotlib.rc_context(rc), writer.saving(fig, str(tmp), dpi=100):
            for snap in snaps:
                if coll is not None:
                    coll.remove()
                faces = build_faces(snap, cut)
                coll = draw_faces_3d(ax, faces, side_colors(np.diff(snap["cell_ptr"])), elev, azim, lw)
                if isinstance(opts["title"], str):
                    ax.set_title(f"{opts['title']}\n$t$ = {snap['t']:g}", fontsize=9)
                elif opts["title"]:
                    ax.set_title(run_title(run, t=snap["t"]), fontsize=9)
                writer.grab_frame()
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)
    return out


KINDS = {"shape": plot_shape, "gallery": plot_gallery, "movie": plot_movie}
