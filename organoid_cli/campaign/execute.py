"""Running planned runs on a backend: the worker function and the worker pools.

Backends: ``loky`` (joblib's process pool on this machine; ``jobs = 1`` runs in the
calling process) and ``dask`` (dask.distributed: a scheduler address, or a
LocalCluster with ``jobs`` single-threaded worker processes).  One simulation is
single-threaded; parallelism is across runs.  :func:`dispatch` yields each run's
summary as it finishes; :func:`organoid_cli.campaign.sweep.run_sweep` records them.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from ..model.spec import SpecError
from .plan import PlannedRun

BACKENDS = ("loky", "dask")


class SweepAborted(RuntimeError):
    """The worker pool itself failed (e.g. a worker process was killed)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM as an exception (:func:`terminate_on_sigterm`): a batch system ending the
    job (scancel, a time limit: SIGTERM to every process, SIGKILL after a grace time).
    A KeyboardInterrupt to everything that handles one: the run in flight releases its
    claim, the sweep rebuilds its catalog, and the process ends."""


def _raise_terminated(signum, frame):
    raise Terminated()


def _redeliver_swallowed(hook):
    """A ``sys.unraisablehook`` for :func:`terminate_on_sigterm`: a :class:`Terminated`
    that the handler raised where Python cannot propagate it (a weakref callback, a
    ``__del__``: Python would print "Exception ignored in ..." and go on, so the sweep
    would not end) is not printed but delivered again: SIGTERM to this process from a
    helper thread 10 ms later (sent from here, the handler would raise at once, still
    inside the finaliser), when the main thread has left the finaliser and the handler's
    exception propagates; should it land in one again, the same happens once more.
    Anything else goes to ``hook``."""

    def unraisable(info):
        if isinstance(info.exc_value, Terminated):
            threading.Timer(0.01, os.kill, (os.getpid(), signal.SIGTERM)).start()
            return
        hook(info)

    return unraisable


@contextmanager
def terminate_on_sigterm():
    """While the block runs, SIGTERM raises :class:`Terminated` instead of ending the
    process on the spot -- in the main thread of a process whose SIGTERM does the default
    (the sweep's own process, a loky worker); elsewhere (dask runs tasks in threads, a
    process with a handler of its own) nothing changes.  A Terminated raised inside a
    weakref callback or a ``__del__``, where Python would swallow it, is delivered again
    (:func:`_redeliver_swallowed`)."""
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return
    hook = sys.unraisablehook
    sys.unraisablehook = _redeliver_swallowed(hook)
    signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        sys.unraisablehook = hook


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
    if scheduler is not None:
        check_scheduler(scheduler)


#: Address schemes of a dask scheduler reached over TCP (the only ones checked and used).
SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss")


def check_scheduler(address: str, timeout_s: float = 5.0) -> None:
    """SpecError (one line) unless a TCP connection to the dask scheduler at ``address``
    (``[tcp://]HOST:PORT``) opens within ``timeout_s``: checked before the sweep writes
    anything, so a typo or a cluster that is down costs nothing."""
    import socket

    scheme, _, rest = address.rpartition("://")
    scheme = scheme or "tcp"
    host, _, port = rest.rpartition(":")
    if scheme not in SCHEDULER_SCHEMES:
        raise SpecError(f"--scheduler {address!r}: scheme {scheme!r}; use tcp://HOST:PORT")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise SpecError(f"--scheduler {address!r}: expected [tcp://]HOST:PORT, e.g. tcp://10.0.0.5:8786")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s):
            pass
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise SpecError(f"--scheduler {address}: cannot reach the dask scheduler ({reason})") from None


#: Status of a run summary whose run another live process holds the claim of (claims.py).
CLAIMED = "claimed"
#: Longest failure message kept in a failure record (a compiler error can be pages long).
MAX_MESSAGE = 500


def _one_line(err: BaseException) -> str:
    """An exception as one line of at most MAX_MESSAGE characters."""
    text = " ".join(f"{type(err).__name__}: {err}".split())
    return text if len(text) <= MAX_MESSAGE else text[:MAX_MESSAGE - 3] + "..."


_WATCHED_PARENT: int | None = None


def die_with_parent(parent: int, poll_s: float = 0.5) -> None:
    """In a worker process of the sweep process ``parent``: end this process when the
    parent is gone (SIGKILL of a sweep, which cannot tell its loky workers): a daemon
    thread sees this process re-parented and sends itself SIGTERM (the run in flight
    releases its claim, :func:`terminate_on_sigterm`), then exits after 5 s whatever
    happens.  Once per process; nothing in the parent itself."""
    global _WATCHED_PARENT
    if parent == os.getpid() or _WATCHED_PARENT == parent:
        return
    _WATCHED_PARENT = parent

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_s)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5.0)
        os._exit(143)

    threading.Thread(target=watch, name="organoid-die-with-parent", daemon=True).start()


def execute_run(spec, path: str, labels: dict | None = None, retry_failed: bool = False,
                owner: str | None = None, parent: int | None = None) -> dict[str, Any]:
    """Worker entry point: claim one run, simulate it and write its run file.

    The run is claimed first (claims.take_claim, for the sweep invocation ``owner``); a
    run claimed by another live process is left to it (status CLAIMED), and one that
    another process finished since the plan was made is not run again (its state,
    ``ran`` False).  A run that raises is recorded
    by a failure record (status ``error``) at ``path``; this function does not raise for
    a failing run, whatever fails.  With ``labels`` (the threshold overrides of a
    refined sweep) a finished run is also analysed and classified in place
    (:func:`organoid_cli.campaign.plan.point_label`), so that the labels are computed in
    parallel.  Returns a small summary: run_id, status, message, wall_s, ran, recorded
    (whether a file was written).  SIGTERM while the run is claimed raises Terminated
    (:func:`terminate_on_sigterm`) after the claim is released: nothing is recorded, the
    run stays to do.  ``parent``: the pid of the sweep process when this runs in one of
    its pool's workers, which then ends with it (:func:`die_with_parent`)."""
    if parent is not None:
        die_with_parent(parent)
    with terminate_on_sigterm():
        return _claim_and_run(spec, path, labels, retry_failed, owner)


def _claim_and_run(spec, path: str, labels: dict | None, retry_failed: bool, owner: str | None) -> dict[str, Any]:
    """:func:`execute_run` within its SIGTERM handling."""
    from .claims import claim_path, read_claim, release_claim, take_claim
    from .results_dir import needs_run, run_state, set_aside_foreign
    from ..model.spec import run_id

    t0 = time.perf_counter()
    rid = run_id(spec)
    if not take_claim(path, owner):
        holder = read_claim(claim_path(path)) or {}
        return {"run_id": rid, "status": CLAIMED, "ran": False, "recorded": False, "wall_s": 0.0,
                "message": f"claimed by pid {holder.get('pid', '?')} on {holder.get('host', '?')} since "
                           f"{holder.get('started', '?')}"}
    try:
        state, message = run_state(Path(path), rid)
        if not needs_run(state, retry_failed):
            return {"run_id": rid, "status": state, "message": message, "wall_s": 0.0, "ran": False,
                    "recorded": False}
        aside = set_aside_foreign(Path(path)) if state == "foreign" else None
        summary = _simulate_and_write(spec, path, rid, labels, t0)
        if aside is not None:
            summary["set_aside"] = str(aside)
        return summary
    finally:
        release_claim(path)


def _simulate_and_write(spec, path: str, rid: str, labels: dict | None, t0: float) -> dict[str, Any]:
    """The claimed part of :func:`execute_run`: run, write the run file or a failure record."""
    from ..simulate import simulate
    from ..store import RunWriter, write_failure

    try:
        with RunWriter(path, spec) as writer:  # snapshots go to the file as they are taken
            result = simulate(spec, snapshot_sink=writer)
            writer.finish(result)
        if labels is not None:
            from .plan import point_label

            point_label(Path(path), rid, labels)
        return {"run_id": rid, "status": result.status, "message": result.message,
                "wall_s": result.wall_s, "ran": True, "recorded": True}
    except Exception as err:  # a failing run must not stop the sweep, whatever failed
        message = _one_line(err)
        wall = time.perf_counter() - t0
        try:
            write_failure(path, spec, message, wall)
            recorded = True
        except Exception as store_err:
            message += f" (and the failure record could not be written: {_one_line(store_err)})"
            recorded = False
        return {"run_id": rid, "status": "error", "message": message, "wall_s": wall, "ran": True,
                "recorded": recorded}


def _loky(tasks: list[PlannedRun], jobs: int, labels: dict | None = None, retry_failed: bool = False,
          owner: str | None = None, **_: Any) -> Iterator[dict]:
    from joblib import Parallel, delayed
    from joblib.externals.loky.process_executor import TerminatedWorkerError

    par = Parallel(n_jobs=jobs, backend="loky", return_as="generator_unordered", batch_size=1,
                   pre_dispatch="n_jobs")
    try:
        yield from par(delayed(execute_run)(t.run.spec, str(t.path), labels, retry_failed, owner, os.getpid())
                       for t in tasks)
    except TerminatedWorkerError as err:
        raise SweepAborted(f"a worker process died ({' '.join(str(err).split())[:200]})") from None


def _dask(tasks: list[PlannedRun], jobs: int, scheduler: str | None = None, labels: dict | None = None,
          retry_failed: bool = False, owner: str | None = None, **_: Any) -> Iterator[dict]:
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="30s")
        else:
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=40)
            client = Client(cluster)
    except (OSError, TimeoutError, ValueError) as err:  # gone since check_scheduler, or no local cluster
        if cluster is not None:
            cluster.close()
        raise SweepAborted(f"cannot start the dask client ({' '.join(str(err).split())[:200]})") from None
    try:
        futures = [client.submit(execute_run, t.run.spec, str(t.path), labels, retry_failed, owner,
                                 key=f"organoid-run-{t.run.run_id}", pure=False) for t in tasks]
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
             labels: dict | None = None, retry_failed: bool = False, owner: str | None = None) -> Iterator[dict]:
    """The summaries (:func:`execute_run`) of ``tasks`` run on ``backend`` with ``jobs``
    workers (dask: at ``scheduler`` if given), in the order they finish, the runs claimed
    for the sweep invocation ``owner``; SweepAborted when the pool itself breaks."""
    run_on = {"loky": _loky, "dask": _dask}[backend]
    return run_on(tasks, jobs, scheduler=scheduler, labels=labels, retry_failed=retry_failed, owner=owner)
