"""Figures of the paper from a results directory (matplotlib; PNG, PDF, SVG; movies GIF, MP4).

``organoid plot KIND PATH -o FILE`` calls ``kinds()[KIND](PATH, FILE, options)``.  Every
kind is a plain function ``(path: Path, out: Path, options: dict) -> Path`` that reads
the catalog or the run files (plot/data.py), draws one figure and writes it with
:func:`organoid_cli.plot.style.save` (atomic, the format from the suffix).  A kind that
lacks the analysis it needs raises :class:`PlotError` with one line saying which
command to run first.

Modules, lowest first: data (loading and checks), style (palette, symbols, legends,
saving), options (the ``--set`` parser of every kind), selection (which runs a diagram
shows, replica summaries), plane (the (alpha, beta) plane of the maps), mesh3d (the
geometry of a 3D render: faces, frames, camera, shading), render (3D shapes on axes;
kinds shape, gallery), and one module per figure family, each with a ``KINDS`` dict:
phase, reduced_volume, energy_activity, correlations, cell_shape, thickness, vesicle, growth,
size_series, render, sequence, movie.  The VTK export is organoid_cli/export.py.
"""
from __future__ import annotations

from importlib import import_module

from .data import PlotError

#: the modules whose KINDS make up the figure kinds, in the order `organoid plot list` shows them
FIGURE_MODULES = ("phase", "reduced_volume", "energy_activity", "correlations", "cell_shape", "thickness", "vesicle",
                  "growth", "size_series", "render", "sequence", "movie")


def kinds() -> dict:
    """Name -> plotting function of every kind (imported on demand: matplotlib is slow)."""
    out: dict = {}
    for name in FIGURE_MODULES:
        module_kinds = import_module(f"{__name__}.{name}").KINDS
        clash = set(out) & set(module_kinds)
        if clash:
            raise RuntimeError(f"plot.{name}: kind(s) {', '.join(sorted(clash))} registered twice")
        out.update(module_kinds)
    return out


__all__ = ["FIGURE_MODULES", "PlotError", "kinds"]
