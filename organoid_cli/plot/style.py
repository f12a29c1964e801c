"""Shared look of the figures: a colour-blind-safe palette (Okabe & Ito), the paper's
symbols on the axes, the paper's polygon colours, and atomic saving."""
from __future__ import annotations

import os
from pathlib import Path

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

SAVE_FORMATS = (".png", ".pdf", ".svg")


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
    tmp = temp_path_for(out)
    tmp = tmp.with_name(tmp.name + out.suffix)  # keep the format's suffix last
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
