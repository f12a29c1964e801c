"""Sweep runner: resume, crash safety, failure records, catalog, backends, CLI contract.

The sweeps here are tiny (Nc = 100 with the rescaled lumen, a few thousand steps),
so each run takes a second or two; the point is the bookkeeping, not the physics.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from organoid_cli.campaign import sweep as sw
from organoid_cli.campaign import plan as sweep_plan
from organoid_cli.campaign.catalog import build_results_catalog, write_catalog
from organoid_cli.campaign.progress import status_report
from organoid_cli.campaign.sweepspec import SweepSpec, expand_sweep, load_sweep
from organoid_cli.store import read_run, read_summary, stale_temp_files, temp_path_for

ROOT = Path(__file__).resolve().parents[2]
ORGANOID = [sys.executable, "-m", "organoid_cli.cli"]

TINY = {
    "name": "tiny",
    "base": str(ROOT / "configs" / "examples" / "demo.yaml"),
    "set": {"protocol.integrator": "euler", "protocol.dt": 1e-4, "protocol.t_pre": 0.2, "protocol.t_max": 0.6, "output.snapshot_dt": None, "output.trace_dt": 0.2,
            "activity.profile": "linear", "activity.k_t1": 100.0},
    "axes": {"model.alpha": [0.7, 1.2], "model.beta": [0.5, 1.2]},
}


def write_sweep(tmp_path, name="tiny.yaml", **changes):
    import yaml

    data = json.loads(json.dumps(TINY))
    for key, value in changes.items():
        data[key] = value
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def plan_for(sweep_path, out, **kw):
    spec, where = load_sweep(sweep_path)
    return sw.plan_sweep(spec, where, out, **kw)


def cli(*args, timeout=300, **kw):
    return subprocess.run([*ORGANOID, *map(str, args)], capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT, **kw)


def file_stamps(out):
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (out / "runs").glob("*.h5")}


def test_sweep_runs_every_point_and_a_rerun_skips_them(tmp_path):
    out = tmp_path / "res"
    plan = plan_for(write_sweep(tmp_path), out)
    assert [p.state for p in plan.planned] == ["pending"] * 4 and not out.exists()  # planning writes nothing
    report = sw.run_sweep(plan, jobs=1)
    assert report.counts() == {"finished": 4} and not report.failures
    for p in plan.planned:
        run = read_run(p.path)
        assert run["run_id"] == p.run.run_id == p.path.stem and run["status"] == "finished"
        assert run["spec"]["model"]["alpha"] == p.run.point["model.alpha"]
    stamps = file_stamps(out)
    again = plan_for(write_sweep(tmp_path), out)
    assert [p.state for p in again.planned] == ["finished"] * 4 and not again.todo
    report = sw.run_sweep(again, jobs=1)
    assert not any(o.ran for o in report.outcomes) and file_stamps(out) == stamps
    manifest = json.loads((out / "sweep.json").read_text())
    assert [r["run_id"] for r in manifest["runs"]] == [p.run.run_id for p in plan.planned]
    assert manifest["axes"] == ["model.alpha", "model.beta"]


def test_run_files_of_another_spec_are_named_kept_and_not_reused(tmp_path):
    out = tmp_path / "res"
    first = plan_for(write_sweep(tmp_path), out)
    sw.run_sweep(first, jobs=1)
    stamps = file_stamps(out)
    other = write_sweep(tmp_path, "other.yaml", axes={"model.alpha": [0.7, 1.2], "model.beta": [0.5, 1.3]})
    plan = plan_for(other, out)
    assert [p.state for p in plan.planned] == ["finished", "pending", "finished", "pending"]
    beta_12 = sorted(p.path.name for p in first.planned if p.run.point["model.beta"] == 1.2)
    assert [p.name for p in plan.foreign_files()] == beta_12
    dry = cli("sweep", other, "-o", out, "--dry-run")
    assert dry.returncode == 0, dry.stderr
    assert f"organoid: note: 2 run file(s) in {out / 'runs'} belong to no run of this sweep" in dry.stderr
    assert file_stamps(out) == stamps
    assert "note:" not in cli("sweep", write_sweep(tmp_path), "-o", out, "--dry-run").stderr


def test_failing_runs_are_recorded_while_the_others_finish(tmp_path, monkeypatch):
    """One run unstable (dt far too large), one raising: both recorded with status and
    message; the other runs finish; a rerun retries only the raised one."""
    import organoid_cli.simulate as simulate_mod

    real = simulate_mod.simulate

    def flaky(spec, progress=None, snapshot_sink=None):
        if spec.model.alpha == 1.2 and spec.model.beta == 0.5:
            raise RuntimeError("disk on fire")
        return real(spec, progress, snapshot_sink)

    monkeypatch.setattr(simulate_mod, "simulate", flaky)
    path = write_sweep(tmp_path, overrides=[{"when": "model.alpha == 0.7 and model.beta == 1.2",
                                             "set": {"protocol.dt": 0.01}}])
    out = tmp_path / "res"
    report = sw.run_sweep(plan_for(path, out), jobs=1)
    by_point = {(o.planned.run.point["model.alpha"], o.planned.run.point["model.beta"]): o for o in report.outcomes}
    assert by_point[(0.7, 0.5)].status == by_point[(1.2, 1.2)].status == "finished"
    unstable, error = by_point[(0.7, 1.2)], by_point[(1.2, 0.5)]
    assert unstable.status == "unstable" and "max_step" in unstable.message
    assert error.status == "error" and error.message == "RuntimeError: disk on fire"
    assert sorted(o.status for o in report.failures) == ["error", "unstable"]
    record = read_run(error.planned.path)
    assert record["status"] == "error" and record["final"] is None and record["message"] == error.message
    assert record["run_id"] == error.planned.run.run_id and record["spec"]["model"]["alpha"] == 1.2
    cat = pd.read_csv(out / "catalog.csv")
    assert sorted(cat["status"]) == ["error", "finished", "finished", "unstable"]
    assert cat.loc[cat["status"] == "error", "message"].item() == "RuntimeError: disk on fire"

    monkeypatch.setattr(simulate_mod, "simulate", real)
    stamps = file_stamps(out)
    plan = plan_for(path, out)
    assert [p.run.run_id for p in plan.todo] == [error.planned.run.run_id]  # unstable is a result, kept
    report = sw.run_sweep(plan, jobs=1)
    assert [o.planned.run.run_id for o in report.outcomes if o.ran] == [error.planned.run.run_id]
    after = file_stamps(out)
    assert {k: v for k, v in after.items() if k != error.planned.path.name} == \
        {k: v for k, v in stamps.items() if k != error.planned.path.name}
    assert read_summary(error.planned.path)["status"] == "finished"
    retry = plan_for(path, out, retry_failed=True)
    assert [p.run.run_id for p in retry.todo] == [unstable.planned.run.run_id]


def test_resume_after_a_crash_with_partial_and_stale_files(tmp_path):
    """A truncated file under a final name, a foreign file under another run's name and a
    temporary file of a dead writer: the first two are rerun (the foreign file kept as
    <name>.foreign-1), the third removed; a temporary file of a live writer (this process)
    is left alone."""
    path = write_sweep(tmp_path)
    out = tmp_path / "res"
    plan = plan_for(path, out)
    sw.run_sweep(plan, jobs=1)
    first, second, third = (p.path for p in plan.planned[:3])
    data = first.read_bytes()
    first.write_bytes(data[: len(data) // 3])  # a half-written file with the final name
    second.unlink()
    os.link(third, second)  # the file of another run under this run's name
    dead = subprocess.Popen([sys.executable, "-c", "import os; print(os.getpid())"], stdout=subprocess.PIPE)
    dead_pid = int(dead.communicate()[0])
    stale = temp_path_for(first).with_name(temp_path_for(first).name.replace(f"-{os.getpid()}-", f"-{dead_pid}-"))
    stale.write_bytes(data[:1000])
    live = temp_path_for(third)
    live.write_bytes(b"being written")
    assert stale_temp_files(out / "runs") == [stale]

    again = plan_for(path, out)
    states = [p.state for p in again.planned]
    assert states == ["damaged", "foreign", "finished", "finished"]
    assert "holds run" in again.planned[1].message
    report = sw.run_sweep(again, jobs=1)
    assert sorted(o.planned.path for o in report.outcomes if o.ran) == sorted([first, second])
    kept = second.with_name(second.name + ".foreign-1")  # issue 38: the foreign file is kept, not overwritten
    assert read_summary(kept)["run_id"] == third.stem
    assert not stale.exists() and live.exists()
    for p in again.planned:
        assert read_summary(p.path)["run_id"] == p.run.run_id
    cat = pd.read_csv(out / "catalog.csv")
    assert list(cat["status"]) == ["finished"] * 4  # hidden temporary files are never catalogued


@pytest.mark.slow
def test_sigkill_leaves_only_whole_files_and_a_rerun_completes_exactly_the_missing(tmp_path):
    path = write_sweep(tmp_path, set={**TINY["set"], "protocol.t_max": 3.0},
                       axes={"model.alpha": [0.7, 0.9, 1.1, 1.3], "model.beta": [0.5, 1.2]})
    out = tmp_path / "res"
    proc = subprocess.Popen([*ORGANOID, "sweep", path, "-o", out, "--jobs", "2", "--quiet"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 240
    while time.time() < deadline and len(list((out / "runs").glob("*.h5"))) < 2:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the whole job, workers included, as a batch system does
    proc.wait()
    visible = sorted((out / "runs").glob("*.h5"))
    assert 2 <= len(visible) < 8, "kill came too late to test anything"
    for f in visible:  # every file with a final name is whole
        assert read_run(f)["status"] == "finished"
    stamps = file_stamps(out)

    res = cli("sweep", path, "-o", out, "--jobs", "2", "--quiet")
    assert res.returncode == 0, res.stderr
    assert f"({8 - len(visible)} run now, {len(visible)} skipped)" in res.stdout
    after = file_stamps(out)
    assert len(after) == 8 and all(after[k] == v for k, v in stamps.items())
    assert not list((out / "runs").glob(".*"))  # the killed writers' temporary files are gone
    assert list(pd.read_csv(out / "catalog.csv")["status"]) == ["finished"] * 8


@pytest.mark.slow
@pytest.mark.parametrize("target", ["job", "sweep"])
def test_sigterm_releases_the_runs_in_flight_and_a_rerun_completes_exactly_the_missing(tmp_path, target):
    """SIGTERM to the whole job, as SLURM's scancel or time limit sends it (then SIGKILL
    after KillWait), or to the sweep process alone (whose pool then SIGKILLs the workers
    mid-run): the runs in flight are given up (no claim, no temporary left), the catalog
    rebuilt, exit 143 with one line; a rerun runs the rest."""
    path = write_sweep(tmp_path, set={**TINY["set"], "protocol.t_max": 3.0},
                       axes={"model.alpha": [0.7, 0.9, 1.1, 1.3], "model.beta": [0.5, 1.2]})
    out = tmp_path / "res"
    proc = subprocess.Popen([*ORGANOID, "sweep", path, "-o", out, "--jobs", "2", "--quiet"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 240
    while time.time() < deadline and not (len(list((out / "runs").glob("*.h5"))) >= 2
                                          and list((out / "runs").glob(".*.claim"))):
        time.sleep(0.05)
    (os.killpg if target == "job" else os.kill)(proc.pid, signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    visible = sorted((out / "runs").glob("*.h5"))
    assert 2 <= len(visible) < 8, "the signal came too late to test anything"
    assert proc.returncode == 143, stderr
    assert stderr.strip() == (f"organoid: error: terminated (SIGTERM); finished runs are kept in {out}; "
                              f"rerun the same command to resume")
    assert not list((out / "runs").glob(".*"))  # claims released, no temporary file
    cat = pd.read_csv(out / "catalog.csv")
    assert (cat["status"] == "finished").sum() == len(visible) and (cat["status"] == "pending").sum() == 8 - len(visible)
    stamps = file_stamps(out)
    res = cli("sweep", path, "-o", out, "--jobs", "2", "--quiet")
    assert res.returncode == 0, res.stderr
    assert f"({8 - len(visible)} run now, {len(visible)} skipped)" in res.stdout
    assert all(file_stamps(out)[k] == v for k, v in stamps.items())


SWALLOWED_SIGTERM = """
import os, signal
from organoid_cli.campaign.execute import Terminated, terminate_on_sigterm


class Finaliser:
    def __del__(self):  # SIGTERM arrives while Python runs a finaliser, which swallows exceptions
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(200_000):
            pass


try:
    with terminate_on_sigterm():
        f = Finaliser()
        del f
        for _ in range(20_000_000):
            pass
        print("not terminated")
except Terminated:
    print("terminated")
"""


def test_sigterm_inside_a_finaliser_still_ends_the_block_and_prints_nothing():
    """The flake of 2026-12-22: SIGTERM landed in a weakref callback, Python printed
    'Exception ignored in ...' and the sweep went on; the signal is now delivered again."""
    res = subprocess.run([sys.executable, "-c", SWALLOWED_SIGTERM], capture_output=True, text=True, cwd=ROOT,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "terminated" and res.stderr == ""


def test_shards_partition_the_sweep_and_fill_one_directory(tmp_path):
    path = write_sweep(tmp_path, replicas=2, set={**TINY["set"], "protocol.t_max": 0.2})
    out = tmp_path / "res"
    full = plan_for(path, out)
    parts = [plan_for(path, out, shard_of=(i, 3)) for i in (1, 2, 3)]
    ids = [p.run.run_id for part in parts for p in part.planned]
    assert sorted(ids) == sorted(p.run.run_id for p in full.planned) and len(set(ids)) == len(ids) == 8
    sw.run_sweep(parts[1], jobs=1)
    cat = build_results_catalog(out)
    assert (cat["status"] == "finished").sum() == len(parts[1].planned)
    assert (cat["status"] == "pending").sum() == 8 - len(parts[1].planned)  # from the manifest
    for part in (parts[0], parts[2]):
        sw.run_sweep(part, jobs=1)
    cat = pd.read_csv(out / "catalog.csv")
    assert len(cat) == 8 and set(cat["status"]) == {"finished"} and sorted(cat["replica"]) == [0] * 4 + [1] * 4
    assert cat.groupby(["alpha", "beta"])["seed"].nunique().eq(2).all()


def test_catalog_final_n_cells_of_a_growing_run_and_the_lumen_columns(tmp_path):
    """final_n_cells is the trace's last n_cells (n_cells stays the spec's initial N_c);
    v_lumen_target stays the spec's (resolved, initial) preferred lumen, v_lumen is the
    trace's final actual lumen volume."""
    out = tmp_path / "res"
    grow = {"model.n_cells": 50, "model.lumen_rescaling": True, "model.v_lumen": None,
            "protocol.t_pre": 0.1, "protocol.t_max": 1.5, "activity.profile": "none", "activity.k_t1": 0.0,
            "growth.enabled": True, "growth.tau_d": 5.0, "growth.tau_g": 0.2, "growth.target_n_cells": 80}
    plan = plan_for(write_sweep(tmp_path, set={**TINY["set"], **grow}, axes={"model.alpha": [1.2, 0.7]}), out)
    sw.run_sweep(plan, jobs=1)
    cat = pd.read_csv(out / "catalog.csv")
    assert len(cat) == 2 and set(cat["status"]) == {"finished"}
    grown = 0
    for _, row in cat.iterrows():
        run = read_run(out / row["file"])
        trace = run["trace"]
        assert row["final_n_cells"] == trace["n_cells"][-1] == run["final"]["cell_ptr"].size - 1
        assert row["n_cells"] == 50 == trace["n_cells"][0]
        grown += row["final_n_cells"] > 50
        assert row["v_lumen_target"] == pytest.approx(run["spec"]["model"]["v_lumen"]) == pytest.approx(0.943, abs=1e-3)
        assert row["v_lumen"] == pytest.approx(trace["v_lumen"][-1], rel=1e-9)
    assert grown == 2  # tau_d = 5: about 15 onsets over t = 1.5 in each run


def test_catalog_is_rebuilt_from_the_run_files(tmp_path):
    out = tmp_path / "res"
    plan = plan_for(write_sweep(tmp_path, axes={"model.alpha": [0.7, 1.2], "t1.dl": [0.1, 0.15]}), out)
    sw.run_sweep(plan, jobs=1)
    written = pd.read_csv(out / "catalog.csv")
    (out / "catalog.csv").unlink()
    (out / "sweep.json").unlink()  # even without the manifest, the files carry everything
    rebuilt = pd.read_csv(write_catalog(out))
    assert len(rebuilt) == 4 and list(rebuilt["run_id"]) == sorted(written["run_id"])
    assert (rebuilt["final_n_cells"] == rebuilt["n_cells"]).all()  # N_c fixed without growth
    import h5py

    with h5py.File(out / written["file"][0], "r+") as f:  # a file from before the trace had n_cells
        del f["trace/n_cells"]
    old = build_results_catalog(out)
    assert (old["final_n_cells"] == old["n_cells"]).all()
    for _, row in written.iterrows():
        run = read_run(out / row["file"])
        assert row["dl"] == run["spec"]["t1"]["dl"] and row["alpha"] == run["spec"]["model"]["alpha"]
        t1 = run["spec"]["t1"]  # every T1 rule choice is a column, swept or not
        assert (row["t1_dl"], row["t1_split_length"], row["t1_rosette_time"]) == (t1["dl"], t1["split_length"],
                                                                               t1["rosette_time"])
        assert (row["t1_resolution"], row["t1_flip_back"], row["t1_length"]) == (t1["resolution"], t1["flip_back"],
                                                                               t1["length"])
        assert row["t1_passive_enabled"] == t1["passive"] and row["t1_refractory_time"] == t1["refractory_time"]
        assert row["face_centre"] == run["spec"]["model"]["face_centre"] == "vertex_mean"
        assert row["unstable_retries"] == run["spec"]["protocol"]["unstable_retries"] == 0
        assert row["dt_used"] == row["dt"] == float(run["rules"]["dt_used"])  # the step of the result
        assert row["energy"] == pytest.approx(run["trace"]["energy"][-1], rel=1e-9)
        assert row["e_lateral"] == pytest.approx(run["trace"]["e_lateral"][-1], rel=1e-9)
        assert row["reduced_volume"] == pytest.approx(run["trace"]["reduced_volume"][-1], rel=1e-9)
        assert row["t1_active"] == run["trace"]["t1_active"][-1] and row["wall_s"] == pytest.approx(run["wall_s"])
    assert written["t1_passive"].gt(0).all()
    text = status_report(out)
    assert "finished       4" in text and "slowest runs:" in text


def test_dry_run_lists_runs_and_cost_and_writes_nothing(tmp_path):
    path = write_sweep(tmp_path, replicas=3)
    out = tmp_path / "res"
    res = cli("sweep", path, "-o", out, "--dry-run", "--jobs", "2")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert sum(" pending " in line for line in lines) == 12
    assert "12 runs of 12 in the sweep: 0 done, 12 to run" in res.stdout
    assert "core-hours" in res.stdout and "on 2 workers" in res.stdout
    assert not out.exists()
    res = cli("sweep", path, "-o", out, "--dry-run", "--shard", "2/5")
    assert "shard 2/5: 3 runs of 12" in res.stdout  # indices 1, 6, 11


def test_replica_order_dispatches_whole_replica_layers_first(tmp_path):
    path = write_sweep(tmp_path, replicas=2, axes={"model.alpha": [0.7, 1.2], "model.beta": [0.5]},
                       set={**TINY["set"], "protocol.t_max": 0.2})
    out = tmp_path / "res"
    default = cli("sweep", path, "-o", out, "--dry-run")
    layered = cli("sweep", path, "-o", out, "--dry-run", "--order", "replica")
    assert default.returncode == 0 and layered.returncode == 0, layered.stderr

    def listing(res):  # (index, run id, replica) of the run lines, in the printed order
        lines = res.stdout.splitlines()
        at = lines[0].split().index("replica")  # the columns before it are one word each in pending rows
        return [(int(r[0]), r[1], int(r[at])) for r in (line.split() for line in lines if " pending " in line)]

    assert [i for i, _, _ in listing(default)] == [0, 1, 2, 3]
    assert [(i, rep) for i, _, rep in listing(layered)] == [(0, 0), (2, 0), (1, 1), (3, 1)]
    assert sorted(listing(layered)) == listing(default)  # the same runs, ids and seeds

    class Order(sw.SweepEvents):
        def __init__(self):
            self.finished = []

        def done(self, outcome):
            self.finished.append(outcome.planned.run.replica)

    events = Order()
    plan = plan_for(path, out, order="replica")
    report = sw.run_sweep(plan, jobs=1, events=events)
    assert report.counts() == {"finished": 4} and events.finished == [0, 0, 1, 1]
    with pytest.raises(sw.SpecError, match="--order sideways: not one of point, replica"):
        plan_for(path, out, order="sideways")


def test_cost_model_calibrates_on_finished_runs(tmp_path):
    runs = expand_sweep(SweepSpec.model_validate({**TINY, "axes": {"model.alpha": [0.7]}}))
    spec = runs[0].spec
    assert sweep_plan.estimate_seconds(spec) == pytest.approx(
        sweep_plan.COST_OVERHEAD_S + sweep_plan.COST_S_PER_CELL_STEP * 8000 * 100)
    assert sweep_plan.estimate_seconds(spec, 1e-6) == pytest.approx(sweep_plan.COST_OVERHEAD_S + 0.8)
    assert sweep_plan.makespan([4, 3, 3, 2], 2) == 6 and sweep_plan.makespan([], 4) == 0
    assert sweep_plan.calibrate(tmp_path) is None


@pytest.mark.parametrize("args, message", [
    (["MISSING"], "no such sweep file"),
    (["BAD_AXIS"], "axes (model.alfa=0.1): model.alfa: unknown key"),
    (["BAD_YAML"], "unreadable YAML"),
    (["GOOD", "--shard", "3/2"], "--shard '3/2': need 1 <= I <= N"),
    (["GOOD", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler: only with --backend dask"),
    (["GOOD", "--backend", "spark"], "'spark' is not one of 'loky', 'dask'"),
    (["GOOD", "--order", "random"], "'random' is not one of 'point', 'replica'"),
    (["GOOD", "--out-is-file"], "exists and is not a directory"),
])
def test_bad_sweep_input_is_one_line_exit_2_and_creates_nothing(tmp_path, args, message):
    good = write_sweep(tmp_path)
    bad_axis = write_sweep(tmp_path, "bad_axis.yaml", axes={"model.alfa": [0.1]})
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("axes: [unclosed\n")
    files = {"MISSING": tmp_path / "nope.yaml", "BAD_AXIS": bad_axis, "BAD_YAML": bad_yaml, "GOOD": good}
    out = tmp_path / "res" / "deeper"
    if "--out-is-file" in args:
        args = [a for a in args if a != "--out-is-file"]
        out = tmp_path / "afile"
        out.write_text("x")
    before = sorted(tmp_path.rglob("*"))
    res = cli("sweep", files[args[0]], "-o", out, *args[1:])
    assert res.returncode == 2
    assert res.stderr.strip() == f"organoid: error: {message}" or message in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and res.stderr.startswith("organoid: error: ")
    assert sorted(tmp_path.rglob("*")) == before


def test_catalog_and_status_refuse_what_is_not_a_results_directory(tmp_path):
    for command in ("catalog", "status"):
        res = cli(command, tmp_path / "nothing")
        assert res.returncode == 2 and res.stderr.strip() == f"organoid: error: {tmp_path / 'nothing'}: no such results directory"
        res = cli(command, tmp_path)
        assert res.returncode == 2 and "not a results directory" in res.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_dask_backend_on_a_local_cluster_with_two_workers(tmp_path):
    """A LocalCluster of 2 worker processes started here; the CLI connects to its scheduler."""
    distributed = pytest.importorskip("dask.distributed", reason="the test extra installs dask.distributed")
    path = write_sweep(tmp_path)
    out = tmp_path / "res"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster:
        res = cli("sweep", path, "-o", out, "--backend", "dask", "--scheduler", cluster.scheduler_address)
        assert res.returncode == 0, res.stderr
    assert "4 finished (4 run now, 0 skipped)" in res.stdout
    cat = pd.read_csv(out / "catalog.csv")
    assert list(cat["status"]) == ["finished"] * 4
    # same spec and seed, same result: the dask runs equal in-process runs bit for bit
    local = tmp_path / "local"
    sw.run_sweep(plan_for(path, local), jobs=1)
    for f in (out / "runs").glob("*.h5"):
        a, b = read_run(f), read_run(local / "runs" / f.name)
        assert (a["final"]["apical"] == b["final"]["apical"]).all()
        assert (a["trace"]["energy"] == b["trace"]["energy"]).all()


@pytest.mark.slow
def test_smoke_preset_end_to_end_on_two_workers(tmp_path):
    out = tmp_path / "smoke"
    res = cli("sweep", ROOT / "configs" / "examples" / "smoke.yaml", "-o", out, "--jobs", "2")
    assert res.returncode == 0, res.stderr
    cat = pd.read_csv(out / "catalog.csv")
    assert len(cat) == 4 and set(cat["status"]) == {"finished"}
    assert sorted(zip(cat["alpha"], cat["beta"])) == [(0.7, 0.5), (0.7, 1.2), (1.2, 0.5), (1.2, 1.2)]
    assert cat["t1_active"].gt(0).all() and cat["n_cells"].eq(100).all()
    assert cat["cell_volume_mean"].between(0.95, 1.05).all()
    assert ((cat["cells_n5"] + cat["cells_n6"] + cat["cells_n7"]) <= 100).all()
    res = cli("status", out)
    assert res.returncode == 0 and "finished       4" in res.stdout
    res = cli("catalog", out)
    assert res.returncode == 0 and res.stdout.count("finished") == 4
