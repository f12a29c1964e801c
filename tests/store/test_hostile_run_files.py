"""Crafted run files are never trusted (issue 38): the one validating reader
(store.read_run / read_summary, check_layout before any data is read) turns each kind of
hostile file of tests/hostile_fixtures.py into one StoreError line "damaged run file
(why)", in bounded memory; a file another process holds open is "busy", not damaged;
every atomic write reserves its temporary name with O_EXCL and never follows a link."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import h5py
import pytest
from hostile_fixtures import DAMAGES, VICTIM, damage_file, make_victim

from organoid_cli import atomic, store
from organoid_cli.campaign.results_dir import needs_run, read_run_file, write_text_atomically
from organoid_cli.store import StoreError, read_run, read_summary

#: Kinds whose damage is in the metadata: read_summary (catalog, status, resume) sees them too.
LAYOUT_KINDS = ("external_storage", "external_link", "virtual", "huge_trace", "long_trace", "wrong_shape", "spec_list",
                "analysis_dataset", "string_dataset", "truncated", "spec_section_list", "spec_no_model",
                "spec_text_number", "committed_datatype", "text_trace", "rules_dt_used", "wall_text")


@pytest.fixture
def good_run(plot_results_raw, tmp_path):
    src = sorted((plot_results_raw / "runs").glob("*.h5"))[0]
    return Path(shutil.copy(src, tmp_path / src.name))


@pytest.mark.parametrize("kind", sorted(DAMAGES))
def test_every_crafted_file_is_one_damaged_line(good_run, tmp_path, kind):
    """A crafted file gives one StoreError line naming the file, no traceback, no victim's
    bytes, and reading it stays under 50 MB (the huge trace declares 2.4 GB)."""
    read_run(good_run)  # the good copy reads
    damage_file(good_run, kind, make_victim(tmp_path / "outside"))
    tracemalloc.start()
    try:
        with pytest.raises(StoreError) as err:
            read_run(good_run)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    text = str(err.value)
    assert str(good_run) in text and len(text.splitlines()) == 1
    assert "damaged" in text or "not a readable HDF5 file" in text or "not JSON" in text, text
    assert VICTIM[:20].decode() not in text
    assert peak < 50 * 2**20, peak
    if kind in LAYOUT_KINDS:
        with pytest.raises(StoreError):
            read_summary(good_run)
        summary, state, message = read_run_file(good_run, good_run.stem)
        assert summary is None and state == "damaged" and message


def test_refusal_names_why(good_run, tmp_path):
    victim = make_victim(tmp_path / "outside")
    cases = {"external_storage": "stored outside the file", "external_link": "ExternalLink",
             "virtual": "virtual", "huge_trace": "declares more than", "long_trace": "rows for its spec", "nan": "not finite",
             "index_out_of_range": "out of range", "bad_cell_ptr": "cell_ptr", "spec_list": "spec",
             "analysis_dataset": "/analysis is not a group", "wrong_shape": "(V, 3)",
             "spec_section_list": "spec model is a list", "spec_no_model": "spec has no model section",
             "spec_text_number": "spec activity.k_t1", "committed_datatype": "Datatype, not a group or a dataset",
             "text_trace": "not a number column", "rules_dt_used": "rules dt_used", "wall_text": "wall_s is not a number"}
    for kind, needle in cases.items():
        path = Path(shutil.copy(good_run, tmp_path / f"{kind}.h5"))
        damage_file(path, kind, victim)
        with pytest.raises(StoreError, match=None) as err:
            read_run(path)
        assert needle in str(err.value), (kind, str(err.value))


def test_a_file_held_open_by_another_process_is_busy(good_run):
    """A finished run whose file another process holds open (HDF5 lock) is busy: not
    damaged, not rerun, its file left as it is."""
    holder = subprocess.Popen([sys.executable, "-c", "import h5py, sys, time; f = h5py.File(sys.argv[1], 'r+'); "
                               "print('open', flush=True); time.sleep(60)", str(good_run)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "open"
        before = good_run.stat().st_mtime_ns
        summary, state, message = read_run_file(good_run, good_run.stem)
        assert state == "busy" and "busy" in message and summary is None
        assert not needs_run(state) and not needs_run(state, retry_failed=True)
        assert good_run.stat().st_mtime_ns == before
    finally:
        holder.kill()
        holder.wait()
    assert read_run_file(good_run, good_run.stem)[1] == "finished"


def test_temporary_names_never_follow_a_planted_link(tmp_path, monkeypatch):
    """The one temporary-name helper reserves its name with O_EXCL: a link planted at the
    name it would use is skipped, its target untouched, for every atomic write."""
    victim = make_victim(tmp_path / "outside")
    tokens = iter(["0" * 16, "1" * 16, "2" * 16, "3" * 16])
    monkeypatch.setattr(atomic.secrets, "token_hex", lambda n: next(tokens))
    target = tmp_path / "catalog.csv"
    planted = target.with_name(f".catalog.csv{store.TEMP_MARK}{store.this_host()}-{os.getpid()}-{'0' * 16}")
    planted.symlink_to(victim)
    write_text_atomically(target, "run_id,status\n")
    assert victim.read_bytes() == VICTIM and planted.is_symlink()
    assert target.read_text() == "run_id,status\n" and not target.is_symlink()


def test_plotly_asset_never_written_through_a_planted_link(tmp_path):
    """report/assets used the fixed name .plotly.min.js.tmp: a link there overwrote its target.
    Links planted at the old and the new asset's temporary names, and at the old
    uncompressed copy (which write_assets removes), all leave their targets alone."""
    pytest.importorskip("plotly")
    from organoid_cli.report.assets import LOADER_NAME, PLOTLY_GZ_NAME, PLOTLY_NAME, write_assets

    victim = make_victim(tmp_path / "outside")
    assets = tmp_path / "report" / "assets"
    assets.mkdir(parents=True)
    for name in (f".{PLOTLY_NAME}.tmp", f".{PLOTLY_GZ_NAME}.tmp", f".{LOADER_NAME}.tmp", PLOTLY_NAME):
        (assets / name).symlink_to(victim)
    write_assets(tmp_path / "report")
    assert victim.read_bytes() == VICTIM
    assert (assets / PLOTLY_GZ_NAME).stat().st_size > 1_000_000 and (assets / LOADER_NAME).is_file()
    assert not (assets / PLOTLY_NAME).exists()


def test_temporary_names_are_unpredictable(tmp_path):
    names = {store.temp_path_for(tmp_path / "x.h5").name for _ in range(50)}
    assert len(names) == 50 and all(len(n.rsplit("-", 1)[1]) == 16 for n in names)
    assert all((tmp_path / n).is_file() for n in names)  # reserved, created empty


def test_full_disk_is_one_line_and_leaves_no_temporary_file(good_run, tmp_path):
    """A write that hits the file-size limit (ulimit -f; as a full disk) is the StoreError
    "disk full", with no temporary file left and no crash of the process."""
    out = tmp_path / "full"
    out.mkdir()
    code = (
        "import resource, sys\n"
        "from organoid_cli.store import read_run, write_run, StoreError\n"
        "from organoid_cli.model.spec import RunSpec\n"
        "from organoid_cli.simulate import SimulationResult\n"
        "run = read_run(sys.argv[1])\n"
        "spec = RunSpec.model_validate(run['spec'])\n"
        "res = SimulationResult(status='finished', message='', trace=run['trace'], snapshots=run['snapshots'],\n"
        "    steps=run['steps'], wall_s=1.0, rules=run['rules'], **run['final'])\n"
        "resource.setrlimit(resource.RLIMIT_FSIZE, (20000, 20000))\n"
        "try:\n"
        "    write_run(sys.argv[2], spec, res)\n"
        "except StoreError as err:\n"
        "    print(err)\n"
        "    sys.exit(1)\n")
    proc = subprocess.run([sys.executable, "-c", code, str(good_run), str(out / "r.h5")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, (proc.returncode, proc.stdout, proc.stderr[-2000:])
    assert "disk full" in proc.stdout and len(proc.stdout.strip().splitlines()) == 1, proc.stdout
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("signame, rc, words", [("SIGTERM", 143, "SIGTERM"), ("SIGINT", 130, "interrupted")])
def test_sigterm_during_the_write_leaves_no_temporary_file(tmp_path, signame, rc, words):
    """SIGTERM or Ctrl-C (SIGINT) while `organoid run` writes its file (it used to exit with
    no message, SIGTERM leaving the temporary file): one line, no temporary file."""
    spec = tmp_path / "s.yaml"
    spec.write_text("name: w\nmodel:\n  n_cells: 32\n  lumen_rescaling: true\n  v_lumen: null\n"
                    "protocol:\n  t_pre: 0.0\n  t_max: 0.01\n  dt: 1.0e-4\noutput:\n  trace_dt: 1.0e-4\n"
                    "  snapshot_dt: 1.0e-4\n")
    out = tmp_path / "o"
    out.mkdir()
    code = (
        "import os, signal, sys\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)  # as at a terminal (not ignored)\n"
        "import organoid_cli.store as st\n"
        "orig = st._write_final\n"
        "def slow(f, final):\n"
        "    orig(f, final)\n"
        f"    os.kill(os.getpid(), signal.{signame})\n"
        "    import time; time.sleep(5)\n"
        "st._write_final = slow\n"
        "from organoid_cli.cli.app import app\n"
        "sys.argv = ['organoid', 'run', sys.argv[1], '-o', sys.argv[2], '-q']\n"
        "app()\n")
    proc = subprocess.run([sys.executable, "-c", code, str(spec), str(out / "r.h5")], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == rc, (proc.returncode, proc.stderr[-2000:])
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in proc.stderr, proc.stderr
    assert list(out.iterdir()) == []
