"""Morphology labels: spherical, stomatocyte, budded, branched, hybrid, non-physical.

The paper classified its shapes by eye (Results, "Phase diagram"); this module does it
from features of the final shape, all computed on the cells (a cell is the point
halfway between its apical and basal face centroids):

* ``reduced_volume`` v of the midplane (1 for a sphere).
* **Invaginations**: connected regions (cell adjacency graph) of cells with negative
  truncated-cone curvature c < ``invagination_curvature`` (the tissue bends towards the
  lumen side), of at least ``invagination_min_cells`` cells (as a fraction of N_c).  A
  stomatocyte is a cup: one such region at the bottom of the cup.
* **Protrusions**: prominent maxima of the distance r of the cells from their centroid,
  found by topological persistence on the cell graph (cells added by decreasing r; a
  maximum is born with its cell and dies when its region merges with an older one at the
  saddle level r_s, its *prominence* being r_peak - r_s).  The global maximum never dies;
  its prominence is r_max - median(r), and when the shape has an invagination it must
  reach ``rim_prominence`` (in a cup the farthest cells are the rim, not a protrusion).  Prominences are in units of
  the radius R_eq = (3 V / 4 pi)^(1/3) of the sphere of the midplane volume V.  For each
  protrusion: its cells (the region at the saddle level), its length L (peak to the
  centroid of the region's boundary cells) and neck width W (twice the mean distance of
  the boundary cells from their centroid).  A protrusion is a *branch* when its
  prominence is at least ``branch_prominence`` and L / W at least ``branch_aspect``,
  else a *bud* when its prominence is at least ``bud_prominence``.
* ``hull_volume_ratio``: midplane volume / volume of the convex hull of the midplane.
* Where the 5- and 7-sided cells sit: their mean curvature relative to all cells, and
  the fraction of them inside protrusions.

Rules, in order (``THRESHOLDS`` are the defaults; ``Thresholds`` validates overrides):

1. non-physical: the shape self-overlaps or has non-physical cells (analysis/overlap.py);
2. no invagination and no protrusion: spherical if v >= ``spherical_min_v``, else
   hybrid (non-spherical but "devoid of any clear features", as the paper uses it);
3. invaginations and protrusions together, or more than one invagination: hybrid;
4. one invagination: stomatocyte;
5. at least ``branched_min_branches`` branches: branched; otherwise budded.
"""
from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

LABELS = ("spherical", "stomatocyte", "budded", "branched", "hybrid", "non-physical")


class Thresholds(BaseModel):
    """Every number the labels depend on, in one place (defaults: module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    spherical_min_v: float = Field(0.95, gt=0, le=1, description="spherical: reduced volume at least this")
    invagination_curvature: float = Field(
        0.0, description="cells with truncated-cone curvature c below this [1/V_cell^(1/3)] can form invaginations")
    invagination_min_cells: float = Field(
        0.03, gt=0, lt=1, description="an invagination has at least this fraction of the cells")
    bud_prominence: float = Field(0.15, gt=0, description="protrusion: prominence at least this x R_eq")
    branch_prominence: float = Field(0.5, gt=0, description="branch: prominence at least this x R_eq ...")
    branch_aspect: float = Field(0.6, gt=0, description="... and length / neck width at least this")
    branched_min_branches: int = Field(2, ge=1, description="branched: at least this many branches")
    rim_prominence: float = Field(
        0.3, gt=0, description="with an invagination, the global maximum (else the cup's rim) counts only "
                               "from this prominence x R_eq")


THRESHOLDS = Thresholds()


def _neighbours(adjacency, i: int) -> np.ndarray:
    return adjacency.indices[adjacency.indptr[i]:adjacency.indptr[i + 1]]


def invaginations(curvature: np.ndarray, adjacency, thresholds: Thresholds = THRESHOLDS) -> list[np.ndarray]:
    """Connected regions of cells with c < invagination_curvature, largest first, at
    least ``invagination_min_cells`` x N_c cells (and 3 cells) each."""
    from scipy.sparse.csgraph import connected_components

    n = len(curvature)
    inside = curvature < thresholds.invagination_curvature
    if not inside.any():
        return []
    idx = np.flatnonzero(inside)
    sub = adjacency[idx][:, idx]
    n_comp, comp = connected_components(sub, directed=False)
    regions = [idx[comp == k] for k in range(n_comp)]
    min_cells = max(3, int(np.ceil(thresholds.invagination_min_cells * n)))
    return sorted((r for r in regions if len(r) >= min_cells), key=len, reverse=True)


def _region_shape(cells: np.ndarray, peak: int, center: np.ndarray, adjacency) -> tuple[float, float]:
    """(length L, neck width W) of a protrusion region (module docstring)."""
    inside = np.zeros(len(center), bool)
    inside[cells] = True
    boundary = [i for i in cells if not inside[_neighbours(adjacency, i)].all()]
    if not boundary:
        return 0.0, float("inf")
    ring = center[boundary]
    mid = ring.mean(axis=0)
    width = 2.0 * float(np.linalg.norm(ring - mid, axis=1).mean())
    return float(np.linalg.norm(center[peak] - mid)), width


def protrusions(center: np.ndarray, adjacency, r_eq: float, global_min: float | None = None,
                thresholds: Thresholds = THRESHOLDS) -> list[dict[str, Any]]:
    """Prominent maxima of the distance from the centroid (module docstring), most
    prominent first.  The global maximum counts when r_max - median(r) is at least
    ``global_min`` x R_eq (default: bud_prominence; None in the call uses that).  Each: peak (cell), prominence (in R_eq), length, width, aspect
    (L / W, lengths in V_cell^(1/3)), cells (array), kind ("bud" or "branch")."""
    r = np.linalg.norm(center - center.mean(axis=0), axis=1)
    n = len(r)
    order = np.argsort(-r, kind="stable")
    parent = np.full(n, -1, dtype=np.int64)
    members: dict[int, list[int]] = {}
    peak_of: dict[int, int] = {}

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    found: list[tuple[int, float, np.ndarray]] = []  # (peak, prominence in length units, cells)
    for i in order:
        parent[i] = i
        roots = {find(j) for j in _neighbours(adjacency, i) if parent[j] >= 0}
        if not roots:
            members[i], peak_of[i] = [i], i
            continue
        roots_sorted = sorted(roots, key=lambda x: (-r[peak_of[x]], peak_of[x]))
        keep = roots_sorted[0]
        for other in roots_sorted[1:]:
            prominence = r[peak_of[other]] - r[i]
            if prominence >= thresholds.bud_prominence * r_eq:
                found.append((peak_of[other], prominence, np.array(sorted(members[other]))))
            parent[other] = keep
            members[keep].extend(members.pop(other))
        parent[i] = keep
        members[keep].append(i)
    top = int(order[0])
    level = float(np.median(r))
    prominence = r[top] - level
    if global_min is None:
        global_min = thresholds.bud_prominence
    if prominence >= global_min * r_eq:
        cells = _component_above(top, r, level, adjacency)
        found.append((top, prominence, cells))
    out = []
    for peak, prominence, cells in found:
        length, width = _region_shape(cells, peak, center, adjacency)
        aspect = length / width if width > 0 else float("inf")
        rel = prominence / r_eq
        kind = "branch" if rel >= thresholds.branch_prominence and aspect >= thresholds.branch_aspect else "bud"
        out.append(dict(peak=int(peak), prominence=float(rel), length=length, width=width, aspect=float(aspect),
                        cells=cells, kind=kind))
    return sorted(out, key=lambda p: -p["prominence"])


def _component_above(start: int, r: np.ndarray, level: float, adjacency) -> np.ndarray:
    """Cells connected to ``start`` through cells with r > level."""
    seen = {start}
    stack = [start]
    while stack:
        i = stack.pop()
        for j in _neighbours(adjacency, i):
            if j not in seen and r[j] > level:
                seen.add(int(j))
                stack.append(int(j))
    return np.array(sorted(seen))


def hull_volume_ratio(midplane_points: np.ndarray, midplane_volume: float) -> float:
    """Midplane volume / volume of its convex hull (1 for a convex shape)."""
    from scipy.spatial import ConvexHull

    return float(midplane_volume / ConvexHull(midplane_points).volume)


def classify_shape(center: np.ndarray, curvature: np.ndarray, n_sides: np.ndarray, adjacency,
                   reduced_volume: float, midplane_volume: float, midplane_points: np.ndarray,
                   nonphysical: bool = False, thresholds: Thresholds = THRESHOLDS) -> dict[str, Any]:
    """Label one shape; returns {"label", "reason", "features" (scalars), "cells" (arrays)}.

    Inputs per cell (N_c,): center (N_c, 3), truncated-cone curvature, number of sides;
    ``adjacency`` the cell graph (scipy sparse); v and V of the midplane; the midplane
    vertices (for the hull); ``nonphysical`` from the overlap check."""
    n = len(curvature)
    r_eq = float((3.0 * midplane_volume / (4.0 * np.pi)) ** (1.0 / 3.0))
    inv = invaginations(curvature, adjacency, thresholds)
    prot = protrusions(center, adjacency, r_eq, thresholds.rim_prominence if inv else thresholds.bud_prominence,
                       thresholds=thresholds)
    n_branch = sum(p["kind"] == "branch" for p in prot)
    n_bud = len(prot) - n_branch
    if nonphysical:
        label, reason = "non-physical", "self-overlapping or non-physical cells"
    elif not inv and not prot:
        if reduced_volume >= thresholds.spherical_min_v:
            label, reason = "spherical", f"v = {reduced_volume:.3f} >= {thresholds.spherical_min_v:g}, no features"
        else:
            label, reason = "hybrid", f"v = {reduced_volume:.3f} < {thresholds.spherical_min_v:g} but no invagination or protrusion"
    elif inv and prot:
        label, reason = "hybrid", f"{len(inv)} invagination(s) and {len(prot)} protrusion(s)"
    elif len(inv) > 1:
        label, reason = "hybrid", f"{len(inv)} invaginations"
    elif inv:
        label, reason = "stomatocyte", "one invagination, no protrusion"
    elif n_branch >= thresholds.branched_min_branches:
        label, reason = "branched", f"{n_branch} branches, {n_bud} buds"
    else:
        label, reason = "budded", f"{n_bud} bud(s), {n_branch} branch(es)"

    in_protrusion = np.zeros(n, bool)
    for p in prot:
        in_protrusion[p["cells"]] = True
    in_invagination = np.zeros(n, bool)
    for region in inv:
        in_invagination[region] = True
    features: dict[str, Any] = {
        "reduced_volume": float(reduced_volume),
        "r_eq": r_eq,
        "hull_volume_ratio": hull_volume_ratio(midplane_points, midplane_volume),
        "n_invaginations": len(inv),
        "invagination_cells": int(in_invagination.sum()),
        "invagination_fraction": float(in_invagination.mean()),
        "n_protrusions": len(prot),
        "n_buds": int(n_bud),
        "n_branches": int(n_branch),
        "max_prominence": max((p["prominence"] for p in prot), default=0.0),
        "max_aspect": max((p["aspect"] for p in prot), default=0.0),
        "negative_curvature_fraction": float(np.mean(curvature < 0.0)),
    }
    mean_c = float(curvature.mean())
    for gamma in (5, 7):
        sel = n_sides == gamma
        features[f"n{gamma}"] = int(sel.sum())
        features[f"c{gamma}_minus_mean"] = float(curvature[sel].mean() - mean_c) if sel.any() else 0.0
        features[f"n{gamma}_in_protrusions"] = float(in_protrusion[sel].mean()) if sel.any() else 0.0
    cells = {
        "in_protrusion": in_protrusion,
        "in_invagination": in_invagination,
        "protrusion_peaks": np.array([p["peak"] for p in prot], dtype=np.int64),
        "protrusion_prominence": np.array([p["prominence"] for p in prot]),
        "protrusion_aspect": np.array([p["aspect"] for p in prot]),
        "protrusion_is_branch": np.array([p["kind"] == "branch" for p in prot], dtype=bool),
    }
    return {"label": label, "reason": reason, "features": features, "cells": cells,
            "thresholds": thresholds.model_dump()}
