"""What the figures read: the catalog of a results directory (rebuilt from the run
files, so it is never stale), a catalog CSV (e.g. merged from several machines:
``organoid catalog merge``), single run files, and clear errors when something the
figure needs is missing (a kind that draws shapes, per-cell arrays or traces from a
catalog CSV: :func:`need_run_files`)."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

import pandas as pd

from ..campaign.combine import unique_runs
from ..store import SHAPE_STATUSES

#: Words accepted for on/off options of the figures (compared lower-case).
TRUE_WORDS = ("on", "true", "yes", "1")
FALSE_WORDS = ("off", "false", "no", "0")


def switch_value(value: Any) -> bool | None:
    """True/False for a bool or one of TRUE_WORDS / FALSE_WORDS (any case), else None
    (the caller words the error)."""
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    return True if text in TRUE_WORDS else False if text in FALSE_WORDS else None


class PlotError(ValueError):
    """A figure that cannot be drawn from what is there; one line saying why and what to run."""


def load_catalog(path: str | Path, include_nonphysical: bool = False,
                 statuses: tuple[str, ...] = SHAPE_STATUSES) -> pd.DataFrame:
    """Catalog rows of a results directory (or of the run files in a plain directory,
    or of one run file, or of a catalog CSV) whose status is in ``statuses`` (finished
    runs only by default), by default without self-overlapping and non-physical shapes
    (analysis.runs.physical_only).  Column ``path`` is each run file's absolute path
    (None for the rows of a catalog CSV, and for rows a results directory imported from
    one with ``organoid sweep --done``).  A run made twice under two run ids (the same
    ``final_digest``) is one row (campaign.combine.unique_runs)."""
    from ..analysis.runs import physical_only
    from ..campaign.catalog import build_results_catalog
    from ..campaign.combine import read_catalog_csv
    from ..campaign.results_dir import RUNS_DIR
    from ..model.spec import SpecError

    path = Path(path)
    if is_catalog_csv(path):
        try:
            df = read_catalog_csv(path).copy()
        except SpecError as err:
            raise PlotError(str(err)) from None
        df["path"] = None
    elif path.is_dir() and (path / RUNS_DIR).is_dir():  # its run files, and the rows it imported (--done)
        df = build_results_catalog(path)
        df["path"] = [str((path / f).resolve()) if isinstance(f, str) else None for f in df["file"]]
    else:
        df = catalog_of_files(run_files_of(path))
    df = unique_runs(df[df["status"].isin(statuses)]).reset_index(drop=True)
    if df.empty or not df["status"].isin(SHAPE_STATUSES).any():
        raise PlotError(f"{path}: no finished runs")
    return physical_only(df, include_nonphysical).reset_index(drop=True)


def is_catalog_csv(path: str | Path) -> bool:
    """Whether PATH is a catalog CSV (a file ending in .csv) rather than run files."""
    return Path(path).suffix.lower() == ".csv"


def need_run_files(path: str | Path, what: str) -> None:
    """PlotError (one line) when ``path`` is a catalog CSV: figure ``what`` draws from
    the run files (shapes, per-cell arrays or traces), which a catalog does not hold."""
    if is_catalog_csv(path):
        raise PlotError(f"{what} draws from the run files (shapes, per-cell arrays or traces), not from the catalog "
                        f"{path}: give its results directory or a run file")


def run_files_of(path: str | Path) -> list[Path]:
    """The run files under ``path`` (analysis.runs.run_files); PlotError if there are none."""
    from ..analysis.runs import AnalysisError, run_files

    try:
        files = run_files(path)
    except AnalysisError as err:
        raise PlotError(str(err)) from None
    if not files:
        raise PlotError(f"{path}: no run files")
    return files


def read_run_file(path: str | Path) -> dict[str, Any]:
    """store.read_run; PlotError (one line) when the file cannot be read, or when a
    catalog row has no run file here (``path`` None: a row of a catalog CSV or one a
    results directory imported with ``--done``)."""
    from ..store import StoreError, read_run

    if not isinstance(path, (str, Path)) or not str(path):
        raise PlotError("a run without a run file here (a row of a catalog CSV, or one imported with "
                        "organoid sweep --done): this figure needs its run file")

    try:
        return read_run(path)
    except StoreError as err:
        raise PlotError(str(err)) from None


def read_final_run(path: str | Path) -> dict[str, Any]:
    """read_run of a file that has a final shape; PlotError (one line) otherwise."""
    run = read_run_file(path)
    if run.get("final") is None:
        raise PlotError(f"{path}: no final shape (status {run.get('status')}: {run.get('message') or 'no message'})")
    return run


def catalog_of_files(files: Iterable[Path]) -> pd.DataFrame:
    """Catalog rows for loose run files (same columns as a results directory's); ``file``
    and ``path`` are each file's absolute path."""
    from ..campaign.catalog import build_catalog

    df = build_catalog([Path(f).resolve() for f in files])
    df["path"] = list(df["file"])
    return df


def require(df: pd.DataFrame, columns: Iterable[str], what: str) -> None:
    """PlotError naming the command to run when a column is absent or empty."""
    hints = {"label": "organoid classify", "n_branches": "organoid classify"}
    for col in columns:
        if col not in df or df[col].isna().all():
            command = hints.get(col, "organoid analyze")
            raise PlotError(f"{what} needs '{col}' of the analysed runs: run `{command}` on the results first")


def read_analysis(path: str | Path, section: str, what: str) -> dict[str, Any]:
    """One /analysis section of a run file, with a PlotError if it is not there."""
    run = read_final_run(path)
    if section not in run["analysis"]:
        command = "organoid classify" if section == "classification" else "organoid analyze"
        raise PlotError(f"{what} needs /analysis/{section} of {path}: run `{command}` on it first")
    return run
