"""A results directory: where its files are, what state each run file is in, the manifest.

Layout (docs/DESIGN.md "Results directory")::

    results/NAME/sweep.json      manifest: the sweep spec as given and its full expansion
                                 (index, run_id, point, replica, seed of every run)
    results/NAME/runs/<id>.h5    one run file per run (store.py), named by the run id
    results/NAME/catalog.csv     one row per run, rebuilt from the run files (catalog.py)

Resume rule: a run whose file exists, is readable, carries its own run id and has
status ``finished``, ``converged`` or ``unstable`` is done and skipped (an unstable run is a
deterministic result of its spec; ``retry_failed`` reruns it).  Anything else --
no file, a damaged or foreign file, a failure record of status ``error`` -- is run
again.  Files are written atomically (store.py), so a sweep killed at any moment
leaves only whole run files and hidden temporary files; the next sweep on the same
host removes the temporary files of dead writers.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from ..model.spec import SpecError
from ..store import SHAPE_STATUSES


RUNS_DIR = "runs"
MANIFEST = "sweep.json"
CATALOG = "catalog.csv"
MANIFEST_FORMAT = "organoid-sweep"

#: Statuses of a run that count as done (skipped by a rerun).
DONE = ("finished", "converged", "unstable")
#: Statuses reported as failures at the end of a sweep.
FAILED = ("unstable", "error", "damaged")


def run_path(out_dir: str | Path, rid: str) -> Path:
    """The run file of run ``rid`` in a results directory."""
    return Path(out_dir) / RUNS_DIR / f"{rid}.h5"


def check_results_dir(path: str | Path) -> Path:
    """SpecError unless ``path`` is a results directory (has runs/ or a manifest)."""
    path = Path(path)
    if not path.is_dir():
        raise SpecError(f"{path}: no such results directory")
    if not (path / RUNS_DIR).is_dir() and not (path / MANIFEST).is_file():
        raise SpecError(f"{path}: not a results directory (no {RUNS_DIR}/ and no {MANIFEST})")
    return path


# ----------------------------------------------------------------------------- state


def read_run_file(path: Path, rid: str | None = None) -> tuple[dict | None, str, str]:
    """(summary, state, message) of the file that should hold run ``rid`` -- the one
    notion of "this file is run X" of sweeps, the catalog and ``organoid status``.

    state: the file's status; ``pending`` (no file); ``damaged`` (unreadable,
    incomplete, or holding another run than ``rid``: a foreign file under this name).
    summary: store.read_summary of a file that is run ``rid`` (None otherwise)."""
    from ..store import StoreError, read_summary

    if not path.is_file():
        return None, "pending", ""
    try:
        attrs = read_summary(path)
    except StoreError as err:
        return None, "damaged", str(err)
    if rid is not None and attrs.get("run_id") != rid:
        return None, "damaged", f"{path}: holds run {attrs.get('run_id')}, not {rid} (a foreign file under this name)"
    return attrs, str(attrs["status"]), str(attrs.get("message", ""))


def run_state(path: Path, rid: str | None = None) -> tuple[str, str]:
    """(state, message) of a run file (:func:`read_run_file`)."""
    _, state, message = read_run_file(path, rid)
    return state, message


def needs_run(state: str, retry_failed: bool = False) -> bool:
    """Whether a run in ``state`` is (re)run by a sweep."""
    return state not in DONE or (retry_failed and state not in SHAPE_STATUSES)


# ----------------------------------------------------------------------------- manifest


def read_manifest(out_dir: str | Path) -> dict | None:
    """The manifest of a results directory, or None if there is none (or it is unreadable)."""
    path = Path(out_dir) / MANIFEST
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and doc.get("format") == MANIFEST_FORMAT else None


def write_text_atomically(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` under a temporary name, then rename it into place."""
    from ..store import fsync_path, temp_path_for

    tmp = temp_path_for(path)
    try:
        with open(tmp, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_path(path.parent)
    return path
