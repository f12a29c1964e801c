"""Export of a run's shape for ParaView (meshio).

``export_vtk(run_path, out_path, snapshot=None)`` writes the final shape (or one
snapshot) of a run file:

``.vtu`` (VTK XML unstructured grid; the recommended format)
    One VTK_POLYHEDRON per cell, so that a cell is one VTK cell: its faces are the basal
    face (ring order, normal outward), the apical face (reversed, normal towards the
    lumen) and one lateral quad (a_j, a_k, b_k, b_j) per ring edge j -> k, all oriented
    out of the cell.  Points 0 .. V-1 are the apical (inner) vertices and V .. 2V-1 the
    basal (outer) ones, with point data ``layer`` (0 apical, 1 basal).  meshio groups the
    polyhedra in blocks by their number of vertices (``polyhedron{2n}`` for n-sided
    cells), so the VTK cell order is by number of sides, then by cell index: use the
    cell data ``cell_id`` to map back.  This is the format of VTK's polyhedron support
    (``faces`` / ``faceoffsets`` arrays) that ParaView 5.x reads; Threshold, Clip and
    colouring by cell data work per cell, and the shared lateral faces of neighbours are
    duplicated (each cell is a closed polyhedron).
``.vtk`` (legacy VTK, version 5.1 as meshio writes it; ParaView >= 5.9)
    The legacy writer of meshio has no polyhedra, so the cells' faces are written as
    polygons: each cell's apical and basal face, and each lateral face once (for the
    junction between two cells), with cell data ``cell_id`` (the cell the face belongs
    to; for a lateral face the cell whose ring runs j -> k), ``neighbor_id`` (the other
    cell of a lateral face, -1 otherwise) and ``face_kind`` (0 apical, 1 basal, 2
    lateral); the per-cell values are those of ``cell_id``.

``.vtp`` is refused: meshio does not write VTK PolyData.

Cell data (per cell, or per face of that cell): ``cell_id``, ``sides`` (number of
sides), ``height`` and ``curvature`` (from /analysis/shape/cells when the run is
analysed and the final shape is exported; otherwise computed with
organoid_cli.analysis.shape: vertex-mean face centroids, fan areas, truncated-cone
curvature), ``volume`` (the model's cell volume: divergence theorem on the fan
triangles), and, when classified, ``in_protrusion`` / ``in_invagination`` (0/1).

Faces are not planar (MODEL.md "Mesh").  By default they are written as the cells'
polygons, which ParaView triangulates its own way; ``triangulate`` writes each face as
the simulator's fan of triangles around its vertex mean (the means become extra points,
``layer`` 2), so ParaView's areas equal the model's exactly.  Either way the faces are
exact input for a divergence-theorem volume (the tests check it to 1e-12), but
ParaView's Cell Size filter does not compute that for non-convex polyhedra (up to 11 %
off on the branched Fig. 1d shape, in both forms): use the ``volume`` array.
Field data (numbers only: meshio cannot write string arrays, so the label is coded):
``t`` (time of the shape), ``alpha``, ``beta``, ``k_t1``, ``n_cells``, and when the run is
classified ``label_code`` (index into organoid_cli.analysis.classify.LABELS) plus an
array named ``label_<label>`` (e.g. ``label_branched``) so that the label shows by name
in ParaView's Information panel.  meshio drops field data when it writes VTU and
legacy VTK, so it is added to the written file here.

Integer arrays are 64-bit: of meshio's legacy type names VTK's reader (ParaView's for
.vtk) knows only vtktypeint64, and it stops reading the data at the first it refuses
(an 8-bit ``vtktypeint8`` lost every array after it).  The tests read both
formats back with VTK's own readers (the ``vtk`` package of the test extra).

The file is written to a temporary name in the same directory and renamed.  Errors are
the figures' :class:`organoid_cli.plot.PlotError` (one line; ``organoid export`` exits 2
on them), and the output path is checked as a figure's (plot.style.check_output).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .plot.data import PlotError, read_final_run
from .plot.style import check_output

VTK_FORMATS = (".vtu", ".vtk")


def _shape_and_time(run: dict, snapshot: int | None) -> tuple[dict, float, bool]:
    """(shape arrays, time, is_final)."""
    if snapshot is None:
        trace_t = run.get("trace", {}).get("t")
        t = float(trace_t[-1]) if trace_t is not None and len(trace_t) else float("nan")
        return run["final"], t, True
    snaps = run.get("snapshots") or []
    if not snaps:
        raise PlotError(f"{run['path']}: the run has no snapshots: set output.snapshot_dt")
    try:
        snap = snaps[int(snapshot)]
    except (IndexError, ValueError, TypeError):
        raise PlotError(f"{run['path']}: no snapshot {snapshot} (the run has {len(snaps)}: 0 .. {len(snaps) - 1})") from None
    return snap, float(snap["t"]), False


def cell_values(run: dict, shape: dict, is_final: bool) -> dict[str, np.ndarray]:
    """Per-cell arrays of the export: cell_id, sides, height, curvature, volume (+ classification flags)."""
    from .analysis.shape import face_centroids_areas, height_from_centroids, truncated_cone_curvature

    ptr, verts = np.asarray(shape["cell_ptr"], dtype=np.int64), np.asarray(shape["cell_verts"], dtype=np.int64)
    nc = ptr.size - 1
    out = {"cell_id": np.arange(nc, dtype=np.int64), "sides": np.diff(ptr).astype(np.int64)}
    cells = run.get("analysis", {}).get("shape", {}).get("cells", {}) if is_final else {}
    if "height" in cells and "curvature" in cells and np.size(cells["height"]) == nc:
        out["height"] = np.asarray(cells["height"], dtype=np.float64)
        out["curvature"] = np.asarray(cells["curvature"], dtype=np.float64)
    else:
        ca, aa, _ = face_centroids_areas(shape["apical"], ptr, verts)
        cb, ab, _ = face_centroids_areas(shape["basal"], ptr, verts)
        h = height_from_centroids(ca, cb)
        out["height"] = h
        out["curvature"] = truncated_cone_curvature(aa, ab, h)
    from .model.tissue import Tissue, cell_volumes

    out["volume"] = cell_volumes(Tissue.from_csr(shape["apical"], shape["basal"], ptr, verts))[0]
    flags = run.get("analysis", {}).get("classification", {}).get("cells", {}) if is_final else {}
    for name in ("in_protrusion", "in_invagination"):
        if name in flags and np.size(flags[name]) == nc:
            out[name] = np.asarray(flags[name]).astype(np.int64)
    return out


def field_values(run: dict, t: float, nc: int, is_final: bool) -> dict[str, np.ndarray]:
    from .analysis.classify import LABELS

    spec = run.get("spec", {})
    model, activity = spec.get("model", {}), spec.get("activity", {})
    out = {"t": np.array([t]), "alpha": np.array([float(model.get("alpha", np.nan))]),
           "beta": np.array([float(model.get("beta", np.nan))]),
           "k_t1": np.array([float(activity.get("k_t1", np.nan))]), "n_cells": np.array([nc], dtype=np.int64)}
    label = run.get("analysis", {}).get("classification", {}).get("label") if is_final else None
    if label:
        code = LABELS.index(label) if label in LABELS else -1
        out["label_code"] = np.array([code], dtype=np.int64)
        out[f"label_{label}"] = np.array([code], dtype=np.int64)
    return out


def _rings(shape: dict) -> list[np.ndarray]:
    ptr = np.asarray(shape["cell_ptr"], dtype=np.int64)
    verts = np.asarray(shape["cell_verts"], dtype=np.int64)
    return [verts[ptr[c]:ptr[c + 1]] for c in range(ptr.size - 1)]


def _face_lists(shape: dict, triangulate: bool):
    """Points and, per cell, its faces as point-index arrays: apical (reversed ring,
    normal towards the lumen), basal (ring) and one lateral (a_j, a_k, b_k, b_j) per ring
    edge, all oriented out of the cell.  With ``triangulate`` every face is replaced by
    the simulator's own fan of triangles around the face's vertex mean (MODEL.md "Mesh"),
    the means appended as points (each cell's apical and basal centre, then one per
    lateral face, shared by its two cells).  Returns (points, faces, layer): faces[c] is
    cell c's list of model faces, each a list of polygons (one polygon, or the fan's
    triangles), in the order apical, basal, then the lateral face of each ring edge;
    layer is 0 apical, 1 basal, 2 face centre."""
    apical, basal = np.asarray(shape["apical"], dtype=np.float64), np.asarray(shape["basal"], dtype=np.float64)
    nv = len(apical)
    points = [apical, basal]
    rings = _rings(shape)
    faces: list[list[np.ndarray]] = []
    lateral_centre: dict[tuple[int, int], int] = {}
    extra: list[np.ndarray] = []
    pts = np.vstack(points)

    def centre(idx) -> int:
        extra.append(pts[np.asarray(idx)].mean(axis=0))
        return 2 * nv + len(extra) - 1

    for ring in rings:
        nxt = np.roll(ring, -1)
        quads = [np.array([j, k, k + nv, j + nv]) for j, k in zip(ring, nxt)]
        if not triangulate:
            faces.append([[ring[::-1].copy()], [ring + nv]] + [[q] for q in quads])
            continue
        ca, cb = centre(ring), centre(ring + nv)
        groups = [[np.array([ca, k, j]) for j, k in zip(ring, nxt)],
                  [np.array([cb, j + nv, k + nv]) for j, k in zip(ring, nxt)]]
        for (j, k), quad in zip(zip(ring, nxt), quads):
            key = (min(int(j), int(k)), max(int(j), int(k)))
            if key not in lateral_centre:
                lateral_centre[key] = centre(quad)
            c = lateral_centre[key]
            groups.append([np.array([c, quad[i], quad[(i + 1) % 4]]) for i in range(4)])
        faces.append(groups)
    layer = [np.zeros(nv, dtype=np.int64), np.ones(nv, dtype=np.int64)]
    if extra:
        points.append(np.array(extra))
        layer.append(np.full(len(extra), 2, dtype=np.int64))
    return np.vstack(points), faces, np.concatenate(layer)


def polyhedron_mesh(shape: dict, values: dict[str, np.ndarray], triangulate: bool = False):
    """meshio.Mesh of one polyhedron per cell (module docstring)."""
    import meshio

    points, groups, layer = _face_lists(shape, triangulate)
    faces = [[poly for group in cell for poly in group] for cell in groups]
    blocks: dict[int, list[int]] = {}
    for c, cell_faces in enumerate(faces):
        blocks.setdefault(len(np.unique(np.concatenate(cell_faces))), []).append(c)
    cells, cell_data = [], {name: [] for name in values}
    for n in sorted(blocks):
        cells.append((f"polyhedron{n}", [faces[c] for c in blocks[n]]))
        for name, arr in values.items():
            cell_data[name].append(np.asarray(arr)[blocks[n]])
    return meshio.Mesh(points, cells, point_data={"layer": layer}, cell_data=cell_data)


def polygon_mesh(shape: dict, values: dict[str, np.ndarray], triangulate: bool = False):
    """meshio.Mesh of the cells' faces as polygons (module docstring, ``.vtk``); with
    ``triangulate`` as the triangles of the simulator's fans."""
    import meshio

    points, faces, layer = _face_lists(shape, triangulate)
    rings = _rings(shape)
    owner = {}
    for c, ring in enumerate(rings):
        for j, k in zip(ring, np.roll(ring, -1)):
            owner[(int(j), int(k))] = c
    out_faces, cell, neighbor, kind = [], [], [], []
    for c, ring in enumerate(rings):
        nxt = np.roll(ring, -1)
        for g, group in enumerate(faces[c]):  # apical, basal, then one per ring edge
            if g < 2:
                other, what = -1, g  # 0 apical, 1 basal
            else:
                j, k = int(ring[g - 2]), int(nxt[g - 2])
                other, what = owner.get((k, j), -1), 2
                if other != -1 and other < c:
                    continue  # written with the other cell
            for f in group:
                out_faces.append(f)
                cell.append(c), neighbor.append(other), kind.append(what)
    cell, neighbor, kind = (np.array(x, dtype=np.int64) for x in (cell, neighbor, kind))
    per_face = {name: np.asarray(arr)[cell] for name, arr in values.items()}
    per_face["neighbor_id"] = neighbor
    per_face["face_kind"] = kind
    sizes = np.array([len(f) for f in out_faces])
    blocks, cell_data = [], {name: [] for name in per_face}
    for n in np.unique(sizes):
        idx = np.flatnonzero(sizes == n)
        data = np.array([out_faces[i] for i in idx], dtype=np.int64)
        blocks.append(("triangle" if n == 3 else "quad" if n == 4 else "polygon", data))
        for name, arr in per_face.items():
            cell_data[name].append(arr[idx])
    return meshio.Mesh(points, blocks, point_data={"layer": layer}, cell_data=cell_data)


_VTU_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.int64): "Int64"}


def _vtu_field_xml(fields: dict[str, np.ndarray]) -> str:
    parts = ["<FieldData>"]
    for name, arr in fields.items():
        arr = np.asarray(arr)
        arr = arr.astype(np.int64) if arr.dtype.kind in "iub" else arr.astype(np.float64)
        text = " ".join(repr(float(x)) if arr.dtype.kind == "f" else str(int(x)) for x in arr)
        parts.append(f'<DataArray type="{_VTU_TYPES[arr.dtype]}" Name="{name}" NumberOfTuples="{arr.size}" '
                     f'format="ascii">{text}</DataArray>')
    parts.append("</FieldData>")
    return "".join(parts)


def _insert_after(path: Path, tag: bytes, block: bytes) -> None:
    """Splice ``block`` into the file right after the first ``tag`` meshio wrote."""
    raw = path.read_bytes()
    at = raw.find(tag)
    if at < 0:
        raise PlotError(f"{path}: unexpected layout from meshio (no {tag.decode().strip()!r})")
    at += len(tag)
    path.write_bytes(raw[:at] + block + raw[at:])


def _add_field_data_vtu(path: Path, fields: dict[str, np.ndarray]) -> None:
    _insert_after(path, b"<UnstructuredGrid>", _vtu_field_xml(fields).encode())


def _add_field_data_legacy(path: Path, fields: dict[str, np.ndarray]) -> None:
    """Dataset-level FIELD block right after the DATASET line (binary, big-endian)."""
    block = [f"FIELD FieldData {len(fields)}\n".encode()]
    for name, arr in fields.items():
        arr = np.asarray(arr)
        if arr.dtype.kind in "iub":
            block.append(f"{name} 1 {arr.size} vtktypeint64\n".encode() + arr.astype(">i8").tobytes() + b"\n")
        else:
            block.append(f"{name} 1 {arr.size} double\n".encode() + arr.astype(">f8").tobytes() + b"\n")
    _insert_after(path, b"DATASET UNSTRUCTURED_GRID\n", b"".join(block))


def export_vtk(run_path: str | Path, out_path: str | Path, snapshot: int | None = None,
               triangulate: bool = False) -> Path:
    """Write the final shape (or snapshot number ``snapshot`` of /snapshots, negative
    counting from the end) of a run file to ``out_path`` (.vtu polyhedra or .vtk polygon
    faces; with ``triangulate`` the faces are the simulator's triangle fans; module
    docstring).  Returns the path; PlotError (one line) for a bad suffix,
    a missing directory, an unreadable run or a missing snapshot."""
    import meshio

    from .store import temp_path_for

    out = check_output(out_path, VTK_FORMATS, "a VTK export (meshio writes no .vtp)")
    suffix = out.suffix.lower()
    run = read_final_run(run_path)
    shape, t, is_final = _shape_and_time(run, snapshot)
    values = cell_values(run, shape, is_final)
    fields = field_values(run, t, len(values["cell_id"]), is_final)
    try:
        tmp = temp_path_for(out, suffix)
    except OSError as err:
        raise PlotError(f"{out}: cannot write ({err.strerror or err})") from None
    try:
        if suffix == ".vtu":
            polyhedron_mesh(shape, values, triangulate).write(tmp, file_format="vtu")
            _add_field_data_vtu(tmp, fields)
        else:
            polygon_mesh(shape, values, triangulate).write(tmp, file_format="vtk", binary=True)
            _add_field_data_legacy(tmp, fields)
        os.replace(tmp, out)
    except OSError as err:
        raise PlotError(f"{out}: cannot write ({err.strerror or err})") from None
    finally:
        tmp.unlink(missing_ok=True)
    return out


__all__ = ["export_vtk", "VTK_FORMATS"]
