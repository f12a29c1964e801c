"""What a report was drawn from: REPORT/report.json, so a rerun redraws only what changed.

For every run page it records the run file's size, modification time (ns) and SHA-256;
a rerun redraws a page when the file's hash differs (the hash is recomputed only when
size or mtime changed, so an untouched results directory costs a stat per file), when
the page is missing, or when the report format (REPORT_VERSION) changed.  The index
page and its figures are redrawn when the signature of the whole campaign (every run's
status and hash, pending runs included, and the sweep manifest) differs from the one
recorded.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

REPORT_MANIFEST = "report.json"
REPORT_FORMAT = "organoid-report"
#: bump when pages change their content or layout, so every page is redrawn once
REPORT_VERSION = 1


def file_hash(path: Path) -> str:
    """SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def fingerprint(path: Path, old: dict | None = None) -> dict[str, Any]:
    """size, mtime_ns and sha256 of a run file; the hash of ``old`` is reused when size and
    mtime are the same."""
    st = path.stat()
    entry = {"size": st.st_size, "mtime_ns": st.st_mtime_ns}
    if old and old.get("size") == entry["size"] and old.get("mtime_ns") == entry["mtime_ns"] and old.get("sha256"):
        entry["sha256"] = old["sha256"]
    else:
        entry["sha256"] = file_hash(path)
    return entry


def read_report_manifest(report_dir: Path) -> dict:
    """The recorded state of a report ({} when there is none, it is unreadable, or it is
    of another REPORT_VERSION: then everything is redrawn)."""
    try:
        doc = json.loads((report_dir / REPORT_MANIFEST).read_text())
    except (OSError, ValueError):
        return {}
    if not isinstance(doc, dict) or doc.get("format") != REPORT_FORMAT or doc.get("version") != REPORT_VERSION:
        return {}
    runs = doc.get("runs")
    # only run ids (16 hex digits) name pages: a key such as "../../x" or "/etc/x" of an
    # edited report.json never makes a path outside the report directory
    doc["runs"] = {rid: entry for rid, entry in runs.items() if is_run_id(rid) and isinstance(entry, dict)} \
        if isinstance(runs, dict) else {}
    if not isinstance(doc.get("index_signature"), str):
        doc["index_signature"] = ""
    return doc


def is_run_id(text) -> bool:
    """True for a run id as model.spec.run_id makes them: 16 lowercase hex digits."""
    return isinstance(text, str) and len(text) == 16 and all(c in "0123456789abcdef" for c in text)


def has_report_manifest(report_dir: Path) -> bool:
    """Whether ``report_dir`` carries a report manifest of this tool (any version)."""
    try:
        doc = json.loads((report_dir / REPORT_MANIFEST).read_text())
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and doc.get("format") == REPORT_FORMAT


def write_report_manifest(report_dir: Path, runs: dict[str, dict], signature: str, results_dir: Path) -> Path:
    """Record the state the report was drawn from (atomically)."""
    from ..campaign.results_dir import write_text_atomically

    doc = {"format": REPORT_FORMAT, "version": REPORT_VERSION, "results": os.path.relpath(results_dir.resolve(), report_dir.resolve()),
           "index_signature": signature, "runs": runs}
    return write_text_atomically(report_dir / REPORT_MANIFEST, json.dumps(doc, indent=1, sort_keys=True))


def campaign_signature(states: list[tuple[str, str, str]], sweep_manifest: Path) -> str:
    """A hash of (run id, status, file hash) of every run and of the sweep manifest."""
    h = hashlib.sha256(json.dumps([REPORT_VERSION, sorted(states)]).encode())
    if sweep_manifest.is_file():
        h.update(file_hash(sweep_manifest).encode())
    return h.hexdigest()
