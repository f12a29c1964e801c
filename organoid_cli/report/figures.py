"""The static figures of the index page: the `organoid plot` kinds drawn into
REPORT/figures/ as PNG, where the data allow.

Per (k_T1^(0), N_c) slice: the phase diagram (Fig. 1e, f) and the thickness views
(delta map and h(c) fits, Fig. 3 / Supp. Fig. 10); per N_c: the vesicle plane (Supp.
Fig. 6); once: the reduced volume against alpha + beta with the theory line (Fig. 1g).
A figure the data do not allow (no classified runs, no fits, ...) is listed with the
one-line reason of its PlotError instead.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

FIGURES_DIR = "figures"


@dataclass
class Figure:
    """One static figure: title, caption, the PNG (None when it could not be drawn), and why not."""

    title: str
    caption: str
    path: Path | None
    note: str = ""


def _num(x: float) -> str:
    return f"{float(x):g}".replace(".", "p").replace("-", "m")


def _draw(kind: str, results: Path, out: Path, options: dict, title: str, caption: str) -> Figure:
    from ..plot import PlotError, kinds

    try:
        path = kinds()[kind](results, out, {k: str(v) for k, v in options.items()})
    except PlotError as err:
        out.unlink(missing_ok=True)
        return Figure(title, caption, None, str(err))
    return Figure(title, caption, Path(path))


def slice_tag(k_t1: float, n_cells: int) -> str:
    """File-name part of a slice: 'k200_n300'."""
    return f"k{_num(k_t1)}_n{int(n_cells)}"


def draw_figures(results: Path, report_dir: Path, slices: list[tuple[float, int]]) -> dict[str, list[Figure]]:
    """Draw every static figure; returns section -> figures ('phase' figures are keyed by
    slice in the same order as ``slices``)."""
    fig_dir = report_dir / FIGURES_DIR
    fig_dir.mkdir(parents=True, exist_ok=True)
    out: dict[str, list[Figure]] = {"phase": [], "reduced volume": [], "vesicle plane": [], "thickness": []}
    for k, n in slices:
        tag = slice_tag(k, n)
        where = f"k_T1^(0) = {k:g}, N_c = {n}"
        out["phase"].append(_draw("phase-diagram", results, fig_dir / f"phase_{tag}.png", {"k_t1": k, "n_cells": n},
                                  f"Phase diagram, {where}",
                                  "Most frequent label per (alpha, beta) point (Fig. 1e, f); unstable runs hatched."))
        out["thickness"].append(_draw("thickness", results, fig_dir / f"thickness_delta_{tag}.png",
                                      {"mode": "delta-map", "k_t1": k, "n_cells": n},
                                      f"Thickness modulation delta, {where}",
                                      "delta = p dh / h over the (alpha, beta) plane (Fig. 3c)."))
        out["thickness"].append(_draw("thickness", results, fig_dir / f"thickness_fits_{tag}.png",
                                      {"mode": "fits", "k_t1": k, "n_cells": n},
                                      f"Fits of h(c), {where}",
                                      "Intercepts n and slopes k of h = n + k c against the paper's lines "
                                      "(Supp. Fig. 10)."))
    out["reduced volume"].append(_draw("reduced-volume", results, fig_dir / "reduced_volume.png", {},
                                       "Reduced volume against tissue tension",
                                       "v of every analysed shape against alpha + beta, with the theory line "
                                       "Eq. 2 per N_c (Fig. 1g)."))
    for n in sorted({n for _, n in slices}):
        out["vesicle plane"].append(_draw("vesicle-plane", results, fig_dir / f"vesicle_n{n}.png", {"n_cells": n},
                                          f"Vesicle plane, N_c = {n}",
                                          "The shapes in the (v, c0) plane of spontaneous-curvature vesicles "
                                          "(Supp. Fig. 6)."))
    return out
