"""The catalog: one row per run (pandas DataFrame), rebuilt from the run files, so it is
never the only copy of anything; results/NAME/catalog.csv is its CSV.

:func:`build_catalog` takes a list of run files (and optionally the manifest of their
sweep, for the swept fields, replicas and pending runs);
:func:`build_results_catalog` is that of a results directory.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterable

from ..model.energy import ENERGY_COLUMNS
from .results_dir import CATALOG, CATALOG_LOCK, DONE, RUNS_DIR, read_manifest, read_run_file, write_text_atomically

#: Catalog columns taken from the resolved spec of each run file (column -> dotted field).
SPEC_COLUMNS = {"name": "name", "n_cells": "model.n_cells", "alpha": "model.alpha", "beta": "model.beta",
                "v_lumen_target": "model.v_lumen", "k_t1": "activity.k_t1", "profile": "activity.profile",
                "activity_scheme": "activity.scheme", "sigma0": "activity.sigma",
                "t_max": "protocol.t_max", "dt": "protocol.dt", "integrator": "protocol.integrator",
                "unstable_retries": "protocol.unstable_retries",
                "t1_length": "t1.length", "t1_resolution": "t1.resolution",
                "t1_flip_back": "t1.flip_back", "t1_refractory_time": "t1.refractory_time",
                "t1_active_on": "t1.active_on", "t1_collapse": "t1.collapse",
                "t1_passive_enabled": "t1.passive", "t1_dl": "t1.dl", "t1_rosette_time": "t1.rosette_time",
                "t1_split_length": "t1.split_length", "t1_edge_trigger": "t1.edge_trigger",
                "position_noise": "initial.position_noise",
                "thomson_hops": "initial.thomson_hops", "face_centre": "model.face_centre",
                "growth": "growth.enabled", "seed": "seed"}
#: Catalog columns taken from the last row of the trace (the final state); a subset of
#: the trace columns of a run file (simulate.TRACE_COLUMNS), "t" becoming final_t and
#: "n_cells" final_n_cells (n_cells is the spec's initial N_c; they differ in growing runs).
CATALOG_TRACE_COLUMNS = ("t", "n_cells", "energy", *ENERGY_COLUMNS, "v_lumen", "cell_volume_mean", "reduced_volume",
                         "t1_passive", "t1_active", "t1_refused",
                         "t1_active_lost", "t1_active_short", "t1_held", "t1_reverted", "cells_n4", "cells_n5", "cells_n6", "cells_n7",
                         "cells_n8")
#: trace columns whose catalog column gets the prefix final_ (the bare name means something else)
FINAL_PREFIXED = ("t", "n_cells")


def trace_catalog_column(name: str) -> str:
    """The catalog column of the final value of trace column ``name``."""
    return f"final_{name}" if name in FINAL_PREFIXED else name


#: /analysis sections whose scalar attributes become catalog columns (a name already
#: taken by another column gets the section as prefix, e.g. shape_reduced_volume).
ANALYSIS_SECTIONS = ("shape", "overlap", "classification")
ANALYSIS_SKIP = ("analysis_version", "thresholds")
#: pair correlations g_gamma(d) of /analysis/shape/correlations written as one column
#: each (:func:`profile_text`), after the analysis sections' columns
CORRELATION_COLUMNS = ("g5", "g7")
#: v(N_c) of a growing run (analysis.growth.growth_profile: entry N_c is the reduced
#: volume of the last main-phase trace row with N_c cells, nan where there is none), one
#: profile column after the correlations; Fig. 4a draws from it without the run files
GROWTH_COLUMN = "v_by_n_cells"
PROFILE_COLUMNS = (*CORRELATION_COLUMNS, GROWTH_COLUMN)
#: significant digits of the values of a profile column (g5, g7, v_by_n_cells)
PROFILE_DIGITS = 6


def profile_text(values) -> str:
    """A profile g(d), d = 0, 1, ..., as one catalog cell: the values at every d in
    order, separated by ';', PROFILE_DIGITS significant digits ("0;2.5;3.16667;...")."""
    return ";".join(f"{float(v):.{PROFILE_DIGITS}g}" for v in values)


def parse_profile(text) -> "np.ndarray | None":
    """The values of a profile cell (:func:`profile_text`), index = d; None for an empty
    cell; ValueError for text that is not such a list."""
    import numpy as np

    if not isinstance(text, str) or not text.strip():
        return None
    return np.array([float(v) for v in text.split(";")], dtype=np.float64)


def shape_digest(shape: dict) -> str:
    """Fingerprint of a final shape: the first 16 hex digits of the SHA-256 of the bytes
    of apical and basal (float64, little-endian) and cell_ptr and cell_verts (int64,
    little-endian), in that order.  Equal digests: the same shape to the last bit."""
    import hashlib

    import numpy as np

    h = hashlib.sha256()
    for key, dtype in (("apical", "<f8"), ("basal", "<f8"), ("cell_ptr", "<i8"), ("cell_verts", "<i8")):
        h.update(np.ascontiguousarray(shape[key], dtype=dtype).tobytes())
    return h.hexdigest()[:16]


def _file_columns(path: Path, grows: bool) -> dict[str, Any]:
    """final_digest (of /final), the CORRELATION_COLUMNS (of an analysed file) and, for
    a growing run (``grows``), the GROWTH_COLUMN of one readable run file; what it lacks
    is left out."""
    import h5py

    from ..analysis.growth import growth_profile
    from ..store import SHAPE_KEYS

    out: dict[str, Any] = {}
    try:
        with h5py.File(path, "r") as f:
            if "final" in f and all(k in f["final"] for k in SHAPE_KEYS):
                out["final_digest"] = shape_digest({k: f["final"][k][()] for k in SHAPE_KEYS})
            corr = f.get("analysis/shape/correlations")
            for name in CORRELATION_COLUMNS:
                if corr is not None and name in corr:
                    out[name] = profile_text(corr[name][()])
            trace = f.get("trace")
            if grows and trace is not None and all(k in trace for k in ("phase", "n_cells", "reduced_volume")):
                profile = growth_profile({k: trace[k][()] for k in ("phase", "n_cells", "reduced_volume")})
                if profile.size:
                    out[GROWTH_COLUMN] = profile_text(profile)
    except (OSError, KeyError, ValueError, TypeError):
        return out
    return out


def _axis_column(dotted: str, taken: set[str]) -> str:
    leaf = dotted.rsplit(".", 1)[-1]
    return leaf if leaf not in taken or SPEC_COLUMNS.get(leaf) == dotted else dotted


def build_catalog(files: Iterable[str | Path], manifest: dict | None = None, root: str | Path | None = None,
                  named_by_id: bool = False):
    """One row per run (pandas DataFrame), from the run files ``files``.

    Rows: every file (status from the file; ``damaged`` when it cannot be read, or, with
    ``named_by_id`` (the files of a results directory, runs/<id>.h5), when it holds
    another run than its name says (results_dir.read_run_file); its run id is then the
    file name's stem) and every run of ``manifest`` (the sweep.json of a
    results directory, :func:`organoid_cli.campaign.results_dir.read_manifest`) without a file
    among ``files`` (``pending``).  Columns: run_id, status, message, the swept fields
    (from the manifest), replica, the SPEC_COLUMNS, k_t1_effective (k_T1^(0) times the
    N_c rescaling factor when it is on), the final trace row (CATALOG_TRACE_COLUMNS:
    final_t, final_n_cells, energy and its terms, reduced volume, T1 counts, polygon
    classes), dt_used, steps, final_digest (:func:`shape_digest` of /final, every file with
    a shape), wall_s, version, created, file (relative to ``root`` if given, else as
    given); then the scalar attributes of the analysis sections (ANALYSIS_SECTIONS) of
    the files that have them, the pair correlations g5, g7 of the analysed files
    (:func:`profile_text` of /analysis/shape/correlations: g_gamma(d) at d = 0, 1, ...,
    analysis.shape.D_MAX) and v(N_c) of the growing runs (GROWTH_COLUMN)."""
    import pandas as pd

    from .expressions import lookup
    from ..model.spec import ActivityParams
    files = [Path(f) for f in files]
    manifest = manifest or {}
    axes = list(manifest.get("axes", []))
    replica_of = {r["run_id"]: r["replica"] for r in manifest.get("runs", [])}
    index_of = {r["run_id"]: r["index"] for r in manifest.get("runs", [])}
    level_of = {r["run_id"]: r["level"] for r in manifest.get("runs", []) if "level" in r}
    taken = set(SPEC_COLUMNS)
    axis_cols = {}
    for a in axes:
        if SPEC_COLUMNS.get(a.rsplit(".", 1)[-1]) == a:
            continue  # already a standard column
        col = _axis_column(a, taken)
        axis_cols[col] = a
        taken.add(col)
    columns = ["run_id", "status", "message", "index", *(["refine_level"] if level_of else []), *axis_cols,
               "replica", *SPEC_COLUMNS, "k_t1_effective",
               *[trace_catalog_column(c) for c in CATALOG_TRACE_COLUMNS], "dt_used", "steps", "final_digest", "wall_s",
               "version", "created", "file"]
    rows = []
    found = set()
    extra: list[str] = []  # analysis columns, in the order first seen
    for path in files:
        rid = path.stem
        row: dict[str, Any] = {"run_id": rid, "file": str(path.relative_to(root) if root is not None else path),
                               "index": index_of.get(rid), "replica": replica_of.get(rid)}
        if level_of:
            row["refine_level"] = level_of.get(rid)
        s, state, message = read_run_file(path, rid if named_by_id else None)
        if s is None:
            row.update(status=state, message=message)
            rows.append(row)
            continue
        found.add(s["run_id"])
        row.update(run_id=s["run_id"], status=s["status"], message=s["message"], steps=s["steps"],
                   wall_s=s["wall_s"], version=s["version"], created=s["created"])
        for col, dotted in {**SPEC_COLUMNS, **axis_cols}.items():
            try:
                row[col] = lookup(s["spec"], dotted)
            except KeyError:
                row[col] = None
        activity = s["spec"].get("activity", {})  # its known fields checked by the reader (model.stored)
        known = {k: v for k, v in activity.items() if k in ActivityParams.model_fields}
        row["k_t1_effective"] = (activity.get("k_t1", 0.0) * ActivityParams.model_validate(known)
                                 .rate_scale(s["spec"]["model"]["n_cells"])) if activity else None
        dt_used = (s.get("rules") or {}).get("dt_used")  # a file from before the retries: the spec's dt
        row["dt_used"] = float(dt_used) if dt_used is not None else row["dt"]
        last = s.get("last", {})
        for c in CATALOG_TRACE_COLUMNS:
            row[trace_catalog_column(c)] = last.get(c)
        if row["final_n_cells"] is None and not s["spec"].get("growth", {}).get("enabled", False):
            row["final_n_cells"] = row["n_cells"]  # a file from before the trace had n_cells: N_c was fixed
        for section in ANALYSIS_SECTIONS:
            for name, value in s.get("analysis", {}).get(section, {}).items():
                if name in ANALYSIS_SKIP:
                    continue
                col = name if name not in columns or name in extra else f"{section}_{name}"
                if col not in extra:
                    extra.append(col)
                row[col] = value
        found_columns = _file_columns(path, bool(s["spec"].get("growth", {}).get("enabled", False)))
        row.update(found_columns)
        for col in PROFILE_COLUMNS:
            if col in found_columns and col not in extra:
                extra.append(col)
        rows.append(row)
    stems = {path.stem for path in files}
    for r in manifest.get("runs", []):
        if r["run_id"] not in found and r["run_id"] not in stems:
            row = {"run_id": r["run_id"], "status": "pending", "message": "", "index": r["index"],
                   "replica": r["replica"], "seed": r["seed"], **({"refine_level": r["level"]} if level_of else {})}
            for col, dotted in axis_cols.items():
                row[col] = r["point"].get(dotted)
            for col, dotted in SPEC_COLUMNS.items():
                if dotted in r["point"]:
                    row[col] = r["point"][dotted]
            rows.append(row)
    df = pd.DataFrame(rows, columns=columns + extra)
    df = df.sort_values(["index", "run_id"], na_position="last", kind="stable").reset_index(drop=True)
    df["index"] = df["index"].astype("Int64")
    df["replica"] = df["replica"].astype("Int64")
    if level_of:
        df["refine_level"] = df["refine_level"].astype("Int64")
    return df


def build_results_catalog(out_dir: str | Path):
    """The catalog (:func:`build_catalog`) of a results directory: the run files in
    runs/, the runs of its manifest, ``file`` relative to ``out_dir``; and the rows of
    imported.csv (the --done catalogs of its sweeps, combine.py) for its runs that have
    no result here (no run file, or one without a final status), with their column
    ``source`` (the catalog each came from; empty for the rows of run files here)."""
    import pandas as pd

    from .combine import imported_rows

    out_dir = Path(out_dir)
    files = sorted((out_dir / RUNS_DIR).glob("*.h5"))
    df = build_catalog(files, read_manifest(out_dir), root=out_dir, named_by_id=True)
    imported = imported_rows(out_dir)
    if imported is None:
        return df
    here = set(df["run_id"][df["status"].isin(DONE)])
    imported = imported[~imported["run_id"].isin(here)]
    if imported.empty:
        return df.assign(source=None)
    mine = df.set_index("run_id")
    plan_columns = [c for c in ("index", "replica", "refine_level") if c in df]
    imported = imported.assign(file=None, **{c: [mine[c].get(r) for r in imported["run_id"]] for c in plan_columns})
    df = df[~df["run_id"].isin(set(imported["run_id"]))]
    columns = list(df.columns) + [c for c in imported.columns if c not in df.columns]
    if "source" not in columns:
        columns.append("source")
    out = pd.concat([df, imported], ignore_index=True).reindex(columns=columns)
    out = out.sort_values(["index", "run_id"], na_position="last", kind="stable").reset_index(drop=True)
    for c in plan_columns:
        out[c] = out[c].astype("Int64")
    return out


def write_catalog(out_dir: str | Path) -> Path:
    """Rebuild results/NAME/catalog.csv from the run files (atomically); return its path.

    The files are read and the catalog written under an exclusive lock (flock on
    ``.catalog.lock``): of two shards ending together, the one that writes last has also
    read last, so a run file renamed into place before either rebuild is never listed
    as pending by the catalog that stays."""
    import fcntl

    out_dir = Path(out_dir)
    fd = os.open(out_dir / CATALOG_LOCK, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        df = build_results_catalog(out_dir)
        return write_text_atomically(out_dir / CATALOG, df.to_csv(index=False, float_format="%.10g"))
    finally:
        os.close(fd)


def catalog_preview(df, max_rows: int = 40) -> str:
    """The catalog columns worth reading on a terminal, as text."""
    cols = [c for c in ("run_id", "status", "n_cells", "alpha", "beta", "k_t1", "replica", "energy",
                        "reduced_volume", "t1_active", "wall_s") if c in df]
    view = df[cols]
    text = view.to_string(index=False, max_rows=max_rows, float_format=lambda x: f"{x:.4g}")
    return text
