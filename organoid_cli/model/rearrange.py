"""Cell rearrangements on a Tissue: T1 swaps and junction lengths (compiled in ``kernels.t1``)."""
from __future__ import annotations

import numpy as np

from ..kernels import t1 as kt
from ..kernels.params import LENGTHS
from .tissue import Tissue

T1_REASONS = {
    kt.T1_OK: "ok",
    kt.T1_FORBIDDEN_SIDES: "a cell that would lose a side has 3 sides",
    kt.T1_TOO_MANY_SIDES: "a cell that would gain a side is at the ring capacity",
    kt.T1_BAD_TOPOLOGY: "the junction's neighbourhood is not 3-fold",
    kt.T1_IN_ROSETTE: "the junction or one of its four cells is in a rosette",
}


def junction_lengths(tissue: Tissue, measure: str = "mean") -> np.ndarray:
    """Length of every junction (E,) in V_cell^(1/3) by ``measure`` (t1.length): "mean",
    l = (l_apical + l_basal)/2; "midplane", the edge between the midplane vertices
    (a + b)/2; "apical", l_apical; "min", min(l_apical, l_basal)."""
    out = np.empty(tissue.n_junctions)
    kt.junction_lengths(tissue.pos, tissue.n_verts, tissue.junctions, tissue.n_junctions, out, LENGTHS[measure])
    return out


def t1(tissue: Tissue, e: int, separation: float | None = None) -> int:
    """T1 swap of junction e in place; returns a T1 status code (kt.T1_OK on success).

    With ``separation`` the new junction's vertex pairs are placed by
    :func:`kernels.t1.split_pair` (centred, ``separation`` apart, perpendicular to
    the apico-basal axis); without it positions are left unchanged.
    """
    cells = np.zeros(4, dtype=np.int32)
    status = kt.t1_swap(tissue.rings, tissue.n_sides, tissue.junctions, tissue.n_junctions, e, cells)
    if status == kt.T1_OK:
        tissue.topology_changed()
    if status == kt.T1_OK and separation is not None:
        j, k = tissue.junctions[e, 0], tissue.junctions[e, 1]
        L, R = int(cells[0]), int(cells[1])
        # j is the vertex kept by L; junction rows are stored with j < k, so find which
        if kt.ring_position(tissue.rings, tissue.n_sides, L, j) < 0:
            j, k = k, j
        kt.split_pair(tissue.pos, tissue.n_verts, tissue.rings, tissue.n_sides, j, k, L, R,
                      float(separation), np.zeros((4, 3)))
    return int(status)


def resolve_short_junctions(tissue: Tissue, min_length: float, max_passes: int = 1000) -> int:
    """Flip junctions shorter than ``min_length`` (shortest first) until none is left
    that can be flipped (a flip refused by :func:`t1`, e.g. next to a triangle, is
    skipped and the junction left as it is).

    Used on the initial shell (MODEL.md "Time-step stability": a nearly vanishing dual
    edge sets a tiny stable dt; resolve it by a T1 rather than shrinking dt).  The new
    junction gets length 2 * ``min_length``, well clear of the threshold.  Returns the number of swaps made.
    """
    flips = 0
    refused: set[int] = set()
    for _ in range(max_passes):
        lengths = junction_lengths(tissue)
        order = np.argsort(lengths)
        e = next((int(q) for q in order if lengths[q] < min_length and int(q) not in refused), None)
        if e is None:
            return flips
        if t1(tissue, e, separation=2.0 * min_length) == kt.T1_OK:
            flips += 1
        else:
            refused.add(e)
    raise RuntimeError(f"short junctions not resolved after {max_passes} passes")
