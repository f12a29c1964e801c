"""Run one spec: initial shell -> pre-relaxation -> main phase -> result object."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class SimulationResult:
    """Everything one run produced.  Positions in V_cell^(1/3), time in tau_0."""

    status: str  # "finished" | "unstable"
    message: str
    apical: np.ndarray  # (V, 3) final apical vertices
    basal: np.ndarray  # (V, 3) final basal vertices
    cell_ptr: np.ndarray  # (Nc + 1,) int64
    cell_verts: np.ndarray  # (sum of sides,) int64, rings CCW seen from outside
    trace: dict[str, np.ndarray]  # equal-length 1D arrays, "t" first
    snapshots: list[dict] = field(default_factory=list)  # each: t, apical, basal, cell_ptr, cell_verts
    steps: int = 0
    wall_s: float = 0.0
    rules: dict[str, str] = field(default_factory=dict)
