"""Which runs a diagram shows and how replicas are summarised: the catalog rows chosen
by the selection options (``alpha``, ``beta``, ``k_t1``, ``n_cells``, ``points``, matched
to ATOL; one time step ``dt``), rounded grouping keys, one summary row per (alpha, beta) point (the most
frequent label, ties to a physical label, then to LABEL_ORDER), and the per-cell
arrays of /analysis that some diagrams read from the run files."""
from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from ..store import SHAPE_STATUSES
from .data import PlotError, load_catalog, require
from .options import Options
from .style import KT1, NC, NONPHYSICAL, UNSTABLE, fmt, label_key

#: options that pick runs by a catalog column
SELECT_KEYS = ("alpha", "beta", "k_t1", "n_cells")
#: tolerance of matching a selection option to a catalog value
ATOL = 1e-6


def mode_label(labels: Iterable) -> str | None:
    """Most frequent label; ties go to a physical label, then to LABEL_ORDER."""
    counts = Counter(lab for lab in labels if isinstance(lab, str) and lab)
    if not counts:
        return None
    best = max(counts.values())
    tied = [lab for lab, n in counts.items() if n == best]
    pool = [lab for lab in tied if lab not in (NONPHYSICAL, UNSTABLE)] or tied
    return min(pool, key=label_key)


def catalog_rows(path: Path, opts: Options, what: str, default_nonphysical: bool = False,
                 statuses: tuple[str, ...] = SHAPE_STATUSES):
    """The catalog rows of ``path`` (data.load_catalog) with the option
    ``include_nonphysical``; PlotError when none is left."""
    df = load_catalog(path, include_nonphysical=opts.bool("include_nonphysical", default_nonphysical),
                      statuses=statuses)
    if df.empty:
        raise PlotError(f"{what}: no finished physical runs in {path} (include_nonphysical=true keeps the others)")
    return df


def column_values(df, key: str) -> list[float]:
    """The distinct finite values of a column, rounded to 6 digits, sorted."""
    col = df[key].astype(float)
    return sorted({round(float(v), 6) for v in col if np.isfinite(v)})


def select(df, opts: Options, what: str, keys: Iterable[str] = SELECT_KEYS, single: Iterable[str] = (),
           pools: bool = True):
    """Rows matching the options ``keys``; for each column in ``single`` one value is
    required (an error lists the values when the data holds several); the rows of one
    time step (:func:`one_time_step`; ``pools`` False for a figure that shows every run
    on its own, never a mean or a distribution over runs)."""
    single = set(single)
    for key in keys:
        if key not in df:
            continue
        want = opts.float(key)
        have = column_values(df, key)
        if want is not None:
            df = df[np.isclose(df[key].astype(float), want, rtol=0.0, atol=ATOL)]
            if df.empty:
                raise PlotError(f"{what}: no runs with {key} = {fmt(want)}; the data has {key} in "
                                f"{{{', '.join(fmt(v) for v in have)}}}")
        elif key in single and len(have) > 1:
            raise PlotError(f"{what}: the data has several {key} values ({', '.join(fmt(v) for v in have)}); "
                            f"choose one with --set {key}=VALUE")
    if df.empty:
        raise PlotError(f"{what}: the selection is empty")
    return one_time_step(df, opts, what, pools).reset_index(drop=True)


def one_time_step(df, opts: Options, what: str, pools: bool = True):
    """The rows of the time step ``dt`` (the spec's, not a retry's ``dt_used``) given as
    an option.  Without it, a figure that ``pools`` runs (means, spreads, fits,
    distributions over replicas) needs the rows to have one dt: a catalog merged from an
    Euler and a lumen-implicit arm holds two discretisations of the same points, which
    are not pooled (PlotError listing the values).  A figure of single runs (the phase
    diagram: a point rerun at a smaller dt after an instability) keeps them all.  Rows
    without a dt column pass as they are."""
    if "dt" not in df:
        return df
    want = opts.float("dt")
    have = column_values(df, "dt")
    if want is not None:
        df = df[np.isclose(df["dt"].astype(float), want, rtol=1e-9, atol=0.0)]
        if df.empty:
            raise PlotError(f"{what}: no runs with dt = {want:g}; the data has dt in "
                            f"{{{', '.join(f'{v:g}' for v in have)}}}")
    elif pools and len(have) > 1:
        raise PlotError(f"{what}: the data has several dt values ({', '.join(f'{v:g}' for v in have)}: "
                        f"runs of different time steps are not pooled); choose one with --set dt=VALUE")
    return df


def select_points(df, opts: Options, what: str, key: str = "points"):
    """Rows at the (alpha, beta) points of option ``key`` ("a1,b1;a2,b2"), all when absent."""
    points = opts.points(key)
    if not points:
        return df
    keep = np.zeros(len(df), dtype=bool)
    for a, b in points:
        at = np.asarray(np.isclose(df["alpha"].astype(float), a, rtol=0.0, atol=ATOL)
                        & np.isclose(df["beta"].astype(float), b, rtol=0.0, atol=ATOL))
        if not at.any():
            raise PlotError(f"{what}: option {key}: no runs at (alpha, beta) = ({fmt(a)}, {fmt(b)}) "
                            f"in the selection")
        keep |= at
    return df[keep].reset_index(drop=True)


def with_keys(df):
    """Adds rounded grouping columns _a, _b (alpha, beta), _k (k_t1), _n (n_cells)."""
    df = df.copy()
    df["_a"] = df["alpha"].astype(float).round(6)
    df["_b"] = df["beta"].astype(float).round(6)
    df["_k"] = df["k_t1"].astype(float).round(6)
    df["_n"] = df["n_cells"].astype(int)
    return df


def v_column(df, what: str) -> str:
    """Reduced volume of the analysed final shape (catalog column 'shape_reduced_volume')."""
    require(df, ["shape_reduced_volume"], what)
    return "shape_reduced_volume"


def need_physical_check(df, opts: Options, what: str, default: bool = False) -> None:
    """Without include_nonphysical the overlap analysis must be there to leave the
    non-physical shapes out."""
    if not opts.bool("include_nonphysical", default):
        require(df, ["nonphysical"], what)


def describe(df) -> str:
    """'$N_c$ = 300, $k_{T1}^{(0)}$ = 200' for the rows of ``df``."""
    parts = []
    n = sorted({int(v) for v in df["n_cells"]})
    parts.append(f"{NC} = " + ", ".join(str(v) for v in n))
    k = column_values(df, "k_t1")
    parts.append(f"{KT1} = " + ", ".join(fmt(v) for v in k))
    return ", ".join(parts)


def analysis_arrays(path: str, names: Iterable[str], what: str, group: str = "shape/cells") -> dict[str, np.ndarray]:
    """Datasets /analysis/<group>/<name> of one run file, read after the run-file reader's
    checks (store.read_summary: no links, external storage or oversized data); a PlotError
    (one line) when the file is damaged, has not been analysed, or holds something other
    than an array of numbers under one of the names."""
    import h5py

    from ..store import StoreError, read_summary

    try:
        read_summary(path)
    except StoreError as err:
        raise PlotError(str(err)) from None
    try:
        with h5py.File(path, "r") as f:
            out = {}
            for name in names:
                key = f"analysis/{group}/{name}"
                if key not in f:
                    raise PlotError(f"{what} needs /analysis/{group}/{name} of {path}: "
                                    f"run `organoid analyze` on it first")
                item = f[key]
                if not isinstance(item, h5py.Dataset) or item.dtype.kind not in "biuf":
                    raise PlotError(f"{path}: damaged run file (/{key} is not an array of numbers)")
                out[name] = np.asarray(item[()])
            return out
    except PlotError:
        raise
    except (OSError, KeyError, ValueError, TypeError) as err:
        raise PlotError(f"{path}: cannot read run file ({str(err).splitlines()[0] if str(err) else err!r})") from None


def point_table(df, value: Callable | None = None):
    """One row per (alpha, beta) point: runs, most frequent label, physical runs and,
    with ``value``, value(rows of the physical runs) (NaN when there are none)."""
    from ..analysis.runs import physical_only

    physical_index = set(physical_only(df).index)
    rows = []
    for (a, b), g in df.groupby(["_a", "_b"], sort=True):
        phys = g[g.index.isin(physical_index)]
        label = mode_label(g["label"]) if "label" in g else None
        if label is None and len(phys) == 0:
            label = NONPHYSICAL
        rows.append({"alpha": a, "beta": b, "runs": len(g), "physical": len(phys), "label": label,
                     "value": value(phys) if (value is not None and len(phys)) else np.nan})
    return rows
