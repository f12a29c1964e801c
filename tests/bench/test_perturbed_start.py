"""bench/perturbed_start.py (issue 12's smooth-start experiment): the radial field is
bounded and seeded, and the deformation scales each apical-basal pair about the centre
without touching the topology."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

import organoid_cli
from organoid_cli import Tissue, check_invariants

SPEC = importlib.util.spec_from_file_location(
    "perturbed_start", Path(__file__).resolve().parents[2] / "bench" / "perturbed_start.py")
perturbed_start = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(perturbed_start)


def _directions(n=400, seed=3):
    d = np.random.default_rng(seed).standard_normal((n, 3))
    return d / np.linalg.norm(d, axis=1)[:, None]


def test_field_is_normalised_seeded_and_smooth():
    d = _directions()
    f = perturbed_start.smooth_radial_field(d, 2, 6, seed=1)
    assert np.abs(f).max() == 1.0
    assert np.array_equal(f, perturbed_start.smooth_radial_field(d, 2, 6, seed=1))
    assert not np.allclose(f, perturbed_start.smooth_radial_field(d, 2, 6, seed=2))
    # a sum of Legendre modes of degree <= 6 varies slowly: directions 0.01 rad apart
    # differ by far less than the field's range
    near = d + 0.01 * np.cross(d, [0.0, 0.0, 1.0])
    near /= np.linalg.norm(near, axis=1)[:, None]
    assert np.abs(perturbed_start.smooth_radial_field(near, 2, 6, seed=1) - f).max() < 0.2


def test_deformation_scales_each_pair_radially_and_keeps_the_topology():
    tissue = Tissue.from_csr(*organoid_cli.spherical_shell(60, v_lumen=10.0))
    before = tissue.pos.copy()
    n = tissue.n_verts
    centre = (0.5 * (before[:n] + before[n:])).mean(axis=0)
    perturbed_start.deform(tissue, 0.3, 2, 4, seed=5)
    check_invariants(tissue, check_volumes=False)
    ratio_apical = np.linalg.norm(tissue.pos[:n] - centre, axis=1) / np.linalg.norm(before[:n] - centre, axis=1)
    ratio_basal = np.linalg.norm(tissue.pos[n:] - centre, axis=1) / np.linalg.norm(before[n:] - centre, axis=1)
    assert np.allclose(ratio_apical, ratio_basal)  # the pair moves together
    assert ratio_apical.min() >= 0.7 - 1e-12 and ratio_apical.max() <= 1.3 + 1e-12
    assert abs(np.abs(ratio_apical - 1.0).max() - 0.3) < 1e-12  # max |f| = 1 is reached
    # moved along the radius: the direction from the centre is unchanged
    u0 = (before - centre) / np.linalg.norm(before - centre, axis=1)[:, None]
    u1 = (tissue.pos - centre) / np.linalg.norm(tissue.pos - centre, axis=1)[:, None]
    assert np.allclose(u0, u1)


def test_bumps_push_both_layers_out_on_the_five_fold_cells_and_keep_the_topology():
    tissue = Tissue.from_csr(*organoid_cli.spherical_shell(100, v_lumen=10.0))
    before = tissue.pos.copy()
    n = tissue.n_verts
    cells = perturbed_start.push_bumps(tissue, 0.8, 1.4, 6)
    check_invariants(tissue, check_volumes=False)
    assert len(cells) == 6 and np.all(tissue.n_sides[cells] == 5)
    move = tissue.pos - before
    assert np.allclose(move[:n], move[n:])  # the pair is translated together: thickness kept
    centre = (0.5 * (before[:n] + before[n:])).mean(axis=0)
    radial = (0.5 * (before[:n] + before[n:])) - centre
    radial /= np.linalg.norm(radial, axis=1)[:, None]
    out = np.einsum("ij,ij->i", move[:n], radial)
    assert np.allclose(np.linalg.norm(move[:n], axis=1), np.abs(out))  # purely radial
    assert abs(out.mean()) < 1e-12  # no net inflation: the mean displacement is removed
    ring = tissue.rings[cells[0], :5]
    assert out[ring].mean() > 0.4 * 0.8 and out[ring].mean() > 3 * out.mean() + 0.1  # near a bump centre: high
    far = out < 0
    assert far.sum() > n // 3 and out.min() > -0.2 * 0.8  # the rest moves a little inward


def test_bump_field_is_a_sum_of_gaussians_in_great_circle_distance():
    centres = np.array([[0.0, 0.0, 1.0]])
    d = np.array([[0.0, 0.0, 1.0], [np.sin(0.1), 0.0, np.cos(0.1)], [0.0, 0.0, -1.0]])
    f = perturbed_start.bump_field(d, centres, radius=2.0, height=0.5, width=0.3)
    assert f[0] == 0.5
    assert np.isclose(f[1], 0.5 * np.exp(-0.5 * (0.2 / 0.3) ** 2))
    assert f[2] < 1e-12


def test_junction_report_gives_the_edge_lengths_of_both_layers(tmp_path, capsys):
    """--junctions on a run file with only /final: the mean-length line, then one line per
    layer whose median is the median of that layer's junction edges."""
    import h5py

    apical, basal, cell_ptr, cell_verts = organoid_cli.spherical_shell(60, v_lumen=10.0)
    path = tmp_path / "run.h5"
    with h5py.File(path, "w") as f:
        g = f.create_group("final")
        for name, arr in (("apical", apical), ("basal", basal), ("cell_ptr", cell_ptr), ("cell_verts", cell_verts)):
            g[name] = arr
    perturbed_start.junction_report(str(path))
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and " final: " in lines[0]
    t = Tissue.from_csr(apical, basal, cell_ptr, cell_verts)
    j, k = t.junctions[:, 0], t.junctions[:, 1]
    for line, rows in ((lines[1], 0), (lines[2], t.n_verts)):
        median = np.median(np.linalg.norm(t.pos[j + rows] - t.pos[k + rows], axis=1))
        assert f"median {median:.3f}" in line
    assert lines[1].lstrip().startswith("apical") and lines[2].lstrip().startswith("basal")
