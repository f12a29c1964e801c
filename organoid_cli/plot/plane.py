"""The (alpha, beta) plane of the maps (phase diagram, mean and s.d. of v, delta): one
square per grid point, equal aspect, the paper's symbols, the hatched region
alpha + beta > hatch_above (spherical shapes, not shown) and the legend under a map."""
from __future__ import annotations

from typing import Iterable

import numpy as np

from .style import MORPHOLOGY_COLORS, NONPHYSICAL, SYMBOLS, fmt

#: alpha + beta above which the paper's diagrams show nothing (all spherical): hatched
HATCH_ABOVE = 2.6


def grid_step(values: Iterable[float]) -> float:
    """Smallest spacing of the distinct values (0.1 for a single value)."""
    v = np.unique(np.round(np.asarray(list(values), dtype=float), 6))
    d = np.diff(v)
    d = d[d > 1e-6]
    return float(d.min()) if d.size else 0.1


def plane_steps(df) -> tuple[float, float]:
    """(step, step) of the squares: the finer of the alpha and beta spacings (columns _a, _b)."""
    sa, sb = grid_step(df["_a"]), grid_step(df["_b"])
    s = min(sa, sb)
    return s, s


def plane_axes(ax, alphas, betas, hatch_above: float | None, steps: tuple[float, float]):
    """Limits, labels, equal aspect and the hatched alpha + beta > hatch_above region;
    returns the legend handle of the hatch (None when it is outside the axes)."""
    from matplotlib.patches import Polygon

    sa, sb = steps
    x0, x1 = min(alphas) - 0.6 * sa, max(alphas) + 0.6 * sa
    y0, y1 = min(betas) - 0.6 * sb, max(betas) + 0.6 * sb
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(SYMBOLS["alpha"])
    ax.set_ylabel(SYMBOLS["beta"])
    handle = None
    if hatch_above is not None and x1 + y1 > hatch_above:
        big = 10.0 * (abs(x1) + abs(y1) + abs(hatch_above) + 1.0)
        h = hatch_above
        ax.add_patch(Polygon([(h - big, big), (big, big), (big, h - big)], closed=True, fill=False,
                             hatch="///", edgecolor="#777777", linewidth=0.0, zorder=0))
        ax.plot([h - big, big], [big, h - big], color="#777777", linewidth=0.8, zorder=0.5)
        from matplotlib.patches import Patch

        handle = Patch(facecolor="none", edgecolor="#777777", hatch="///",
                       label=rf"$\alpha+\beta>{fmt(h)}$: spherical, not shown")
    return handle


def squares(ax, points, steps, **kw):
    """One PatchCollection of squares (grid cells) centred on ``points`` (data units)."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    sa, sb = steps
    w, h = 0.94 * sa, 0.94 * sb
    patches = [Rectangle((a - w / 2, b - h / 2), w, h) for a, b in points]
    coll = PatchCollection(patches, **kw)
    ax.add_collection(coll)
    return coll


def square_centers(coll) -> np.ndarray:
    """Centres of the squares of a collection made by :func:`squares` (for tests)."""
    return np.array([p.vertices[:4].mean(axis=0) for p in coll.get_paths()])


def map_legend(ax, steps, nonphysical_rows, handles: list, hatch_handle) -> None:
    """Grey squares at the points without a physical run, then the legend of a map
    (``handles`` + non-physical + hatched region) under the axes."""
    from matplotlib.patches import Patch

    handles = list(handles)
    if nonphysical_rows:
        squares(ax, [(r["alpha"], r["beta"]) for r in nonphysical_rows], steps,
                facecolor=MORPHOLOGY_COLORS[NONPHYSICAL], edgecolor="white", linewidth=0.3, zorder=2)
        handles.append(Patch(facecolor=MORPHOLOGY_COLORS[NONPHYSICAL], label=NONPHYSICAL))
    if hatch_handle is not None:
        handles.append(hatch_handle)
    if handles:
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=len(handles),
                  frameon=False, fontsize=7)
