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
