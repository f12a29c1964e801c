"""Run claims (issue 16, item 16): two sweeps on one results directory run every run
exactly once between them, and a SIGKILL of one leaves the other to finish everything.

The claim rules are organoid_cli/claims.py; the waiting and taking over,
organoid_cli/sweep.py (_run_plan, wait_for_claims); the claim of each run,
organoid_cli/sweep_execute.py (execute_run).
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import yaml

from organoid_cli.campaign.claims import (UNREADABLE_STALE_S, claim_files, claim_path, read_claim, release_claim,
                                 stale_claims, take_claim)
from organoid_cli.campaign.results_dir import RUNS_DIR
from organoid_cli.model.spec import spec_from_dict
from organoid_cli.store import read_summary, this_host
from organoid_cli.campaign.execute import CLAIMED, execute_run

#: Six short runs of 32 cells (about a second each on a busy 2-core machine).
TINY_SWEEP = textwrap.dedent("""\
    name: claims
    base:
      name: claims
      model: {n_cells: 32, lumen_rescaling: true, v_lumen: null}
      protocol: {t_pre: 0.1, t_max: 0.9, dt: 1.0e-4}
      output: {trace_dt: 0.1}
    axes:
      model.alpha: [0.9, 1.0, 1.1]
      model.beta: [1.0, 1.2]
""")
N_RUNS = 6


def _dead_pid() -> int:
    """The pid of a process of this host that has exited (and been reaped)."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def _write_claim(run_file: Path, **holder) -> Path:
    path = claim_path(run_file)
    path.write_text(json.dumps(holder))
    return path


# ------------------------------------------------------------------ the claim file


def test_claim_is_exclusive_and_released(tmp_path):
    run_file = tmp_path / "abc.h5"
    assert take_claim(run_file)
    holder = read_claim(claim_path(run_file))
    assert holder["host"] == this_host() and holder["pid"] == os.getpid() and holder["started"][:2] == "20"
    assert claim_path(run_file).name == ".abc.claim"
    assert not take_claim(run_file)  # held (by a live process: this one)
    release_claim(run_file)
    assert read_claim(claim_path(run_file)) is None
    assert take_claim(run_file)


def test_stale_claims_are_taken_over(tmp_path):
    """A claim of a dead local process is stale (taken over, listed by stale_claims); a
    live one, one of another host, and a fresh unreadable one are kept."""
    dead = _write_claim(tmp_path / "dead.h5", host=this_host(), pid=_dead_pid(), started="x")
    live = _write_claim(tmp_path / "live.h5", host=this_host(), pid=os.getppid(), started="x")
    other = _write_claim(tmp_path / "other.h5", host="elsewhere", pid=_dead_pid(), started="x")
    empty = claim_path(tmp_path / "empty.h5")
    empty.write_text("")
    assert stale_claims(tmp_path) == [dead]
    old = time.time() - UNREADABLE_STALE_S - 10
    os.utime(empty, (old, old))
    assert sorted(stale_claims(tmp_path)) == sorted([dead, empty])
    assert take_claim(tmp_path / "dead.h5") and read_claim(dead)["pid"] == os.getpid()
    assert not take_claim(tmp_path / "live.h5") and not take_claim(tmp_path / "other.h5")
    release_claim(tmp_path / "live.h5")  # another process's claim is left alone
    assert live.exists() and other.exists()


def test_a_claim_of_the_same_sweep_invocation_is_taken_over_from_any_host(tmp_path):
    """A claim made for this sweep invocation (its owner token) is an attempt its backend
    gave up on - a dask task run again after its worker, maybe on another node, died -
    and is taken over; another invocation's claim from another host is kept."""
    from organoid_cli.campaign.claims import new_owner

    owner = new_owner()
    assert owner.startswith(f"{this_host()}-{os.getpid()}-") and new_owner() != owner
    mine = _write_claim(tmp_path / "mine.h5", host="node_b", pid=_dead_pid(), started="x", owner=owner)
    theirs = _write_claim(tmp_path / "theirs.h5", host="node_b", pid=_dead_pid(), started="x", owner=new_owner())
    assert not take_claim(tmp_path / "mine.h5")  # without the token: another host's claim, left alone
    assert take_claim(tmp_path / "mine.h5", owner)
    assert read_claim(mine) == {**read_claim(mine), "host": this_host(), "pid": os.getpid(), "owner": owner}
    assert not take_claim(tmp_path / "theirs.h5", owner) and read_claim(theirs)["host"] == "node_b"


def test_taking_over_a_claim_deletes_the_partial_run_file_its_holder_left(tmp_path):
    """The run file is streamed to its temporary name while the run goes, so a holder
    killed mid-run leaves a partial file.  Taking over its claim (here: a dask worker of
    another node, killed, whose task this invocation runs again) deletes that file and
    only that one: another holder's temporary file, and one of another run, are kept
    (seen in CI, 2026-12-24: the killed node's ``.<id>.h5.tmp-organoid_node_b-26387-...``
    left beside the finished run)."""
    from organoid_cli.campaign.claims import new_owner

    owner, dead = new_owner(), _dead_pid()
    _write_claim(tmp_path / "run.h5", host="node_b", pid=dead, started="x", owner=owner)
    partial = tmp_path / f".run.h5.tmp-node_b-{dead}-0123456789abcdef"
    other_writer = tmp_path / f".run.h5.tmp-node_b-{dead + 1}-0123456789abcdef"
    other_run = tmp_path / f".run2.h5.tmp-node_b-{dead}-0123456789abcdef"
    for tmp in (partial, other_writer, other_run):
        tmp.write_bytes(b"partial")
    assert not take_claim(tmp_path / "run.h5") and partial.exists()  # not taken over: kept
    assert take_claim(tmp_path / "run.h5", owner)
    assert not partial.exists() and other_writer.exists() and other_run.exists()


def test_worker_leaves_a_claimed_run_alone(tmp_path):
    """execute_run does not start a run another live process has claimed: nothing written."""
    spec = spec_from_dict(yaml.safe_load(TINY_SWEEP)["base"])
    path = tmp_path / "run.h5"
    _write_claim(path, host=this_host(), pid=os.getppid(), started="now")
    summary = execute_run(spec, str(path))
    assert summary["status"] == CLAIMED and not summary["ran"] and str(os.getppid()) in summary["message"]
    assert not path.exists()


# ------------------------------------------------------------------ two real sweeps


def _start_sweep(sweep_file: Path, out: Path) -> subprocess.Popen:
    """`organoid sweep` in its own process (group), one worker, in-process runs."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(Path(__file__).parents[2]),
                                                                      os.environ.get("PYTHONPATH")]))}
    return subprocess.Popen([sys.executable, "-c", "from organoid_cli.cli.app import app; app()", "sweep",
                             str(sweep_file), "-o", str(out), "--jobs", "1", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)


def _ran_now(stdout: str) -> int:
    """The runs a sweep ran itself, from its summary line '(N run now, M skipped)'."""
    return int(re.search(r"\((\d+) run now", stdout).group(1))


def _all_finished(out: Path) -> None:
    files = sorted((out / RUNS_DIR).glob("*.h5"))
    assert len(files) == N_RUNS
    for f in files:
        s = read_summary(f)
        assert s["status"] == "finished" and s["run_id"] == f.stem
    assert claim_files(out / RUNS_DIR) == []


@pytest.mark.slow
def test_two_sweeps_split_the_work(tmp_path):
    """Two sweeps started at once on one directory: every run is run exactly once."""
    sweep_file = tmp_path / "sweep.yaml"
    sweep_file.write_text(TINY_SWEEP)
    out = tmp_path / "res"
    procs = [_start_sweep(sweep_file, out) for _ in range(2)]
    results = [p.communicate(timeout=300) for p in procs]
    for p, (stdout, stderr) in zip(procs, results):
        assert p.returncode == 0, stderr
    assert sum(_ran_now(stdout) for stdout, _ in results) == N_RUNS, results
    _all_finished(out)


@pytest.mark.slow
def test_sigkill_of_one_sweep_leaves_the_other_to_finish(tmp_path):
    """Two sweeps at once; one is killed (SIGKILL, its whole process group) while it holds
    a claim: the other takes the stale claim over and finishes every run."""
    sweep_file = tmp_path / "sweep.yaml"
    sweep_file.write_text(TINY_SWEEP)
    out = tmp_path / "res"
    victim, survivor = _start_sweep(sweep_file, out), _start_sweep(sweep_file, out)
    deadline = time.time() + 120
    while time.time() < deadline and victim.poll() is None:
        if any((read_claim(c) or {}).get("pid") == victim.pid for c in claim_files(out / RUNS_DIR)):
            break
        time.sleep(0.05)
    assert victim.poll() is None, "the first sweep ended before it claimed a run"
    os.killpg(victim.pid, signal.SIGKILL)
    victim.communicate(timeout=60)  # reaped: its pid no longer exists
    stdout, stderr = survivor.communicate(timeout=300)
    assert survivor.returncode == 0, stderr
    _all_finished(out)
