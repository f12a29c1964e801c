"""Campaigns: plan a sweep, run it on a worker pool (resumable and crash-safe), rebuild
its catalog.

The one entry point of a sweep: :func:`plan_sweep` (expand, shard, refinement levels,
the state of every run in the results directory) then :func:`run_sweep` (dispatch the
runs not done, record every outcome, plan and run further refinement levels).  The
pieces: sweepspec.py (the sweep spec and its expansion), results_dir.py (layout, run
states, resume rule, manifest), sweep_plan.py (planned runs, cost model, refinement),
sweep_execute.py (worker and backends), catalog.py (catalog.csv), progress.py (what
the user sees).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from .catalog import write_catalog
from .claims import claim_path, is_stale, new_owner, read_claim, stale_claims
from .results_dir import FAILED, RUNS_DIR, check_own_results_dir, needs_run, run_path, run_state
from ..store import stale_temp_files, this_host
from .execute import CLAIMED, SweepAborted, default_jobs, dispatch

#: Seconds between looks at the claims of runs that other live sweeps are running.
CLAIM_POLL_S = 1.0
#: Seconds between two lines naming the claims a sweep waits for.
WAIT_REPORT_S = 300.0
from .plan import (ORDERS, Plan, PlannedRun, Refinement, calibrate, dispatch_order, estimate_seconds, refine_sweep,
                   write_manifest)
from .sweepspec import SweepRun, SweepSpec, expand_sweep, shard
from .combine import write_imported
from ..model.spec import SpecError


def plan_sweep(sweep: SweepSpec, base_dir: str | Path, out_dir: str | Path,
               shard_of: tuple[int, int] | None = None, retry_failed: bool = False,
               done: tuple[str | Path, ...] = (), only: tuple[str, ...] = (), order: str = "point") -> Plan:
    """Expand a sweep, select the shard and look at which runs already have a result.
    With ``refine:`` the runs are those of the refinement levels the results so far
    determine (:func:`refine_sweep`).  ``done``: catalog CSVs (--done) whose rows with
    a final status count as done (combine.load_done; with those of the directory's
    imported.csv), unless a run file here says otherwise; ``only``: run ids or unique
    prefixes (--only) -- only these runs are planned, and they are run even when a
    catalog holds them as done (a reproducibility check), not when a run file here
    does; ``order`` (--order): the dispatch order of the runs (plan.dispatch_order).
    Reads only; raises SpecError (one line) for a bad sweep, catalog, id or order."""
    from .combine import load_done

    out_dir = Path(out_dir)
    check_own_results_dir(out_dir)
    if only and shard_of:
        raise SpecError("--only and --shard: choose one")
    if order not in ORDERS:
        raise SpecError(f"--order {order}: not one of {', '.join(ORDERS)}")
    columns, imported = load_done(done, out_dir)
    refinement = refine_sweep(sweep, base_dir, out_dir, imported=imported) if sweep.refine is not None else None
    runs = refinement.runs if refinement else expand_sweep(sweep, base_dir)
    only_ids = resolve_only(runs, only, refinement is not None)
    mine = [r for r in runs if r.run_id in only_ids] if only else shard(runs, *shard_of) if shard_of else runs
    rate = calibrate(out_dir) if (out_dir / RUNS_DIR).is_dir() else None
    planned = []
    for run in mine:
        path = run_path(out_dir, run.run_id)
        state, message = run_state(path, run.run_id)
        todo, source = needs_run(state, retry_failed), ""
        row = imported.get(run.run_id)
        if todo and row is not None and run.run_id not in only_ids and not needs_run(row["status"], retry_failed):
            state, message, todo, source = row["status"], row.get("message", ""), False, row.get("source") or "catalog"
        planned.append(PlannedRun(run=run, path=path, state=state, message=message,
                                  estimate_s=estimate_seconds(run.spec, rate), todo=todo, source=source))
    return Plan(sweep=sweep, out_dir=out_dir, runs=runs, planned=dispatch_order(planned, order),
                s_per_cell_step=rate, shard=shard_of,
                refinement=refinement, base_dir=Path(base_dir), retry_failed=retry_failed,
                done_files=tuple(Path(p) for p in done), imported=imported, imported_columns=tuple(columns),
                only=tuple(sorted(only_ids)), order=order)


def resolve_only(runs: list[SweepRun], only: tuple[str, ...], refined: bool = False) -> set[str]:
    """The run ids meant by ``--only`` values (a run id, or a prefix of exactly one);
    SpecError naming the first value that matches no run (or several)."""
    ids = [r.run_id for r in runs]
    out = set()
    for want in only:
        want = want.strip()
        hits = [rid for rid in ids if rid == want] or [rid for rid in ids if want and rid.startswith(want)]
        if not hits:
            later = "; a refined sweep knows the runs of the levels its results so far decide" if refined else ""
            raise SpecError(f"--only {want}: no run of this sweep has this id ({len(ids)} runs{later})")
        if len(hits) > 1:
            raise SpecError(f"--only {want}: {len(hits)} runs start with it; give more of the id")
        out.add(hits[0])
    return out


def reproduction_checks(report: "SweepReport") -> list[tuple[str, str, list[tuple[str, str, str]], int]]:
    """For every run this sweep ran that a --done catalog also holds (a rerun of
    ``--only``): (run id, that catalog, its disagreeing result columns as (column, here,
    there), how many result columns both fill), from the rebuilt catalog.  Empty when
    nothing of the kind ran."""
    from .combine import BOOKKEEPING, disagreements, read_catalog_text

    imported = report.plan.imported or {}
    ran = [o.planned.run.run_id for o in report.outcomes if o.ran and o.planned.run.run_id in imported]
    if not ran or report.catalog is None:
        return []
    _, rows = read_catalog_text(report.catalog)
    here = {row["run_id"]: row for row in rows}
    out = []
    for rid in ran:
        mine, theirs = here.get(rid), imported[rid]
        if mine is None:
            continue
        shared = sum(1 for c, v in mine.items() if c not in BOOKKEEPING and v != "" and theirs.get(c, "") != "")
        out.append((rid, theirs.get("source") or "catalog", disagreements(mine, theirs), shared))
    return out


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
    elsewhere: list[PlannedRun] = field(default_factory=list)  # claimed by a process of another host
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


class SweepEvents:
    """Progress callbacks: start(plan, todo), done(outcome), stop(), refined(refinement)
    (a refined sweep planned its next level); these do nothing, progress.SweepProgress
    shows them."""

    def start(self, plan: Plan, todo: list[PlannedRun]) -> None: ...
    def done(self, outcome: Outcome) -> None: ...
    def stop(self) -> None: ...
    def refined(self, refinement: Refinement) -> None: ...
    def waiting(self, line: str) -> None: ...


def run_sweep(plan: Plan, jobs: int | None = None, backend: str = "loky", scheduler: str | None = None,
              events: SweepEvents | None = None, source: str | None = None) -> SweepReport:
    """Run the runs of ``plan`` that are not done; record every outcome; rebuild the catalog.

    Creates the results directory, writes the manifest, removes temporary files and run
    claims of dead writers, dispatches the runs to the backend and, whatever happens
    (including KeyboardInterrupt, which is re-raised), rebuilds the catalog from the run
    files.  Every run is claimed before it starts (claims.py): a run that another live
    sweep of this host holds is waited for, and taken over if that sweep dies; one held
    by another host is left to it (``report.elsewhere``), unless it was made by this very
    invocation (claims.new_owner: a dask task run again after its worker died).
    A refined sweep (``plan.refinement``) then plans the next level from the labels of
    the runs just done and goes on until the refinement is complete or waits for runs
    this invocation does not run (other shards; failures already tried once here)."""
    jobs = jobs or default_jobs()
    events = events or SweepEvents()
    t0 = time.perf_counter()
    owner = new_owner()
    report = _run_plan(plan, jobs, backend, scheduler, events, source, owner)
    outcomes = {o.planned.run.run_id: o for o in report.outcomes}
    attempted = {rid for rid, o in outcomes.items() if o.ran}
    while plan.refinement is not None and not report.aborted:
        plan = plan_sweep(plan.sweep, plan.base_dir, plan.out_dir, plan.shard, plan.retry_failed,
                          plan.done_files, plan.only, plan.order)
        events.refined(plan.refinement)
        for p in plan.planned:
            if p.todo and p.run.run_id in attempted:
                p.todo = False  # failed once in this invocation: not again
        if not plan.todo:
            write_manifest(plan, source)
            break
        report = _run_plan(plan, jobs, backend, scheduler, events, source, owner)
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


def _run_plan(plan: Plan, jobs: int, backend: str, scheduler: str | None, events: SweepEvents,
              source: str | None, owner: str | None = None) -> SweepReport:
    """One pass of :func:`run_sweep` over ``plan`` (no refinement), claiming as ``owner``."""
    t0 = time.perf_counter()
    runs_dir = plan.out_dir / RUNS_DIR
    runs_dir.mkdir(parents=True, exist_ok=True)
    write_manifest(plan, source)
    if plan.done_files:
        write_imported(plan.out_dir, list(plan.imported_columns), plan.imported or {})
    remove_stale(plan.out_dir)
    report = SweepReport(plan=plan)
    for p in plan.done:
        report.outcomes.append(Outcome(p, p.state, p.message, 0.0, ran=False))
    todo = plan.todo
    by_id = {p.run.run_id: p for p in todo}
    labels = plan.sweep.refine.thresholds if plan.refinement is not None else None
    events.start(plan, todo)
    seen: set[str] = set()
    try:
        batch = todo
        while batch:
            busy = []
            for summary in dispatch(backend, batch, min(jobs, len(batch)) if backend == "loky" else jobs,
                                    scheduler=scheduler, labels=labels, retry_failed=plan.retry_failed,
                                    owner=owner):
                p = by_id[summary["run_id"]]
                if summary["status"] == CLAIMED:
                    busy.append(p)
                    continue
                seen.add(p.run.run_id)
                outcome = Outcome(p, summary["status"], summary["message"], summary["wall_s"],
                                  ran=summary.get("ran", True))
                report.outcomes.append(outcome)
                events.done(outcome)
            batch, elsewhere = wait_for_claims(busy, say=events.waiting)
            report.elsewhere.extend(elsewhere)
            seen.update(p.run.run_id for p in elsewhere)
    except SweepAborted as err:
        report.aborted = str(err)
    finally:
        events.stop()
        report.not_run = [p for p in todo if p.run.run_id not in seen]
        report.outcomes.extend(Outcome(p, CLAIMED, "run by a sweep on another host", 0.0, ran=False)
                               for p in report.elsewhere)
        report.wall_s = time.perf_counter() - t0
        remove_stale(plan.out_dir)  # left by workers that died in this pass (a pool killed on SIGTERM, Ctrl-C)
        report.catalog = write_catalog(plan.out_dir)
    return report


def remove_stale(out_dir: Path) -> None:
    """Delete the temporary files and run claims that dead processes of this host left in
    a results directory (never those of live writers or of other hosts)."""
    runs_dir = out_dir / RUNS_DIR
    for tmp in stale_temp_files(runs_dir) + stale_temp_files(out_dir):
        tmp.unlink(missing_ok=True)
    for claim in stale_claims(runs_dir):
        claim.unlink(missing_ok=True)


def wait_for_claims(busy: list[PlannedRun], poll_s: float | None = None,
                    say=None) -> tuple[list[PlannedRun], list[PlannedRun]]:
    """Wait while runs of ``busy`` are claimed by live processes of this host; return
    (runs to dispatch again: their claim is gone or stale -- done by their holder, which
    the worker then sees, or left by a dead one --, runs claimed on other hosts, which
    are not waited for).  ``say(line)`` gets one line naming the waiting claims, their
    holders and their age when the wait begins and every WAIT_REPORT_S after."""
    from .claims import claim_age_s

    poll_s = CLAIM_POLL_S if poll_s is None else poll_s
    again, elsewhere, waiting = [], [], list(busy)
    reported = None
    while waiting:
        still = []
        for p in waiting:
            holder = read_claim(claim_path(p.path))
            if holder is None or is_stale(holder, claim_path(p.path)):
                again.append(p)
            elif holder and holder.get("host") != this_host():
                elsewhere.append(p)
            else:
                still.append(p)
        waiting = still
        if waiting and say is not None and (reported is None or time.monotonic() - reported >= WAIT_REPORT_S):
            reported = time.monotonic()
            ages = [claim_age_s(claim_path(p.path)) for p in waiting]
            holders = sorted({str((read_claim(claim_path(p.path)) or {}).get("pid", "?")) for p in waiting})
            say(f"organoid: waiting for {len(waiting)} run(s) claimed by live process(es) {', '.join(holders[:5])} "
                f"of this host (oldest claim {max(ages):.0f} s old): {claim_path(waiting[0].path).name}"
                + (f" and {len(waiting) - 1} more" if len(waiting) > 1 else ""))
        if waiting:
            time.sleep(poll_s)
    return again, elsewhere
