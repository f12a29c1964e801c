"""Catalogs from several places (docs/DESIGN.md "Campaigns that span machines"): read a
catalog CSV, merge catalogs by run id, and the rows a sweep takes as done with
``--done`` (results/NAME/imported.csv).

A catalog here is what :func:`organoid_cli.campaign.catalog.write_catalog` writes: one
row per run, keyed by ``run_id``, with a ``status``.  Merging works on the text of the
cells (nothing is reformatted), so a merged catalog carries every number exactly as its
input did.  The rules of :func:`merge_tables`:

- a row with a final status (results_dir.DONE: finished, converged, unstable) wins over
  one without (pending, damaged, error: the run had no result where that catalog was
  written); of two rows without one, error wins over damaged over pending;
- two final rows of one run id must agree on every result column (all but
  BOOKKEEPING) that both fill; numbers agree when they are equal as floats ("100" and
  "100.0"); a column one of them leaves empty (not analysed there, or a catalog
  from before the column) is filled from the other; the first row's bookkeeping
  values are kept;
- rows are sorted by ``index`` (empty last), then ``run_id``; the columns are those of
  the inputs in the order first seen.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable

from ..model.spec import SpecError
from .results_dir import DONE, MANIFEST, write_text_atomically

#: results/NAME/imported.csv: the final rows of the --done catalogs of the sweeps run
#: into this directory (merged); the catalog lists those of its runs without a result here
IMPORTED = "imported.csv"
#: every status a catalog row can have
STATUSES = (*DONE, "error", "damaged", "pending")
#: which of two rows without a final status a merge keeps (the earlier in this tuple)
NOT_FINAL_ORDER = ("error", "damaged", "pending")
#: columns that say where, when and how fast a row was made, or how the sweep that made it
#: numbered it -- not what the run gave: not compared between two rows of one run id
BOOKKEEPING = ("index", "refine_level", "replica", "message", "wall_s", "version", "created", "file", "source")


class CatalogError(SpecError):
    """A catalog CSV that cannot be used, or catalogs that disagree; one line."""


def _read_frame(path: Path, as_text: bool):
    import pandas as pd

    if not path.is_file():
        raise CatalogError(f"{path}: no such catalog file")
    try:
        kw = dict(dtype=str, keep_default_na=False) if as_text else {}
        df = pd.read_csv(path, **kw)
    except pd.errors.EmptyDataError:
        raise CatalogError(f"{path}: empty file, not a catalog CSV") from None
    except (pd.errors.ParserError, UnicodeDecodeError, ValueError, OSError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise CatalogError(f"{path}: not a readable catalog CSV ({first})") from None
    missing = [c for c in ("run_id", "status") if c not in df.columns]
    if missing:
        raise CatalogError(f"{path}: not a catalog CSV (no column {missing[0]})")
    for i, (rid, status) in enumerate(zip(df["run_id"], df["status"]), start=2):
        if not isinstance(rid, str) or not rid.strip():
            raise CatalogError(f"{path}: line {i}: empty run_id")
        if status not in STATUSES:
            raise CatalogError(f"{path}: line {i}: status {status!r} is not a run status ({', '.join(STATUSES)})")
    return df


def read_catalog_csv(path: str | Path):
    """A catalog CSV as a pandas DataFrame with pandas' own column types (for figures).
    CatalogError (one line) unless it is a CSV with the columns run_id and status, every
    row a run id and a known status (STATUSES)."""
    return _read_frame(Path(path), as_text=False)


def read_catalog_text(path: str | Path) -> tuple[list[str], list[dict[str, str]]]:
    """(columns, rows) of a catalog CSV with every cell as its text ('' when empty);
    the checks of :func:`read_catalog_csv`."""
    df = _read_frame(Path(path), as_text=True)
    return list(df.columns), df.to_dict("records")


def same_value(a: str, b: str) -> bool:
    """Whether two cells of a catalog say the same: equal text, or equal numbers ("100"
    and "100.0"; nan and nan)."""
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    return x == y or (math.isnan(x) and math.isnan(y))


def disagreements(a: dict[str, str], b: dict[str, str]) -> list[tuple[str, str, str]]:
    """(column, value in a, value in b) for every result column (not BOOKKEEPING) that
    both rows fill with different values (:func:`same_value`)."""
    out = []
    for col, va in a.items():
        vb = b.get(col, "")
        if col not in BOOKKEEPING and va != "" and vb != "" and not same_value(va, vb):
            out.append((col, va, vb))
    return out


def _combine(a: dict[str, str], b: dict[str, str], where_a: str, where_b: str) -> tuple[dict[str, str], str]:
    """The row kept of two rows of one run id, and the input it came from."""
    final_a, final_b = a["status"] in DONE, b["status"] in DONE
    if final_a != final_b:
        return (a, where_a) if final_a else (b, where_b)
    if not final_a:
        keep_a = NOT_FINAL_ORDER.index(a["status"]) <= NOT_FINAL_ORDER.index(b["status"])
        return (a, where_a) if keep_a else (b, where_b)
    bad = disagreements(a, b)
    if bad:
        col, va, vb = bad[0]
        raise CatalogError(f"run {a['run_id']}: column {col} is {va} in {where_a} but {vb} in {where_b}; "
                           f"refusing to merge")
    merged = dict(a)
    for col, vb in b.items():
        if merged.get(col, "") == "" and vb != "":
            merged[col] = vb
    return merged, where_a


def merge_tables(tables: Iterable[tuple[str, list[str], list[dict[str, str]]]],
                 mark_source: bool = True) -> tuple[list[str], list[dict[str, str]]]:
    """Merge catalogs given as (where, columns, rows) (rows as from
    :func:`read_catalog_text`) by run id, by the rules of the module docstring.
    ``mark_source``: a row whose ``source`` is empty gets its input's ``where``.  Returns
    (columns, rows), every row filled for every column ('' where its input had none).
    CatalogError naming the run id and the column when two rows disagree."""
    columns: list[str] = []
    by_id: dict[str, tuple[dict[str, str], str]] = {}
    for where, cols, rows in tables:
        columns += [c for c in cols if c not in columns]
        if mark_source and "source" not in columns:
            columns.append("source")
        for row in rows:
            row = dict(row)
            if mark_source and not row.get("source"):
                row["source"] = where
            rid = row["run_id"]
            if rid in by_id:
                old, old_where = by_id[rid]
                by_id[rid] = _combine(old, row, old_where, where)
            else:
                by_id[rid] = (row, where)

    def order(row: dict[str, str]):
        try:
            index = float(row.get("index") or "nan")
        except ValueError:
            index = math.nan
        missing = not math.isfinite(index)
        return (missing, 0.0 if missing else index, row["run_id"])

    rows = sorted((row for row, _ in by_id.values()), key=order)
    return columns, [{c: row.get(c, "") for c in columns} for row in rows]


def table_text(columns: list[str], rows: list[dict[str, str]]) -> str:
    """The CSV text of a merged table (cells written as they are)."""
    import pandas as pd

    return pd.DataFrame(rows, columns=columns).to_csv(index=False)


def merge_catalogs(inputs: Iterable[str | Path], out: str | Path) -> tuple[Path, int, int]:
    """``organoid catalog merge``: merge the catalog CSVs ``inputs`` (:func:`merge_tables`)
    and write the result to ``out`` atomically.  Returns (path, rows read, rows written).
    CatalogError (nothing written) for a bad input or a disagreement."""
    tables = []
    n_read = 0
    for path in inputs:
        cols, rows = read_catalog_text(path)
        n_read += len(rows)
        tables.append((str(path), cols, rows))
    columns, rows = merge_tables(tables)
    return write_text_atomically(Path(out), table_text(columns, rows)), n_read, len(rows)


# ----------------------------------------------------------------------------- --done


def unique_runs(df):
    """``df`` without the rows whose ``final_digest`` an earlier row already has.

    Two run ids with one final digest are one run made twice under two names. Two
    presets with the same physics and seed give different run ids, because the run
    name is part of the id. Supp. Fig. 5's replica 0 and the Fig. 1f runs at the same
    points are such a pair. A merged catalog keeps both rows; a figure or a statistic
    counts the shape once. Rows without a digest are all kept.
    """
    if "final_digest" not in df.columns:
        return df
    digest = df["final_digest"]
    repeated = digest.notna() & (digest.astype(str) != "") & digest.duplicated(keep="first")
    return df[~repeated]


def imported_path(out_dir: str | Path) -> Path:
    """results/NAME/imported.csv."""
    return Path(out_dir) / IMPORTED


def load_done(done: Iterable[str | Path], out_dir: str | Path | None = None) -> tuple[list[str], dict[str, dict]]:
    """The rows a sweep takes as done: those of the catalogs ``done`` (--done) and of
    ``out_dir``/imported.csv (earlier --done catalogs of this directory) with a final
    status, merged (:func:`merge_tables`; each row's ``source`` is the catalog it came
    from, kept from imported.csv).  Returns (columns, run id -> row as text).
    CatalogError (one line) for a malformed file or catalogs that disagree."""
    tables = []
    if out_dir is not None and imported_path(out_dir).is_file():
        tables.append((str(imported_path(out_dir)), *read_catalog_text(imported_path(out_dir))))
    for path in done:
        tables.append((str(path), *read_catalog_text(path)))
    if not tables:
        return [], {}
    columns, rows = merge_tables(tables)
    return columns, {row["run_id"]: row for row in rows if row["status"] in DONE}


def write_imported(out_dir: str | Path, columns: list[str], rows: dict[str, dict]) -> Path | None:
    """Write results/NAME/imported.csv (atomically) from :func:`load_done`; nothing when
    there are no rows."""
    if not rows:
        return None
    return write_text_atomically(imported_path(out_dir), table_text(columns, list(rows.values())))


def imported_rows(out_dir: str | Path):
    """The rows of results/NAME/imported.csv as a DataFrame (pandas' column types), or
    None when there is none; only the runs of the manifest, when there is one."""
    from .results_dir import read_manifest

    path = imported_path(out_dir)
    if not path.is_file():
        return None
    df = read_catalog_csv(path)
    manifest = read_manifest(out_dir) if (Path(out_dir) / MANIFEST).is_file() else None
    if manifest is not None:
        df = df[df["run_id"].isin({r["run_id"] for r in manifest.get("runs", [])})]
    return df.reset_index(drop=True)
