"""Hostile files and hostile neighbours, round two (issue 38), at the command line: no
file outside what a command owns is written or deleted; a crafted run file among good
ones is reported as damaged and skipped by every command that reads it, never a
traceback; a crafted sweep.json is not trusted; spec values that do not convert,
duplicate keys and impossible initial shells are one line."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hostile_fixtures import DAMAGES, VICTIM, hostile_results, make_victim
from test_cli import TINY, _assert_bad_input, invoke, outdir, tiny  # noqa: F401 (fixtures)

#: The damage kinds in batches that fit the 12 runs of the plot fixture (2 kept good).
BATCHES = [sorted(DAMAGES)[i:i + 7] for i in range(0, len(DAMAGES), 7)]


ROOT = Path(__file__).resolve().parents[2]


def _no_traceback(res):
    text = (res.stdout or "") + (res.stderr or "")
    assert "Traceback" not in text and res.exception is None or isinstance(res.exception, SystemExit), text[-3000:]
    assert VICTIM[:20].decode() not in text


# ------------------------------------------------------------------ files outside the results


def test_report_json_keys_never_reach_outside_the_report(plot_results, tmp_path):
    """A runs key of ``../../x`` or an absolute path in report.json made `report` delete
    x.html and x.vtu wherever the user could write."""
    pytest.importorskip("plotly")
    results = tmp_path / "res"
    shutil.copytree(plot_results, results)
    assert invoke("report", results).exit_code == 0
    outside = tmp_path / "outside"
    outside.mkdir()
    for name in ("x.html", "x.vtu", "y.html", "y.vtu"):
        (outside / name).write_text("keep me")
    manifest = results / "report" / "report.json"
    doc = json.loads(manifest.read_text())
    doc["runs"]["../../../outside/x"] = {"sha256": "0", "size": 1, "mtime_ns": 1, "file": "runs/x.h5"}
    doc["runs"][str(outside / "y")] = {"sha256": "0", "size": 1, "mtime_ns": 1, "file": "runs/y.h5"}
    manifest.write_text(json.dumps(doc))
    res = invoke("report", results)
    assert res.exit_code == 0, res.stderr
    assert sorted(p.name for p in outside.iterdir()) == ["x.html", "x.vtu", "y.html", "y.vtu"]
    assert all(p.read_text() == "keep me" for p in outside.iterdir())


@pytest.mark.parametrize("name", ["index.html", "report.json"])
def test_report_into_a_directory_of_someone_else_is_refused(plot_results, tmp_path, name):
    pytest.importorskip("plotly")
    theirs = tmp_path / "site"
    theirs.mkdir()
    (theirs / name).write_text("their page")
    res = invoke("report", plot_results, "-o", theirs)
    assert res.exit_code == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "no report manifest" in res.stderr and name in res.stderr
    assert (theirs / name).read_text() == "their page" and sorted(p.name for p in theirs.iterdir()) == [name]


@pytest.mark.parametrize("name", ["catalog.csv", "sweep.json"])
def test_sweep_into_a_directory_of_someone_else_is_refused(tmp_path, name):
    (tmp_path / "tiny.yaml").write_text(TINY)
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("name: s\nbase: tiny.yaml\naxes:\n  model.alpha: [1.0]\n")
    theirs = tmp_path / "data"
    theirs.mkdir()
    (theirs / name).write_text("theirs\n")
    res = invoke("sweep", sweep, "-o", theirs, "--dry-run")
    assert res.exit_code == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "no sweep manifest" in res.stderr and name in res.stderr
    assert (theirs / name).read_text() == "theirs\n" and [p.name for p in theirs.iterdir()] == [name]


# ------------------------------------------------------------------ crafted run files


@pytest.mark.parametrize("batch", range(len(BATCHES)))
def test_every_reading_command_skips_and_counts_damaged_files(plot_results_raw, tmp_path, batch):
    """Each kind of crafted file (tests/hostile_fixtures.py) among good ones: catalog,
    status, analyze, classify, plot, export and report finish (exit 0 or 1), list the
    file as damaged, never print a traceback or the bytes of a file outside."""
    kinds = BATCHES[batch]
    victim = make_victim(tmp_path / "outside")
    results = hostile_results(plot_results_raw, tmp_path / "res", kinds, victim)
    damaged = sorted(p for p in (results / "runs").glob("*.h5"))[2:]
    res = invoke("catalog", results, "-q")
    _no_traceback(res)
    assert res.exit_code == 0, res.stderr
    catalog = (results / "catalog.csv").read_text()
    assert VICTIM[:20].decode() not in catalog
    res = invoke("status", results)
    _no_traceback(res)
    assert res.exit_code == 0
    res = invoke("analyze", results, "-j", "1")
    _no_traceback(res)
    assert res.exit_code == 1 and "failed" in res.stderr
    res = invoke("classify", results, "-j", "1")
    _no_traceback(res)
    assert res.exit_code in (0, 1)
    import pandas as pd

    cat = pd.read_csv(results / "catalog.csv")
    bad = cat[cat["file"].isin([f"runs/{p.name}" for p in damaged])]
    # damage only /final values shows in read_run; read_summary (the catalog) sees the layout kinds
    assert (bad["status"] == "damaged").sum() >= sum(k not in ("nan", "inf_snapshot", "index_out_of_range",
                                                               "bad_cell_ptr") for k in kinds)
    for path in damaged:
        for args in (("plot", "shape", path, "-o", tmp_path / "s.png"),
                     ("export", path, "--vtk", tmp_path / "s.vtu")):
            res = invoke(*args)
            _no_traceback(res)
            assert res.exit_code in (1, 2) and len(res.stderr.strip().splitlines()) == 1, (args, res.stderr)
    if pytest.importorskip("plotly"):
        res = invoke("report", results)
        _no_traceback(res)
        assert res.exit_code == 0, res.stderr
        for page in (results / "report").rglob("*.html"):
            assert VICTIM[:20].decode() not in page.read_text()


@pytest.mark.parametrize("doc", [
    {"format": "organoid-sweep", "name": "x", "runs": [1, 2, 3]},
    {"format": "organoid-sweep", "name": "x", "axes": 5, "runs": []},
    {"format": "organoid-sweep", "name": ["x"], "runs": [{"run_id": "a"}]},
    {"format": "organoid-sweep", "name": "x", "runs": [{"run_id": "a", "index": "0", "replica": 0, "seed": 0,
                                                        "point": {}}]},
    [1, 2],
])
def test_a_crafted_sweep_json_is_not_trusted(plot_results_raw, tmp_path, doc):
    results = tmp_path / "res"
    shutil.copytree(plot_results_raw, results)
    (results / "sweep.json").write_text(json.dumps(doc))
    for args in (("catalog", results, "-q"), ("status", results)):
        res = invoke(*args)
        _no_traceback(res)
        assert res.exit_code == 0, res.stderr


# ------------------------------------------------------------------ specs


@pytest.mark.parametrize("text, needle", [
    ("name: x\nseed: 2026-13-45\n", "cannot be converted"),
    ("model:\n  alpha: !!float abc\n", "cannot be converted"),
    ('seed: !!int "0xZZ"\n', "cannot be converted"),
    ("model:\n  alpha: 1.0\n  beta: 1.0\n  alpha: 2.0\n", "duplicate key 'alpha' on line 4"),
    ("initial:\n  min_junction: 0.5\n", "initial.min_junction"),
    # snapshot_dt = dt over a long run: about 45 GB of snapshots, refused before it starts
    ("protocol:\n  t_max: 100.0\n  dt: 1.0e-4\noutput:\n  snapshot_dt: 1.0e-4\n", "above limits.max_file_bytes"),
])
def test_bad_spec_values_are_one_line(tmp_path, outdir, text, needle):
    spec = tmp_path / "bad.yaml"
    spec.write_text(text)
    _assert_bad_input(invoke("run", spec, "-o", outdir / "r.h5"), outdir, needle)


def test_a_shell_the_spec_cannot_make_is_a_recorded_failure(tmp_path, outdir):
    """position_noise = 0.2 at N_c = 21 (seed 1) turns the shell inside out: it ended in a
    TissueInvariantError traceback; now one line, exit 1, a failure record."""
    from organoid_cli.store import read_run

    spec = tmp_path / "pn.yaml"
    spec.write_text("name: pn\nseed: 1\nmodel:\n  n_cells: 21\n  lumen_rescaling: true\n  v_lumen: null\n"
                    "protocol:\n  t_pre: 0.01\n  t_max: 0.01\n  dt: 1.0e-4\noutput:\n  trace_dt: 0.01\n"
                    "initial:\n  position_noise: 0.2\n")
    res = invoke("run", spec, "-o", outdir / "r.h5", "-q")
    _no_traceback(res)
    assert res.exit_code == 1 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "TissueInvariantError" in res.stderr
    assert read_run(outdir / "r.h5")["status"] == "error"


def test_sweep_refuses_a_crafted_sweep_json(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("name: s\nbase: tiny.yaml\naxes:\n  model.alpha: [1.0]\n")
    out = tmp_path / "res"
    (out / "runs").mkdir(parents=True)
    (out / "sweep.json").write_text(json.dumps({"format": "organoid-sweep", "name": "s", "runs": [{"run_id": 1}]}))
    res = invoke("sweep", sweep, "-o", out, "--dry-run")
    _no_traceback(res)
    assert res.exit_code == 2 and "no sweep manifest" in res.stderr and len(res.stderr.strip().splitlines()) == 1


# ------------------------------------------------------------------ a full disk


def _with_file_size_limit(limit: int, *args, cwd: Path) -> subprocess.CompletedProcess:
    """``organoid ARGS`` in a process whose files may not grow past ``limit`` bytes
    (ulimit -f: every write beyond it fails with EFBIG, as on a full disk)."""
    code = ("import resource, sys\n"
            "from organoid_cli.cli.app import app\n"
            "resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[1]), int(sys.argv[1])))\n"
            "sys.argv = ['organoid', *sys.argv[2:]]\n"
            "app()\n")
    return subprocess.run([sys.executable, "-c", code, str(limit), *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)})


def _one_disk_full_line(proc, name: str) -> None:
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 1, (proc.returncode, proc.stderr[-3000:])
    assert len(lines) == 1 and "disk full" in lines[0] and name in lines[0], proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr


def test_a_full_disk_is_one_line_for_run_sweep_and_catalog(plot_results_raw, tmp_path):
    """`run` whose file does not fit (it crashed with rc 139 and 99 lines of HDF5 errors);
    `sweep` that cannot write its manifest and `catalog` that cannot write catalog.csv
    (both ended in an OSError traceback): one 'disk full' line naming the file, exit 1,
    no temporary file left."""
    (tmp_path / "tiny.yaml").write_text(TINY + "  snapshot_dt: 0.01\n")
    (tmp_path / "sweep.yaml").write_text("name: s\nbase: tiny.yaml\naxes:\n  model.alpha: [1.0]\n")
    out = tmp_path / "out"
    out.mkdir()
    _one_disk_full_line(_with_file_size_limit(20_000, "run", "tiny.yaml", "-o", out / "r.h5", "-q", cwd=tmp_path),
                        "r.h5")
    assert list(out.iterdir()) == []
    _one_disk_full_line(_with_file_size_limit(0, "sweep", "sweep.yaml", "-o", out / "res", "-q", "-j", "1",
                                              cwd=tmp_path), "sweep.json")
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*")) == ["res", "res/runs"]
    results = tmp_path / "results"
    shutil.copytree(plot_results_raw, results)
    (results / "catalog.csv").unlink(missing_ok=True)
    _one_disk_full_line(_with_file_size_limit(0, "catalog", results, "-q", cwd=tmp_path), "catalog.csv")
    assert not (results / "catalog.csv").exists() and not list(results.glob(".*.tmp-*"))


# ------------------------------------------------------------------ every atomic write


def test_no_atomic_write_goes_through_a_planted_link(tmp_path, monkeypatch):
    """Links to a file outside the results, planted at every temporary name a writer could
    use for each file it writes -- the fixed names of before (``.NAME.tmp``, ``NAME.tmp``)
    and the reserved name it will try first (store.temp_path_for, its random part made
    predictable here) --: run files (sweep), the manifest and the catalog, the analysis
    update (analyze), a figure (plot), a VTK export, report pages, VTK files, assets and
    report.json.  Every target stays as it was; every file is written, and is no link."""
    pytest.importorskip("plotly")
    from organoid_cli import atomic
    from organoid_cli.campaign import sweep as sw
    from organoid_cli.campaign.sweepspec import SweepSpec
    from organoid_cli.report.assets import ASSETS_DIR, CSS_NAME, LOADER_NAME, PLOTLY_GZ_NAME
    from organoid_cli.report.runpage import page_path, vtk_path
    from organoid_cli.store import TEMP_MARK, this_host

    victim = make_victim(tmp_path / "outside")
    real, skipped = atomic.secrets.token_hex, set()

    def token_hex(n):  # zeros at the first try of each temp_path_for call; note the names it had to skip
        frame = sys._getframe(1)
        if frame.f_code is not atomic.temp_path_for.__code__:  # secrets.token_hex of someone else
            return real(n)
        if frame.f_locals["_"] == 0:
            return "0" * 2 * n
        skipped.add(Path(frame.f_locals["path"]))
        return real(n)

    monkeypatch.setattr(atomic.secrets, "token_hex", token_hex)
    (tmp_path / "tiny.yaml").write_text(TINY)
    (tmp_path / "sweep.yaml").write_text("name: s\nbase: tiny.yaml\naxes:\n  model.alpha: [0.9, 1.1]\n")
    res = tmp_path / "res"
    plan = sw.plan_sweep(SweepSpec.model_validate({"name": "s", "base": str(tmp_path / "tiny.yaml"),
                                                   "axes": {"model.alpha": [0.9, 1.1]}}), tmp_path, res)
    rids = [p.run.run_id for p in plan.planned]
    report = res / "report"
    targets = [res / "sweep.json", res / "catalog.csv", *(p.path for p in plan.planned), tmp_path / "s.png",
               tmp_path / "s.vtu", report / "index.html", report / "report.json",
               *(report / ASSETS_DIR / n for n in (PLOTLY_GZ_NAME, LOADER_NAME, CSS_NAME)),
               *(page_path(report, r) for r in rids), *(vtk_path(report, r) for r in rids)]
    planted = []
    for target in targets:
        target.parent.mkdir(parents=True, exist_ok=True)
        suffix = target.suffix if target.suffix in (".png", ".vtu") else ""  # figures and VTK keep theirs last
        for name in (f".{target.name}.tmp", f"{target.name}.tmp",
                     f".{target.name}{TEMP_MARK}{this_host()}-{os.getpid()}-{'0' * 16}{suffix}"):
            (target.parent / name).symlink_to(victim)
            planted.append(target.parent / name)
    (report / "report.json").unlink(missing_ok=True)
    for args in (("sweep", "sweep.yaml", "-o", res, "-q", "-j", "1"), ("analyze", res, "-j", "1", "-q"),
                 ("plot", "shape", plan.planned[0].path, "-o", tmp_path / "s.png"),
                 ("export", plan.planned[0].path, "--vtk", tmp_path / "s.vtu"), ("report", res)):
        monkeypatch.chdir(tmp_path)
        result = invoke(*args)
        _no_traceback(result)
        assert result.exit_code == 0, (args, result.stderr)
    assert victim.read_bytes() == VICTIM
    assert all(p.is_symlink() and p.resolve() == victim.resolve() for p in planted)
    written = [t for t in targets if t.exists()]
    assert all(not t.is_symlink() for t in written)
    must = {res / "sweep.json", res / "catalog.csv", tmp_path / "s.png", tmp_path / "s.vtu", report / "index.html",
            report / "report.json", *(p.path for p in plan.planned)}
    assert must <= set(written)
    assert set(written) <= skipped, set(written) - skipped  # each writer met its planted link and went round it


# ------------------------------------------------------------------ busy and foreign files


def test_the_sweep_leaves_a_busy_file_and_keeps_a_foreign_one_and_says_so(tmp_path):
    """A run file another process holds open (HDF5 lock) read as damaged and was rerun and
    replaced, its analysis lost; another run's file under a run's name was overwritten.
    Now the sweep leaves the busy file as it is, keeps the foreign one as
    <name>.foreign-1, runs that run again, and says both in a note line each."""
    from organoid_cli.store import read_summary

    (tmp_path / "tiny.yaml").write_text(TINY)
    (tmp_path / "sweep.yaml").write_text("name: s\nbase: tiny.yaml\naxes:\n  model.alpha: [0.8, 1.0, 1.2]\n")
    res = tmp_path / "res"
    monkey_cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        assert invoke("sweep", "sweep.yaml", "-o", res, "-q", "-j", "1").exit_code == 0
        busy, other, foreign = sorted((res / "runs").glob("*.h5"))
        shutil.copyfile(other, foreign)  # another run's file under this run's name
        before = (busy.stat().st_ino, read_summary(busy)["created"], busy.stat().st_size)
        holder = subprocess.Popen([sys.executable, "-c", "import h5py, sys, time; f = h5py.File(sys.argv[1], 'r+'); "
                                   "print('open', flush=True); time.sleep(120)", str(busy)],
                                  stdout=subprocess.PIPE, text=True)
        try:
            assert holder.stdout.readline().strip() == "open"
            result = invoke("sweep", "sweep.yaml", "-o", res, "-j", "1")
        finally:
            holder.kill()
            holder.wait()
    finally:
        os.chdir(monkey_cwd)
    _no_traceback(result)
    assert result.exit_code == 0, result.stderr
    notes = [line for line in result.stderr.splitlines() if line.startswith("organoid: note:")]
    assert "organoid: note: 1 run file(s) are held open by another process: left as they are, not rerun" in notes
    assert "organoid: note: 1 run file(s) hold another run under this run's name: kept as <name>.foreign-N, " \
           "run again" in notes
    # the same file (a rerun renames a new one into place), the same run (the holder's r+ flips
    # a status byte of the superblock, so the bytes are not compared)
    assert (busy.stat().st_ino, read_summary(busy)["created"], busy.stat().st_size) == before
    kept = foreign.with_name(foreign.name + ".foreign-1")
    assert read_summary(kept)["run_id"] == other.stem and read_summary(foreign)["run_id"] == foreign.stem


@pytest.mark.parametrize("damage", ["group", "text", "external"])
def test_crafted_analysis_arrays_are_one_line_in_plot_thickness(plot_results, tmp_path, damage):
    """/analysis/shape/cells/height as a group or as text, read by plot.selection.analysis_arrays
    with h5py past the validating reader, raised a TypeError or ValueError traceback in
    `plot thickness`; now one line, exit 2, no figure (stored outside the file: refused by
    the reader's layout check, as before)."""
    import h5py
    import numpy as np

    victim = make_victim(tmp_path / "outside")
    run = Path(shutil.copy(sorted((plot_results / "runs").glob("*.h5"))[0], tmp_path / "run.h5"))
    assert invoke("plot", "thickness", run, "-o", tmp_path / "ok.png").exit_code == 0
    with h5py.File(run, "r+") as f:
        n = f["analysis/shape/cells/height"].shape[0]
        del f["analysis/shape/cells/height"]
        cells = f["analysis/shape/cells"]
        if damage == "group":
            cells.create_group("height")
        elif damage == "text":
            cells["height"] = np.array([b"tall"] * n)
        else:
            cells.create_dataset("height", shape=(n,), dtype="f8", external=[(str(victim), 0, h5py.h5f.UNLIMITED)])
    res = invoke("plot", "thickness", run, "-o", tmp_path / "t.png")
    _no_traceback(res)
    assert res.exit_code == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "damaged run file" in res.stderr and not (tmp_path / "t.png").exists()
