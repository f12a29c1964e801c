"""Running planned runs on a backend: the worker function and the worker pools.

Backends: ``loky`` (joblib's process pool on this machine; ``jobs = 1`` runs in the
calling process) and ``dask`` (dask.distributed: a scheduler address, or a
LocalCluster with ``jobs`` single-threaded worker processes).  One simulation is
single-threaded; parallelism is across runs.  :func:`dispatch` yields each run's
summary as it finishes; :func:`organoid_cli.sweep.run_sweep` records them.
"""
from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, Iterator

from .spec import SpecError
from .sweep_plan import PlannedRun

BACKENDS = ("loky", "dask")


class SweepAborted(RuntimeError):
    """The worker pool itself failed (e.g. a worker process was killed)."""


def default_jobs() -> int:
    """Cores this process may use (the affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def check_backend(backend: str, scheduler: str | None) -> None:
    """SpecError (one line) for a backend that cannot be used as asked."""
    if backend not in BACKENDS:
        raise SpecError(f"--backend {backend!r}: choose one of {', '.join(BACKENDS)}")
    if scheduler and backend != "dask":
        raise SpecError("--scheduler: only with --backend dask")
    if backend == "dask":
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            raise SpecError("--backend dask needs dask.distributed: pip install 'organoid[dask]'") from None


def execute_run(spec, path: str, labels: dict | None = None) -> dict[str, Any]:
    """Worker entry point: simulate one run and write its run file.

    A run that raises is recorded by a failure record (status ``error``) at ``path``;
    this function itself does not raise for a failing run.  With ``labels`` (the
    threshold overrides of a refined sweep) a finished run is also analysed and
    classified in place (:func:`organoid_cli.sweep_plan.point_label`), so that the labels are computed in
    parallel.  Returns a small summary: run_id, status, message, wall_s, recorded
    (whether a file was written)."""
    from .simulate import simulate
    from .spec import run_id
    from .store import StoreError, write_failure, write_run

    t0 = time.perf_counter()
    rid = run_id(spec)
    try:
        result = simulate(spec)
        write_run(path, spec, result)
        if labels is not None:
            from .sweep_plan import point_label

            point_label(Path(path), rid, labels)
        return {"run_id": rid, "status": result.status, "message": result.message,
                "wall_s": result.wall_s, "recorded": True}
    except Exception as err:  # a failing run must not stop the sweep
        message = " ".join(f"{type(err).__name__}: {err}".split())
        wall = time.perf_counter() - t0
        try:
            write_failure(path, spec, message, wall)
            recorded = True
        except (StoreError, OSError) as store_err:
            message += f" (and the failure record could not be written: {store_err})"
            recorded = False
        return {"run_id": rid, "status": "error", "message": message, "wall_s": wall, "recorded": recorded}


def _loky(tasks: list[PlannedRun], jobs: int, labels: dict | None = None, **_: Any) -> Iterator[dict]:
    from joblib import Parallel, delayed
    from joblib.externals.loky.process_executor import TerminatedWorkerError

    par = Parallel(n_jobs=jobs, backend="loky", return_as="generator_unordered", batch_size=1,
                   pre_dispatch="n_jobs")
    try:
        yield from par(delayed(execute_run)(t.run.spec, str(t.path), labels) for t in tasks)
    except TerminatedWorkerError as err:
        raise SweepAborted(f"a worker process died ({' '.join(str(err).split())[:200]})") from None


def _dask(tasks: list[PlannedRun], jobs: int, scheduler: str | None = None, labels: dict | None = None,
          **_: Any) -> Iterator[dict]:
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        client = Client(scheduler, timeout="30s")
    else:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    try:
        futures = [client.submit(execute_run, t.run.spec, str(t.path), labels, key=f"organoid-run-{t.run.run_id}",
                                 pure=False) for t in tasks]
        for future in as_completed(futures):
            try:
                yield future.result()
            except Exception as err:  # the task died with its worker more often than allowed
                raise SweepAborted(f"dask task {future.key} failed: {' '.join(str(err).split())[:200]}") from None
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def dispatch(backend: str, tasks: list[PlannedRun], jobs: int, scheduler: str | None = None,
             labels: dict | None = None) -> Iterator[dict]:
    """The summaries (:func:`execute_run`) of ``tasks`` run on ``backend`` with ``jobs``
    workers (dask: at ``scheduler`` if given), in the order they finish; SweepAborted
    when the pool itself breaks."""
    run_on = {"loky": _loky, "dask": _dask}[backend]
    return run_on(tasks, jobs, scheduler=scheduler, labels=labels)
