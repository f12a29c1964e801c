"""bench/t1_collapse_cost.py: the energy cost of a T1 under the two collapse readings, on
the N_c = 100 initial shell (rescaled lumen, alpha = beta = 1.2)."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from organoid_cli import Tissue
from organoid_cli.model.initial import spherical_shell
from organoid_cli.model.protocol import rescaled_lumen_volume

SPEC = importlib.util.spec_from_file_location(
    "t1_collapse_cost", Path(__file__).resolve().parents[2] / "bench" / "t1_collapse_cost.py")
t1_collapse_cost = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(t1_collapse_cost)


def test_collapse_costs_of_the_two_readings():
    """20 junctions (seed 2): with both pairs collapsed the swap changes the energy only
    through the vertex-mean centre (at most 2 % of what the collapse cost); with the
    apical pair only the swap itself is expensive (the basal polygons cross); collapsing
    the apical pair alone costs less than collapsing both (measured: for every junction
    here); the shell is left untouched."""
    v = rescaled_lumen_volume(100)
    tis = Tissue.from_csr(*spherical_shell(100, v_lumen=v))
    pos = tis.pos.copy()
    picks = np.random.default_rng(2).choice(tis.n_junctions, 20, replace=False)
    costs = t1_collapse_cost.collapse_costs(tis, 1.2, 1.2, picks, v_lumen=v)
    both, apical = costs["both"], costs["apical"]
    assert both.shape == apical.shape and len(both) >= 15
    assert np.all(np.abs(both[:, 1]) <= 0.02 * both[:, 0])
    assert np.all(apical[:, 0] > 0) and np.all(both[:, 0] > apical[:, 0])
    assert np.median(apical[:, 1]) > 20 * np.median(np.abs(both[:, 1]))
    assert np.array_equal(tis.pos, pos)


def test_follow_one_t1_under_each_reading():
    """follow_t1 on the N_c = 100 initial shell, its longest flippable junction: with both
    pairs collapsed the fresh junction starts at the split length in both layers; with
    the apical pair only its basal edge starts at its old length; the run leaves the
    tissue given untouched."""
    v = rescaled_lumen_volume(100)
    tis = Tissue.from_csr(*spherical_shell(100, v_lumen=v))
    pos = tis.pos.copy()
    from organoid_cli.model.rearrange import junction_lengths

    nv = tis.n_verts
    for e in np.argsort(junction_lengths(tis))[::-1]:
        got = {c: t1_collapse_cost.follow_t1(tis, 1.2, 1.2, int(e), c, steps=40, every=20, v_lumen=v)
               for c in ("both", "apical")}
        if all(g is not None for g in got.values()):
            break
    j, k = (int(x) for x in tis.junctions[e, :2])
    lb0 = np.linalg.norm(tis.pos[j + nv] - tis.pos[k + nv])
    for c, (passive, lengths) in got.items():
        assert len(lengths) == 2 and passive >= 0
    (la, lb) = got["both"][1][0]
    assert la < 0.05 and lb < 0.05  # 20 steps after a split of 5e-4
    (la, lb) = got["apical"][1][0]
    assert la < 0.05 and lb > 0.5 * lb0
    assert np.array_equal(tis.pos, pos)
