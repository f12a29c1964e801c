"""Shared look of the figures: a colour-blind-safe palette (Okabe & Ito), the paper's
symbols and units on the axes, the paper's polygon colours, the morphology legends and
panel grids of the diagrams, number formatting, and atomic saving."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterable

from .data import PlotError

#: Okabe-Ito colours (distinguishable with the common colour-vision deficiencies).
OKABE_ITO = {"black": "#000000", "orange": "#E69F00", "sky": "#56B4E9", "green": "#009E73",
             "yellow": "#F0E442", "blue": "#0072B2", "vermillion": "#D55E00", "purple": "#CC79A7"}

#: Morphology -> colour in phase diagrams and scatter plots (non-physical: grey).
MORPHOLOGY_COLORS = {"spherical": OKABE_ITO["sky"], "stomatocyte": OKABE_ITO["orange"],
                     "budded": OKABE_ITO["green"], "branched": OKABE_ITO["vermillion"],
                     "hybrid": OKABE_ITO["purple"], "non-physical": "#9E9E9E",
                     "unstable": "#E4E4E4"}

#: Cell colours by number of sides, as in the paper's figures (5 yellow, 6 white, 7 brown).
SIDE_COLORS = {4: "#4B4B9A", 5: "#F2C300", 6: "#FFFFFF", 7: "#8B4513", 8: "#2F1B0C"}
OTHER_SIDES_COLOR = "#D55E00"

#: Axis labels with the paper's symbols (matplotlib mathtext).
SYMBOLS = {"alpha": r"apical tension $\alpha$", "beta": r"basal tension $\beta$",
           "tension": r"tissue tension $\alpha+\beta$", "differential": r"differential tension $\alpha-\beta$",
           "v": r"reduced volume $v$", "k_t1": r"initial active T1 rate $k_{\rm T1}^{(0)}$",
           "energy": r"final energy $W$", "h": r"cell height $h$", "c": r"mean curvature $c$",
           "d": r"topological distance $d$", "delta": r"thickness modulation $\delta$",
           "c0": r"spontaneous curvature $c_0$"}

#: units appended to the axis labels (lengths in V_cell^(1/3), energies in Gamma_l V_cell^(2/3))
L_UNIT = r"[$V_{\rm cell}^{1/3}$]"
C_UNIT = r"[$V_{\rm cell}^{-1/3}$]"
K_UNIT = r"[$V_{\rm cell}^{2/3}$]"
E_UNIT = r"[$\Gamma_l\,V_{\rm cell}^{2/3}$]"
RATE_UNIT = r"[$\tau_0^{-1}$]"
KT1 = r"$k_{\rm T1}^{(0)}$"
NC = r"$N_c$"

#: the labels of MORPHOLOGY_COLORS in legend order; two of them are not morphologies
LABEL_ORDER = list(MORPHOLOGY_COLORS)
NONPHYSICAL = "non-physical"
UNSTABLE = "unstable"  # phase diagram and size series only: runs stopped as unstable (no final shape)
UNKNOWN_COLOR = OKABE_ITO["black"]
UNSTABLE_EDGE = "#8A8A8A"  # edge of the cross-hatched squares and legend patch of unstable runs

#: most panels of a figure of several points (reduced-volume histograms, correlations)
MAX_PANELS = 16

SAVE_FORMATS = (".png", ".pdf", ".svg")


def fmt(x: Any, spec: str = "g") -> str:
    """A number as text in format ``spec`` (anything else as str)."""
    try:
        return format(float(x), spec)
    except (TypeError, ValueError):
        return str(x)


def label_color(label: str) -> str:
    """Colour of a morphology label (UNKNOWN_COLOR for one not in MORPHOLOGY_COLORS)."""
    return MORPHOLOGY_COLORS.get(label, UNKNOWN_COLOR)


def square_style(label: str) -> dict:
    """Edge and hatch of a diagram square of ``label``: an unstable run's square is
    cross-hatched with a grey edge, every other one has a white edge."""
    return dict(hatch="xxx", edgecolor=UNSTABLE_EDGE) if label == UNSTABLE else dict(edgecolor="white")


def label_key(label: str) -> tuple:
    """Sort key of labels: LABEL_ORDER first, then any others by name."""
    return (LABEL_ORDER.index(label) if label in LABEL_ORDER else len(LABEL_ORDER), str(label))


def label_handles(labels: Iterable[str], counts: dict | None = None):
    """Legend patches of the labels (with their counts when given), in LABEL_ORDER."""
    from matplotlib.patches import Patch

    out = []
    for lab in sorted(set(labels), key=label_key):
        text = lab if counts is None else f"{lab} ({counts[lab]})"
        if lab == UNSTABLE:
            out.append(Patch(facecolor=label_color(lab), **square_style(lab),
                             label=text.replace(UNSTABLE, "unstable run (no shape)", 1)))
        else:
            out.append(Patch(facecolor=label_color(lab), edgecolor="none", label=text))
    return out


def outside_legend(ax, handles, title: str | None = None, **kw):
    """A legend to the right of the axes (None without handles)."""
    if not handles:
        return None
    return ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                     frameon=False, title=title, **kw)


def n_runs(lo: int, hi: int) -> str:
    """'1 run', '3 runs', '2-100 runs'."""
    return f"{lo} run" + ("" if hi == lo == 1 else "s") if lo == hi else f"{lo}-{hi} runs"


def panel_grid(n: int, max_cols: int = 3) -> tuple[int, int]:
    """(ncols, nrows) of a grid of n panels: 2 x 2 for four, else rows of max_cols."""
    ncols = 2 if n == 4 else min(max_cols, n)
    return ncols, -(-n // ncols)


def hide_unused(axes, n: int) -> None:
    """Hide the panels after the first n of a grid."""
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)


def check_output(out: str | Path, formats: tuple[str, ...] = SAVE_FORMATS, what: str = "output") -> Path:
    """PlotError for an output path whose format (suffix in ``formats``) or directory is unusable."""
    out = Path(out)
    if out.suffix.lower() not in formats:
        raise PlotError(f"{out}: {what} must end in {', '.join(formats)}")
    if not out.parent.is_dir():
        raise PlotError(f"{out}: directory {out.parent} does not exist")
    return out


def save(fig, out: str | Path, dpi: int = 150) -> Path:
    """Write ``fig`` to ``out`` (format from the suffix) via a temporary file and a
    rename, then close it.  Returns the path."""
    import matplotlib.pyplot as plt

    from ..store import temp_path_for

    out = check_output(out)
    tmp = temp_path_for(out, out.suffix)  # keep the format's suffix last
    try:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=out.suffix[1:].lower())
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)
    return out


def new_figure(width: float = 5.0, height: float = 4.0, **kw):
    """A figure with the package's defaults (non-interactive backend)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10, "legend.fontsize": 8,
                         "figure.dpi": 100, "savefig.dpi": 150})
    return plt.subplots(figsize=(width, height), **kw)
