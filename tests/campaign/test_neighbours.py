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
