"""HDF5 run files: layout, atomic writes, reading back.

One file per run (docs/DESIGN.md "HDF5 run file")::

    /                 attrs: format, spec (resolved spec JSON), run_id, seed, version (with the git
                             commit of a development install: 0.3.0+g<hash>[.dirty]),
                             status, message, wall_s, steps, rules (JSON), created (ISO 8601)
    /final/apical     (V, 3) float64      /final/basal      (V, 3) float64
    /final/cell_ptr   (Nc + 1,) int64     /final/cell_verts (sum of sides,) int64
    /trace/<name>     (T,) one array per trace column, "t" first (creation order kept)
    /snapshots/NNNN   same four datasets as /final, attr t
    /analysis/...     written later by analyze / classify

Files are written to a hidden temporary name in the target directory and renamed
into place only once complete, so a file with the final name is always whole.
A run that raised instead of finishing (status ``error``) is recorded by a file with
the root attributes only (no /final): ``write_failure``.
Everything is plain HDF5: strings are UTF-8 attributes, JSON where a mapping is stored.
"""
from __future__ import annotations

import datetime as _dt
import json
import os
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ._version import full_version
from .atomic import (TEMP_MARK, AtomicHDF5, first_line, fsync_path, local_writer_dead,  # noqa: F401
                     stale_temp_files, temp_files_of, temp_path_for, this_host, write_error)
from .model import protocol as _protocol
from .model import spec as _spec
from .model import stored as _stored

#: Value of the root attribute ``format``; read_run refuses files without it.
FORMAT = "organoid-run"
FORMAT_VERSION = 1

#: Statuses of a run whose final shape is a result: it ran to t_max, or stopped early
#: because nothing was left to happen (protocol.stop_when_converged).  The other
#: statuses: "unstable" (a guard stopped it; the last shape is kept), "error" (the run
#: raised; no /final, see write_failure).
SHAPE_STATUSES = ("finished", "converged")

#: Values of the trace column ``phase`` (model.protocol): pre-relaxation and the main phase.
PHASE_PRE, PHASE_MAIN = _protocol.PHASE_PRE, _protocol.PHASE_MAIN

#: The layout of a run file, one source of truth: the writer's attribute names, the shape
#: datasets and their dtypes come from here, and the documentation's file-format page is
#: generated from it (docs/_ext).  Rows: (path, kind, type, description).
SCHEMA: tuple[tuple[str, str, str, str], ...] = (
    ("/format", "attr", "str", f'"{FORMAT}"; read_run refuses files without it'),
    ("/format_version", "attr", "int", f"layout version, {FORMAT_VERSION}"),
    ("/spec", "attr", "str (JSON)", "the resolved run spec: every field, defaults filled in"),
    ("/run_id", "attr", "str", "16 hex digits of SHA-256 of the resolved spec (model.spec.run_id)"),
    ("/seed", "attr", "int", "seed of every random draw of the run"),
    ("/version", "attr", "str", "version of the code that wrote it; a development install adds the git "
                                "commit: 0.3.0+g<hash>[.dirty]"),
    ("/status", "attr", "str", "finished | converged | unstable | error"),
    ("/message", "attr", "str", "why it stopped, if not finished"),
    ("/wall_s", "attr", "float", "wall time of the run [s]"),
    ("/steps", "attr", "int", "time steps taken (all attempts of protocol.unstable_retries)"),
    ("/rules", "attr", "str (JSON)", "the model conventions in force (dynamics, T1 rules, ...)"),
    ("/created", "attr", "str", "when it was written, ISO 8601 with the UTC offset"),
    ("/final/apical", "dataset", "float64 (V, 3)", "inner (lumen-side) vertex positions"),
    ("/final/basal", "dataset", "float64 (V, 3)", "outer vertex positions, the same indices"),
    ("/final/cell_ptr", "dataset", "int64 (N_c + 1,)", "cell c is the ring cell_verts[cell_ptr[c]:cell_ptr[c+1]]"),
    ("/final/cell_verts", "dataset", "int64 (sum of sides,)", "vertex rings, counter-clockwise seen from outside"),
    ("/trace/<name>", "dataset", "(T,)", "one column per quantity every output.trace_dt, t first "
                                         "(energies, T1 counts, reduced volume, ...; creation order kept)"),
    ("/snapshots/NNNN", "group", "attr t", "the four datasets of /final at time t (every output.snapshot_dt)"),
    ("/analysis/...", "group", "", "written later by organoid analyze and classify"),
)

#: The four topology/position arrays of /final and of every snapshot.
SHAPE_KEYS = tuple(p.split("/")[-1] for p, kind, _, _ in SCHEMA if p.startswith("/final/"))
#: dtype of each shape array (from SCHEMA's type column)
SHAPE_DTYPES = {p.split("/")[-1]: np.dtype(t.split()[0]) for p, _, t, _ in SCHEMA if p.startswith("/final/")}

#: Root attributes every complete run file carries.
REQUIRED_ATTRS = tuple(p[1:] for p, kind, _, _ in SCHEMA if kind == "attr" and p != "/format_version")

# Compress only arrays big enough for it to matter; small ones stay contiguous.
_COMPRESS_MIN = 4096
_COMPRESSION = dict(compression="gzip", compression_opts=4, shuffle=True)


class StoreError(RuntimeError):
    """A run file that cannot be read or written; the message is one line naming the file."""


def _atomic(path: Path, verb: str = "write") -> AtomicHDF5:
    """An HDF5 file written whole under ``path`` (atomic.AtomicHDF5), failing with StoreError."""
    return AtomicHDF5(path, verb, StoreError)


# ----------------------------------------------------------------------------- writing


def _shape_arrays(obj: Any, where: str) -> dict[str, np.ndarray]:
    """Validate and convert one shape (final or snapshot) to contiguous typed arrays."""
    get = obj.get if isinstance(obj, dict) else (lambda k: getattr(obj, k, None))
    out: dict[str, np.ndarray] = {}
    for key in SHAPE_KEYS:
        value = get(key)
        if value is None:
            raise StoreError(f"{where}: missing {key}")
        dtype = SHAPE_DTYPES[key]
        out[key] = np.ascontiguousarray(value, dtype=dtype)
    a, b, ptr, verts = (out[k] for k in SHAPE_KEYS)
    if a.ndim != 2 or a.shape[1] != 3 or b.shape != a.shape:
        raise StoreError(f"{where}: apical/basal must both be (V, 3), got {a.shape} and {b.shape}")
    if ptr.ndim != 1 or ptr.size < 1 or verts.ndim != 1 or ptr[0] != 0 or ptr[-1] != verts.size:
        raise StoreError(f"{where}: cell_ptr/cell_verts are not a CSR ring list")
    return out


def _dataset(group: h5py.Group, name: str, data: np.ndarray, compress: bool) -> None:
    kwargs = _COMPRESSION if compress and data.size >= _COMPRESS_MIN else {}
    group.create_dataset(name, data=data, **kwargs)


def _write_shape(group: h5py.Group, arrays: dict[str, np.ndarray], compress: bool) -> None:
    for key in SHAPE_KEYS:
        _dataset(group, key, arrays[key], compress)


def _write_attrs(f: h5py.File, spec, result) -> None:
    from .model.spec import run_id

    attrs = f.attrs
    attrs["format"] = FORMAT
    attrs["format_version"] = FORMAT_VERSION
    attrs["spec"] = spec.to_json()
    attrs["run_id"] = run_id(spec)
    attrs["seed"] = int(spec.seed)
    attrs["version"] = full_version()  # "0.3.0+g<commit>[.dirty]" in a git checkout
    attrs["status"] = str(result.status)
    attrs["message"] = str(result.message or "")
    attrs["wall_s"] = float(result.wall_s)
    attrs["steps"] = int(result.steps)
    attrs["rules"] = json.dumps(dict(result.rules or {}), sort_keys=True)
    attrs["created"] = _dt.datetime.now(_dt.timezone.utc).astimezone().isoformat(timespec="seconds")


def _write_final(f: h5py.File, final: dict[str, np.ndarray]) -> None:
    _write_shape(f.create_group("final"), final, compress=False)


def _write_trace(f: h5py.File, trace: dict[str, np.ndarray]) -> None:
    group = f.create_group("trace", track_order=True)
    for name, column in trace.items():
        _dataset(group, name, column, compress=True)


def _prepare(result) -> tuple[dict, dict, list]:
    """Check the whole result before touching the disk."""
    final = _shape_arrays(result, "result")
    trace: dict[str, np.ndarray] = {}
    length = None
    for name, column in (result.trace or {}).items():
        if not name or "/" in name:
            raise StoreError(f"result.trace: bad column name {name!r}")
        arr = np.asarray(column)
        if arr.ndim != 1:
            raise StoreError(f"result.trace[{name!r}]: expected a 1D array, got shape {arr.shape}")
        if length is not None and arr.size != length:
            raise StoreError(f"result.trace[{name!r}]: length {arr.size}, other columns {length}")
        length = arr.size
        trace[name] = arr
    snapshots = []
    for i, snap in enumerate(result.snapshots or []):
        if "t" not in snap:
            raise StoreError(f"result.snapshots[{i}]: missing t")
        snapshots.append((float(snap["t"]), _shape_arrays(snap, f"result.snapshots[{i}]")))
    return final, trace, snapshots


class RunWriter:
    """A run file written while its run goes: snapshots go to the disk as they are taken.

    Use as a context manager around :func:`organoid_cli.simulate.simulate`, passing the
    writer as its ``snapshot_sink``; then :meth:`finish` with the result::

        with RunWriter(path, spec) as writer:
            result = simulate(spec, snapshot_sink=writer)
            writer.finish(result)

    Memory stays that of one snapshot however many the spec asks for (output.snapshot_dt
    = dt over a long run included).  Until :meth:`finish` the file lives under a hidden
    temporary name in the target directory; leaving the block without it (an error, an
    interrupt) removes that file and leaves an existing file at ``path`` untouched.  A
    full disk raises StoreError at the first snapshot that does not fit."""

    def __init__(self, path: str | Path, spec):
        self.path, self.spec = Path(path), spec
        self._file = _atomic(self.path)
        self._snapshots: h5py.Group | None = None
        self.n_snapshots = 0

    def __enter__(self) -> "RunWriter":
        self._start()
        return self

    def __exit__(self, *exc) -> None:
        self._file.discard()  # a no-op after finish()

    def _start(self) -> None:
        f = self._file.open("w")
        self._snapshots = f.create_group("snapshots", track_order=True)
        self.n_snapshots = 0

    def snapshot(self, t: float, apical, basal, cell_ptr, cell_verts) -> None:
        """Write one snapshot (time t [tau_0], the four shape arrays of /final) now."""
        self._append(t, _shape_arrays(dict(apical=apical, basal=basal, cell_ptr=cell_ptr, cell_verts=cell_verts),
                                      f"snapshot at t = {t:g}"))

    def _append(self, t: float, arrays: dict[str, np.ndarray]) -> None:
        group = self._snapshots.create_group(f"{self.n_snapshots:04d}")
        group.attrs["t"] = float(t)
        _write_shape(group, arrays, compress=True)
        self.n_snapshots += 1
        self._file.check()

    def restart(self) -> None:
        """Drop every snapshot written so far (a rerun of the run from its start:
        protocol.unstable_retries): the temporary file starts again, empty."""
        self._file.discard()
        self._file = _atomic(self.path)
        self._start()

    def finish(self, result) -> Path:
        """Write the result (attributes, /final, /trace, and any snapshots it holds itself),
        then rename the file into place.  Returns the final path."""
        final, trace, snapshots = _prepare(result)
        f = self._file.file
        _write_attrs(f, self.spec, result)
        _write_final(f, final)
        _write_trace(f, trace)
        for t, arrays in snapshots:  # checked by _prepare
            self._append(t, arrays)
        width = len(str(self.n_snapshots - 1))
        if width > 4:  # one width for all, so that names sort as numbers; creation order kept
            wide = f.create_group("snapshots.wide", track_order=True)
            for i in range(self.n_snapshots):
                f.move(f"snapshots/{i:04d}", f"snapshots.wide/{i:0{width}d}")
            del f["snapshots"]
            f.move("snapshots.wide", "snapshots")
            self._snapshots = wide
        return self._file.commit()


def write_run(path: str | Path, spec, result) -> Path:
    """Write one run (a RunSpec and its SimulationResult) to ``path`` atomically.

    The data go to a hidden temporary file in the same directory, which is flushed,
    closed and then renamed over ``path``; on any error (or interrupt) the temporary
    file is removed and an existing file at ``path`` is left untouched (:class:`RunWriter`,
    which also streams the snapshots of a run in progress).
    Returns the final path.  Raises StoreError for an inconsistent result or an
    unwritable destination.
    """
    with RunWriter(path, spec) as writer:  # finish() checks the whole result before writing it
        return writer.finish(result)


def write_failure(path: str | Path, spec, message: str, wall_s: float = 0.0, status: str = "error") -> Path:
    """Record a run that raised instead of producing a result: a run file with the root
    attributes only (status ``error``, the message, no /final), written atomically."""
    from types import SimpleNamespace

    record = SimpleNamespace(status=status, message=message, wall_s=wall_s, steps=0, rules={})
    target = _atomic(Path(path))
    try:
        _write_attrs(target.open("w"), spec, record)
        return target.commit()
    finally:
        target.discard()


def _write_tree(group: h5py.Group, tree: dict[str, Any]) -> None:
    """A nested mapping as HDF5: mappings -> groups, arrays and lists -> datasets,
    numbers, strings and booleans -> attributes (None -> attribute "none" absent)."""
    for key, value in tree.items():
        if "/" in key or not key:
            raise StoreError(f"analysis: bad name {key!r}")
        if isinstance(value, dict):
            _write_tree(group.create_group(key, track_order=True), value)
        elif isinstance(value, (np.ndarray, list, tuple)):
            arr = np.asarray(value)
            if arr.dtype == object:
                raise StoreError(f"analysis: {key!r} is not a numeric array")
            _dataset(group, key, arr, compress=True)
        elif value is None:
            continue
        elif isinstance(value, (bool, np.bool_)):
            group.attrs[key] = bool(value)
        elif isinstance(value, (int, float, str, np.integer, np.floating)):
            group.attrs[key] = value
        else:
            raise StoreError(f"analysis: {key!r} has unsupported type {type(value).__name__}")


def write_analysis(path: str | Path, sections: dict[str, dict[str, Any]]) -> Path:
    """Replace sections of /analysis in a run file (e.g. {"shape": {...}}), atomically.

    The file is copied to a temporary name, the sections are deleted and rewritten there
    (other sections stay), and the copy is renamed over the original: an interrupted
    update leaves the old file whole.  Each section is a nested mapping (_write_tree)."""
    path = Path(path)
    read_attrs(path)  # refuses foreign or damaged files with a one-line StoreError
    target = _atomic(path, verb="update")
    try:
        f = target.open("r+", copy_of=path)  # a copy on the disk, updated there
        group = f.require_group("analysis")
        for name, tree in sections.items():
            if name in group:
                del group[name]
            _write_tree(group.create_group(name, track_order=True), tree)
        target.check()
        return target.commit()
    finally:
        target.discard()


# ----------------------------------------------------------------------------- reading


def _decode(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist() if value.ndim else value.item()
    return value


class StoreBusy(StoreError):
    """A run file another process holds open for writing (HDF5 file lock): not damaged."""


def _open(path: Path) -> h5py.File:
    if not path.is_file():
        raise StoreError(f"{path}: no such run file")
    try:
        return h5py.File(path, "r")
    except OSError as err:
        if "unable to lock file" in str(err) or getattr(err, "errno", None) in (11, 35):
            raise StoreBusy(f"{path}: busy (held open by another process); left as it is") from None
        raise StoreError(f"{path}: not a readable HDF5 file ({first_line(err)})") from None


def _attrs(f: h5py.File, path: Path) -> dict[str, Any]:
    try:
        raw = {k: _decode(v) for k, v in f.attrs.items()}
    except (OSError, KeyError, RuntimeError, ValueError, TypeError) as err:
        raise StoreError(f"{path}: damaged run file (attributes unreadable: {first_line(err)})") from None
    if raw.get("format") != FORMAT:
        raise StoreError(f"{path}: not an organoid run file (no format={FORMAT!r} attribute)")
    missing = [k for k in REQUIRED_ATTRS if k not in raw]
    if missing:
        raise StoreError(f"{path}: incomplete run file (missing attributes: {', '.join(missing)})")
    for key in ("spec", "rules"):
        try:
            raw[key] = json.loads(raw[key])
        except (TypeError, ValueError, RecursionError):
            raise StoreError(f"{path}: incomplete run file (attribute {key} is not JSON)") from None
        if not isinstance(raw[key], dict):
            raise StoreError(f"{path}: damaged run file (attribute {key} is not a JSON mapping)")
    for key, kind in (("run_id", str), ("status", str), ("message", str), ("version", str), ("created", str),
                      ("steps", int), ("seed", int), ("wall_s", (int, float))):
        if not isinstance(raw[key], kind) or isinstance(raw[key], bool):
            raise StoreError(f"{path}: damaged run file (attribute {key} is not a "
                             f"{'number' if key == 'wall_s' else kind.__name__})")
    why = _stored.stored_spec_problem(raw["spec"]) or _stored.stored_rules_problem(raw["rules"])
    if why:
        raise StoreError(f"{path}: damaged run file ({why})")
    return raw


# ----------------------------------------------------------------------------- validation
# check_layout before any data is read: no dataset read from another file (links,
# external storage, virtual datasets), no array larger than the file's spec allows.

#: Most bytes of data one run file may declare (uncompressed): the default of the spec's
#: limits.max_file_bytes, which refuses runs whose file would be larger.
MAX_RUN_BYTES = _spec.MAX_FILE_BYTES
_MAX_OBJECTS = 200_000  # groups and datasets in one file
_MAX_DEPTH = 8


def _expected_sizes(spec: dict) -> tuple[int, int]:
    """(most cells, most trace rows) a run of ``spec`` (the file's own) can have."""
    def num(section, key, default):
        value = spec.get(section, {}).get(key, default) if isinstance(spec.get(section, {}), dict) else default
        return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else float(default)

    cells = num("model", "n_cells", 5000)
    if spec.get("growth", {}).get("enabled", False) if isinstance(spec.get("growth"), dict) else False:
        cells = max(cells, num("growth", "target_n_cells", 5000)) + 2
    span = num("protocol", "t_pre", 0.0) + num("protocol", "t_max", 0.0)
    trace_dt = num("output", "trace_dt", 1.0)
    rows = 2 * span / trace_dt + 16 if np.isfinite(span) and trace_dt > 0 else np.inf
    return int(min(max(cells, 12), 10**7)), int(min(max(rows, 100_000), 10**9))  # rows: 100,000 at least


def check_layout(f: h5py.File, path: Path, spec: dict) -> None:
    """StoreError ("damaged run file (why)") unless every object of ``f`` is a plain group
    or a dataset stored in this file, the shape arrays have the shapes and types the
    file's spec allows, the trace is not longer than the spec's span, and all data
    together stay under MAX_RUN_BYTES.  Reads metadata only."""
    cells, rows = _expected_sizes(spec)
    state = {"objects": 0, "bytes": 0}

    def bad(why: str) -> StoreError:
        return StoreError(f"{path}: damaged run file ({why})")

    def walk(group: h5py.Group, where: str, depth: int) -> None:
        if depth > _MAX_DEPTH:
            raise bad(f"{where}: nested deeper than {_MAX_DEPTH} groups")
        for name in group:
            state["objects"] += 1
            if state["objects"] > _MAX_OBJECTS:
                raise bad(f"more than {_MAX_OBJECTS} objects")
            link = group.get(name, getlink=True)
            at = f"{where.rstrip('/')}/{name}"
            if not isinstance(link, h5py.HardLink):
                raise bad(f"{at} is a {type(link).__name__} (links to other objects or files are refused)")
            item = group[name]
            if isinstance(item, h5py.Group):
                walk(item, at, depth + 1)
                continue
            if not isinstance(item, h5py.Dataset):  # a committed datatype, ...
                raise bad(f"{at} is a {type(item).__name__}, not a group or a dataset")
            if item.is_virtual or item.external:
                raise bad(f"{at} is stored outside the file ({'virtual' if item.is_virtual else 'external'})")
            if item.dtype.kind not in "biufS":
                raise bad(f"{at} has dtype {item.dtype}, not numeric")
            state["bytes"] += int(np.prod(item.shape, dtype=np.float64)) * item.dtype.itemsize
            if state["bytes"] > MAX_RUN_BYTES:
                raise bad(f"declares more than {MAX_RUN_BYTES} bytes of data")

    walk(f, "/", 0)
    for name in ("final", "trace", "snapshots", "analysis"):
        if name in f and not isinstance(f[name], h5py.Group):
            raise bad(f"/{name} is not a group")
    groups = [("/final", f["final"])] if "final" in f else []
    if "snapshots" in f:
        groups += [(f"/snapshots/{n}", g) for n, g in f["snapshots"].items()]
    for where, group in groups:
        if not isinstance(group, h5py.Group):
            raise bad(f"{where} is not a group")
        for key in SHAPE_KEYS:
            if key not in group or not isinstance(group[key], h5py.Dataset):
                raise bad(f"missing {where}/{key}")
        a, b, ptr, verts = (group[k] for k in SHAPE_KEYS)
        if a.ndim != 2 or a.shape[1:] != (3,) or b.shape != a.shape or a.dtype.kind != "f" or b.dtype.kind != "f":
            raise bad(f"{where}: apical/basal are not two (V, 3) float arrays")
        if ptr.ndim != 1 or verts.ndim != 1 or ptr.dtype.kind not in "iu" or verts.dtype.kind not in "iu":
            raise bad(f"{where}: cell_ptr/cell_verts are not 1D integer arrays")
        if not 2 <= ptr.shape[0] <= cells + 1 or a.shape[0] > 2 * cells + 8 or verts.shape[0] > 6 * cells + 12:
            raise bad(f"{where}: {ptr.shape[0] - 1} cells, {a.shape[0]} vertices: not a shape of its spec "
                      f"(at most {cells} cells)")
    if "trace" in f:
        for name, ds in f["trace"].items():
            if not isinstance(ds, h5py.Dataset):
                raise bad(f"/trace/{name} is a group, not a column")
            if ds.ndim != 1 or ds.shape[0] > rows:
                raise bad(f"/trace/{name}: shape {ds.shape}, at most {rows} rows for its spec")
            if ds.dtype.kind not in "biuf":
                raise bad(f"/trace/{name} has dtype {ds.dtype}, not a number column")


def check_shape_values(shape: dict[str, np.ndarray], where: str, path: Path) -> None:
    """StoreError unless a read shape is a whole ring list over finite vertices."""
    a, b, ptr, verts = (shape[k] for k in SHAPE_KEYS)
    why = ""
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        why = "coordinates that are not finite"
    elif ptr[0] != 0 or ptr[-1] != verts.size or (np.diff(ptr) < 3).any():
        why = "a cell_ptr that is not a ring list of cell_verts"
    elif verts.size and (verts.min() < 0 or verts.max() >= a.shape[0]):
        why = "vertex indices out of range"
    if why:
        raise StoreError(f"{path}: damaged run file ({where} has {why})")


def _read_shape(group: h5py.Group, where: str, path: Path) -> dict[str, np.ndarray]:
    out = {key: group[key][()] for key in SHAPE_KEYS}
    check_shape_values(out, where, path)
    return out


def _read_tree(group: h5py.Group) -> dict[str, Any]:
    out: dict[str, Any] = {k: _decode(v) for k, v in group.attrs.items()}
    for name, item in group.items():
        out[name] = _read_tree(item) if isinstance(item, h5py.Group) else item[()]
    return out


def _checked(path: Path, read) -> dict[str, Any]:
    """``read(f, attrs)`` on the open, layout-checked file; any HDF5 or data error as one
    StoreError line ("damaged run file (why)")."""
    with _open(path) as f:
        run = _attrs(f, path)
        try:
            check_layout(f, path, run["spec"])
            read(f, run)
        except StoreError:
            raise
        except (OSError, KeyError, RuntimeError, ValueError, TypeError, IndexError, AttributeError,
                RecursionError) as err:
            raise StoreError(f"{path}: damaged run file ({first_line(err)})") from None
    run["path"] = str(path)
    return run


def read_attrs(path: str | Path) -> dict[str, Any]:
    """Only the root attributes (cheap; for resume checks and catalogs); spec/rules as dicts."""
    path = Path(path)
    with _open(path) as f:
        return _attrs(f, path)


def read_run(path: str | Path) -> dict[str, Any]:
    """Read a run file back into plain Python / numpy objects: the one validating reader.

    Returns a dict with every root attribute at the top level (``spec`` and ``rules``
    decoded from JSON to dicts), ``final`` (dict of the four shape arrays; None for a
    failure record of status ``error``), ``trace`` (dict name -> 1D array, stored order),
    ``snapshots`` (list of dicts with ``t`` and the four arrays), ``analysis`` (nested
    dict, empty if not analysed) and ``path``.  Raises StoreError (one line) for a
    missing, non-HDF5, foreign, incomplete or damaged file (check_layout before reading,
    check_shape_values after), StoreBusy for a file another process holds open.
    """
    def read(f: h5py.File, run: dict) -> None:
        if "final" in f:
            run["final"] = _read_shape(f["final"], "/final", path)
        elif run["status"] == "error":  # a failure record (write_failure)
            run["final"] = None
        else:
            raise StoreError(f"{path}: incomplete run file (no /final group)")
        run["trace"] = {name: ds[()] for name, ds in f["trace"].items()} if "trace" in f else {}
        snapshots = []
        for name in sorted(f["snapshots"]) if "snapshots" in f else []:
            snap = f["snapshots"][name]
            t = _decode(snap.attrs.get("t", np.nan))
            if not isinstance(t, (int, float)) or not np.isfinite(t):
                raise StoreError(f"{path}: damaged run file (/snapshots/{name} has no finite time t)")
            snapshots.append({"t": float(t), **_read_shape(snap, f"/snapshots/{name}", path)})
        run["snapshots"] = snapshots
        run["analysis"] = _read_tree(f["analysis"]) if "analysis" in f else {}

    path = Path(path)
    return _checked(path, read)


def read_summary(path: str | Path) -> dict[str, Any]:
    """Root attributes plus ``last`` (the final row of /trace as a dict; empty for a
    failure record) and ``analysis`` (the attributes of each /analysis section, e.g.
    analysis["shape"]["reduced_volume"]).  Reads a few bytes per column, after the same
    layout check as read_run; for catalogs and resume checks."""
    def read(f: h5py.File, run: dict) -> None:
        trace = f["trace"] if "trace" in f else {}
        run["last"] = {name: _decode(ds[-1]) for name, ds in trace.items() if ds.shape and ds.shape[0]}
        analysis = f["analysis"] if "analysis" in f else {}
        run["analysis"] = {name: {k: _decode(v) for k, v in group.attrs.items()}
                           for name, group in analysis.items() if isinstance(group, h5py.Group)}
        run["complete"] = "final" in f or run["status"] == "error"

    path = Path(path)
    run = _checked(path, read)
    if not run["complete"]:
        raise StoreError(f"{path}: incomplete run file (no /final group)")
    run["path"] = str(path)
    return run
