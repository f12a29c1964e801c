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
CATALOG_LOCK = ".catalog.lock"  # serialises catalog rebuilds (catalog.write_catalog)
MANIFEST_FORMAT = "organoid-sweep"

#: Statuses of a run that count as done (skipped by a rerun).
DONE = ("finished", "converged", "unstable")
#: Statuses reported as failures at the end of a sweep.
FAILED = ("unstable", "error", "damaged", "foreign")
#: States of a run file that gives no summary: unreadable (``damaged``), held open by
#: another process (``busy``: left alone, not rerun), or holding another run under this
#: run's name (``foreign``: kept as runs/<id>.h5.foreign-N when the run is run).
NO_SUMMARY = ("damaged", "busy", "foreign")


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


def check_own_results_dir(path: str | Path) -> None:
    """SpecError (one line) when ``path`` holds a catalog.csv or sweep.json that this tool
    did not write: no sweep manifest of ours (format organoid-sweep) beside them.  A sweep
    never overwrites the files of a directory it did not create."""
    path = Path(path)
    if not path.is_dir():
        return
    theirs = [name for name in (MANIFEST, CATALOG) if (path / name).exists() or (path / name).is_symlink()]
    # the manifest is read after the files are seen: a concurrent sweep of this tool that
    # renames its manifest into place in between is then recognised, not refused
    if theirs and read_manifest(path) is None:
        raise SpecError(f"{path}: holds {' and '.join(theirs)} but no sweep manifest of organoid: not a results "
                        f"directory of this tool, nothing overwritten (choose another -o)")


# ----------------------------------------------------------------------------- state


def read_run_file(path: Path, rid: str | None = None) -> tuple[dict | None, str, str]:
    """(summary, state, message) of the file that should hold run ``rid`` -- the one
    notion of "this file is run X" of sweeps, the catalog and ``organoid status``.

    state: the file's status; ``pending`` (no file); ``damaged`` (unreadable or
    incomplete: store.read_summary's validation); ``busy`` (another process holds the
    file open); ``foreign`` (a whole run file of another run than ``rid``).
    summary: store.read_summary of a file that is run ``rid`` (None otherwise)."""
    from ..store import StoreBusy, StoreError, read_summary

    if not path.is_file():
        return None, "pending", ""
    try:
        attrs = read_summary(path)
    except StoreBusy as err:
        return None, "busy", str(err)
    except StoreError as err:
        return None, "damaged", str(err)
    if rid is not None and attrs.get("run_id") != rid:
        return None, "foreign", f"{path}: holds run {attrs.get('run_id')}, not {rid} (a foreign file under this name)"
    return attrs, str(attrs["status"]), str(attrs.get("message", ""))


def run_state(path: Path, rid: str | None = None) -> tuple[str, str]:
    """(state, message) of a run file (:func:`read_run_file`)."""
    _, state, message = read_run_file(path, rid)
    return state, message


def needs_run(state: str, retry_failed: bool = False) -> bool:
    """Whether a run in ``state`` is (re)run by a sweep (never a ``busy`` one)."""
    if state == "busy":
        return False
    return state not in DONE or (retry_failed and state not in SHAPE_STATUSES)


def set_aside_foreign(path: Path) -> Path:
    """Rename the foreign file at ``path`` to the first free ``<name>.foreign-N`` (never
    over an existing file) and return the new name."""
    for n in range(1, 10_000):
        aside = path.with_name(f"{path.name}.foreign-{n}")
        try:
            os.link(path, aside)  # fails if ``aside`` exists: nothing is replaced
        except FileExistsError:
            continue
        path.unlink()
        return aside
    raise OSError(f"{path}: no free .foreign-N name")  # pragma: no cover


# ----------------------------------------------------------------------------- manifest


def read_manifest(out_dir: str | Path) -> dict | None:
    """The manifest of a results directory, or None if there is none, it is unreadable,
    or it is not one this tool writes (manifest_ok): an edited or crafted sweep.json is
    not trusted."""
    path = Path(out_dir) / MANIFEST
    try:
        if path.stat().st_size > MAX_MANIFEST_BYTES:
            return None
        doc = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError, UnicodeDecodeError):
        return None
    return doc if manifest_ok(doc) else None


#: Largest sweep.json read (a million runs take about 200 MB).
MAX_MANIFEST_BYTES = 512 * 2**20


def manifest_ok(doc) -> bool:
    """Whether ``doc`` has the layout of plan.write_manifest: format, a name, axes (a list
    of dotted names) and runs (each with run_id, index, replica, seed, point; an
    optional level), refinement (optional) with a text."""
    def is_int(x):
        return isinstance(x, int) and not isinstance(x, bool)

    if not isinstance(doc, dict) or doc.get("format") != MANIFEST_FORMAT or not isinstance(doc.get("name"), str):
        return False
    axes, runs, ref = doc.get("axes", []), doc.get("runs", []), doc.get("refinement")
    if not isinstance(axes, list) or not all(isinstance(a, str) for a in axes) or not isinstance(runs, list):
        return False
    if ref is not None and not (isinstance(ref, dict) and isinstance(ref.get("text", ""), str)):
        return False
    if ("sweep" in doc and not isinstance(doc["sweep"], dict)) or not isinstance(doc.get("source") or "", str):
        return False
    return all(isinstance(r, dict) and isinstance(r.get("run_id"), str) and is_int(r.get("index"))
               and is_int(r.get("replica")) and is_int(r.get("seed")) and isinstance(r.get("point"), dict)
               and (is_int(r["level"]) if "level" in r else True) for r in runs)


def write_text_atomically(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` under a temporary name, then rename it into place."""
    return _replace_atomically(Path(path), lambda tmp: tmp.write_text(text))


def copy_file_atomically(src: Path, path: Path) -> Path:
    """Copy the file ``src`` to ``path`` under a temporary name, then rename it into place."""
    import shutil

    return _replace_atomically(Path(path), lambda tmp: shutil.copyfile(src, tmp))


def _replace_atomically(path: Path, write) -> Path:
    """``write(tmp)`` fills a fresh temporary name (store.temp_path_for: created with O_EXCL,
    never a planted link), which is flushed and renamed over ``path``; on any error the
    temporary file is removed and ``path`` is left as it was."""
    from ..store import fsync_path, temp_path_for

    tmp = None
    try:
        tmp = temp_path_for(path)
        write(tmp)
        fsync_path(tmp)
        os.replace(tmp, path)
    except BaseException as err:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
        if isinstance(err, OSError) and err.errno is not None:  # named by the file meant, not its temporary name
            raise OSError(err.errno, err.strerror or str(err), str(path)) from None
        raise
    fsync_path(path.parent)
    return path
