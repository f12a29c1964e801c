"""The whole report of a results directory, brought up to date incrementally.

Steps: the catalog (catalog.py, rebuilt from the run files; runs of the sweep manifest
without a file are ``pending``), the shared assets, a page for every run file whose
content changed since the last report (manifest.py; pages of runs whose file is gone
are removed), then the index page and its figures when anything about the campaign
changed.  A run file that cannot be read (``damaged``) gets no page and is listed on the
index with its status.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from . import ReportError, require_plotly
from .manifest import (REPORT_MANIFEST, campaign_signature, fingerprint, has_report_manifest, read_report_manifest,
                       write_report_manifest)

#: default report directory inside a results directory
REPORT_DIR = "report"
#: columns a run that is not yet done takes from the done runs when they all agree (a
#: field that is not swept has one value in the whole sweep)
FILLED_COLUMNS = ("k_t1", "n_cells", "alpha", "beta", "profile", "v_lumen_target")


@dataclass
class ReportResult:
    """What a report run did: the index path, the run pages drawn now, those kept as they
    were, those removed, whether the index was redrawn, and the pending runs."""

    index: Path
    drawn: list[str] = field(default_factory=list)
    kept: list[str] = field(default_factory=list)
    removed: list[str] = field(default_factory=list)
    index_drawn: bool = False
    pending: int = 0
    runs: int = 0

    def summary(self) -> str:
        """One line for the terminal."""
        idx = "index redrawn" if self.index_drawn else "index unchanged"
        return (f"report {self.index}: {self.runs} runs ({self.pending} pending); {len(self.drawn)} run page(s) "
                f"drawn, {len(self.kept)} unchanged, {len(self.removed)} removed; {idx}")


def _fill_pending(df):
    """Pending rows take the single value of the done rows in FILLED_COLUMNS."""
    done = df["status"] != "pending"
    for col in FILLED_COLUMNS:
        if col not in df or not done.any():
            continue
        values = df.loc[done, col].dropna().unique()
        if len(values) == 1:
            df[col] = df[col].astype(object)
            df.loc[~done & df[col].isna(), col] = values[0]
    return df


def report_dir_of(results: Path, out: Path | None) -> Path:
    """The report directory: ``out``, else RESULTS/report."""
    return Path(out) if out is not None else Path(results) / REPORT_DIR


def build_report(results: str | Path, out: str | Path | None = None,
                 log: Callable[[str], None] | None = None) -> ReportResult:
    """Write or update the report of ``results`` in ``out`` (default RESULTS/report).
    ReportError (one line) for a path that is not a results directory or a missing extra."""
    from ..campaign.catalog import build_results_catalog
    from ..campaign.results_dir import MANIFEST, NO_SUMMARY, check_results_dir, read_manifest
    from ..model.spec import SpecError
    from ..store import StoreError, read_run
    from .assets import write_assets
    from .figures import draw_figures
    from .index import INDEX, slices_of, write_index
    from .runpage import page_path, row_dict, vtk_path, write_run_page

    results = Path(results)
    try:
        check_results_dir(results)
    except SpecError as err:
        raise ReportError(str(err)) from None
    require_plotly()
    report_dir = report_dir_of(results, Path(out) if out is not None else None)
    if report_dir.exists() and not report_dir.is_dir():
        raise ReportError(f"{report_dir}: exists and is not a directory")
    theirs = [name for name in (INDEX, REPORT_MANIFEST)
              if (report_dir / name).exists() or (report_dir / name).is_symlink()]
    if out is not None and theirs and not has_report_manifest(report_dir):  # -o DIR of someone else's
        raise ReportError(f"{report_dir}: holds {' and '.join(theirs)} but no report manifest of organoid: not a "
                          f"report directory of this tool, nothing overwritten (choose another -o)")
    report_dir.mkdir(parents=True, exist_ok=True)
    say = log or (lambda text: None)

    df = _fill_pending(build_results_catalog(results))
    old = read_report_manifest(report_dir)
    old_runs = old.get("runs", {})
    write_assets(report_dir)
    result = ReportResult(index=report_dir / INDEX, runs=len(df), pending=int((df["status"] == "pending").sum()))
    nav = [("../" + INDEX, "campaign index")]
    runs: dict[str, dict] = {}
    states = []
    for row in df.to_dict("records"):
        rid, status = row["run_id"], row["status"]
        if status in ("pending", *NO_SUMMARY) or not isinstance(row.get("file"), str):
            states.append((rid, status, ""))
            continue
        path = results / row["file"]
        entry = {**fingerprint(path, old_runs.get(rid)), "file": row["file"], "status": status}
        states.append((rid, status, entry["sha256"]))
        runs[rid] = entry
        if old_runs.get(rid, {}).get("sha256") == entry["sha256"] and page_path(report_dir, rid).is_file():
            result.kept.append(rid)
            continue
        try:
            run = read_run(path)
        except StoreError as err:  # changed under us: listed, no page
            say(f"organoid: report: skipped {path}: {err}")
            runs.pop(rid)
            continue
        write_run_page(run, row_dict(row), report_dir, results, nav)
        result.drawn.append(rid)
        say(f"page {page_path(report_dir, rid)}")
    for rid in sorted(set(old_runs) - set(runs)):
        for stale in (page_path(report_dir, rid), vtk_path(report_dir, rid)):
            stale.unlink(missing_ok=True)
        result.removed.append(rid)
    signature = campaign_signature(states, results / MANIFEST)
    if signature != old.get("index_signature") or not result.index.is_file() or result.drawn or result.removed:
        slices = slices_of(df)
        figures = draw_figures(results, report_dir, slices)
        write_index(results, report_dir, df, read_manifest(results), set(runs), figures, slices)
        result.index_drawn = True
    write_report_manifest(report_dir, runs, signature, results)
    return result
