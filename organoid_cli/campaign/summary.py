"""Grouped statistics of a catalog, the tables of docs/validation (``organoid catalog table``).

One row per group of runs (the distinct values of the ``by`` columns, e.g. ``k_t1`` for
Fig. 2a, ``alpha, beta`` for Supp. Fig. 5): how many runs have a final status, how many
stopped as unstable, how many finished shapes there are and how many are kept; the mean,
sample standard deviation (ddof = 1), minimum and maximum of each value column over the
kept shapes; the label mix of all finished shapes; and the core-hours (sum of
``wall_s`` over the final rows / 3600).  Kept are, by default, the physical shapes
(analysis.runs.physical_only) that the overlap check has seen: a shape not analysed yet
is not kept.  A run made twice under two run ids (one ``final_digest``) counts once
(:func:`organoid_cli.campaign.combine.unique_runs`).

The table is computed from the catalog alone, so a page's table can be regenerated from
the committed CSV and checked against it (tests/campaign/test_validation_tables.py;
bench/page_tables.py redraws them).
"""
from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Iterable

from ..store import SHAPE_STATUSES
from .combine import CatalogError, read_catalog_csv, unique_runs
from .results_dir import DONE, RUNS_DIR

#: the formats of ``organoid catalog table``
FORMATS = ("markdown", "csv")
#: label text of a finished shape that has not been classified
UNLABELLED = "unclassified"


def read_catalog(path: str | Path):
    """A campaign's catalog, from a CSV or from a results directory.

    Parameters
    ----------
    path : str or Path
        A catalog CSV (read as it is, e.g. a committed one of docs/validation) or a
        results directory (its catalog rebuilt from the run files and the imported rows:
        catalog.build_results_catalog).

    Returns
    -------
    pandas.DataFrame
        One row per run; columns as docs/DESIGN.md lists them.

    Raises
    ------
    CatalogError
        One line, for anything else or a CSV that is not a catalog.
    """
    from .catalog import build_results_catalog

    path = Path(path)
    if path.suffix.lower() == ".csv":
        return read_catalog_csv(path)
    if path.is_dir() and (path / RUNS_DIR).is_dir():
        return build_results_catalog(path)
    raise CatalogError(f"{path}: neither a catalog CSV nor a results directory (with {RUNS_DIR}/)")


def _column(df, name: str, what: str) -> str:
    """``name`` if ``df`` has it, else CatalogError naming the closest columns."""
    if name in df.columns:
        return name
    close = difflib.get_close_matches(name, [str(c) for c in df.columns], n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    raise CatalogError(f"{what} {name!r}: no such catalog column{hint}")


def _is_number(text) -> bool:
    try:
        float(text)
    except (TypeError, ValueError):
        return False
    return True


def parse_where(items: Iterable[str]) -> list[tuple[str, str]]:
    """``COLUMN=VALUE`` filters as (column, value text); CatalogError (one line) for an
    item without '=' or with an empty column name."""
    out = []
    for item in items:
        col, sep, value = str(item).partition("=")
        if not sep or not col.strip():
            raise CatalogError(f"--where {item!r}: expected COLUMN=VALUE")
        out.append((col.strip(), value.strip()))
    return out


def select_rows(df, where: Iterable[tuple[str, str]]):
    """Rows of ``df`` that match every (column, value): numbers compare as floats (to
    1e-9 relative: "200" matches 200.0), anything else as text."""
    keep = None
    for col, value in where:
        col = _column(df, col, "--where")
        cells = df[col]
        if _is_number(value):
            x = float(value)
            num = cells.map(lambda c: float(c) if _is_number(c) else math.nan)
            hit = (num - x).abs() <= 1e-9 * max(1.0, abs(x))
        else:
            hit = cells.astype(str) == value
        keep = hit if keep is None else keep & hit
    return df if keep is None else df[keep]


def _key(value):
    """A group key: a number rounded to 9 digits (so 0.7 from two catalogs is one key),
    anything else its text ('' for empty)."""
    if _is_number(value) and not (isinstance(value, float) and math.isnan(value)):
        return round(float(value), 9)
    return "" if value is None or (isinstance(value, float) and math.isnan(value)) else str(value)


def kept_shapes(shapes, include_nonphysical: bool = False):
    """The rows of ``shapes`` (finished runs) that the statistics are over: all of them
    with ``include_nonphysical``, else the physical ones (analysis.runs.physical_only) that
    the overlap check has seen (a shape not analysed yet is not known to be physical)."""
    from ..analysis.runs import physical_only

    kept = physical_only(shapes, include_nonphysical)
    if not include_nonphysical and "nonphysical" in kept:
        kept = kept[kept["nonphysical"].notna() & (kept["nonphysical"].astype(str) != "")]
    return kept


def group_table(df, by: list[str], values: list[str] = (), include_nonphysical: bool = False):
    """The grouped statistics of the module docstring, as a pandas DataFrame.

    Parameters
    ----------
    df : pandas.DataFrame
        A catalog (one row per run, columns ``run_id`` and ``status``).
    by : list of str
        Catalog columns whose distinct values make the groups (at least one).
    values : list of str
        Numeric catalog columns to summarise over the kept shapes of each group.
    include_nonphysical : bool
        Keep self-overlapping and non-physical shapes in the statistics.

    Returns
    -------
    pandas.DataFrame
        Columns: the ``by`` columns; ``runs`` (final rows), ``unstable``, ``shapes``
        (finished or converged), ``kept`` (the shapes the statistics are over); for each
        value V: ``V_n``, ``V_mean``, ``V_sd`` (NaN for fewer than two), ``V_min``,
        ``V_max``; ``labels`` (``"7 hybrid, 2 non-physical"``, over all shapes, in the
        order of analysis.classify.LABELS) and ``core_h``.  Groups sorted by key.
    """
    import numpy as np
    import pandas as pd

    from ..analysis.classify import LABELS

    if not by:
        raise CatalogError("give at least one --by column")
    by = [_column(df, c, "--by") for c in by]
    values = [_column(df, c, "--value") for c in values]
    final = unique_runs(df[df["status"].isin(DONE)])
    for v in values:
        if (pd.to_numeric(final[v], errors="coerce").isna() & final[v].notna()).any():
            raise CatalogError(f"--value {v!r}: not a numeric column")
    if final.empty:
        raise CatalogError("no run with a final status in the selection")
    keys = final[by].apply(lambda row: tuple(_key(x) for x in row), axis=1)
    rows = []
    for key in sorted(set(keys), key=lambda k: tuple((isinstance(x, str), x) for x in k)):
        g = final[keys == key]
        shapes = g[g["status"].isin(SHAPE_STATUSES)]
        kept = kept_shapes(shapes, include_nonphysical)
        row = dict(zip(by, key))
        row.update(runs=len(g), unstable=int((g["status"] == "unstable").sum()), shapes=len(shapes), kept=len(kept))
        for v in values:
            x = pd.to_numeric(kept[v], errors="coerce").to_numpy(dtype=float)
            x = x[np.isfinite(x)]
            row.update({f"{v}_n": len(x), f"{v}_mean": x.mean() if len(x) else math.nan,
                        f"{v}_sd": x.std(ddof=1) if len(x) > 1 else math.nan,
                        f"{v}_min": x.min() if len(x) else math.nan, f"{v}_max": x.max() if len(x) else math.nan})
        labels = shapes["label"].fillna("").astype(str).replace("", UNLABELLED) if "label" in shapes else \
            pd.Series([UNLABELLED] * len(shapes), dtype=str)
        counts = labels.value_counts()
        known = (*LABELS, UNLABELLED)
        order = [lab for lab in known if lab in counts] + sorted(set(counts.index) - set(known))
        row["labels"] = ", ".join(f"{counts[lab]} {lab}" for lab in order)
        wall = pd.to_numeric(g["wall_s"], errors="coerce") if "wall_s" in g else pd.Series(dtype=float)
        row["core_h"] = float(wall.sum()) / 3600.0
        rows.append(row)
    return pd.DataFrame(rows)


def _number(x: float, decimals: int) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{decimals}f}"


def markdown_table(table, by: list[str], values: list[str], decimals: int = 3) -> str:
    """``table`` (from :func:`group_table`) as a Markdown table: per value one column
    "V (mean +- s.d.)" (the mean alone for one shape, '-' for none) and one "V (range)"."""
    head = [*by, "runs", "unstable", "shapes", "kept"]
    for v in values:
        head += [f"{v} (mean +- s.d.)", f"{v} (range)"]
    head += ["labels", "core-h"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in table.iterrows():
        cells = [format(r[c], "g") if isinstance(r[c], float) else str(r[c]) for c in by]
        cells += [str(int(r[c])) for c in ("runs", "unstable", "shapes", "kept")]
        for v in values:
            n, mean, sd = int(r[f"{v}_n"]), r[f"{v}_mean"], r[f"{v}_sd"]
            cells.append(_number(mean, decimals) if n < 2 else f"{_number(mean, decimals)} +- {_number(sd, decimals)}")
            low, high = _number(r[f"{v}_min"], decimals), _number(r[f"{v}_max"], decimals)
            cells.append("-" if n == 0 else f"{low} ... {high}")
        cells += [r["labels"] or "-", f"{r['core_h']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def csv_table(table) -> str:
    """``table`` as CSV text (every statistic its own column, 10 significant digits)."""
    return table.to_csv(index=False, float_format="%.10g")
