"""The Tissue: vertex positions and topology as flat arrays, plus the invariant check.

Conventions (MODEL.md "Mesh"): two vertex layers with identical topology; apical vertex
j (inner, lumen side) and basal vertex j (outer) are rows j and V + j of ``pos``.  A cell
is a ring of vertex indices, counter-clockwise seen from outside.  A junction is one
edge (j, k) of the network, i.e. one lateral quad (a_j, a_k, b_k, b_j) shared by the two
cells on either side.  Rings live in a fixed-stride (Nc, MAX_SIDES) array so that T1
transitions and divisions can rewrite them in place.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..kernels import faces as kf
from ..kernels import mechanics as mk

#: largest number of sides a cell may have (T1 swaps grow cells one side at a time)
MAX_SIDES = 16


class TissueInvariantError(RuntimeError):
    """The tissue arrays violate a mesh invariant; the message lists every violation."""


@dataclass
class Tissue:
    """Positions + topology of an organoid shell (structure of arrays).

    pos        (2V, 3) float64  apical rows 0..V-1, basal rows V..2V-1 [V_cell^(1/3)]
    rings      (Nc, MAX_SIDES) int32  apical vertex indices, CCW seen from outside
    n_sides    (Nc,) int32
    junctions  (E, 4) int32  (j, k, left, right): ``left`` has j -> k in its ring
    v0_cell    (Nc,) float64  preferred cell volumes [V_cell]
    alias      (V,) int32  representative of each vertex: itself, or j for the partner k
               of a junction (j, k) collapsed into a rosette while the rosette lasts (in
               both layers, or in the apical layer only when ``collapse`` is "apical")
    in_rosette (E,) int8  nonzero for a junction collapsed into a rosette (its quad is left out):
                          1 begun by an active T1, 2 by a passive one (kernels.params.ROSETTE_*)
    face_centre  the fan centre of every face (model.face_centre, MODEL.md "Mesh"):
               "vertex_mean" (1/n) sum_i p_i or "perimeter" sum_i l_i (p_i + p_{i+1}) / (2L);
               energy, gradient and volumes (:func:`cell_volumes`) use it
    collapse   what a rosette merges (t1.collapse, MODEL.md "T1 transitions"): "both"
               vertex pairs (the junction's quad left out) or the "apical" pair only
               (the basal pair stays apart; the quad becomes the triangle (a_j, b_k, b_j))
    """

    pos: np.ndarray
    rings: np.ndarray
    n_sides: np.ndarray
    junctions: np.ndarray
    v0_cell: np.ndarray
    alias: np.ndarray = None
    in_rosette: np.ndarray = None
    face_centre: str = "vertex_mean"
    collapse: str = "both"
    scratch: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self):
        if self.alias is None:
            self.alias = np.arange(self.pos.shape[0] // 2, dtype=np.int32)
        if self.in_rosette is None:
            self.in_rosette = np.zeros(self.junctions.shape[0], dtype=np.int8)
        if self.face_centre not in kf.CENTRE_CODES:
            raise ValueError(f"face_centre: '{self.face_centre}' is not one of {', '.join(kf.CENTRE_CODES)}")
        if self.collapse not in ("both", "apical"):
            raise ValueError(f"collapse: '{self.collapse}' is not one of both, apical")

    @property
    def collapses_basal(self) -> bool:
        """Whether a rosette merges the basal pair too (``collapse`` "both"): the kernels' flag."""
        return self.collapse == "both"

    @property
    def n_verts(self) -> int:
        return self.pos.shape[0] // 2

    @property
    def n_cells(self) -> int:
        return self.n_sides.shape[0]

    @property
    def n_junctions(self) -> int:
        return self.junctions.shape[0]

    @property
    def apical(self) -> np.ndarray:
        return self.pos[: self.n_verts]

    @property
    def basal(self) -> np.ndarray:
        return self.pos[self.n_verts:]

    @classmethod
    def from_csr(cls, apical, basal, cell_ptr, cell_verts, v0_cell=1.0, face_centre="vertex_mean") -> "Tissue":
        """Build from the public CSR layout (apical (V,3), basal (V,3), cell_ptr, cell_verts)."""
        apical = np.asarray(apical, dtype=np.float64)
        basal = np.asarray(basal, dtype=np.float64)
        if apical.shape != basal.shape or apical.ndim != 2 or apical.shape[1] != 3:
            raise ValueError("apical and basal must both have shape (V, 3)")
        cell_ptr = np.asarray(cell_ptr, dtype=np.int64)
        cell_verts = np.asarray(cell_verts, dtype=np.int64)
        n_cells = cell_ptr.shape[0] - 1
        sides = np.diff(cell_ptr)
        if sides.size and (sides.min() < 3 or sides.max() > MAX_SIDES):
            raise ValueError(f"cells must have 3..{MAX_SIDES} sides (found {sides.min()}..{sides.max()})")
        if cell_verts.size and (cell_verts.min() < 0 or cell_verts.max() >= apical.shape[0]):
            raise ValueError("cell_verts refers to a vertex that does not exist")
        rings = np.full((n_cells, MAX_SIDES), -1, dtype=np.int32)
        for c in range(n_cells):
            rings[c, : sides[c]] = cell_verts[cell_ptr[c]: cell_ptr[c + 1]]
        n_sides = sides.astype(np.int32)
        pos = np.ascontiguousarray(np.vstack([apical, basal]))
        v0 = np.broadcast_to(np.asarray(v0_cell, dtype=np.float64), (n_cells,)).copy()
        return cls(pos, rings, n_sides, build_junctions(rings, n_sides), v0, face_centre=face_centre)

    def to_csr(self):
        """(apical, basal, cell_ptr, cell_verts) copies in the public layout (int64)."""
        cell_ptr = np.zeros(self.n_cells + 1, dtype=np.int64)
        np.cumsum(self.n_sides, out=cell_ptr[1:])
        cell_verts = np.concatenate(
            [self.rings[c, : self.n_sides[c]] for c in range(self.n_cells)]
        ).astype(np.int64)
        return self.apical.copy(), self.basal.copy(), cell_ptr, cell_verts

    def buffers(self) -> dict:
        """Kernel scratch and the face list, allocated once per tissue size.

        The face list (``fptr``, ``fidx``, ``fown``; see ``kernels.mechanics``) is derived
        from rings and junctions: call :meth:`topology_changed` after editing them.
        """
        key = (self.pos.shape[0], self.n_cells, self.n_junctions)
        if self.scratch.get("key") != key:
            n_faces = 2 * self.n_cells + self.n_junctions
            n_corners = 8 * self.n_junctions
            self.scratch.clear()
            self.scratch.update(
                key=key,
                fptr=np.zeros(n_faces + 1, dtype=np.uint64),
                fidx=np.zeros(n_corners, dtype=np.uint64),
                fown=np.zeros((n_faces, 2), dtype=np.uint64),
                batches=kf.new_face_batches(n_faces, n_corners, self.n_cells, self.pos.shape[0]),
                grad=np.zeros_like(self.pos),
                cell_vol=np.zeros(self.n_cells),
                terms=np.zeros(mk.N_TERMS),
                faces_stale=True,
            )
        if self.scratch["faces_stale"]:
            b = self.scratch
            b["n_faces"] = kf.build_faces(self.n_verts, self.rings, self.n_sides, self.junctions,
                                          self.n_junctions, self.alias, self.in_rosette,
                                          b["fptr"], b["fidx"], b["fown"], self.collapses_basal)
            kf.build_face_batches(self.n_cells, b["n_faces"], b["fptr"], b["fidx"], b["fown"], self.in_rosette,
                                  self.collapses_basal, b["batches"])
            b["faces_stale"] = False
        self.scratch["batches"].meta[kf.META_CENTRE] = kf.CENTRE_CODES[self.face_centre]
        return self.scratch

    def topology_changed(self) -> None:
        """Mark the derived face list stale after rings / junctions were edited."""
        if self.scratch:
            self.scratch["faces_stale"] = True


def build_junctions(rings: np.ndarray, n_sides: np.ndarray) -> np.ndarray:
    """Junction table (E, 4) int32 of (j, k, left, right) from the rings.

    Each undirected edge appears once with j < k; ``left`` is the cell whose ring runs
    j -> k.  Raises TissueInvariantError when a directed edge occurs twice or has no
    reverse (the rings do not form a closed, consistently oriented surface).
    """
    owner: dict[tuple[int, int], int] = {}
    for c in range(n_sides.shape[0]):
        ns = int(n_sides[c])
        for i in range(ns):
            a = int(rings[c, i])
            b = int(rings[c, (i + 1) % ns])
            if (a, b) in owner:
                raise TissueInvariantError(f"directed edge {a}->{b} occurs in cells {owner[(a, b)]} and {c}")
            owner[(a, b)] = c
    out = []
    for (a, b), c in owner.items():
        if a < b:
            r = owner.get((b, a))
            if r is None:
                raise TissueInvariantError(f"edge {a}->{b} of cell {c} has no reverse: the surface is not closed")
            out.append((a, b, c, r))
        elif (b, a) not in owner:
            raise TissueInvariantError(f"edge {a}->{b} of cell {c} has no reverse: the surface is not closed")
    out.sort()
    return np.asarray(out, dtype=np.int32).reshape(-1, 4)


def cell_volumes(tissue: Tissue) -> tuple[np.ndarray, float]:
    """(cell volumes (Nc,), lumen volume) by the divergence theorem on the fan triangles."""
    b = tissue.buffers()
    lumen = mk.face_volumes(tissue.pos, tissue.n_cells, b["batches"], b["cell_vol"])
    return b["cell_vol"].copy(), float(lumen)


def check_invariants(tissue: Tissue, *, check_volumes: bool = True) -> None:
    """Raise TissueInvariantError listing every violated mesh invariant.

    Checks: rings closed (3..MAX_SIDES distinct vertices, unused slots -1); every directed
    edge once and its reverse once (each junction shared by exactly two cells, consistent
    orientation); the junction table matches the rings; every vertex 3-fold (in exactly
    three rings, three junctions); Euler characteristic V - E + F = 2; outward
    orientation (positive lumen volume and positive volume inside the basal surface);
    positive cell volumes.
    """
    problems: list[str] = []
    nv, nc = tissue.n_verts, tissue.n_cells
    rings, ns = tissue.rings, tissue.n_sides
    if tissue.pos.shape != (2 * nv, 3) or not np.all(np.isfinite(tissue.pos)):
        problems.append("positions are not a finite (2V, 3) array")
    for c in range(nc):
        n = int(ns[c])
        if n < 3 or n > MAX_SIDES:
            problems.append(f"cell {c} has {n} sides")
            continue
        ring = rings[c, :n]
        if np.any(ring < 0) or np.any(ring >= nv):
            problems.append(f"cell {c} ring refers to missing vertices")
        if len(set(ring.tolist())) != n:
            problems.append(f"cell {c} ring repeats a vertex")
        if np.any(rings[c, n:] != -1):
            problems.append(f"cell {c} has stale entries past its ring")
    if problems:
        raise TissueInvariantError("; ".join(problems))
    try:
        junc = build_junctions(rings, ns)
    except TissueInvariantError as err:
        raise TissueInvariantError(str(err)) from None
    mine = np.asarray(sorted(map(tuple, tissue.junctions.tolist())), dtype=np.int32).reshape(-1, 4)
    if mine.shape != junc.shape or np.any(mine != junc):
        problems.append("junction table does not match the rings")
    counts = np.bincount(np.concatenate([rings[c, : ns[c]] for c in range(nc)]), minlength=nv)
    bad = np.flatnonzero(counts != 3)
    if bad.size:
        problems.append(f"{bad.size} vertices are not 3-fold (e.g. vertex {bad[0]} in {counts[bad[0]]} cells)")
    deg = np.bincount(junc[:, :2].ravel(), minlength=nv)
    if np.any(deg != 3):
        problems.append("some vertices do not have three junctions")
    euler = nv - junc.shape[0] + nc
    if euler != 2:
        problems.append(f"Euler characteristic V - E + F = {euler}, expected 2")
    if check_volumes and not problems:
        tissue.topology_changed()  # never trust a face list cached from the arrays under test
        vols, lumen = cell_volumes(tissue)
        if lumen <= 0.0 or vols.sum() + lumen <= 0.0:
            problems.append("surfaces are oriented inward (non-positive enclosed volume)")
        neg = np.flatnonzero(vols <= 0.0)
        if neg.size:
            problems.append(f"{neg.size} cells have non-positive volume (e.g. cell {neg[0]}: {vols[neg[0]]:.3g})")
    if problems:
        raise TissueInvariantError("; ".join(problems))
