"""The consumers of a grown run file, whose snapshots have different cell counts (one
topology per snapshot, store.py): the VTK export (organoid_cli/export.py, ``organoid
export``) of every snapshot and of the final shape, the analysis (organoid_cli/analysis,
``organoid analyze`` / ``organoid classify``) of the final shape, and the kinds of
``organoid plot`` that draw one run's shape (shape, gallery; the movie is in
test_plot_growth.py).

On the growing runs of the session fixture ``growing_results`` (tests/plot_fixtures.py,
GROWING: four runs from N_c = 50 to more than 50 cells by t = 1.5, snapshots at t = -0.1,
0, 0.5, 1, 1.5), analysed and classified here on a copy.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from organoid_cli.cli.app import app
from organoid_cli.export import export_vtk
from organoid_cli.plot import kinds
from organoid_cli.store import read_run

KINDS = kinds()


def _runs(results: Path) -> list[Path]:
    return sorted((results / "runs").glob("*.h5"))


def _n_cells(shape: dict) -> int:
    return len(shape["cell_ptr"]) - 1


def _invoke(*args) -> None:
    res = CliRunner().invoke(app, [str(a) for a in args])
    assert res.exit_code == 0, res.output


def _read_with_vtk(path: Path):
    """VTK's own reader of the format (ParaView's), every field read; (data set, errors)."""
    import vtk

    errors = vtk.vtkStringOutputWindow()
    vtk.vtkOutputWindow.SetInstance(errors)
    reader = vtk.vtkXMLUnstructuredGridReader() if path.suffix == ".vtu" else vtk.vtkUnstructuredGridReader()
    reader.SetFileName(str(path))
    if hasattr(reader, "ReadAllFieldsOn"):
        reader.ReadAllFieldsOn()
    reader.Update()
    return reader.GetOutput(), errors.GetOutput()


def _array(data, name: str) -> np.ndarray:
    from vtk.util.numpy_support import vtk_to_numpy

    arr = data.GetArray(name)
    assert arr is not None, f"no array {name!r}"
    return vtk_to_numpy(arr)


@pytest.fixture(scope="module")
def snapshots(growing_results) -> list[tuple[Path, int, dict]]:
    """(run file, snapshot number, snapshot) of every snapshot of every growing run."""
    out = [(f, i, snap) for f in _runs(growing_results) for i, snap in enumerate(read_run(f)["snapshots"])]
    counts = {f: {_n_cells(s) for g, _, s in out if g == f} for f in _runs(growing_results)}
    assert all(len(c) > 1 for c in counts.values()), counts  # every file has several topologies
    return out


@pytest.fixture(scope="module")
def analysed(growing_results, tmp_path_factory) -> Path:
    """A copy of the growing results, analysed and classified by ``organoid analyze`` and
    ``organoid classify`` (which also rewrite its catalog)."""
    out = tmp_path_factory.mktemp("growing_analysed") / "res"
    shutil.copytree(growing_results, out)
    _invoke("analyze", out, "-q", "-j", "1")
    _invoke("classify", out, "-q", "-j", "1")
    return out


# ------------------------------------------------------------------------------ VTK


def test_vtu_of_every_snapshot_has_that_snapshots_cells(snapshots, tmp_path):
    """Read back with VTK: one polyhedron per cell of the snapshot (apical, basal and one
    lateral face per side), 2V points, its sides and volumes, its N_c and t."""
    import vtk

    from organoid_cli.model.tissue import Tissue, cell_volumes

    for f, i, snap in snapshots:
        nc, nv = _n_cells(snap), len(snap["apical"])
        grid, errors = _read_with_vtk(export_vtk(f, tmp_path / f"{f.stem}_{i}.vtu", snapshot=i))
        assert errors == ""
        assert grid.GetNumberOfCells() == nc and grid.GetNumberOfPoints() == 2 * nv
        assert {grid.GetCellType(c) for c in range(nc)} == {vtk.VTK_POLYHEDRON}
        cd = grid.GetCellData()
        ids = _array(cd, "cell_id")
        assert np.array_equal(np.sort(ids), np.arange(nc))
        sides = np.diff(snap["cell_ptr"])
        np.testing.assert_array_equal(_array(cd, "sides"), sides[ids])
        assert [grid.GetCell(c).GetNumberOfFaces() for c in range(nc)] == list(sides[ids] + 2)
        tissue = Tissue.from_csr(snap["apical"], snap["basal"], snap["cell_ptr"], snap["cell_verts"])
        np.testing.assert_allclose(_array(cd, "volume"), cell_volumes(tissue)[0][ids], rtol=1e-12)
        fd = grid.GetFieldData()
        assert _array(fd, "n_cells")[0] == nc and _array(fd, "t")[0] == pytest.approx(snap["t"])


def test_legacy_vtk_of_every_snapshot_has_that_snapshots_faces(snapshots, tmp_path):
    """Read back with VTK: N_c apical, N_c basal and E lateral polygons (E = sum of sides / 2,
    each junction once), 2V points, neighbours that are cells of the snapshot."""
    for f, i, snap in snapshots:
        nc, nv, n_junctions = _n_cells(snap), len(snap["apical"]), len(snap["cell_verts"]) // 2
        mesh, errors = _read_with_vtk(export_vtk(f, tmp_path / f"{f.stem}_{i}.vtk", snapshot=i))
        assert errors == ""
        assert mesh.GetNumberOfCells() == 2 * nc + n_junctions and mesh.GetNumberOfPoints() == 2 * nv
        cd = mesh.GetCellData()
        kind = _array(cd, "face_kind")
        assert np.bincount(kind).tolist() == [nc, nc, n_junctions]
        assert set(_array(cd, "cell_id")) == set(range(nc))
        neighbour = _array(cd, "neighbor_id")
        assert set(neighbour[kind == 2]) <= set(range(nc)) and (neighbour[kind != 2] == -1).all()
        assert _array(mesh.GetFieldData(), "n_cells")[0] == nc


def test_triangulated_snapshots_add_one_centre_per_face(snapshots, tmp_path):
    """With triangulate: the face centres of the snapshot's own faces (2 N_c + E) are the
    extra points, and each model face becomes as many triangles as it has sides."""
    import meshio

    for f, i, snap in snapshots:
        nc, nv, n_junctions = _n_cells(snap), len(snap["apical"]), len(snap["cell_verts"]) // 2
        mesh = meshio.read(export_vtk(f, tmp_path / f"{f.stem}_{i}.vtk", snapshot=i, triangulate=True))
        assert len(mesh.points) == 2 * nv + 2 * nc + n_junctions
        assert [block.type for block in mesh.cells] == ["triangle"]
        assert len(mesh.cells[0]) == 2 * len(snap["cell_verts"]) + 4 * n_junctions


def test_final_shape_export_of_a_grown_run(analysed, tmp_path):
    """``organoid export`` of the final shape: the final cell count (that of the last
    trace row and of the analysis), the analysis' heights and the label; the last
    snapshot (t_max) is the same shape."""
    from vtk.util.numpy_support import vtk_to_numpy

    for f in _runs(analysed):
        run = read_run(f)
        nc = _n_cells(run["final"])
        assert nc == run["trace"]["n_cells"][-1] > 50
        out = tmp_path / f"{f.stem}.vtu"
        _invoke("export", f, "--vtk", out)
        grid, errors = _read_with_vtk(out)
        assert errors == "" and grid.GetNumberOfCells() == nc
        assert grid.GetNumberOfPoints() == 2 * len(run["final"]["apical"])
        cd, fd = grid.GetCellData(), grid.GetFieldData()
        ids = _array(cd, "cell_id")
        np.testing.assert_allclose(_array(cd, "height"), run["analysis"]["shape"]["cells"]["height"][ids])
        assert len(_array(cd, "in_protrusion")) == nc
        label = run["analysis"]["classification"]["label"]
        assert _array(fd, f"label_{label}")[0] >= 0 and _array(fd, "n_cells")[0] == nc
        last = tmp_path / f"{f.stem}_last.vtu"
        _invoke("export", f, "--vtk", last, "--snapshot", "-1")
        np.testing.assert_array_equal(vtk_to_numpy(_read_with_vtk(last)[0].GetPoints().GetData()),
                                      vtk_to_numpy(grid.GetPoints().GetData()))


# ------------------------------------------------------------------------------ analysis


def test_analysis_of_a_grown_run_is_of_its_final_cells(analysed):
    """/analysis/shape counts the final cells (one row per cell), its reduced volume and
    energy terms are those of the run's last trace row (the final shape, with the
    preferred volumes the run had at its end), and /analysis/overlap finds a clean shape."""
    from organoid_cli.model.energy import ENERGY_COLUMNS

    for f in _runs(analysed):
        run = read_run(f)
        nc, last = _n_cells(run["final"]), {name: col[-1] for name, col in run["trace"].items()}
        shape, overlap = run["analysis"]["shape"], run["analysis"]["overlap"]
        assert shape["n_cells"] == nc == last["n_cells"]
        assert {name: len(v) for name, v in shape["cells"].items()} == {name: nc for name in shape["cells"]}
        np.testing.assert_array_equal(shape["cells"]["n_sides"], np.diff(run["final"]["cell_ptr"]))
        assert shape["topological_charge"] == 12
        assert shape["reduced_volume"] == pytest.approx(last["reduced_volume"], rel=1e-12)
        for name in ("energy", *ENERGY_COLUMNS, "v_lumen"):
            assert shape[name] == pytest.approx(last[name], rel=1e-9), name
        assert not overlap["self_overlap"] and not overlap["nonphysical"]


def test_a_grown_run_without_its_last_trace_row_is_refused(growing_results):
    """The final preferred volumes of a growing run are only in its trace: without a last
    row of the final shape (no trace, or one of another cell count) the analysis says
    so (one line) instead of an energy with V0 = 1 and the initial lumen target."""
    from organoid_cli.analysis.runs import AnalysisError, analyze_run

    run = read_run(_runs(growing_results)[0])
    for trace in ({}, {**run["trace"], "n_cells": run["trace"]["n_cells"] - 1}):
        with pytest.raises(AnalysisError, match="run whose trace has no last row of the final shape") as err:
            analyze_run({**run, "trace": trace})
        assert "\n" not in str(err.value)


def test_classification_of_a_grown_run_labels_its_final_cells(analysed):
    """A label for every grown run, per-cell flags of the final cell count, and the
    catalog rows of the analysis count the final cells (not the spec's initial N_c)."""
    import pandas as pd

    from organoid_cli.analysis.classify import LABELS

    cat = pd.read_csv(analysed / "catalog.csv")
    assert len(cat) == 4
    for f in _runs(analysed):
        run = read_run(f)
        nc = _n_cells(run["final"])
        section = run["analysis"]["classification"]
        assert section["label"] in LABELS and section["label"] != "non-physical"
        assert len(section["cells"]["in_protrusion"]) == len(section["cells"]["in_invagination"]) == nc
        row = cat[cat["run_id"] == run["run_id"]].iloc[0]
        assert row["label"] == section["label"]
        assert row["n_cells"] == 50 and row["final_n_cells"] == row["shape_n_cells"] == nc


# ------------------------------------------------------------------------------ figures


def _image(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


@pytest.mark.parametrize("options", [{}, {"color": "height", "cut": "auto"}, {"cut": "z", "title": "off"}])
def test_shape_of_a_grown_run(analysed, tmp_path, options):
    """``organoid plot shape`` of a grown run's final shape (colour by sides, or by the
    analysis' heights, whose count must match the final cells) writes a real picture."""
    run_file = _runs(analysed)[0]
    out = tmp_path / "s.png"
    _invoke("plot", "shape", run_file, "-o", out, *[x for k, v in options.items() for x in ("--set", f"{k}={v}")])
    img = _image(out)
    assert img.shape[0] > 200 and img.shape[1] > 200
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20, "a blank or single-colour render"


def test_gallery_and_thumbnails_of_grown_runs(analysed, tmp_path):
    """The gallery of the grown runs (final shapes of different cell counts, coloured by
    height) and a thumbnail, whose back-face culling keeps about half of the final
    shape's basal faces."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from organoid_cli.plot.render import draw_shape_thumbnail

    out = KINDS["gallery"](analysed, tmp_path / "g.png", {"color": "height"})
    assert len(np.unique(_image(out).reshape(-1, 3), axis=0)) > 20
    run_file = _runs(analysed)[-1]
    fig, ax = plt.subplots(figsize=(2, 2))
    try:
        coll = draw_shape_thumbnail(ax, run_file)
        fig.canvas.draw()
    finally:
        plt.close(fig)
    nc = _n_cells(read_run(run_file)["final"])
    assert nc // 4 < len(coll.get_paths()) < nc
