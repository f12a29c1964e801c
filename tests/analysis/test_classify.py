"""Morphology labels on shapes built by hand from a perfect shell, whose answer is known:
a sphere, a cup (a cap reflected into the lumen), a shell with one bud, one with three
long fingers, a cup with a bud (hybrid), a flagged shape (non-physical)."""
import numpy as np
import pytest

from organoid_cli import spherical_shell
from organoid_cli.analysis.classify import THRESHOLDS, Thresholds, classify_shape, invaginations, protrusions
from organoid_cli.analysis.shape import midplane, observe
from organoid_cli.analysis.neighbours import cell_adjacency
from organoid_cli.analysis.runs import load_thresholds
from organoid_cli.model.spec import SpecError

N_CELLS = 300


@pytest.fixture(scope="module")
def shell():
    return spherical_shell(N_CELLS, v_lumen=100.0, seed=0)


def bumped(shell, directions, amplitude, width):
    """Scale every vertex radially by 1 + A sum_u exp(-theta_u^2 / (2 w^2)) (theta_u: angle to u)."""
    apical, basal, ptr, verts = shell
    out = []
    for layer in (apical, basal):
        r = np.linalg.norm(layer, axis=1, keepdims=True)
        unit = layer / r
        factor = 1.0
        for u in directions:
            u = np.asarray(u, float) / np.linalg.norm(u)
            theta = np.arccos(np.clip(unit @ u, -1, 1))
            factor = factor + amplitude * np.exp(-theta ** 2 / (2 * width ** 2))
        out.append(layer * (factor if np.ndim(factor) == 0 else factor[:, None]))
    return out[0], out[1], ptr, verts


def cupped(shell, depth_fraction=0.45, axis=(0, 0, 1)):
    """A cup: the midplane cap beyond the plane m.u = d reflected into the lumen, each
    cell keeping its thickness with the basal side towards the outside (the reflection
    alone would turn the cells inside out)."""
    apical, basal, ptr, verts = shell
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    mid, half = 0.5 * (apical + basal), 0.5 * (basal - apical)
    d = np.linalg.norm(mid, axis=1).mean() * (1 - depth_fraction)
    beyond = mid @ u > d
    mirror = lambda x: x - 2 * (x @ u)[:, None] * u
    mid[beyond] = mid[beyond] - 2 * (mid[beyond] @ u - d)[:, None] * u
    half[beyond] = -mirror(half[beyond])
    return mid - half, mid + half, ptr, verts


def label(shape, nonphysical=False, thresholds=THRESHOLDS):
    apical, basal, ptr, verts = shape
    o = observe(apical, basal, ptr, verts)
    return classify_shape(o["cells"]["center"], o["cells"]["curvature"], o["cells"]["n_sides"],
                          cell_adjacency(ptr, verts), o["scalars"]["reduced_volume"],
                          o["scalars"]["midplane_volume"], midplane(apical, basal), nonphysical, thresholds)


def test_perfect_shell_is_spherical(shell):
    res = label(shell)
    assert res["label"] == "spherical"
    f = res["features"]
    assert f["n_invaginations"] == 0 and f["n_protrusions"] == 0
    assert f["hull_volume_ratio"] == pytest.approx(1.0, abs=1e-3)  # convex up to the fan centres
    assert f["reduced_volume"] > 0.99


def test_cup_is_a_stomatocyte(shell):
    res = label(cupped(shell))
    assert res["label"] == "stomatocyte", res["reason"]
    f = res["features"]
    assert f["n_invaginations"] == 1 and f["invagination_fraction"] > 0.05
    assert f["hull_volume_ratio"] < 0.95
    inside = res["cells"]["in_invagination"]
    centers = observe(*cupped(shell))["cells"]["center"]
    assert centers[inside][:, 2].mean() > 0.0  # the invagination is the reflected cap (+z)


def test_one_bud_is_budded_and_three_fingers_are_branched(shell):
    bud = label(bumped(shell, [(0, 0, 1)], amplitude=0.35, width=0.3))
    assert bud["label"] == "budded", bud["reason"]
    assert bud["features"]["n_buds"] >= 1 and bud["features"]["n_branches"] == 0
    peaks = bud["cells"]["protrusion_peaks"]
    centers = observe(*bumped(shell, [(0, 0, 1)], 0.35, 0.3))["cells"]["center"]
    assert (centers[peaks[0]] / np.linalg.norm(centers[peaks[0]]))[2] > 0.95  # the peak is the bump

    fingers = [(0, 0, 1), (np.sin(2.1), 0, np.cos(2.1)), (np.sin(2.1) * np.cos(2.1), np.sin(2.1) * np.sin(2.1),
                                                          np.cos(2.1))]
    branched = label(bumped(shell, fingers, amplitude=1.2, width=0.28))
    assert branched["label"] == "branched", branched["reason"]
    assert branched["features"]["n_branches"] >= 3
    assert branched["features"]["reduced_volume"] < bud["features"]["reduced_volume"]


def test_cup_with_a_bud_is_hybrid_and_flags_win(shell):
    apical, basal, ptr, verts = cupped(shell)
    shape = bumped((apical, basal, ptr, verts), [(1, 0, -0.3)], amplitude=0.6, width=0.3)
    res = label(shape)
    assert res["label"] == "hybrid" and "invagination" in res["reason"] and "protrusion" in res["reason"]
    assert label(shell, nonphysical=True)["label"] == "non-physical"


def test_small_bumps_leave_a_sphere_spherical_and_thresholds_move_the_line(shell):
    small = bumped(shell, [(0, 0, 1)], amplitude=0.08, width=0.3)
    assert label(small)["label"] == "spherical"
    strict = Thresholds(bud_prominence=0.02)
    assert label(small, thresholds=strict)["label"] == "budded"
    prominence = label(small, thresholds=strict)["features"]["max_prominence"]
    assert 0.02 < prominence < THRESHOLDS.bud_prominence


def test_invagination_regions_are_connected_components():
    import scipy.sparse as sp

    # a path graph 0-1-2-3-4-5-6-7-8-9: cells 1, 2, 3 and 6, 7, 8, 9 negative
    n = 10
    rows = np.arange(n - 1)
    adj = sp.coo_matrix((np.ones(n - 1), (rows, rows + 1)), shape=(n, n))
    adj = (adj + adj.T).tocsr()
    c = np.ones(n)
    c[[1, 2, 3, 6, 7, 8, 9]] = -1
    regions = invaginations(c, adj, Thresholds(invagination_min_cells=0.3))
    assert [list(r) for r in regions] == [[6, 7, 8, 9], [1, 2, 3]]
    assert [list(r) for r in invaginations(c, adj, Thresholds(invagination_min_cells=0.35))] == [[6, 7, 8, 9]]


def test_protrusion_prominence_is_the_drop_to_the_saddle():
    """Cells on a path graph placed on a half circle at chosen distances from the origin;
    after centring, each non-global maximum's prominence must equal its height minus the
    highest saddle on a path to a higher cell (brute force on the path)."""
    import scipy.sparse as sp

    r = np.array([0.5, 1.5, 3.0, 1.5, 1.0, 1.5, 2.0, 1.2, 0.4, 1.8, 0.9])
    n = len(r)
    rows = np.arange(n - 1)
    adj = sp.coo_matrix((np.ones(n - 1), (rows, rows + 1)), shape=(n, n))
    adj = (adj + adj.T).tocsr()
    angles = np.linspace(0, np.pi, n)
    centers = np.stack([r * np.cos(angles), r * np.sin(angles), np.zeros(n)], axis=1)
    dist = np.linalg.norm(centers - centers.mean(axis=0), axis=1)
    found = protrusions(centers, adj, r_eq=1.0, global_min=np.inf, thresholds=Thresholds(bud_prominence=1e-3))
    local_max = [i for i in range(n) if all(dist[i] > dist[j] for j in (i - 1, i + 1) if 0 <= j < n)]
    top = int(np.argmax(dist))
    assert sorted(p["peak"] for p in found) == sorted(i for i in local_max if i != top)
    for p in found:
        peak = p["peak"]
        saddle = max(dist[min(peak, h):max(peak, h) + 1].min() for h in np.flatnonzero(dist > dist[peak]))
        assert p["prominence"] == pytest.approx(dist[peak] - saddle)


def test_thresholds_load_from_yaml_and_refuse_unknown_names(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_text("classify:\n  spherical_min_v: 0.97\n  bud_prominence: 0.2\n")
    t = load_thresholds(path, ["branch_aspect=0.8"])
    assert (t.spherical_min_v, t.bud_prominence, t.branch_aspect) == (0.97, 0.2, 0.8)
    assert t.invagination_curvature == THRESHOLDS.invagination_curvature
    with pytest.raises(SpecError, match="thresholds: .*spherical_max"):
        load_thresholds(None, ["spherical_max=1"])
    with pytest.raises(SpecError, match="spherical_min_v"):
        load_thresholds(None, ["spherical_min_v=2"])
