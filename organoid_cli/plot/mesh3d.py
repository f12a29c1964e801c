"""Geometry of what a 3D render draws: the faces of a shape (basal faces, and in a
cutaway the apical faces and the cut walls), each with its outward normal and its cell;
the principal frame of a shape (for ``cut=auto``); the camera of mplot3d's (elev, azim)
view, with the default view of each cut; back-face culling and Lambert shading.  No
matplotlib here: plain numpy on the four shape arrays (apical, basal, cell_ptr,
cell_verts)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.shape import cell_centers, face_centroids_areas

#: cutaways: none, along an axis of the data, or along the middle principal axis (auto)
CUTS = ("none", "x", "y", "z", "auto")
#: default (elev, azim) per cut: the camera on the side of the removed half
DEFAULT_VIEW = {"none": (20.0, -60.0), "x": (15.0, 15.0), "y": (15.0, 75.0), "z": (75.0, -60.0),
                "auto": (15.0, 75.0)}
#: share of the light that does not depend on the face normal, per colour mode (keeps
#: shaded yellow from reading as brown, and the height colour code readable)
AMBIENT = {"sides": 0.45, "height": 0.65}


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


def principal_frame(shape: dict) -> np.ndarray:
    """(3, 3) rotation whose columns are the principal axes of the cell centres, by
    decreasing variance (x: longest, y: middle, z: shortest).  Cutting along the middle
    axis keeps the longest and the shortest in the cut plane, so the cut passes through
    the axis of a cup (oblate: shortest) and along a pear or a finger (prolate: longest)."""
    centers = cell_centers(shape["apical"], shape["basal"], shape["cell_ptr"], shape["cell_verts"])
    centered = centers - centers.mean(axis=0)
    w, v = np.linalg.eigh(centered.T @ centered)
    frame = v[:, np.argsort(w)[::-1]]
    if np.linalg.det(frame) < 0:
        frame[:, 2] = -frame[:, 2]
    return frame


def drawn_faces(shape: dict, cut: str = "none") -> Faces:
    """The faces a render draws: the basal faces of all cells; with a cut, those of the
    kept cells plus their apical faces (normal towards the lumen) and their lateral
    faces towards removed cells.  ``cut="auto"`` first turns the shape into its
    principal frame (:func:`principal_frame`) and cuts along the middle axis."""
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
        centers = cell_centers(a, b, ptr, verts)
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


def view_angles(cut: str, elev: float | None, azim: float | None) -> tuple[float, float]:
    """(elev, azim) of the view: the given angles, else DEFAULT_VIEW of the cut."""
    e0, a0 = DEFAULT_VIEW[cut]
    return (e0 if elev is None else float(elev)), (a0 if azim is None else float(azim))


def facing_camera(faces: Faces, elev: float, azim: float) -> np.ndarray:
    """Back-face culling: True for the faces whose normal does not point away from the camera."""
    d, _, _ = view_vectors(elev, azim)
    return faces.normals @ d > -0.05


def shaded_rgba(faces: Faces, cell_rgb: np.ndarray, elev: float, azim: float, sel: np.ndarray,
                ambient: float) -> np.ndarray:
    """RGBA of the faces ``sel``: their cell's RGB times the Lambert factor (opaque)."""
    shade = lambert(faces.normals[sel], elev, azim, ambient)
    rgb = cell_rgb[faces.cell[sel]] * shade[:, None]
    return np.column_stack([rgb, np.ones(len(rgb))])
