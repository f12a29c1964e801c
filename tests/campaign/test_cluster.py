"""The cluster recipes of workflows/ on real engines: a SLURM job array
(workflows/slurm_array.sh), a dask scheduler with two ``dask worker`` processes, and
workflows/dask_cluster.py (dask-jobqueue's SLURMCluster).

Run by ``make cluster-test`` only: tests/slurm_sandbox.sh starts a one-node SLURM
(munged, slurmctld, slurmd) in a private network namespace and runs this module with
``--cluster``; ``make test`` deselects it (tests/conftest.py).  Every wait here is
bounded and fails naming what it waited for; the sandbox bounds the whole run and
stops whatever is left.  Simulations stay tiny (N_c = 100, a few seconds each) and at
most two run at a time (the node has the machine's 2 CPUs; the dask clusters have 2
workers).
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from organoid_cli.campaign.claims import read_claim
from organoid_cli.campaign.results_dir import read_manifest, read_run_file, run_path
from organoid_cli.store import read_run, this_host
from organoid_cli.campaign.sweepspec import expand_sweep, load_sweep, shard

pytestmark = pytest.mark.cluster

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "configs" / "examples" / "smoke.yaml"
ARRAY_SCRIPT = ROOT / "workflows" / "slurm_array.sh"
DASK_CLUSTER = ROOT / "workflows" / "dask_cluster.py"
VENV_BIN = Path(sys.executable).parent
ORGANOID = VENV_BIN / "organoid"
#: Terminal states of a SLURM job (squeue/scontrol JobState).
ENDED = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL", "DEADLINE",
         "PREEMPTED"}


# ----------------------------------------------------------------------------- helpers


def wait_until(predicate, timeout_s: float, what: str, poll_s: float = 0.25, detail=lambda: ""):
    """Poll ``predicate`` until it returns something true (returned); fail the test with
    ``what`` (and ``detail()``) after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f"{what}: not within {timeout_s:.0f} s. {detail()}".strip())
        time.sleep(poll_s)


def run(cmd, timeout_s: float = 120, **kw) -> subprocess.CompletedProcess:
    """A command run to its end (at most ``timeout_s``), output captured as text."""
    try:
        return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout_s, **kw)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{Path(str(cmd[0])).name} {' '.join(map(str, cmd[1:]))[:200]}: did not end within {timeout_s} s")


def plain_env(activated: bool) -> dict[str, str]:
    """This environment for a submission: the venv's bin on PATH only with ``activated``
    (as after ``source .venv/bin/activate``), so that a job which needs the venv must
    activate it itself (slurm_array.sh's VENV)."""
    env = dict(os.environ)
    env.pop("VIRTUAL_ENV", None)
    path = [p for p in env.get("PATH", "").split(os.pathsep) if p and Path(p) != VENV_BIN]
    env["PATH"] = os.pathsep.join(([str(VENV_BIN)] if activated else []) + path)
    return env


def sbatch(*args, cwd: Path, env: dict[str, str]) -> str:
    """Submit with sbatch --parsable; the job id."""
    res = run(["sbatch", "--parsable", *args], 60, cwd=cwd, env=env)
    assert res.returncode == 0, f"sbatch {' '.join(map(str, args))}: {res.stderr.strip()}"
    return res.stdout.strip().split(";")[0]


def job_records(job_id: str) -> list[dict[str, str]]:
    """``scontrol -o show job JOBID`` as one dict per line (an array: one per task, the
    pending ones in one line with ArrayTaskId=A-B); [] once SLURM has forgotten it."""
    res = run(["scontrol", "-o", "show", "job", job_id], 30)
    records = []
    for line in res.stdout.splitlines():
        fields = dict(tok.split("=", 1) for tok in line.split() if "=" in tok)
        if fields.get("JobId"):
            records.append(fields)
    return records


def ended_tasks(job_id: str, n_tasks: int) -> dict[int, tuple[str, str]] | None:
    """{array task id: (JobState, ExitCode)} once all ``n_tasks`` tasks have ended, else None."""
    records = job_records(job_id)
    tasks = {}
    for rec in records:
        task = rec.get("ArrayTaskId", "")
        if not task.isdigit() or rec.get("JobState") not in ENDED:
            return None
        tasks[int(task)] = (rec["JobState"], rec.get("ExitCode", ""))
    return tasks if len(tasks) == n_tasks else None


def job_state(job_id: str) -> str:
    records = job_records(job_id)
    return records[0].get("JobState", "") if records else ""


def queue_text() -> str:
    return "squeue: " + run(["squeue", "-o", "%i %j %T %r"], 30).stdout.replace("\n", "; ")


def wait_for_array(job_id: str, n_tasks: int, timeout_s: float) -> dict[int, tuple[str, str]]:
    return wait_until(lambda: ended_tasks(job_id, n_tasks), timeout_s, f"the {n_tasks} tasks of job {job_id} ending",
                      poll_s=0.5, detail=queue_text)


def queue_empty() -> bool:
    return run(["squeue", "-h", "-o", "%i"], 30).stdout.strip() == ""


def write_six_run_sweep(where: Path, t_max: float = 15.0) -> Path:
    """The smoke sweep on a 3 x 2 grid with longer runs (t_max 15: about 6 s each on an idle
    core), so that a task or worker can be killed while one runs."""
    data = yaml.safe_load(SMOKE.read_text())
    data["name"] = "cluster6"
    data["base"] = str(SMOKE.parent / data["base"])
    data["set"]["protocol.t_max"] = t_max
    data["axes"]["model.alpha"] = [0.7, 0.95, 1.2]
    path = where / "cluster6.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def shard_ids(sweep_path: Path, i: int, n: int) -> list[str]:
    spec, where = load_sweep(sweep_path)
    return [r.run_id for r in shard(expand_sweep(spec, where), i, n)]


def run_files(out: Path) -> dict[str, Path]:
    return {p.stem: p for p in (out / "runs").glob("*.h5")} if (out / "runs").is_dir() else {}


def file_stamps(out: Path) -> dict[str, tuple[int, int, int]]:
    """(inode, mtime, size) of every run file: a run written again is a new file (rename)."""
    return {rid: (p.stat().st_ino, p.stat().st_mtime_ns, p.stat().st_size) for rid, p in run_files(out).items()}


def assert_complete(out: Path, n_runs: int) -> list[str]:
    """Every run of the manifest has a finished, whole run file (the project's reader),
    runs/ holds nothing else (no temporary, no claim), and catalog.csv lists them all."""
    manifest = read_manifest(out)
    assert manifest is not None, f"{out}: no manifest"
    ids = [r["run_id"] for r in manifest["runs"]]
    assert len(ids) == n_runs
    for rid in ids:
        _, state, message = read_run_file(run_path(out, rid), rid)
        assert state == "finished", f"{rid}: {state} {message}"
        assert read_run(run_path(out, rid))["final"] is not None
    assert sorted(p.name for p in (out / "runs").iterdir()) == sorted(f"{rid}.h5" for rid in ids)
    cat = pd.read_csv(out / "catalog.csv")
    assert sorted(cat["run_id"]) == sorted(ids) and set(cat["status"]) == {"finished"}
    return ids


def assert_same_results(out: Path, reference: Path) -> None:
    """The run files of ``out`` hold bit for bit the shapes and traces of ``reference``'s."""
    mine, theirs = run_files(out), run_files(reference)
    assert sorted(mine) == sorted(theirs)
    for rid, path in mine.items():
        a, b = read_run(path), read_run(theirs[rid])
        assert a["spec"] == b["spec"] and a["seed"] == b["seed"]
        for key in b["final"]:
            assert np.array_equal(a["final"][key], b["final"][key]), f"{rid}: final {key} differs"
        assert sorted(a["trace"]) == sorted(b["trace"])
        for key in b["trace"]:
            assert np.array_equal(a["trace"][key], b["trace"][key]), f"{rid}: trace {key} differs"
        assert len(a["snapshots"]) == len(b["snapshots"])
        for sa, sb in zip(a["snapshots"], b["snapshots"]):
            assert all(np.array_equal(sa[k], sb[k]) for k in sb), f"{rid}: a snapshot differs"


def log_text(path: Path) -> str:
    return path.read_text() if path.is_file() else f"(no log {path})"


# ----------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def slurm() -> dict[str, str]:
    """The sandbox's SLURM (never a real cluster: its name is checked) with its node idle."""
    if not os.environ.get("SLURM_CONF") or not os.environ.get("SLURM_SANDBOX_DIR"):
        pytest.fail("no sandbox SLURM: run these tests with make cluster-test (tests/slurm_sandbox.sh)")
    res = run(["scontrol", "show", "config"], 30)
    config = dict(line.split("=", 1) for line in res.stdout.splitlines() if " = " in line)
    config = {k.strip(): v.strip() for k, v in config.items()}
    assert config.get("ClusterName") == "organoid-sandbox", f"not the sandbox's SLURM: {config.get('ClusterName')}"
    assert queue_empty(), queue_text()
    return {"dir": os.environ["SLURM_SANDBOX_DIR"]}


@pytest.fixture(scope="module")
def local_smoke(tmp_path_factory) -> Path:
    """The smoke sweep run here on 2 loky workers: the reference of every route."""
    out = tmp_path_factory.mktemp("local") / "smoke"
    res = run([ORGANOID, "sweep", SMOKE, "-o", out, "--jobs", "2", "--quiet"], 600)
    assert res.returncode == 0, res.stderr
    assert_complete(out, 4)
    return out


#: Host name of the second dask worker (its own UTS namespace): to the worker, and to the
#: claims it writes, it is another machine sharing the results directory, as on a cluster.
OTHER_HOST = "organoid-node-b"


class DaskProcesses:
    """A dask scheduler and single-threaded worker processes started with the dask CLI
    (``dask scheduler``, ``dask worker``: separate processes talking TCP on 127.0.0.1,
    not a LocalCluster), each in its own process group so that a worker can be killed
    whole (nanny and worker process) as when its node dies.  Worker 0 runs on this host,
    worker 1 under the host name OTHER_HOST (unshare --uts), as on two nodes."""

    def __init__(self, where: Path, n_workers: int = 2):
        self.where, self.n_workers = where, n_workers
        self.scheduler: subprocess.Popen | None = None
        self.workers: list[subprocess.Popen] = []
        self.address = ""

    def _spawn(self, args: list[str], name: str, host: str | None = None) -> subprocess.Popen:
        env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
               "NUMBA_NUM_THREADS": "1"}
        cmd = [str(VENV_BIN / "dask"), *args]
        if host:  # the same process, in a UTS namespace of its own with its own host name
            cmd = ["unshare", "--uts", "--", "sh", "-c", 'hostname "$0" && exec "$@"', host, *cmd]
        log = open(self.where / f"{name}.log", "w")
        try:
            return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=self.where, env=env,
                                    start_new_session=True)
        finally:
            log.close()

    def _address(self) -> str:
        try:
            return json.loads((self.where / "scheduler.json").read_text()).get("address", "")
        except (OSError, ValueError):
            return ""

    def start(self) -> "DaskProcesses":
        from dask.distributed import Client

        self.scheduler = self._spawn(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                      "--scheduler-file", "scheduler.json"], "scheduler")
        self.address = wait_until(self._address, 60, "dask scheduler writing its address",
                                  detail=lambda: log_text(self.where / "scheduler.log")[-800:])
        for i in range(self.n_workers):
            self.workers.append(self._spawn(
                ["worker", "--scheduler-file", "scheduler.json", "--name", f"worker-{i}", "--nworkers", "1",
                 "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard", "--memory-limit", "2GB",
                 "--death-timeout", "60"], f"worker-{i}", OTHER_HOST if i == 1 else None))
        with Client(self.address, timeout="30s") as client:
            try:
                client.wait_for_workers(self.n_workers, timeout=120)
            except TimeoutError:
                pytest.fail(f"dask: {self.n_workers} workers not registered within 120 s: "
                            + log_text(self.where / "worker-0.log")[-800:])
        return self

    def worker_of(self, pid: int) -> int | None:
        """Index of the worker whose process group holds process ``pid`` (None: none)."""
        try:
            group = os.getpgid(pid)
        except ProcessLookupError:
            return None
        return next((i for i, w in enumerate(self.workers) if w.pid == group), None)

    def kill_worker(self, i: int) -> None:
        """SIGKILL to worker i's whole process group; waits until the group is gone."""
        os.killpg(self.workers[i].pid, signal.SIGKILL)
        self.workers[i].wait(timeout=30)

        def gone():
            try:
                os.killpg(self.workers[i].pid, 0)
            except ProcessLookupError:
                return True
            return False

        wait_until(gone, 30, f"dask worker {i}'s processes exiting after SIGKILL")

    def stop(self) -> None:
        procs = [p for p in [*self.workers, self.scheduler] if p is not None and p.poll() is None]
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=10)


@pytest.fixture
def dask_processes(tmp_path):
    cluster = DaskProcesses(tmp_path / "dask")
    cluster.where.mkdir()
    try:
        yield cluster.start()
    finally:
        cluster.stop()


def claim_holders(out: Path) -> dict[str, dict]:
    """{run id: holder (host, pid, ...)} of the claims in ``out``/runs now (runs being run)."""
    holders = {}
    for claim in (out / "runs").glob(".*.claim") if (out / "runs").is_dir() else []:
        holder = read_claim(claim) or {}
        if str(holder.get("pid", "")).isdigit():
            holders[claim.name[1:-len(".claim")]] = holder
    return holders


# ----------------------------------------------------------------------------- SLURM job arrays


def array_submission(sweep: Path, out: Path, logs: Path) -> list[str]:
    """The README's submission (workflows/README.md, "Job arrays" step 3) for this node:
    2 shards of one single-threaded worker each; the logs into ``logs``."""
    return ["--array=1-2", "--cpus-per-task=1", "--time=00:20:00", f"--output={logs}/organoid-sweep-%A_%a.out",
            f"--export=ALL,SWEEP={sweep},OUT={out},VENV={sys.prefix}", str(ARRAY_SCRIPT)]


def test_slurm_array_runs_the_smoke_sweep_end_to_end(slurm, local_smoke, tmp_path):
    """sbatch --array=1-2 workflows/slurm_array.sh: both shards complete (exit 0), the
    catalog job queued behind the array (README step 6) lists the 4 runs, every run file
    is whole and holds bit for bit what a local run computes."""
    out = tmp_path / "smoke"
    job = sbatch(*array_submission(SMOKE.relative_to(ROOT), out, tmp_path), cwd=ROOT, env=plain_env(False))
    catalog_job = sbatch(f"--dependency=afterany:{job}", f"--output={tmp_path}/catalog-%j.out",
                         "--wrap", f"organoid catalog {out}", cwd=tmp_path, env=plain_env(True))
    tasks = wait_for_array(job, 2, 300)
    logs = {i: log_text(tmp_path / f"organoid-sweep-{job}_{i}.out") for i in (1, 2)}
    assert tasks == {1: ("COMPLETED", "0:0"), 2: ("COMPLETED", "0:0")}, logs
    for i in (1, 2):
        assert f"shard {i}/2 on " in logs[i] and f"shard {i}/2: all runs done" in logs[i], logs[i]
        assert "2 finished (2 run now, 0 skipped)" in logs[i], logs[i]
    wait_until(lambda: job_state(catalog_job) in ENDED, 120, f"catalog job {catalog_job} ending", detail=queue_text)
    assert job_state(catalog_job) == "COMPLETED", log_text(tmp_path / f"catalog-{catalog_job}.out")
    assert f"wrote {out / 'catalog.csv'}" in log_text(tmp_path / f"catalog-{catalog_job}.out")
    assert_complete(out, 4)
    assert_same_results(out, local_smoke)


def test_slurm_array_resubmitted_after_scancel_redoes_exactly_the_missing_runs(slurm, tmp_path):
    """scancel of one array task while it runs a simulation: the task gives the run up
    (claim released, exit 143 logged); resubmitting only that task id without SHARDS is
    refused (exit 2, README step 5's warning); the same sbatch again runs the cancelled
    shard's missing runs and nothing else, the runs finished before untouched."""
    sweep = write_six_run_sweep(tmp_path)
    out = tmp_path / "six"
    first, *rest = shard_ids(sweep, 2, 2)
    submit = array_submission(sweep, out, tmp_path)
    job = sbatch(*submit, cwd=tmp_path, env=plain_env(False))

    def second_run_of_shard_2_in_flight():
        return first in run_files(out) and rest[0] in claim_holders(out) and rest[0] not in run_files(out)

    wait_until(second_run_of_shard_2_in_flight, 300, "shard 2 finishing its first run and starting the next",
               detail=lambda: log_text(tmp_path / f"organoid-sweep-{job}_2.out"))
    res = run(["scancel", f"{job}_2"], 30)
    assert res.returncode == 0, res.stderr
    tasks = wait_for_array(job, 2, 300)
    assert tasks[1] == ("COMPLETED", "0:0") and tasks[2][0] == "CANCELLED", tasks
    done = file_stamps(out)
    assert sorted(done) == sorted(shard_ids(sweep, 1, 2) + [first])  # the cancelled run never got a file
    for rid in done:
        assert read_run_file(run_path(out, rid), rid)[1] == "finished"
    log = log_text(tmp_path / f"organoid-sweep-{job}_2.out")
    assert "organoid: error: terminated (SIGTERM)" in log and "shard 2/2: stopped by SIGTERM" in log, log
    assert not claim_holders(out) and not list((out / "runs").glob(".*"))  # the run in flight given up

    wrong = sbatch("--array=2", *submit[1:], cwd=tmp_path, env=plain_env(False))  # no SHARDS=2
    assert wait_for_array(wrong, 1, 120) == {2: ("FAILED", "2:0")}
    assert "array task id 2 outside 1..1" in log_text(tmp_path / f"organoid-sweep-{wrong}_2.out")
    assert file_stamps(out) == done

    job2 = sbatch(*submit, cwd=tmp_path, env=plain_env(False))  # "submit the same command again"
    tasks = wait_for_array(job2, 2, 300)
    logs = {i: log_text(tmp_path / f"organoid-sweep-{job2}_{i}.out") for i in (1, 2)}
    assert tasks == {1: ("COMPLETED", "0:0"), 2: ("COMPLETED", "0:0")}, logs
    assert "3 finished (0 run now, 3 skipped)" in logs[1], logs[1]
    assert "3 finished (2 run now, 1 skipped)" in logs[2], logs[2]
    after = file_stamps(out)
    assert {rid: after[rid] for rid in done} == done  # finished runs untouched
    assert sorted(set(after) - set(done)) == sorted(rest)  # exactly the missing runs redone
    res = run([ORGANOID, "catalog", out, "--quiet"], 120)  # README step 6, once every task has ended
    assert res.returncode == 0, res.stderr
    assert_complete(out, 6)


# ----------------------------------------------------------------------------- dask


def run_sweep_watching_claims(cmd: list, out: Path, cluster: DaskProcesses, timeout_s: float, on_claim=None):
    """Run ``organoid sweep`` to its end while noting which dask worker claims each run;
    ``on_claim(run_id, worker, holders)``, called when a worker's claim is first seen (at
    most a poll, 0.1 s, after the run started), may act (kill) and returns True once done.
    Returns (exit code, stdout, stderr, {run id: set of worker indices}, {worker: host
    names written into its claims})."""
    ran_on: dict[str, set[int]] = {}
    hosts: dict[int, set[str]] = {}
    proc = subprocess.Popen([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    acted = on_claim is None
    deadline = time.monotonic() + timeout_s
    try:
        while proc.poll() is None:
            if time.monotonic() > deadline:
                pytest.fail(f"organoid sweep --backend dask: not finished within {timeout_s} s")
            holders = claim_holders(out)
            for rid, holder in holders.items():
                worker = cluster.worker_of(int(holder["pid"]))
                if worker is None:
                    continue
                fresh = worker not in ran_on.get(rid, set())
                ran_on.setdefault(rid, set()).add(worker)
                hosts.setdefault(worker, set()).add(str(holder.get("host")))
                if fresh and not acted:
                    acted = on_claim(rid, worker, holders)
            time.sleep(0.1)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return proc.returncode, stdout, stderr, ran_on, hosts


def test_dask_scheduler_with_two_worker_processes_matches_a_local_run(dask_processes, local_smoke, tmp_path):
    """organoid sweep --backend dask --scheduler tcp://127.0.0.1:PORT against a `dask
    scheduler` and two `dask worker` processes: both workers run runs, and the results
    equal the local run's bit for bit."""
    out = tmp_path / "smoke"
    cmd = [ORGANOID, "sweep", SMOKE, "-o", out, "--backend", "dask", "--scheduler", dask_processes.address]
    rc, stdout, stderr, ran_on, hosts = run_sweep_watching_claims(cmd, out, dask_processes, 600)
    assert rc == 0, stderr
    assert "4 finished (4 run now, 0 skipped)" in stdout
    assert set().union(*ran_on.values()) == {0, 1}, ran_on  # the two worker processes shared the sweep
    assert hosts == {0: {this_host()}, 1: {OTHER_HOST.replace("-", "_")}}  # as on two machines
    assert_complete(out, 4)
    assert_same_results(out, local_smoke)


def test_dask_sweep_completes_when_a_worker_is_killed_mid_run(dask_processes, tmp_path):
    """SIGKILL to one worker (nanny and worker process) while it runs a simulation: the
    scheduler gives the run to the other worker - on the other host - which takes over
    the dead worker's claim; the sweep completes with every run whole, and a rerun has
    nothing to do."""
    sweep = write_six_run_sweep(tmp_path)
    out = tmp_path / "six"
    killed: dict[str, int] = {}

    def kill_when_a_second_round_runs(rid, worker, holders):
        if len(run_files(out)) < 2:
            return False  # wait for a run that starts after two have finished
        dask_processes.kill_worker(worker)
        killed[rid] = worker
        return True

    cmd = [ORGANOID, "sweep", sweep, "-o", out, "--backend", "dask", "--scheduler", dask_processes.address]
    rc, stdout, stderr, ran_on, _ = run_sweep_watching_claims(cmd, out, dask_processes, 900,
                                                              kill_when_a_second_round_runs)
    assert len(killed) == 1, f"no worker was killed mid-run: {ran_on}"
    (rid, worker), = killed.items()
    assert rc == 0, stderr
    # 6 run now, or 5: a run the killed worker had finished but whose result the client had
    # not fetched yet is lost with the worker, and dask computes it again on the other one,
    # where the run file is already whole (seen in CI, 2026-12-21: "6 finished (5 run now,
    # 0 skipped)"); either way nothing was skipped at the start and all six are finished
    assert re.search(r"6 finished \([56] run now, 0 skipped\)", stdout), stdout
    assert dask_processes.workers[1 - worker].poll() is None  # the other worker lives on
    assert ran_on[rid] == {0, 1}, ran_on  # the killed run was run again by the other worker
    assert_complete(out, 6)
    stamps = file_stamps(out)
    res = run([ORGANOID, "sweep", sweep, "-o", out, "--backend", "dask", "--scheduler", dask_processes.address],
              300)
    assert res.returncode == 0, res.stderr
    assert "6 finished (0 run now, 6 skipped)" in res.stdout and file_stamps(out) == stamps


def test_dask_cluster_py_runs_the_smoke_sweep_on_slurm_worker_jobs(slurm, local_smoke, tmp_path):
    """workflows/dask_cluster.py: dask-jobqueue's SLURMCluster submits a worker job to the
    sandbox's SLURM, the sweep runs on it, the job is cancelled at the end, and the
    results equal the local run's bit for bit."""
    import dask_jobqueue  # noqa: F401  (in the test extra: missing, the test fails here)

    out = tmp_path / "smoke"
    args = [sys.executable, DASK_CLUSTER, SMOKE, "-o", out, "--workers", "2", "--cores", "2", "--memory", "2GB",
            "--walltime", "00:15:00", "--interface", "lo", "--dashboard", "127.0.0.1:0",
            "--log-directory", tmp_path / "dask-logs"]
    script = run([*args, "--print-job-script"], 120, cwd=tmp_path)
    assert script.returncode == 0, script.stderr
    assert "#SBATCH --cpus-per-task=2" in script.stdout and "export OMP_NUM_THREADS=1" in script.stdout
    assert queue_empty(), "--print-job-script submitted a job: " + queue_text()

    res = run(args, 600, cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "dask scheduler: tcp://127.0.0.1:" in res.stdout
    assert "4 finished (4 run now, 0 skipped)" in res.stdout
    wait_until(queue_empty, 60, "the worker job leaving the queue after the sweep", detail=queue_text)
    jobcomp = log_text(Path(slurm["dir"]) / "log" / "jobcomp.txt")
    worker_jobs = [line for line in jobcomp.splitlines() if "Name=organoid-dask " in line]
    assert len(worker_jobs) == 1 and "JobState=CANCELLED" in worker_jobs[0], jobcomp
    assert_complete(out, 4)
    assert_same_results(out, local_smoke)
