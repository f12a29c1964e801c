"""The interactive 3D view of a run page: the final shape as plotly Mesh3d traces.

The faces are those of the static renders (plot/mesh3d.py :func:`drawn_faces`): the
basal faces of the whole shape, and a cutaway along the middle principal axis (cut
``auto``: the kept cells' basal, apical and cut lateral faces).  Each polygon becomes the
simulator's fan of triangles around its vertex mean, coloured by its cell: by polygon
class (the paper's colours, plot/style.py SIDE_COLORS, as plot/render.py draws them), by
cell height or by mean curvature.  Two plotly menus switch the view (whole / cutaway)
and the colouring; cell outlines are drawn as lines.  Rotating and zooming are plotly's.
"""
from __future__ import annotations

import numpy as np

#: colourings of the 3D view (menu texts); "features" (the cells of the classification's
#: protrusions and invaginations) only for a classified run
COLOR_MODES = ("polygon class", "height", "curvature", "features")
#: colours of the "features" mode (plot/style.py MORPHOLOGY_COLORS of the matching labels)
FEATURE_COLORS = {"protrusion": "#009E73", "invagination": "#E69F00", "other": "#D9D9D9"}
HEIGHT_CMAP = "viridis"
CURVATURE_CMAP = "RdBu_r"
#: digits kept of the coordinates (the pages stay small)
DIGITS = 4


def _hex(rgb: np.ndarray) -> list[str]:
    rgb = np.clip(np.round(np.asarray(rgb) * 255), 0, 255).astype(int)
    return [f"#{r:02x}{g:02x}{b:02x}" for r, g, b in rgb]


def cell_values(run: dict) -> dict[str, np.ndarray]:
    """Per-cell height and curvature of the final shape: /analysis/shape/cells when
    analysed (and of the final shape's size), else computed (analysis/shape.py)."""
    from ..analysis.shape import cell_curvatures, cell_heights

    final = run["final"]
    n = len(final["cell_ptr"]) - 1
    cells = run.get("analysis", {}).get("shape", {}).get("cells", {})
    out = {}
    for name in ("height", "curvature"):
        value = cells.get(name)
        if value is not None and len(value) == n:
            out[name] = np.asarray(value, dtype=np.float64)
    if len(out) < 2:
        args = (final["apical"], final["basal"], final["cell_ptr"], final["cell_verts"])
        out.setdefault("height", np.asarray(cell_heights(*args), dtype=np.float64))
        out.setdefault("curvature", np.asarray(cell_curvatures(*args), dtype=np.float64))
    return out


def cell_colors(run: dict) -> tuple[dict[str, list[str]], dict[str, tuple[float, float]]]:
    """(mode -> hex colour of every cell, mode -> value range) for COLOR_MODES."""
    import matplotlib

    from ..plot.render import side_colors

    final = run["final"]
    n_sides = np.diff(np.asarray(final["cell_ptr"]))
    values = cell_values(run)
    colors = {"polygon class": _hex(side_colors(n_sides))}
    ranges = {"polygon class": (float(n_sides.min()), float(n_sides.max()))}
    h = values["height"]
    lo, hi = float(np.nanmin(h)), float(np.nanmax(h))
    span = hi - lo if hi - lo > 1e-9 else 1.0
    colors["height"] = _hex(matplotlib.colormaps[HEIGHT_CMAP]((h - lo) / span)[:, :3])
    ranges["height"] = (lo, hi)
    c = values["curvature"]
    m = float(np.nanmax(np.abs(c))) or 1.0
    colors["curvature"] = _hex(matplotlib.colormaps[CURVATURE_CMAP](0.5 + 0.5 * c / m)[:, :3])
    ranges["curvature"] = (-m, m)
    feats = feature_of_cells(run)
    if feats is not None:
        colors["features"] = [FEATURE_COLORS[f] for f in feats]
    return colors, ranges


def feature_of_cells(run: dict) -> list[str] | None:
    """Each cell's part in the classification: protrusion (a bud or a branch),
    invagination or other (None when the run is not classified)."""
    cls = run.get("analysis", {}).get("classification", {}).get("cells")
    n = len(run["final"]["cell_ptr"]) - 1
    if not cls or len(cls.get("in_protrusion", ())) != n:
        return None
    out = np.array(["other"] * n, dtype=object)
    out[np.asarray(cls["in_invagination"], dtype=bool)] = "invagination"
    out[np.asarray(cls["in_protrusion"], dtype=bool)] = "protrusion"
    return out.tolist()


def fan_mesh(polys: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(points, triangles (T, 3), polygon of each triangle) of the fans of the polygons
    around their vertex means (the simulator's triangulation)."""
    points, tris, owner = [], [], []
    base = 0
    for p, poly in enumerate(polys):
        poly = np.asarray(poly, dtype=np.float64)
        k = len(poly)
        points.append(poly)
        points.append(poly.mean(axis=0)[None, :])
        j = np.arange(k)
        tris.append(np.column_stack([base + j, base + (j + 1) % k, np.full(k, base + k)]))
        owner.append(np.full(k, p))
        base += k + 1
    return np.vstack(points), np.vstack(tris), np.concatenate(owner)


def outline(polys: list[np.ndarray]) -> tuple[list, list, list]:
    """x, y, z of the closed outlines of the polygons, separated by None (one line trace)."""
    xs, ys, zs = [], [], []
    for poly in polys:
        ring = np.round(np.vstack([poly, poly[:1]]), DIGITS)
        xs += [*ring[:, 0].tolist(), None]
        ys += [*ring[:, 1].tolist(), None]
        zs += [*ring[:, 2].tolist(), None]
    return xs, ys, zs


def _view_traces(faces, colors: dict[str, list[str]], visible: bool, name: str):
    import plotly.graph_objects as go

    pts, tris, owner = fan_mesh(faces.polys)
    pts = np.round(pts, DIGITS)
    cell = faces.cell[owner]
    mesh = go.Mesh3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], i=tris[:, 0], j=tris[:, 1], k=tris[:, 2],
                     facecolor=[colors["polygon class"][c] for c in cell], flatshading=True, name=name,
                     hoverinfo="skip", visible=visible,
                     lighting=dict(ambient=0.55, diffuse=0.6, specular=0.05, roughness=0.9),
                     lightposition=dict(x=1000, y=2000, z=3000))
    xs, ys, zs = outline(faces.polys)
    edges = go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="#333333", width=1.5),
                         hoverinfo="skip", showlegend=False, visible=visible, name=f"{name} outlines")
    return mesh, edges, cell


def camera(cut: str, distance: float = 2.0) -> dict:
    """plotly's scene camera looking from the default view of a cut (plot/mesh3d.py
    DEFAULT_VIEW, the static renders' view: the cutaway faces the camera)."""
    from ..plot.mesh3d import DEFAULT_VIEW, view_vectors

    d, _, _ = view_vectors(*DEFAULT_VIEW[cut])
    return dict(eye=dict(x=float(distance * d[0]), y=float(distance * d[1]), z=float(distance * d[2])),
                up=dict(x=0, y=0, z=1))


def shape_figure(run: dict, title: str = ""):
    """The plotly figure of the 3D view of a run's final shape (see the module docstring)."""
    import plotly.graph_objects as go

    from ..plot.mesh3d import drawn_faces

    colors, _ = cell_colors(run)
    whole = drawn_faces(run["final"], "none")
    cut = drawn_faces(run["final"], "auto")
    m0, e0, cells0 = _view_traces(whole, colors, True, "whole shape")
    m1, e1, cells1 = _view_traces(cut, colors, False, "cutaway")
    fig = go.Figure([m0, e0, m1, e1])
    color_buttons = [dict(label=mode, method="restyle",
                          args=[{"facecolor": [[colors[mode][c] for c in cells0], [colors[mode][c] for c in cells1]]},
                                [0, 2]])
                     for mode in COLOR_MODES if mode in colors]
    view_buttons = [dict(label="whole shape", method="update",
                         args=[{"visible": [True, True, False, False]}, {"scene.camera": camera("none")}]),
                    dict(label="cutaway", method="update",
                         args=[{"visible": [False, False, True, True]}, {"scene.camera": camera("auto")}])]
    axis = dict(visible=False, showbackground=False)
    fig.update_layout(
        title=dict(text=title, x=0.01, font=dict(size=13)), height=620, margin=dict(l=0, r=0, t=40, b=0),
        paper_bgcolor="white", showlegend=False,
        scene=dict(xaxis=axis, yaxis=axis, zaxis=axis, aspectmode="data", bgcolor="white",
                   camera=camera("none")),
        updatemenus=[dict(type="buttons", direction="right", buttons=view_buttons, x=0.0, y=1.0, xanchor="left",
                          yanchor="top", showactive=True, pad=dict(r=4, t=4)),
                     dict(type="buttons", direction="right", buttons=color_buttons, x=0.0, y=0.93,
                          xanchor="left", yanchor="top", showactive=True, pad=dict(r=4, t=4))])
    return fig
