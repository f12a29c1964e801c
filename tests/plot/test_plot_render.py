"""3D renders (plot/render.py: shape, gallery, thumbnails; plot/movie.py; plot/mesh3d.py)
and the VTK export (organoid_cli/export.py), on the session fixtures of
tests/plot_fixtures.py (12 short N_c = 100 runs with snapshots at t = -0.2, 0, 0.5, 1;
analysed and classified, or raw)."""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from organoid_cli.export import export_vtk
from organoid_cli.plot import kinds
from organoid_cli.plot.data import PlotError
from organoid_cli.plot.render import draw_shape_thumbnail
from organoid_cli.store import read_run

KINDS = kinds()


def _runs(results: Path) -> list[Path]:
    return sorted((results / "runs").glob("*.h5"))


def _image(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def _colours(img: np.ndarray) -> int:
    return len(np.unique(img.reshape(-1, 3), axis=0))


def _no_temporaries(directory: Path) -> bool:
    return not any(p.name.startswith(".") for p in directory.iterdir())


@pytest.fixture(scope="module")
def run_file(plot_results):
    return _runs(plot_results)[0]


# ------------------------------------------------------------------------------ shape


def test_kinds_are_registered():
    assert {"shape", "gallery", "movie"} <= set(KINDS)


@pytest.mark.parametrize("color", ["sides", "height"])
def test_shape_renders_every_cut(plot_results, run_file, tmp_path, color):
    images = {}
    for cut in ("none", "x", "y", "z"):
        out = tmp_path / f"{color}_{cut}.png"
        # the results directory + run prefix for one variant, the file itself otherwise
        path, opts = (plot_results, {"run": run_file.stem[:8]}) if cut == "x" else (run_file, {})
        assert KINDS["shape"](path, out, {**opts, "color": color, "cut": cut}) == out
        img = _image(out)
        assert img.shape[0] > 200 and img.shape[1] > 200
        assert _colours(img) > 20, "a blank or single-colour render"
        images[cut] = img
    for cut in ("x", "y", "z"):
        same_shape = images[cut].shape == images["none"].shape
        assert not same_shape or not np.array_equal(images[cut], images["none"]), cut
    assert _no_temporaries(tmp_path)


def test_shape_view_and_title_options(run_file, tmp_path):
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    KINDS["shape"](run_file, a, {"elev": "10", "azim": "30", "title": "off"})
    KINDS["shape"](run_file, b, {"elev": "80", "azim": "30", "title": "my organoid"})
    assert _colours(_image(a)) > 20 and not np.array_equal(_image(a)[:100], _image(b)[:100])


@pytest.mark.parametrize("elev, azim", [(10.0, 30.0), (80.0, 30.0), (-40.0, 200.0)])
def test_view_angles_are_the_camera(run_file, elev, azim):
    """The view options are the camera.  view_vectors is a right-handed orthonormal frame
    (towards the camera d, screen right, screen up; right x up = d) with d =
    (cos e cos a, cos e sin a, sin e); on 3D axes draw_shape leaves mplot3d's camera at
    the given angles (the cut's DEFAULT_VIEW when none are given); on 2D axes it draws the
    near half of the shell: every drawn face lies on the camera's side of the centre
    (its mean point at least -0.2 R along d) and every face left out on the far side
    (at most +0.2 R), about half of them each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from organoid_cli.plot.mesh3d import DEFAULT_VIEW, drawn_faces, view_vectors
    from organoid_cli.plot.render import draw_shape

    d, right, up = view_vectors(elev, azim)
    e, a = np.radians(elev), np.radians(azim)
    np.testing.assert_allclose(d, [np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], atol=1e-12)
    frame = np.array([d, right, up])
    np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.cross(right, up), d, atol=1e-12)

    run = read_run(run_file)
    fig = plt.figure(figsize=(6, 3))
    try:
        ax3 = fig.add_subplot(121, projection="3d")
        draw_shape(ax3, run, elev=elev, azim=azim)
        assert (ax3.elev, ax3.azim) == pytest.approx((elev, azim))
        ax_cut = fig.add_subplot(122, projection="3d")
        draw_shape(ax_cut, run, cut="z")
        assert (ax_cut.elev, ax_cut.azim) == pytest.approx(DEFAULT_VIEW["z"])
        ax2 = fig.add_axes([0, 0, 0.3, 0.3])
        coll = draw_shape(ax2, run, elev=elev, azim=azim)
    finally:
        plt.close(fig)
    faces = drawn_faces(run["final"], "none")
    means = np.array([p.mean(axis=0) for p in faces.polys])
    centre = means.mean(axis=0)
    radius = np.linalg.norm(means - centre, axis=1).mean()
    along = (means - centre) @ d / radius
    drawn = {tuple(np.round(p, 9).ravel()) for p in coll.get_paths() for p in [p.vertices[:-1]]}
    projected = [np.column_stack([q @ right, q @ up]) for q in faces.polys]
    is_drawn = np.array([tuple(np.round(q, 9).ravel()) in drawn for q in projected])
    assert is_drawn.sum() == len(coll.get_paths())  # every drawn path is one of the faces
    assert np.all(along[is_drawn] > -0.2) and np.all(along[~is_drawn] < 0.2)
    assert 0.35 < is_drawn.mean() < 0.65


def test_shape_height_needs_analysis(plot_results_raw, tmp_path):
    out = tmp_path / "h.png"
    with pytest.raises(PlotError, match="organoid analyze"):
        KINDS["shape"](_runs(plot_results_raw)[0], out, {"color": "height"})
    assert not out.exists()
    KINDS["shape"](_runs(plot_results_raw)[0], out, {})  # sides need no analysis
    assert out.exists()


def test_shape_option_errors(plot_results, run_file, tmp_path):
    out = tmp_path / "x.png"
    with pytest.raises(PlotError, match="allowed: .*azim.*color.*cut"):
        KINDS["shape"](run_file, out, {"colour": "sides"})
    with pytest.raises(PlotError, match="none, x, y, z"):
        KINDS["shape"](run_file, out, {"cut": "w"})
    with pytest.raises(PlotError, match="a number"):
        KINDS["shape"](run_file, out, {"elev": "high"})
    with pytest.raises(PlotError, match="run=RUN_ID_PREFIX"):
        KINDS["shape"](plot_results, out, {})
    with pytest.raises(PlotError, match="no run matches"):
        KINDS["shape"](plot_results, out, {"run": "zzzz"})
    with pytest.raises(PlotError, match=r"\.png"):
        KINDS["shape"](run_file, tmp_path / "x.jpg", {})
    assert not out.exists()


def test_thumbnail_on_2d_and_3d_axes(run_file):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(4, 2))
    try:
        ax2 = fig.add_subplot(121)
        ax3 = fig.add_subplot(122, projection="3d")
        inset = ax2.inset_axes([0.6, 0.6, 0.4, 0.4])
        c2 = draw_shape_thumbnail(inset, run_file)
        c3 = draw_shape_thumbnail(ax3, run_file)
        assert isinstance(c2, PolyCollection) and not isinstance(c2, Poly3DCollection)
        assert isinstance(c3, Poly3DCollection)
        n_cells = len(read_run(run_file)["final"]["cell_ptr"]) - 1
        # back-face culling: roughly the half of the basal faces that faces the camera
        assert n_cells // 4 < len(c2.get_paths()) < n_cells
        fig.canvas.draw()
    finally:
        plt.close(fig)


# ------------------------------------------------------------------------------ gallery


def test_gallery_default_and_chosen_runs(plot_results, tmp_path):
    out = tmp_path / "g.png"
    KINDS["gallery"](plot_results, out, {"max": "6", "columns": "3"})
    assert _colours(_image(out)) > 20
    ids = [p.stem for p in _runs(plot_results)[:2]]
    out2 = tmp_path / "g2.pdf"
    KINDS["gallery"](plot_results, out2, {"runs": f"{ids[0][:6]},{ids[1]}", "color": "height", "cut": "z"})
    assert out2.read_bytes()[:4] == b"%PDF"
    with pytest.raises(PlotError, match="matches"):
        KINDS["gallery"](plot_results, tmp_path / "g3.png", {"runs": "nonexistent"})
    with pytest.raises(PlotError, match="organoid analyze"):
        KINDS["gallery"](_raw_dir(plot_results), tmp_path / "g4.png", {"color": "height"})
    assert _no_temporaries(tmp_path)


def _raw_dir(plot_results: Path) -> Path:
    # the raw fixture is not requested here (see test_shape_height_needs_analysis);
    # strip the analysis from a copy of one run instead
    import h5py

    raw = plot_results.parent / "gallery_raw"
    if not raw.exists():
        raw.mkdir()
        dst = raw / _runs(plot_results)[0].name
        shutil.copyfile(_runs(plot_results)[0], dst)
        with h5py.File(dst, "r+") as f:
            del f["analysis"]
    return raw


# ------------------------------------------------------------------------------ movie


def test_movie_gif_has_one_frame_per_snapshot(run_file, tmp_path):
    from PIL import Image, ImageSequence

    out = tmp_path / "m.gif"
    KINDS["movie"](run_file, out, {"fps": "4", "cut": "y"})
    n_snap = len(read_run(run_file)["snapshots"])
    assert n_snap == 4
    with Image.open(out) as im:
        frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]
        assert len(frames) == n_snap
        assert im.info.get("duration") == 250
    assert all(f.shape == frames[0].shape for f in frames)  # fixed camera and canvas
    assert not np.array_equal(frames[0], frames[-1])
    assert _no_temporaries(tmp_path)


def test_movie_refusals(run_file, tmp_path, monkeypatch):
    import h5py

    with pytest.raises(PlotError, match="gif"):
        KINDS["movie"](run_file, tmp_path / "m.avi", {})
    with pytest.raises(PlotError, match="sides"):
        KINDS["movie"](run_file, tmp_path / "m.gif", {"color": "height"})
    bare = tmp_path / "bare.h5"
    shutil.copyfile(run_file, bare)
    with h5py.File(bare, "r+") as f:
        del f["snapshots"]
    with pytest.raises(PlotError, match="no snapshots: set output.snapshot_dt"):
        KINDS["movie"](bare, tmp_path / "m.gif", {})
    import organoid_cli.plot.movie as movie

    monkeypatch.setattr(movie, "find_ffmpeg", lambda: None)
    with pytest.raises(PlotError, match="MP4 needs ffmpeg .*; write .gif"):
        KINDS["movie"](run_file, tmp_path / "m.mp4", {})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bare.h5"]


# ------------------------------------------------------------------------------ VTK


def _cell_data(mesh) -> dict[str, np.ndarray]:
    return {name: np.concatenate(blocks) for name, blocks in mesh.cell_data.items()}


def test_vtu_polyhedra_carry_the_run_values(run_file, tmp_path):
    import meshio

    run = read_run(run_file)
    cells = run["analysis"]["shape"]["cells"]
    nc = len(run["final"]["cell_ptr"]) - 1
    out = export_vtk(run_file, tmp_path / "s.vtu")
    mesh = meshio.read(out)
    assert all(block.type.startswith("polyhedron") for block in mesh.cells)
    assert sum(len(block) for block in mesh.cells) == nc
    assert len(mesh.points) == 2 * len(run["final"]["apical"])
    data = _cell_data(mesh)
    ids = data["cell_id"]
    assert np.array_equal(np.sort(ids), np.arange(nc))
    np.testing.assert_array_equal(data["sides"], cells["n_sides"][ids])
    np.testing.assert_allclose(data["height"], cells["height"][ids])
    np.testing.assert_allclose(data["curvature"], cells["curvature"][ids])
    # each polyhedron: apical, basal and one lateral face per side
    for block in mesh.cells:
        for poly, n in zip(block.data, [int(block.type[len("polyhedron"):]) // 2] * len(block)):
            assert len(poly) == n + 2
    label = run["analysis"]["classification"]["label"]
    assert f"label_{label}" in mesh.field_data and "label_code" in mesh.field_data
    assert mesh.field_data["alpha"][0] == pytest.approx(run["spec"]["model"]["alpha"])
    assert _no_temporaries(tmp_path)


def test_vtk_legacy_faces_and_snapshot(run_file, plot_results_raw, tmp_path):
    import meshio

    from organoid_cli.analysis.shape import cell_curvatures, cell_heights

    run = read_run(run_file)
    final = run["final"]
    nc = len(final["cell_ptr"]) - 1
    mesh = meshio.read(export_vtk(run_file, tmp_path / "s.vtk"))
    n_junctions = len(final["cell_verts"]) // 2
    assert sum(len(block) for block in mesh.cells) == 2 * nc + n_junctions
    data = _cell_data(mesh)
    assert np.bincount(data["face_kind"]).tolist() == [nc, nc, n_junctions]
    cells = run["analysis"]["shape"]["cells"]
    np.testing.assert_allclose(data["height"], cells["height"][data["cell_id"]])
    np.testing.assert_array_equal(data["sides"], cells["n_sides"][data["cell_id"]])
    lateral = data["face_kind"] == 2
    assert (data["neighbor_id"][lateral] >= 0).all() and (data["neighbor_id"][~lateral] == -1).all()
    # a snapshot, and a raw (not analysed) run: values computed from the shape
    snap = run["snapshots"][0]
    mesh = meshio.read(export_vtk(run_file, tmp_path / "snap.vtu", snapshot=0))
    assert mesh.field_data["t"][0] == pytest.approx(snap["t"]) and "label_code" not in mesh.field_data
    data = _cell_data(mesh)
    args = (snap["apical"], snap["basal"], snap["cell_ptr"], snap["cell_verts"])
    np.testing.assert_allclose(data["height"], cell_heights(*args)[data["cell_id"]])
    raw = _runs(plot_results_raw)[0]
    data = _cell_data(meshio.read(export_vtk(raw, tmp_path / "raw.vtu")))
    rf = read_run(raw)["final"]
    args = (rf["apical"], rf["basal"], rf["cell_ptr"], rf["cell_verts"])
    np.testing.assert_allclose(data["curvature"], cell_curvatures(*args)[data["cell_id"]])


def test_vtk_refusals(run_file, tmp_path):
    for name in ("s.vtp", "s.stl", "s"):
        with pytest.raises(PlotError, match=r"\.vtu, \.vtk"):
            export_vtk(run_file, tmp_path / name)
    with pytest.raises(PlotError, match="does not exist"):
        export_vtk(run_file, tmp_path / "missing" / "s.vtu")
    with pytest.raises(PlotError, match="no snapshot 99"):
        export_vtk(run_file, tmp_path / "s.vtu", snapshot=99)
    with pytest.raises(PlotError, match="no such run file"):
        export_vtk(tmp_path / "none.h5", tmp_path / "s.vtu")
    assert list(tmp_path.iterdir()) == []


def test_auto_cut_uses_the_principal_frame_of_the_shape():
    """The frame is a proper rotation ordering the cell-centre variances; on a shell
    stretched along a tilted axis, the first column is that axis."""
    from organoid_cli import spherical_shell
    from organoid_cli.analysis.shape import cell_centers
    from organoid_cli.plot.mesh3d import drawn_faces, principal_frame

    apical, basal, ptr, verts = spherical_shell(100, v_lumen=8.534, seed=0)
    u = np.array([1.0, 2.0, 2.0]) / 3.0
    stretch = np.eye(3) + 0.8 * np.outer(u, u)  # 1.8x along u
    shape = {"apical": apical @ stretch, "basal": basal @ stretch, "cell_ptr": ptr, "cell_verts": verts}
    frame = principal_frame(shape)
    assert np.allclose(frame.T @ frame, np.eye(3), atol=1e-12) and np.linalg.det(frame) == pytest.approx(1.0)
    assert abs(frame[:, 0] @ u) > 0.999
    var = np.var((cell_centers(**shape) - cell_centers(**shape).mean(0)) @ frame, axis=0)
    assert var[0] > var[1] >= var[2]
    auto, plain = drawn_faces(shape, "auto"), drawn_faces(shape, "none")
    assert 0 < len(auto.polys) and len(auto.cell) != len(plain.cell)
    assert set(auto.kind) == {0, 1, 2} and set(plain.kind) == {0}


def test_movie_writes_an_mp4_with_one_frame_per_snapshot(plot_results, tmp_path):
    """With ffmpeg (on PATH or from imageio-ffmpeg, which the test extra installs)."""
    from organoid_cli.plot.movie import find_ffmpeg

    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="the test extra installs imageio-ffmpeg")
    assert find_ffmpeg() is not None
    run_file = sorted((plot_results / "runs").glob("*.h5"))[0]
    out = KINDS["movie"](run_file, tmp_path / "m.mp4", {"fps": "4"})
    data = out.read_bytes()
    assert data[4:8] == b"ftyp"  # an MP4 container
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == len(read_run(run_file)["snapshots"]) and seconds == pytest.approx(frames / 4, abs=0.3)


def _read_with_vtk(path):
    """VTK's own reader of the format (ParaView's), with its error output captured."""
    import vtk

    errors = vtk.vtkStringOutputWindow()
    vtk.vtkOutputWindow.SetInstance(errors)
    reader = vtk.vtkXMLUnstructuredGridReader() if str(path).endswith(".vtu") else vtk.vtkUnstructuredGridReader()
    reader.SetFileName(str(path))
    if hasattr(reader, "ReadAllFieldsOn"):
        reader.ReadAllFieldsOn()
    reader.Update()
    return reader.GetOutput(), errors.GetOutput()


def _vtk_array(data, name):
    from vtk.util.numpy_support import vtk_to_numpy

    arr = data.GetArray(name)
    assert arr is not None, f"no array {name!r}"
    return vtk_to_numpy(arr)


def _fan_volume(points, faces) -> float:
    """Divergence-theorem volume of closed faces, each fanned around its vertex mean."""
    vol = 0.0
    for ids in faces:
        x = points[ids]
        m = x.mean(axis=0)
        vol += sum(np.dot(m, np.cross(x[i], x[(i + 1) % len(ids)])) for i in range(len(ids))) / 6.0
    return vol


def test_export_cli_takes_snapshots_counted_from_the_end(run_file, tmp_path):
    """``organoid export --snapshot -1`` is the last snapshot (as the README says); a
    snapshot that does not exist is one line, exit 2, nothing written."""
    import meshio
    from typer.testing import CliRunner

    from organoid_cli.cli.app import app

    snaps = read_run(run_file)["snapshots"]
    last = CliRunner().invoke(app, ["export", str(run_file), "--vtk", str(tmp_path / "last.vtu"), "--snapshot", "-1"])
    assert last.exit_code == 0, last.output
    ref = export_vtk(run_file, tmp_path / "ref.vtu", snapshot=len(snaps) - 1)
    np.testing.assert_array_equal(meshio.read(tmp_path / "last.vtu").points, meshio.read(ref).points)
    bad = CliRunner().invoke(app, ["export", str(run_file), "--vtk", str(tmp_path / "bad.vtu"), "--snapshot", "99"])
    assert bad.exit_code == 2 and "no snapshot 99" in bad.output and len(bad.output.strip().splitlines()) == 1
    assert not (tmp_path / "bad.vtu").exists()


@pytest.mark.parametrize("triangulate", [False, True])
def test_vtk_reads_the_exports(run_file, tmp_path, triangulate):
    """Both formats open in VTK (no reader error, every array there); the polyhedra are
    the model's cells (their faces give the model's volumes to 1e-12), and with
    triangulate=True VTK's own face areas are the model's apical, basal, lateral areas."""
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy

    from organoid_cli.model.energy import tissue_energy
    from organoid_cli.model.tissue import Tissue, cell_volumes

    run = read_run(run_file)
    final = run["final"]
    nc = len(final["cell_ptr"]) - 1
    tissue = Tissue.from_csr(final["apical"], final["basal"], final["cell_ptr"], final["cell_verts"])
    volumes = cell_volumes(tissue)[0]
    _, terms, _ = tissue_energy(tissue, 1.0, 1.0, 0.0, 0.0, 0.0)  # unit tensions: the areas
    names = ["cell_id", "sides", "height", "curvature", "volume", "in_protrusion", "in_invagination"]

    grid, errors = _read_with_vtk(export_vtk(run_file, tmp_path / "s.vtu", triangulate=triangulate))
    assert errors == ""
    assert grid.GetNumberOfCells() == nc
    assert {grid.GetCellType(i) for i in range(nc)} == {vtk.VTK_POLYHEDRON}
    cd = grid.GetCellData()
    ids = _vtk_array(cd, "cell_id")
    for name in names:
        assert len(_vtk_array(cd, name)) == nc
    np.testing.assert_allclose(_vtk_array(cd, "volume"), volumes[ids], rtol=1e-12)
    points = vtk_to_numpy(grid.GetPoints().GetData())
    for i in range(0, nc, 7):
        cell = grid.GetCell(i)
        faces = [[cell.GetFace(k).GetPointId(m) for m in range(cell.GetFace(k).GetNumberOfPoints())]
                 for k in range(cell.GetNumberOfFaces())]
        assert _fan_volume(points, faces) == pytest.approx(volumes[ids[i]], rel=1e-12)
    assert _vtk_array(grid.GetFieldData(), "alpha")[0] == pytest.approx(run["spec"]["model"]["alpha"])

    mesh, errors = _read_with_vtk(export_vtk(run_file, tmp_path / "s.vtk", triangulate=triangulate))
    assert errors == ""
    cd = mesh.GetCellData()
    for name in names + ["neighbor_id", "face_kind"]:
        assert len(_vtk_array(cd, name)) == mesh.GetNumberOfCells()
    assert _vtk_array(mesh.GetFieldData(), "beta")[0] == pytest.approx(run["spec"]["model"]["beta"])
    sizes = vtk.vtkCellSizeFilter()
    sizes.SetInputData(mesh)
    sizes.Update()
    area = _vtk_array(sizes.GetOutput().GetCellData(), "Area")
    kind = _vtk_array(cd, "face_kind")
    model = [terms["apical"], terms["basal"], terms["lateral"]]
    got = [area[kind == k].sum() for k in range(3)]
    if triangulate:
        np.testing.assert_allclose(got, model, rtol=1e-10)
    else:  # ParaView's own triangulation of the non-planar polygons: close, not equal
        np.testing.assert_allclose(got, model, rtol=2e-2)
        assert not np.allclose(got, model, rtol=1e-10)
    assert _no_temporaries(tmp_path)
