"""Crafted run files and results directories for the hostile-file tests (issue 38): each
DAMAGES entry turns a copy of a good run file into one kind of hostile file, written here
with h5py (no committed binaries).  ``VICTIM`` text is what a file must never leak."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import h5py
import numpy as np

#: Bytes of a file outside the results that a crafted run file points at.
VICTIM = b"VICTIM-SECRET-0123456789-" * 40


def _replace(f: h5py.File, where: str, **kwargs) -> None:
    del f[where]
    f.create_dataset(where, **kwargs)


def _external_storage(f, victim):
    ds = f["final/apical"]
    shape, dtype = ds.shape, ds.dtype
    del f["final/apical"]
    f.create_dataset("final/apical", shape=shape, dtype=dtype, external=[(str(victim), 0, h5py.h5f.UNLIMITED)])
    tshape = f["trace/t"].shape
    del f["trace/t"]
    f.create_dataset("trace/t", shape=tshape, dtype="f8", external=[(str(victim), 0, h5py.h5f.UNLIMITED)])


def _external_link(f, victim):
    other = Path(victim).with_suffix(".h5")
    with h5py.File(other, "w") as g:
        g["data"] = np.frombuffer(VICTIM[:len(VICTIM) // 8 * 8], dtype="f8")
    del f["trace/t"]
    f["trace/t"] = h5py.ExternalLink(str(other), "/data")


def _virtual(f, victim):
    other = Path(victim).with_suffix(".vds.h5")
    n = min(f["trace/t"].shape[0], 10_000)  # (after huge_trace: not 2.4 GB of data)
    with h5py.File(other, "w") as g:
        g["data"] = np.arange(n, dtype="f8")
    layout = h5py.VirtualLayout(shape=(n,), dtype="f8")
    layout[:] = h5py.VirtualSource(str(other), "data", shape=(n,))
    del f["trace/t"]
    f["trace"].create_virtual_dataset("t", layout)


def _huge_trace(f, victim):
    """A 300-million-row trace: a few KB on disk (chunks never written), 2.4 GB to read."""
    for name in list(f["trace"]):
        del f["trace"][name]
        f["trace"].create_dataset(name, shape=(300_000_000,), dtype="f8", chunks=(1 << 20,), compression="gzip")


def _long_trace(f, victim):
    """A trace of 200,000 rows where the spec allows at most 100,000: small, but not its run's."""
    name = next(iter(f["trace"]))
    del f["trace"][name]
    f["trace"].create_dataset(name, shape=(200_000,), dtype="f8", chunks=True, compression="gzip")


def _nan(f, victim):
    a = f["final/apical"][()]
    a[3, 1] = np.nan
    f["final/apical"][...] = a


def _inf_snapshot(f, victim):
    for name in f.get("snapshots", {}):
        b = f["snapshots"][name]["basal"][()]
        b[0, 0] = np.inf
        f["snapshots"][name]["basal"][...] = b
        return
    _nan(f, victim)


def _wrong_shape(f, victim):
    a = f["final/apical"][()]
    _replace(f, "final/apical", data=a[:, :2])


def _index_out_of_range(f, victim):
    v = f["final/cell_verts"][()]
    v[5] = 10**9
    f["final/cell_verts"][...] = v


def _bad_cell_ptr(f, victim):
    p = f["final/cell_ptr"][()]
    p[2], p[3] = p[3], p[2] - 7
    f["final/cell_ptr"][...] = p


def _spec_list(f, victim):
    f.attrs["spec"] = json.dumps([1, 2, 3])


def _analysis_dataset(f, victim):
    if "analysis" in f:
        del f["analysis"]
    f["analysis"] = np.zeros(3)


def _string_dataset(f, victim):
    _replace(f, "final/cell_ptr", data=np.array([b"x"] * f["final/cell_ptr"].shape[0]))


def _edit_spec(f, edit) -> None:
    spec = json.loads(f.attrs["spec"])
    if isinstance(spec, dict) and isinstance(spec.get("activity"), dict):  # else damaged already (spec_list)
        edit(spec)
        f.attrs["spec"] = json.dumps(spec)


def _spec_section_list(f, victim):
    """A stored spec whose model section is a list (the spec itself a mapping)."""
    _edit_spec(f, lambda s: s.update(model=[1, 2, 3]))


def _spec_no_model(f, victim):
    _edit_spec(f, lambda s: s.pop("model"))


def _spec_text_number(f, victim):
    """activity.k_t1 as text: every consumer that multiplies or formats it raised."""
    _edit_spec(f, lambda s: s["activity"].update(k_t1="fast"))


def _committed_datatype(f, victim):
    """A named (committed) datatype among the datasets: neither a group nor a dataset."""
    f["final/kind"] = np.dtype("f8")


def _text_trace(f, victim):
    name = next(iter(f["trace"]))
    rows = min(f["trace"][name].shape[0], 10_000)  # (after huge_trace: not 300 million)
    _replace(f, f"trace/{name}", data=np.array([b"x"] * rows))


def _rules_dt_used(f, victim):
    f.attrs["rules"] = json.dumps({**json.loads(f.attrs["rules"]), "dt_used": "small"})


def _wall_text(f, victim):
    f.attrs["wall_s"] = "long"


def _truncated(f, victim):
    """Stand-in: replaced by truncating the file (see damage_file)."""


DAMAGES = {
    "external_storage": _external_storage, "external_link": _external_link, "virtual": _virtual,
    "huge_trace": _huge_trace, "long_trace": _long_trace, "nan": _nan, "inf_snapshot": _inf_snapshot, "wrong_shape": _wrong_shape,
    "index_out_of_range": _index_out_of_range, "bad_cell_ptr": _bad_cell_ptr, "spec_list": _spec_list,
    "analysis_dataset": _analysis_dataset, "string_dataset": _string_dataset, "truncated": _truncated,
    "spec_section_list": _spec_section_list, "spec_no_model": _spec_no_model, "spec_text_number": _spec_text_number,
    "committed_datatype": _committed_datatype, "text_trace": _text_trace, "rules_dt_used": _rules_dt_used,
    "wall_text": _wall_text,
}


def damage_file(path: Path, kind: str, victim: Path) -> Path:
    """Turn the run file ``path`` (a copy) into the hostile file ``kind`` (DAMAGES)."""
    if kind == "truncated":
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2])
        return path
    with h5py.File(path, "r+") as f:
        DAMAGES[kind](f, victim)
    return path


def make_victim(directory: Path) -> Path:
    """A file outside the results whose bytes must never appear in any output."""
    directory.mkdir(parents=True, exist_ok=True)
    victim = directory / "victim.bin"
    victim.write_bytes(VICTIM)
    return victim


def hostile_results(good: Path, out: Path, kinds, victim: Path, keep: int = 2) -> Path:
    """A results directory ``out``: the manifest and ``keep`` good run files of ``good``,
    plus one damaged copy per kind of ``kinds``, each under the name of another run of
    the manifest (so the sweep's own layout, with some files damaged)."""
    runs = sorted((good / "runs").glob("*.h5"))
    assert len(runs) >= keep + len(kinds), "not enough runs in the good results"
    (out / "runs").mkdir(parents=True)
    shutil.copy(good / "sweep.json", out / "sweep.json")
    for src in runs[:keep]:
        shutil.copy(src, out / "runs" / src.name)
    for src, kind in zip(runs[keep:], kinds):
        damage_file(Path(shutil.copy(src, out / "runs" / src.name)), kind, victim)
    return out
