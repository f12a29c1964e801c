"""Hostile neighbours (issue 38): a claim whose pid now belongs to another process is
stale, and waiting claims are reported in one line with their age; loky workers end with
their parent; two catalog rebuilds ending together never list a finished run as pending."""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from organoid_cli.campaign import catalog as catalog_mod
from organoid_cli.campaign.claims import claim_path, is_stale, process_start, read_claim, take_claim
from organoid_cli.campaign.plan import PlannedRun
from organoid_cli.campaign.sweep import wait_for_claims
from organoid_cli.store import this_host


def _sleeper() -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])


def _claim(run_file: Path, **holder) -> Path:
    path = claim_path(run_file)
    path.write_text(json.dumps({"host": this_host(), "started": "x", **holder}))
    return path


def test_a_claim_records_the_start_time_of_its_process(tmp_path):
    run = tmp_path / "a.h5"
    assert take_claim(run)
    holder = read_claim(claim_path(run))
    assert holder["pid"] == os.getpid() and holder["pid_start"] == process_start(os.getpid()) is not None
    assert not is_stale(holder, claim_path(run))


def test_a_reused_pid_does_not_hold_a_claim(tmp_path):
    """pid 1, a live pid whose start time is not the recorded one, and (a claim without a
    start time) a live process started after the claim was written: all stale; the true
    holder is not."""
    proc = _sleeper()
    try:
        assert is_stale({"host": this_host(), "pid": 1}, _claim(tmp_path / "a.h5", pid=1))
        wrong = _claim(tmp_path / "b.h5", pid=proc.pid, pid_start=process_start(proc.pid) - 1)
        assert is_stale(read_claim(wrong), wrong)
        right = _claim(tmp_path / "c.h5", pid=proc.pid, pid_start=process_start(proc.pid))
        assert not is_stale(read_claim(right), right)
        old = _claim(tmp_path / "d.h5", pid=proc.pid)
        os.utime(old, (time.time() - 3600, time.time() - 3600))  # written an hour before the process began
        assert is_stale(read_claim(old), old)
        young = _claim(tmp_path / "e.h5", pid=proc.pid)
        assert not is_stale(read_claim(young), young)
    finally:
        proc.kill()
        proc.wait()


def test_waiting_claims_are_reported_with_their_age(tmp_path):
    proc = _sleeper()
    try:
        run = tmp_path / "abc.h5"
        path = _claim(run, pid=proc.pid, pid_start=process_start(proc.pid))
        os.utime(path, (time.time() - 42, time.time() - 42))
        threading.Timer(0.6, path.unlink).start()
        lines: list[str] = []
        p = PlannedRun(run=None, path=run, state="pending", message="", estimate_s=1.0, todo=True)
        again, elsewhere = wait_for_claims([p], poll_s=0.1, say=lines.append)
        assert again == [p] and elsewhere == []
        assert len(lines) == 1 and "waiting for 1 run(s)" in lines[0] and str(proc.pid) in lines[0], lines
        assert "4" in lines[0].split("oldest claim")[1][:6]  # about 42 s old
    finally:
        proc.kill()
        proc.wait()


def test_a_worker_ends_with_its_parent(tmp_path):
    """die_with_parent (what every loky worker of a sweep runs): SIGKILL of the parent ends
    the worker within seconds instead of leaving it running."""
    code = ("import subprocess, sys, time\n"
            "child = subprocess.Popen([sys.executable, '-c', "
            "'import os, sys, time; from organoid_cli.campaign.execute import die_with_parent; "
            "die_with_parent(os.getppid(), 0.1); print(os.getpid(), flush=True); time.sleep(60)'])\n"
            "time.sleep(60)\n")
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    child_pid = int(parent.stdout.readline())
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            os.kill(child_pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(child_pid, signal.SIGKILL)
        raise AssertionError("the worker outlived its parent by 10 s")


def test_concurrent_catalog_rebuilds_never_leave_a_finished_run_pending(plot_results_raw, tmp_path, monkeypatch):
    """Shard A reads the run files, shard B's last run lands, B rebuilds, A writes last:
    A's stale catalog (B's run pending) was the one left.  Rebuilds are serialised."""
    results = tmp_path / "res"
    shutil.copytree(plot_results_raw, results)
    last = sorted((results / "runs").glob("*.h5"))[-1]
    aside = tmp_path / last.name
    shutil.move(last, aside)
    real = catalog_mod.build_results_catalog
    read = threading.Event()

    def slow(out_dir):
        df = real(out_dir)
        if threading.current_thread().name == "shard-a":
            read.set()
            time.sleep(1.0)
        return df

    monkeypatch.setattr(catalog_mod, "build_results_catalog", slow)
    a = threading.Thread(target=catalog_mod.write_catalog, args=(results,), name="shard-a")
    a.start()
    read.wait(30)
    shutil.move(aside, last)  # shard B's run is written ...
    catalog_mod.write_catalog(results)  # ... and B rebuilds the catalog
    a.join()
    cat = pd.read_csv(results / "catalog.csv")
    assert cat.loc[cat["run_id"] == last.stem, "status"].tolist() == ["finished"]


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.slow
def test_sigkill_of_a_sweep_ends_its_loky_workers(tmp_path):
    """`sweep --jobs 2` killed with SIGKILL (the parent only): its loky workers ran on for
    45 s and more; now they end within seconds."""
    (tmp_path / "sweep.yaml").write_text(
        "name: k\nbase:\n  name: k\n  model: {n_cells: 32, lumen_rescaling: true, v_lumen: null}\n"
        "  protocol: {t_pre: 0.1, t_max: 30.0, dt: 1.0e-4}\n  output: {trace_dt: 1.0}\n"
        "axes:\n  model.alpha: [0.9, 1.1]\n")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    sweep = subprocess.Popen([sys.executable, "-m", "organoid_cli.cli", "sweep", str(tmp_path / "sweep.yaml"), "-o",
                              str(tmp_path / "res"), "--jobs", "2", "--quiet"], env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and len(list((tmp_path / "res" / "runs").glob(".*.claim"))) < 2:
            time.sleep(0.2)
        workers = [c for c in _children(sweep.pid) if "loky" in Path(f"/proc/{c}/cmdline").read_text()
                   and "resource_tracker" not in Path(f"/proc/{c}/cmdline").read_text()]
        assert len(workers) >= 2, workers
        sweep.send_signal(signal.SIGKILL)
        sweep.wait()
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.2)
        assert not any(_alive(w) for w in workers), "loky workers outlived their sweep by 15 s"
    finally:
        for w in workers:
            try:
                os.kill(w, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if sweep.poll() is None:
            sweep.kill()
