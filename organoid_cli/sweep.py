"""Campaigns: the expanded runs of a sweep on a worker pool, resumable and crash-safe.

Layout of a results directory (docs/DESIGN.md "Results directory")::

    results/NAME/sweep.json      manifest: the sweep spec as given and its full expansion
                                 (index, run_id, point, replica, seed of every run)
    results/NAME/runs/<id>.h5    one run file per run (store.py), named by the run id
    results/NAME/catalog.csv     one row per run, rebuilt from the run files

Resume rule: a run whose file exists, is readable, carries its own run id and has
status ``finished``, ``converged`` or ``unstable`` is done and skipped (an unstable run is a
deterministic result of its spec; ``retry_failed`` reruns it).  Anything else --
no file, a damaged or foreign file, a failure record of status ``error`` -- is run
again.  Files are written atomically (store.py), so a sweep killed at any moment
leaves only whole run files and hidden temporary files; the next sweep on the same
host removes the temporary files of dead writers.

Backends: ``loky`` (joblib's process pool on this machine; ``jobs = 1`` runs in the
calling process) and ``dask`` (dask.distributed: a scheduler address, or a
LocalCluster with ``jobs`` single-threaded worker processes).  One simulation is
single-threaded; parallelism is across runs.
"""
from __future__ import annotations

import json
import math
import os
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

from .spec import SpecError, SweepRun, SweepSpec, expand_sweep, shard
from .store import SHAPE_STATUSES

RUNS_DIR = "runs"
MANIFEST = "sweep.json"
CATALOG = "catalog.csv"
MANIFEST_FORMAT = "organoid-sweep"

#: Statuses of a run that count as done (skipped by a rerun).
DONE = ("finished", "converged", "unstable")
#: Statuses reported as failures at the end of a sweep.
FAILED = ("unstable", "error", "damaged")

#: Cost model of ``--dry-run``: wall seconds per cell per time step, measured on the
#: development machine (2 cores) in N_c = 300 preset runs with passive T1s (53.5 us/step,
#: 18,700 steps/s, with a second simulation on the other core; 2026-12-15).  Replaced by
#: the median of the finished runs of the results directory when there are any.  Runs
#: that stop early (protocol.stop_when_converged) cost less than this estimate.
COST_S_PER_CELL_STEP = 0.19e-6
#: Per-run overhead (process start, loading compiled kernels, initial shell, writing).
COST_OVERHEAD_S = 3.0

BACKENDS = ("loky", "dask")


class SweepAborted(RuntimeError):
    """The worker pool itself failed (e.g. a worker process was killed)."""


def default_jobs() -> int:
    """Cores this process may use (the affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def run_path(out_dir: str | Path, rid: str) -> Path:
    """The run file of run ``rid`` in a results directory."""
    return Path(out_dir) / RUNS_DIR / f"{rid}.h5"


# ----------------------------------------------------------------------------- state


def run_state(path: Path, rid: str | None = None) -> tuple[str, str]:
    """(state, message) of a run file: its status, ``pending`` (no file) or ``damaged``
    (unreadable, incomplete, or the file of another run)."""
    from .store import StoreError, read_summary

    if not path.is_file():
        return "pending", ""
    try:
        attrs = read_summary(path)
    except StoreError as err:
        return "damaged", str(err)
    if rid is not None and attrs.get("run_id") != rid:
        return "damaged", f"{path}: holds run {attrs.get('run_id')}, not {rid}"
    return str(attrs["status"]), str(attrs.get("message", ""))


def needs_run(state: str, retry_failed: bool = False) -> bool:
    """Whether a run in ``state`` is (re)run by a sweep."""
    return state not in DONE or (retry_failed and state not in SHAPE_STATUSES)


# ----------------------------------------------------------------------------- cost


def steps_of(spec) -> int:
    p = spec.protocol
    return int(round((p.t_pre + p.t_max) / p.dt))


def calibrate(out_dir: str | Path) -> float | None:
    """Median measured seconds per cell-step of the finished runs in ``out_dir``, or None."""
    from .store import StoreError, read_summary

    rates = []
    for path in sorted((Path(out_dir) / RUNS_DIR).glob("*.h5")):
        try:
            attrs = read_summary(path)
        except StoreError:
            continue
        steps, n_cells = attrs.get("steps", 0), attrs["spec"]["model"]["n_cells"]
        if attrs["status"] in SHAPE_STATUSES and steps > 0 and attrs["wall_s"] > COST_OVERHEAD_S:
            rates.append((attrs["wall_s"] - COST_OVERHEAD_S) / (steps * n_cells))
    return statistics.median(rates) if rates else None


def estimate_seconds(spec, s_per_cell_step: float | None = None) -> float:
    """Estimated wall seconds of one run on one core (see COST_S_PER_CELL_STEP)."""
    rate = COST_S_PER_CELL_STEP if s_per_cell_step is None else s_per_cell_step
    return COST_OVERHEAD_S + rate * steps_of(spec) * spec.model.n_cells


def format_duration(seconds: float) -> str:
    """'42 s', '17.6 min', '3.2 h', '4.1 d'."""
    if not math.isfinite(seconds):
        return "?"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    if seconds < 3 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} d"


# ----------------------------------------------------------------------------- plan


@dataclass
class PlannedRun:
    run: SweepRun
    path: Path
    state: str  # state before this sweep: pending | damaged | finished | unstable | error
    message: str
    estimate_s: float  # estimated wall seconds on one core
    todo: bool  # run by this invocation


@dataclass
class Plan:
    """What a sweep invocation will do: every run of the shard and its state."""

    sweep: SweepSpec
    out_dir: Path
    runs: list[SweepRun]  # the whole expansion (all shards)
    planned: list[PlannedRun]  # this shard
    s_per_cell_step: float | None
    shard: tuple[int, int] | None = None
    refinement: "Refinement | None" = None  # the refinement so far (sweeps with ``refine:``)
    base_dir: Path = Path(".")  # where the sweep file lives (to plan further levels)
    retry_failed: bool = False

    @property
    def todo(self) -> list[PlannedRun]:
        return [p for p in self.planned if p.todo]

    @property
    def done(self) -> list[PlannedRun]:
        return [p for p in self.planned if not p.todo]


def plan_sweep(sweep: SweepSpec, base_dir: str | Path, out_dir: str | Path,
               shard_of: tuple[int, int] | None = None, retry_failed: bool = False) -> Plan:
    """Expand a sweep, select the shard and look at which runs already have a result.
    With ``refine:`` the runs are those of the refinement levels the results so far
    determine (:func:`refine_sweep`).  Reads only; raises SpecError (one line) for a
    bad sweep."""
    out_dir = Path(out_dir)
    refinement = refine_sweep(sweep, base_dir, out_dir) if sweep.refine is not None else None
    runs = refinement.runs if refinement else expand_sweep(sweep, base_dir)
    mine = shard(runs, *shard_of) if shard_of else runs
    rate = calibrate(out_dir) if (out_dir / RUNS_DIR).is_dir() else None
    planned = []
    for run in mine:
        path = run_path(out_dir, run.run_id)
        state, message = run_state(path, run.run_id)
        planned.append(PlannedRun(run=run, path=path, state=state, message=message,
                                  estimate_s=estimate_seconds(run.spec, rate),
                                  todo=needs_run(state, retry_failed)))
    return Plan(sweep=sweep, out_dir=out_dir, runs=runs, planned=planned, s_per_cell_step=rate, shard=shard_of,
                refinement=refinement, base_dir=Path(base_dir), retry_failed=retry_failed)


# ----------------------------------------------------------------------------- refinement


@dataclass
class Refinement:
    """The runs of a refined sweep that its results so far determine (organoid_cli.refine).

    ``runs``: level 0 (the sweep's own expansion), then every level whose cells could be
    decided, in order; ``level``: run id -> level; ``points_per_level``: grid points per
    level (over all slices of the other axes); ``waiting``: runs of the newest level
    without a decisive result yet (pending, failed, or finished without a label);
    ``complete``: no cell left to refine (or the finest level reached and decided)."""

    levels: int
    runs: list[SweepRun]
    level: dict[str, int]
    points_per_level: list[int]
    waiting: int
    complete: bool

    def describe(self) -> str:
        done = len(self.points_per_level) - 1
        per = ", ".join(f"level {i}: {n}" for i, n in enumerate(self.points_per_level))
        state = ("complete" if self.complete else
                 f"level {done} waits for {self.waiting} run(s) to finish before level {done + 1} can be planned")
        return f"refinement to level {self.levels}: points {per}; {state}"


def point_label(path: Path, rid: str, thresholds: dict | None = None, classify: bool = True) -> str | None:
    """The morphology label of a run for the refinement: the stored classification of a
    finished (or converged) run -- analysed and classified now, in place, if it has
    none and ``classify`` -- ``"unstable"`` for an unstable run, None when undecided."""
    state, _ = run_state(path, rid)
    if state == "unstable":
        return "unstable"
    if state not in SHAPE_STATUSES:
        return None
    from .store import StoreError, read_summary

    label = read_summary(path).get("analysis", {}).get("classification", {}).get("label")
    if label is None and classify:
        from .analysis.runs import AnalysisError, analyze_file, classify_file, load_thresholds

        try:
            analyze_file(path)
            label = classify_file(path, load_thresholds(overrides=[f"{k}={v}" for k, v in
                                                                   (thresholds or {}).items()]))["label"]
        except (AnalysisError, StoreError):
            return None
    return label


def refine_sweep(sweep: SweepSpec, base_dir: str | Path, out_dir: str | Path,
                 classify: bool = True) -> Refinement:
    """Walk the refinement levels as far as the run files in ``out_dir`` decide them.

    Level 0 is the sweep's expansion.  The cells of each slice (one combination of the
    other axes' values) start as the coarse grid squares; a level's cells are refined
    (:func:`organoid_cli.refine.next_level`) once every run at their corners has a
    decisive result, and a point's label is the most common one of its replicas (ties:
    alphabetical).  Finished runs without a label are classified on the way (with
    ``refine.thresholds``) unless ``classify`` is false.  Deterministic: the same run
    files give the same plan."""
    from collections import Counter

    from . import refine as rf
    from .spec import expand_points

    grid = sweep.refine_grid()
    fa, fb = grid.fields
    out_dir = Path(out_dir)
    runs = expand_sweep(sweep, base_dir)
    level = {r.run_id: 0 for r in runs}
    slices: dict[tuple, dict[rf.Point, list[SweepRun]]] = {}

    def lattice(axis: int, value: float) -> int:
        return int(round((value - grid.start[axis]) / grid.step[axis] * grid.scale))

    def slice_key(point: dict) -> tuple:
        return tuple(sorted((k, json.dumps(v)) for k, v in point.items() if k not in (fa, fb)))

    def add(new_runs):
        for r in new_runs:
            pts = slices.setdefault(slice_key(r.point), {})
            pts.setdefault((lattice(0, r.point[fa]), lattice(1, r.point[fb])), []).append(r)

    add(runs)
    labels: dict[str, str | None] = {}

    def label_of_run(r: SweepRun) -> str | None:
        if r.run_id not in labels:
            labels[r.run_id] = point_label(run_path(out_dir, r.run_id), r.run_id, sweep.refine.thresholds, classify)
        return labels[r.run_id]

    cells = {key: grid.coarse_cells() for key in slices}
    points_per_level = [len({(k, p) for k, pts in slices.items() for p in pts})]
    waiting, complete = 0, False
    for lev in range(1, grid.levels + 1):
        needed = [r for key, cs in cells.items() for p in {q for c in cs for q in rf.corners(c)}
                  for r in slices[key].get(p, [])]
        undecided = [r for r in needed if label_of_run(r) is None]
        if undecided:
            waiting = len(undecided)
            break
        new_cells, new_pts = {}, []
        for key, cs in cells.items():
            pts = slices[key]

            def label_of(p, pts=pts):
                got = [label_of_run(r) for r in pts.get(p, [])]
                got = [g for g in got if g is not None]
                if not got:
                    return None
                counts = Counter(got)
                best = max(counts.values())
                return min(g for g, n in counts.items() if n == best)

            nxt = rf.next_level(cs, label_of)
            if nxt:
                new_cells[key] = nxt
                base_point = {k: json.loads(v) for k, v in key}
                for p in rf.new_points(nxt, set(pts)):
                    new_pts.append({**base_point, **grid.values(p)})
        if not new_cells:
            complete = True
            break
        # keep the sweep's axis order in every point (the run id does not depend on it)
        order = [f.strip() for k in sweep.axes for f in k.split(",")]
        new_pts = [{f: pt[f] for f in order if f in pt} for pt in new_pts]
        new_runs = expand_points(sweep, base_dir, new_pts, first_index=len(runs),
                                 known_ids=frozenset(level))
        for r in new_runs:
            level[r.run_id] = lev
        runs.extend(new_runs)
        add(new_runs)
        cells = new_cells
        points_per_level.append(len({(r.point[fa], r.point[fb], slice_key(r.point)) for r in new_runs}))
    else:
        # the finest level is planned: done once its runs are decided
        needed = [r for r in runs if level[r.run_id] == grid.levels]
        waiting = sum(label_of_run(r) is None for r in needed)
        complete = waiting == 0
    return Refinement(levels=grid.levels, runs=runs, level=level, points_per_level=points_per_level,
                      waiting=waiting, complete=complete)


def axis_fields(sweep: SweepSpec) -> list[str]:
    """The swept run-spec fields, in axis order (zipped axes split into their fields)."""
    return [f.strip() for key in sweep.axes for f in key.split(",")]


def dry_run_table(plan: Plan, jobs: int) -> str:
    """The listing printed by ``organoid sweep --dry-run``: one line per run, then totals."""
    fields = axis_fields(plan.sweep)
    header = ["#", "run_id", "state", *fields, "replica", "seed", "estimate"]
    rows = []
    for p in plan.planned:
        r = p.run
        rows.append([str(r.index), r.run_id, p.state if not p.todo or p.state == "pending" else f"{p.state}->rerun",
                     *[f"{r.point[f]:g}" if isinstance(r.point[f], float) else str(r.point[f]) for f in fields],
                     str(r.replica), str(r.seed), format_duration(p.estimate_s) if p.todo else "-"])
    widths = [max(len(h), *(len(row[i]) for row in rows)) if rows else len(h) for i, h in enumerate(header)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(header, widths))]
    lines += ["  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in rows]
    todo = plan.todo
    core_s = sum(p.estimate_s for p in todo)
    wall_s = _makespan([p.estimate_s for p in todo], jobs)
    where = f"shard {plan.shard[0]}/{plan.shard[1]}: " if plan.shard else ""
    source = ("measured on this directory's finished runs" if plan.s_per_cell_step is not None
              else "default cost model")
    rate = plan.s_per_cell_step if plan.s_per_cell_step is not None else COST_S_PER_CELL_STEP
    lines.append("")
    lines.append(f"{where}{len(plan.planned)} runs of {len(plan.runs)} in the sweep: {len(plan.done)} done, "
                 f"{len(todo)} to run")
    if plan.refinement is not None:
        lines.append(f"{plan.refinement.describe()}; later levels add runs as labels come in (not in the estimate)")
    lines.append(f"estimated cost: {core_s / 3600:.3g} core-hours ({format_duration(core_s)} on one core); about {format_duration(wall_s)} on {jobs} "
                 f"worker{'s' if jobs != 1 else ''} ({rate * 1e6:.3f} us per cell-step, {source})")
    return "\n".join(lines)


def _makespan(costs: list[float], jobs: int) -> float:
    """Wall time of running ``costs`` in order on ``jobs`` workers (greedy list schedule)."""
    import heapq

    workers = [0.0] * max(1, jobs)
    for c in costs:
        heapq.heapreplace(workers, workers[0] + c)
    return max(workers) if costs else 0.0


# ----------------------------------------------------------------------------- manifest


def write_manifest(plan: Plan, source: str | None = None) -> Path:
    """Write results/NAME/sweep.json atomically: the sweep as given and its expansion."""
    from . import __version__

    doc = {
        "format": MANIFEST_FORMAT,
        "version": __version__,
        "name": plan.sweep.name,
        "source": source,
        "sweep": plan.sweep.model_dump(mode="json"),
        "axes": axis_fields(plan.sweep),
        "runs": [{"index": r.index, "run_id": r.run_id, "point": r.point, "replica": r.replica, "seed": r.seed,
                  **({"level": plan.refinement.level[r.run_id]} if plan.refinement else {})}
                 for r in plan.runs],
    }
    if plan.refinement is not None:
        ref = plan.refinement
        doc["refinement"] = {"levels": ref.levels, "points_per_level": ref.points_per_level,
                             "waiting": ref.waiting, "complete": ref.complete, "text": ref.describe()}
    return _write_text_atomically(plan.out_dir / MANIFEST, json.dumps(doc, indent=1, sort_keys=False))


def read_manifest(out_dir: str | Path) -> dict | None:
    """The manifest of a results directory, or None if there is none (or it is unreadable)."""
    path = Path(out_dir) / MANIFEST
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and doc.get("format") == MANIFEST_FORMAT else None


def _write_text_atomically(path: Path, text: str) -> Path:
    from .store import _fsync, temp_path_for

    tmp = temp_path_for(path)
    try:
        with open(tmp, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync(path.parent)
    return path


# ----------------------------------------------------------------------------- executing


def execute_run(spec, path: str, labels: dict | None = None) -> dict[str, Any]:
    """Worker entry point: simulate one run and write its run file.

    A run that raises is recorded by a failure record (status ``error``) at ``path``;
    this function itself does not raise for a failing run.  With ``labels`` (the
    threshold overrides of a refined sweep) a finished run is also analysed and
    classified in place (:func:`point_label`), so that the labels are computed in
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


@dataclass
class Outcome:
    planned: PlannedRun
    status: str
    message: str
    wall_s: float
    ran: bool  # run by this invocation (False: an earlier result)


@dataclass
class SweepReport:
    plan: Plan
    outcomes: list[Outcome] = field(default_factory=list)
    not_run: list[PlannedRun] = field(default_factory=list)  # left pending by an abort
    aborted: str = ""
    wall_s: float = 0.0
    catalog: Path | None = None

    @property
    def failures(self) -> list[Outcome]:
        return [o for o in self.outcomes if o.status in FAILED]

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for o in self.outcomes:
            out[o.status] = out.get(o.status, 0) + 1
        if self.not_run:
            out["pending"] = len(self.not_run)
        return out


class _Events:
    """Progress callbacks: start(plan, todo), done(outcome), stop(), refined(refinement)
    (a refined sweep planned its next level)."""

    def start(self, plan: Plan, todo: list[PlannedRun]) -> None: ...
    def done(self, outcome: Outcome) -> None: ...
    def stop(self) -> None: ...
    def refined(self, refinement: Refinement) -> None: ...


def run_sweep(plan: Plan, jobs: int | None = None, backend: str = "loky", scheduler: str | None = None,
              events: _Events | None = None, source: str | None = None) -> SweepReport:
    """Run the runs of ``plan`` that are not done; record every outcome; rebuild the catalog.

    Creates the results directory, writes the manifest, removes temporary files of
    dead writers, dispatches the runs to the backend and, whatever happens (including
    KeyboardInterrupt, which is re-raised), rebuilds the catalog from the run files.
    A refined sweep (``plan.refinement``) then plans the next level from the labels of
    the runs just done and goes on until the refinement is complete or waits for runs
    this invocation does not run (other shards; failures already tried once here)."""
    jobs = jobs or default_jobs()
    events = events or _Events()
    t0 = time.perf_counter()
    report = _run_plan(plan, jobs, backend, scheduler, events, source)
    outcomes = {o.planned.run.run_id: o for o in report.outcomes}
    attempted = {rid for rid, o in outcomes.items() if o.ran}
    while plan.refinement is not None and not report.aborted:
        plan = plan_sweep(plan.sweep, plan.base_dir, plan.out_dir, plan.shard, plan.retry_failed)
        events.refined(plan.refinement)
        for p in plan.planned:
            if p.todo and p.run.run_id in attempted:
                p.todo = False  # failed once in this invocation: not again
        if not plan.todo:
            write_manifest(plan, source)
            break
        report = _run_plan(plan, jobs, backend, scheduler, events, source)
        for o in report.outcomes:
            rid = o.planned.run.run_id
            if o.ran or rid not in outcomes:
                outcomes[rid] = o
                if o.ran:
                    attempted.add(rid)
    report.plan = plan
    report.outcomes = list(outcomes.values())
    report.wall_s = time.perf_counter() - t0
    return report


def _run_plan(plan: Plan, jobs: int, backend: str, scheduler: str | None, events: _Events,
              source: str | None) -> SweepReport:
    """One pass of :func:`run_sweep` over ``plan`` (no refinement)."""
    from .store import stale_temp_files

    t0 = time.perf_counter()
    runs_dir = plan.out_dir / RUNS_DIR
    runs_dir.mkdir(parents=True, exist_ok=True)
    write_manifest(plan, source)
    for tmp in stale_temp_files(runs_dir) + stale_temp_files(plan.out_dir):
        tmp.unlink(missing_ok=True)
    report = SweepReport(plan=plan)
    for p in plan.done:
        report.outcomes.append(Outcome(p, p.state, p.message, 0.0, ran=False))
    todo = plan.todo
    by_id = {p.run.run_id: p for p in todo}
    dispatch = {"loky": _loky, "dask": _dask}[backend]
    labels = plan.sweep.refine.thresholds if plan.refinement is not None else None
    events.start(plan, todo)
    seen: set[str] = set()
    try:
        if todo:
            for summary in dispatch(todo, min(jobs, len(todo)) if backend == "loky" else jobs,
                                    scheduler=scheduler, labels=labels):
                p = by_id[summary["run_id"]]
                seen.add(p.run.run_id)
                outcome = Outcome(p, summary["status"], summary["message"], summary["wall_s"], ran=True)
                report.outcomes.append(outcome)
                events.done(outcome)
    except SweepAborted as err:
        report.aborted = str(err)
    finally:
        events.stop()
        report.not_run = [p for p in todo if p.run.run_id not in seen]
        report.wall_s = time.perf_counter() - t0
        report.catalog = write_catalog(plan.out_dir)
    return report


# ----------------------------------------------------------------------------- catalog

#: Catalog columns taken from the resolved spec of each run file (column -> dotted field).
SPEC_COLUMNS = {"n_cells": "model.n_cells", "alpha": "model.alpha", "beta": "model.beta",
                "v_lumen_target": "model.v_lumen", "k_t1": "activity.k_t1", "profile": "activity.profile",
                "t_max": "protocol.t_max", "dt": "protocol.dt", "integrator": "protocol.integrator",
                "t1_length": "t1.length", "t1_resolution": "t1.resolution",
                "t1_flip_back": "t1.flip_back",
                "position_noise": "initial.position_noise", "seed": "seed"}
#: Catalog columns taken from the last row of the trace (the final state).
TRACE_COLUMNS = ("t", "energy", "e_apical", "e_basal", "e_lateral", "e_cell_volume", "e_lumen_volume",
                 "v_lumen", "cell_volume_mean", "reduced_volume", "t1_passive", "t1_active", "t1_refused",
                 "t1_active_lost", "t1_held", "t1_reverted", "cells_n4", "cells_n5", "cells_n6", "cells_n7", "cells_n8")


#: /analysis sections whose scalar attributes become catalog columns (a name already
#: taken by another column gets the section as prefix, e.g. shape_reduced_volume).
ANALYSIS_SECTIONS = ("shape", "overlap", "classification")
ANALYSIS_SKIP = ("analysis_version", "thresholds")


def _axis_column(dotted: str, taken: set[str]) -> str:
    leaf = dotted.rsplit(".", 1)[-1]
    return leaf if leaf not in taken or SPEC_COLUMNS.get(leaf) == dotted else dotted


def build_catalog(out_dir: str | Path):
    """One row per run of a results directory (pandas DataFrame), from the run files.

    Rows: every run file in runs/ (status from the file; ``damaged`` when it cannot be
    read) and every run of the manifest without a file (``pending``).  Columns: run_id,
    status, message, the swept fields, replica, the SPEC_COLUMNS, k_t1_effective (k_T1^(0)
    times the N_c rescaling factor when it is on), the final trace row
    (energy and its terms, reduced volume, T1 counts, polygon classes), steps, wall_s,
    version, created, file (relative to out_dir); then the scalar attributes of the
    analysis sections (ANALYSIS_SECTIONS) of the files that have them."""
    import pandas as pd

    from .expressions import lookup
    from .spec import ActivityParams
    from .store import StoreError, read_summary

    out_dir = Path(out_dir)
    manifest = read_manifest(out_dir) or {}
    axes = list(manifest.get("axes", []))
    replica_of = {r["run_id"]: r["replica"] for r in manifest.get("runs", [])}
    index_of = {r["run_id"]: r["index"] for r in manifest.get("runs", [])}
    level_of = {r["run_id"]: r["level"] for r in manifest.get("runs", []) if "level" in r}
    taken = set(SPEC_COLUMNS)
    axis_cols = {}
    for a in axes:
        if SPEC_COLUMNS.get(a.rsplit(".", 1)[-1]) == a:
            continue  # already a standard column
        col = _axis_column(a, taken)
        axis_cols[col] = a
        taken.add(col)
    columns = ["run_id", "status", "message", "index", *(["refine_level"] if level_of else []), *axis_cols,
               "replica", *SPEC_COLUMNS, "k_t1_effective",
               *[f"final_{c}" if c == "t" else c for c in TRACE_COLUMNS], "steps", "wall_s", "version",
               "created", "file"]
    rows = []
    found = set()
    extra: list[str] = []  # analysis columns, in the order first seen
    for path in sorted((out_dir / RUNS_DIR).glob("*.h5")):
        rid = path.stem
        row: dict[str, Any] = {"run_id": rid, "file": str(path.relative_to(out_dir)),
                               "index": index_of.get(rid), "replica": replica_of.get(rid)}
        if level_of:
            row["refine_level"] = level_of.get(rid)
        try:
            s = read_summary(path)
        except StoreError as err:
            row.update(status="damaged", message=str(err))
            rows.append(row)
            continue
        found.add(s["run_id"])
        row.update(run_id=s["run_id"], status=s["status"], message=s["message"], steps=s["steps"],
                   wall_s=s["wall_s"], version=s["version"], created=s["created"])
        for col, dotted in {**SPEC_COLUMNS, **axis_cols}.items():
            try:
                row[col] = lookup(s["spec"], dotted)
            except KeyError:
                row[col] = None
        activity = s["spec"].get("activity", {})
        row["k_t1_effective"] = (activity.get("k_t1", 0.0) * ActivityParams.model_validate(activity)
                                 .rate_scale(s["spec"]["model"]["n_cells"])) if activity else None
        last = s.get("last", {})
        for c in TRACE_COLUMNS:
            row[f"final_{c}" if c == "t" else c] = last.get(c)
        for section in ANALYSIS_SECTIONS:
            for name, value in s.get("analysis", {}).get(section, {}).items():
                if name in ANALYSIS_SKIP:
                    continue
                col = name if name not in columns or name in extra else f"{section}_{name}"
                if col not in extra:
                    extra.append(col)
                row[col] = value
        rows.append(row)
    for r in manifest.get("runs", []):
        if r["run_id"] not in found and not (out_dir / RUNS_DIR / f"{r['run_id']}.h5").exists():
            row = {"run_id": r["run_id"], "status": "pending", "message": "", "index": r["index"],
                   "replica": r["replica"], "seed": r["seed"], **({"refine_level": r["level"]} if level_of else {})}
            for col, dotted in axis_cols.items():
                row[col] = r["point"].get(dotted)
            for col, dotted in SPEC_COLUMNS.items():
                if dotted in r["point"]:
                    row[col] = r["point"][dotted]
            rows.append(row)
    df = pd.DataFrame(rows, columns=columns + extra)
    df = df.sort_values(["index", "run_id"], na_position="last", kind="stable").reset_index(drop=True)
    df["index"] = df["index"].astype("Int64")
    df["replica"] = df["replica"].astype("Int64")
    if level_of:
        df["refine_level"] = df["refine_level"].astype("Int64")
    return df


def write_catalog(out_dir: str | Path) -> Path:
    """Rebuild results/NAME/catalog.csv from the run files (atomically); return its path."""
    out_dir = Path(out_dir)
    df = build_catalog(out_dir)
    return _write_text_atomically(out_dir / CATALOG, df.to_csv(index=False, float_format="%.10g"))


def check_results_dir(path: str | Path) -> Path:
    """SpecError unless ``path`` is a results directory (has runs/ or a manifest)."""
    path = Path(path)
    if not path.is_dir():
        raise SpecError(f"{path}: no such results directory")
    if not (path / RUNS_DIR).is_dir() and not (path / MANIFEST).is_file():
        raise SpecError(f"{path}: not a results directory (no {RUNS_DIR}/ and no {MANIFEST})")
    return path


def status_report(out_dir: str | Path, slowest: int = 5) -> str:
    """Text of ``organoid status``: counts by status, time spent, slowest runs, failures."""
    from .store import TEMP_MARK

    out_dir = Path(out_dir)
    df = build_catalog(out_dir)
    manifest = read_manifest(out_dir)
    lines = [f"{out_dir}: {len(df)} runs" + (f" (sweep {manifest['name']!r}, {len(manifest['runs'])} in its "
                                              f"expansion)" if manifest else "")]
    order = ["finished", "converged", "unstable", "error", "damaged", "pending"]
    counts = df["status"].value_counts()
    for status in order + sorted(set(counts.index) - set(order)):
        if status in counts:
            lines.append(f"  {status:<9} {counts[status]:>6}")
    if manifest and manifest.get("refinement"):
        lines.append("  " + manifest["refinement"]["text"])
        if "refine_level" in df:
            for lev, group in df.groupby("refine_level"):
                done = int(group["status"].isin((*SHAPE_STATUSES, "unstable")).sum())
                lines.append(f"    level {lev}: {len(group)} runs, {done} done")
    temps = list((out_dir / RUNS_DIR).glob(f".*{TEMP_MARK}*")) if (out_dir / RUNS_DIR).is_dir() else []
    if temps:
        lines.append(f"  {len(temps)} temporary file(s) in {RUNS_DIR}/: runs being written now, or left by "
                     f"killed writers (removed by the next sweep on their host)")
    ran = df[df["wall_s"].notna()]
    if len(ran):
        lines.append(f"wall time spent: {ran['wall_s'].sum() / 3600:.2f} core-hours; median run "
                     f"{format_duration(float(ran['wall_s'].median()))}")
        lines.append(f"slowest runs:")
        fields = [c for c in ("n_cells", "alpha", "beta", "k_t1") if c in ran]
        for _, r in ran.sort_values("wall_s", ascending=False).head(slowest).iterrows():
            params = ", ".join(f"{c} = {r[c]:g}" for c in fields if r[c] is not None and r[c] == r[c])
            lines.append(f"  {r['run_id']}  {format_duration(float(r['wall_s'])):>9}  {r['status']:<9} {params}")
    bad = df[df["status"].isin(FAILED)]
    if len(bad):
        lines.append("failures:")
        for _, r in bad.iterrows():
            lines.append(f"  {r['run_id']}  {r['status']}: {r['message']}")
    return "\n".join(lines)


def catalog_preview(df, max_rows: int = 40) -> str:
    """The catalog columns worth reading on a terminal, as text."""
    cols = [c for c in ("run_id", "status", "n_cells", "alpha", "beta", "k_t1", "replica", "energy",
                        "reduced_volume", "t1_active", "wall_s") if c in df]
    view = df[cols]
    text = view.to_string(index=False, max_rows=max_rows, float_format=lambda x: f"{x:.4g}")
    return text
