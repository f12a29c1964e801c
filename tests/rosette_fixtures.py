"""A rosette resolved on copies, for the tests of the force-decided resolution
(tests/model/test_t1.py, both pairs collapsed; tests/model/test_t1_collapse.py, the
apical pair only): what ``kernels.rosettes.rosette_decision`` weighs, computed the plain
way so that its decision can be checked."""
from __future__ import annotations

import numpy as np

from organoid_cli import Tissue, check_invariants
from organoid_cli.kernels import rosettes as kr
from organoid_cli.kernels import t1 as kt


def resolved_copy(integ, split, revert):
    """The integrator's tissue with its one rosette split by ``split`` (after the reverse
    swap when ``revert``), on copies; the tissue's collapse rule decides which pairs are
    split.  Returns (tissue, j, k, the junction's two cells)."""
    t = integ.tissue
    tis = Tissue(t.pos.copy(), t.rings.copy(), t.n_sides.copy(), t.junctions.copy(), t.v0_cell.copy(),
                 t.alias.copy(), t.in_rosette.copy(), t.face_centre, t.collapse)
    cell_ros, ros_e, ros_cells, ros_t = (integ.cell_ros.copy(), integ.ros_e.copy(), integ.ros_cells.copy(),
                                         integ.ros_t.copy())
    counts, prev = integ.counts.copy(), integ.prev_len.copy()
    if revert:
        assert kr.revert_rosette(tis.rings, tis.n_sides, tis.junctions, ros_e, ros_cells, 0,
                                 np.zeros(4, dtype=np.int32)) == kt.T1_OK
    e = int(ros_e[0])
    kr.resolve_rosette(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.alias, tis.in_rosette,
                       cell_ros, ros_e, ros_cells, ros_t, counts, 0, split, np.zeros((4, 3)), prev, 0.0,
                       tis.collapses_basal)
    tis.topology_changed()
    check_invariants(tis, check_volumes=False)
    j, k = (int(x) for x in tis.junctions[e, :2])
    return tis, j, k, frozenset(tis.junctions[e, 2:4].tolist())
