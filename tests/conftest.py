"""Shared fixtures: the independent geometry of test_energy.py, test_tissue.py and
test_simulate.py, the plot fixture results, the growing fixture results, and the
session's own Thomson cache.

The helpers are exposed as fixtures (session scope) so that the test modules do not
import this file.  Geometry here is written independently of ``organoid_cli.kernels``:
enclosed volumes use the divergence theorem with the field F = (x - x0) e_x (not the
package's c . (p_i x p_{i+1}) / 6 cone formula), on the same fan triangulation around
each face's vertex mean (MODEL.md "Mesh").
"""
from __future__ import annotations

import os
import shutil
from types import SimpleNamespace

import numpy as np
import pytest

# one parameter set per energy term: (alpha, beta, k_cell, k_lumen); lateral tension is
# always 1, so every set also carries the lateral term, removed by subtraction
TERM_PARAMS = {
    "apical": (1.3, 0.0, 0.0, 0.0),
    "basal": (0.0, 0.8, 0.0, 0.0),
    "lateral": (0.0, 0.0, 0.0, 0.0),
    "cell_volume": (0.0, 0.0, 100.0, 0.0),
    "lumen_volume": (0.0, 0.0, 0.0, 100.0),
}


def _rings_from_csr(cell_ptr, cell_verts):
    cell_ptr = np.asarray(cell_ptr)
    return [np.asarray(cell_verts[cell_ptr[c]: cell_ptr[c + 1]]) for c in range(len(cell_ptr) - 1)]


def _face_flux_x(points, ring, x0):
    """Flux of F = (x - x0) e_x through the fan triangles of one polygon (oriented by ring order).

    Each triangle (m, q_i, q_{i+1}) has area vector N = (q_i - m) x (q_{i+1} - m) / 2 and, F
    being linear, flux N_x * mean(x - x0) over its three corners.
    """
    q = points[ring]
    m = q.mean(axis=0)
    q1 = np.roll(q, -1, axis=0)
    n_x = 0.5 * ((q[:, 1] - m[1]) * (q1[:, 2] - m[2]) - (q[:, 2] - m[2]) * (q1[:, 1] - m[1]))
    xbar = (m[0] + q[:, 0] + q1[:, 0]) / 3.0 - x0
    return float(np.sum(n_x * xbar))


def enclosed_volume(points, rings, x0=0.37):
    """Volume enclosed by the closed polygon surface (rings CCW seen from outside)."""
    return sum(_face_flux_x(points, np.asarray(r), x0) for r in rings)


def cell_volumes_independent(apical, basal, rings, x0=-0.61):
    """Volume of each cell as a closed polyhedron: basal face (outward), apical face
    (reversed), one lateral quad (a_j, a_k, b_k, b_j) per ring edge j -> k."""
    nv = apical.shape[0]
    pts = np.vstack([apical, basal])
    out = np.empty(len(rings))
    for c, ring in enumerate(rings):
        ring = np.asarray(ring)
        v = _face_flux_x(pts, ring + nv, x0) + _face_flux_x(pts, ring[::-1], x0)
        for j, k in zip(ring, np.roll(ring, -1)):
            v += _face_flux_x(pts, np.array([j, k, k + nv, j + nv]), x0)
        out[c] = v
    return out


def fan_area(points, ring):
    """Area of the fan of triangles around the polygon's vertex mean."""
    q = points[np.asarray(ring)]
    m = q.mean(axis=0)
    q1 = np.roll(q, -1, axis=0)
    return float(0.5 * np.linalg.norm(np.cross(q - m, q1 - m), axis=1).sum())


def perturbed_shell(n_cells, v_lumen, sigma=0.05, seed=1):
    """spherical_shell(n_cells, v_lumen) with every apical and basal coordinate moved by
    an independent N(0, sigma^2) draw of ``np.random.default_rng(seed)``."""
    import organoid_cli

    a, b, ptr, verts = organoid_cli.spherical_shell(n_cells, v_lumen=v_lumen)
    rng = np.random.default_rng(seed)
    a = a + sigma * rng.standard_normal(a.shape)
    b = b + sigma * rng.standard_normal(b.shape)
    return a, b, ptr, verts


def aliased_rings(tissue):
    """A Tissue's rings as its faces see them: vertices through ``alias`` (rosettes),
    consecutive repeats dropped."""
    out = []
    for c in range(tissue.n_cells):
        r = [int(tissue.alias[v]) for v in tissue.rings[c, : tissue.n_sides[c]]]
        r = [v for i, v in enumerate(r) if v != r[i - 1]] if len(r) > 1 else r
        out.append(np.asarray(r))
    return out


def volume_identity_error(tissue):
    """|sum_c V_c + V_lumen - V(basal)| / V(basal): the package's cell and lumen volumes
    against the volume inside the basal surface computed here (:func:`enclosed_volume`)."""
    from organoid_cli.model.tissue import cell_volumes

    vols, lumen = cell_volumes(tissue)
    v_basal = enclosed_volume(tissue.pos[tissue.n_verts:], aliased_rings(tissue))
    return abs(vols.sum() + lumen - v_basal) / abs(v_basal)


def central_differences(tissue, value, coords, h):
    """Central differences (value(+h) - value(-h)) / 2h of ``value(tissue)`` along the
    flat coordinates ``coords`` of ``tissue.pos``; the positions are restored."""
    x0 = tissue.pos.copy()
    out = np.empty(len(coords))
    try:
        for q, k in enumerate(coords):
            vals = []
            for sign in (1.0, -1.0):
                tissue.pos[:] = x0
                tissue.pos.flat[k] += sign * h
                vals.append(value(tissue))
            out[q] = (vals[0] - vals[1]) / (2 * h)
    finally:
        tissue.pos[:] = x0
    return out


def sides_balance(n_sides):
    """sum_n (6 - n) count_n; 12 on a closed shell of 3-fold vertices."""
    return int(np.sum(6 - np.asarray(n_sides, dtype=np.int64)))


def invoke_cli(*args):
    """Run the organoid CLI in-process with ``args`` (each made a str); stderr kept apart
    from stdout where click allows it (click < 8.2 mixes them unless told not to)."""
    from typer.testing import CliRunner

    from organoid_cli.cli.app import app

    try:
        runner = CliRunner(mix_stderr=False)
    except TypeError:
        runner = CliRunner()
    return runner.invoke(app, [str(a) for a in args])


#: modules whose tests share session fixtures: one xdist group, so the fixture runs are
#: simulated once (make test runs pytest-xdist with --dist loadgroup)
SHARED_FIXTURE_GROUPS = {"test_plot_diagrams": "plot_results", "test_plot_render": "plot_results",
                         "test_report": "plot_results", "test_plot_cell_shape": "plot_results",
                         "test_snapshot_labels": "plot_results", "test_plot_sequence": "plot_results",
                         "test_catalog_table": "plot_results",
                         "test_plot_growth": "growing_results", "test_growth_io": "growing_results"}


def pytest_addoption(parser):
    parser.addoption("--cluster", action="store_true",
                     help="run the tests marked cluster (tests/campaign/test_cluster.py); they need the one-node SLURM "
                          "of tests/slurm_sandbox.sh: use make cluster-test")


def pytest_sessionstart(session):
    """Compile the kernels once, in a helper process, before any test runs
    (organoid_cli.model.warmup; the controller only, not each xdist worker): the test processes
    then load them from the cache, and no test sees the helper's message."""
    if not hasattr(session.config, "workerinput"):
        from organoid_cli.model.warmup import ensure_warm

        ensure_warm()


def pytest_collection_modifyitems(config, items):
    """Keep each test module on one xdist worker (its module fixtures are built once), and
    the modules of SHARED_FIXTURE_GROUPS together.  Without ``--cluster`` the tests marked
    cluster are deselected (make test); make cluster-test runs them."""
    if not config.getoption("--cluster"):
        cluster = [item for item in items if item.get_closest_marker("cluster")]
        if cluster:
            config.hook.pytest_deselected(items=cluster)
            items[:] = [item for item in items if not item.get_closest_marker("cluster")]
    for item in items:
        module = item.module.__name__.rsplit(".", 1)[-1]
        item.add_marker(pytest.mark.xdist_group(SHARED_FIXTURE_GROUPS.get(module, module)))


@pytest.fixture(scope="session", autouse=True)
def isolated_thomson_cache(tmp_path_factory):
    """Every test (and every ``organoid`` subprocess it starts, which inherits the
    environment) reads and writes the Thomson cache in a directory of this session, never
    the user's ~/.cache/organoid: a stale or foreign cache file cannot change a result,
    and the tests leave nothing behind."""
    old = os.environ.get("ORGANOID_CACHE")
    os.environ["ORGANOID_CACHE"] = str(tmp_path_factory.mktemp("organoid_cache"))
    yield os.environ["ORGANOID_CACHE"]
    if old is None:
        os.environ.pop("ORGANOID_CACHE", None)
    else:
        os.environ["ORGANOID_CACHE"] = old


@pytest.fixture(scope="session")
def geom():
    """Namespace of independent geometry helpers (see module docstring)."""
    return SimpleNamespace(
        rings_from_csr=_rings_from_csr,
        enclosed_volume=enclosed_volume,
        cell_volumes_independent=cell_volumes_independent,
        fan_area=fan_area,
        perturbed_shell=perturbed_shell,
        sides_balance=sides_balance,
        aliased_rings=aliased_rings,
        volume_identity_error=volume_identity_error,
        central_differences=central_differences,
    )


@pytest.fixture(scope="session")
def plot_results_raw(tmp_path_factory):
    """A small results directory of finished runs, not analysed (tests/plot_fixtures.py;
    for the 'analysis missing' errors).  Tests must not change it."""
    from plot_fixtures import build_results

    return build_results(tmp_path_factory.mktemp("plot_results_raw") / "res")


@pytest.fixture(scope="session")
def plot_results(tmp_path_factory, plot_results_raw):
    """The same runs copied, then analysed and classified (tests/plot_fixtures.py)."""
    from plot_fixtures import analyse_results

    out = tmp_path_factory.mktemp("plot_results") / "res"
    shutil.copytree(plot_results_raw, out)
    return analyse_results(out)


@pytest.fixture(scope="session")
def growing_results(tmp_path_factory):
    """A small results directory of growing runs whose snapshots have different cell
    counts, not analysed (tests/plot_fixtures.py, GROWING).  Tests must not change it:
    copy it to analyse it."""
    from plot_fixtures import build_growing

    return build_growing(tmp_path_factory.mktemp("growing_results") / "res")
