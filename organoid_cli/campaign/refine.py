"""Boundary refinement of a two-axis grid by quadtree bisection (sweep ``refine:``).

The coarse grid is the product of two range axes of a sweep (start a0, b0, steps sa, sb).
Every point lives on the finest lattice: lattice coordinates (I, J) mean the values
a0 + I sa / 2^L, b0 + J sb / 2^L, L the number of levels.  A *cell* (I, J, D) is the
square with corners (I, J), (I + D, J), (I, J + D), (I + D, J + D); the coarse cells
have D = 2^L (level 0) and a cell of level l has D = 2^(L - l).  A cell is *refined*
when the labels of its corners that exist (constraints may leave points out; points
without a decisive result are ignored) are not all equal: its four children, of half
the size, enter the next level, and their corners not yet in the grid are new points.
Refinement stops at level L (spacing sa / 2^L, sb / 2^L).  Everything here is plain
integer geometry; :mod:`organoid_cli.campaign.plan` turns points into runs and reads labels.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable, Optional

Cell = tuple[int, int, int]  # (I, J, D) on the finest lattice
Point = tuple[int, int]


@dataclass(frozen=True)
class RefineGrid:
    """The two refined axes: names, coarse starts and steps, coarse point counts, levels."""

    fields: tuple[str, str]
    start: tuple[float, float]
    step: tuple[float, float]  # coarse steps
    n: tuple[int, int]  # coarse points per axis
    levels: int

    @property
    def scale(self) -> int:
        """Lattice units per coarse step, 2^levels."""
        return 2 ** self.levels

    def value(self, axis: int, index: int) -> float:
        """The axis value of lattice index ``index`` (rounded like Range.values)."""
        return round(self.start[axis] + index * self.step[axis] / self.scale, 10)

    def values(self, point: Point) -> dict[str, float]:
        return {self.fields[0]: self.value(0, point[0]), self.fields[1]: self.value(1, point[1])}

    def coarse_points(self) -> list[Point]:
        s = self.scale
        return [(i * s, j * s) for i in range(self.n[0]) for j in range(self.n[1])]

    def coarse_cells(self) -> list[Cell]:
        s = self.scale
        return [(i * s, j * s, s) for i in range(self.n[0] - 1) for j in range(self.n[1] - 1)]

    def level_of(self, cell: Cell) -> int:
        return self.levels - int(round(math.log2(cell[2])))


def levels_for(step: float, resolution: float, name: str) -> int:
    """Halvings that take ``step`` to ``resolution``; ValueError unless step / resolution
    is a power of two (to 1e-9)."""
    ratio = step / resolution
    levels = int(round(math.log2(ratio))) if ratio > 0 else -1
    if levels < 0 or abs(2 ** levels - ratio) > 1e-9 * ratio:
        raise ValueError(f"refine.resolution: the step {step:g} of {name} is not a power of two times "
                         f"{resolution:g}")
    return levels


def corners(cell: Cell) -> list[Point]:
    i, j, d = cell
    return [(i, j), (i + d, j), (i, j + d), (i + d, j + d)]


def children(cell: Cell) -> list[Cell]:
    i, j, d = cell
    h = d // 2
    return [(i, j, h), (i + h, j, h), (i, j + h, h), (i + h, j + h, h)]


def differs(cell: Cell, label_of: Callable[[Point], Optional[str]]) -> bool:
    """True when the decisive labels of the cell's corners are not all equal."""
    labels = {label_of(p) for p in corners(cell)}
    labels.discard(None)
    return len(labels) > 1


def next_level(cells: Iterable[Cell], label_of: Callable[[Point], Optional[str]]) -> list[Cell]:
    """Children of the cells whose corner labels differ (cells of size 1 are final)."""
    out: list[Cell] = []
    for cell in cells:
        if cell[2] > 1 and differs(cell, label_of):
            out.extend(children(cell))
    return sorted(set(out))


def new_points(cells: Iterable[Cell], known: set[Point]) -> list[Point]:
    """Corners of ``cells`` not in ``known``, in a deterministic order."""
    return sorted({p for c in cells for p in corners(c)} - known)


def simulate_plan(grid: RefineGrid, label: Callable[[dict[str, float]], Optional[str]]) -> list[list[Point]]:
    """The points of every level (level 0: the coarse grid) when the label of a point is
    ``label(values)``: how many runs a refinement costs for a known label map."""
    levels = [grid.coarse_points()]
    known = set(levels[0])
    cells = grid.coarse_cells()

    def label_of(p: Point) -> Optional[str]:
        return label(grid.values(p)) if p in known else None

    for _ in range(grid.levels):
        cells = next_level(cells, label_of)
        pts = new_points(cells, known)
        if not cells:
            break
        known.update(pts)
        levels.append(pts)
    return levels
