"""Figures of the paper from a results directory (matplotlib; PNG and PDF).

``organoid plot KIND PATH -o FILE`` calls ``KINDS[KIND](PATH, FILE, options)``.  Every
kind is a plain function ``(path: Path, out: Path, options: dict) -> Path`` that reads
the catalog or the run files (plot/data.py), draws one figure and writes it with
:func:`organoid_cli.plot.style.save` (atomic, the format from the suffix).  A kind that
lacks the analysis it needs raises :class:`PlotError` with one line saying which
command to run first.  Modules: data (loading and checks), style (palette, symbols,
saving), diagrams (phase diagram, reduced volume, energy, correlations, thickness,
vesicle plane), render (3D shapes, galleries, movies), vtk (ParaView export).
"""
from __future__ import annotations

from .data import PlotError


def kinds() -> dict:
    """Name -> plotting function of every kind (imported on demand: matplotlib is slow)."""
    from .diagrams import KINDS as diagram_kinds
    from .render import KINDS as render_kinds

    return {**diagram_kinds, **render_kinds}


__all__ = ["PlotError", "kinds"]
