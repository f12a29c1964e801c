"""bench/t1_collapse_cost.py: the energy cost of a T1 under the two collapse readings, on
the N_c = 100 initial shell (rescaled lumen, alpha = beta = 1.2)."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from organoid_cli import Tissue
from organoid_cli.initial import spherical_shell
from organoid_cli.protocol import rescaled_lumen_volume

SPEC = importlib.util.spec_from_file_location(
    "t1_collapse_cost", Path(__file__).resolve().parent.parent / "bench" / "t1_collapse_cost.py")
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
