"""What a sweep invocation will do: the planned runs and their states, the cost model of
``--dry-run``, the refinement levels of a sweep with ``refine:`` and the dry-run listing.

:func:`organoid_cli.campaign.sweep.plan_sweep` builds a :class:`Plan` from these pieces;
:func:`organoid_cli.campaign.sweep.run_sweep` runs it.
"""
from __future__ import annotations

import json
import math
import statistics
from dataclasses import dataclass
from pathlib import Path

from .._version import full_version
from ..store import SHAPE_STATUSES
from .results_dir import MANIFEST, MANIFEST_FORMAT, RUNS_DIR, read_run_file, run_path, run_state, write_text_atomically
from .sweepspec import SweepRun, SweepSpec, axis_fields, expand_points, expand_sweep

#: Cost model of ``--dry-run``: wall seconds per cell per time step, measured on the
#: development machine (2 cores) in N_c = 300 preset runs with passive T1s (53.5 us/step,
#: 18,700 steps/s, with a second simulation on the other core; 2026-12-15).  Replaced by
#: the median of the finished runs of the results directory when there are any.  Runs
#: that stop early (protocol.stop_when_converged) cost less than this estimate.
COST_S_PER_CELL_STEP = 0.19e-6
#: Per-run overhead (process start, loading compiled kernels, initial shell, writing).
COST_OVERHEAD_S = 3.0
#: Dispatch orders of ``organoid sweep --order``: ``point`` (the expansion's order: every
#: replica of a point, point after point) or ``replica`` (replica 0 of every point, then
#: replica 1, ...: a campaign stopped midway holds whole replica layers).
ORDERS = ("point", "replica")


# ----------------------------------------------------------------------------- cost


def steps_of(spec) -> int:
    p = spec.protocol
    return int(round((p.t_pre + p.t_max) / p.dt))


def calibrate(out_dir: str | Path) -> float | None:
    """Median measured seconds per cell-step of the finished runs in ``out_dir``, or None."""
    rates = []
    for path in sorted((Path(out_dir) / RUNS_DIR).glob("*.h5")):
        attrs, _, _ = read_run_file(path, path.stem)
        if attrs is None:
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
    source: str = ""  # done in this catalog (--done; combine.load_done), not by a run file here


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
    done_files: tuple[Path, ...] = ()  # the --done catalogs
    imported: dict | None = None  # run id -> row (text) of the runs they hold as done (combine.load_done)
    imported_columns: tuple[str, ...] = ()
    only: tuple[str, ...] = ()  # --only: the run ids (resolved) this invocation runs, empty for all
    order: str = "point"  # --order: the dispatch order of ``planned`` (ORDERS; dispatch_order)

    @property
    def todo(self) -> list[PlannedRun]:
        return [p for p in self.planned if p.todo]

    @property
    def done(self) -> list[PlannedRun]:
        return [p for p in self.planned if not p.todo]

    def foreign_files(self) -> list[Path]:
        """Run files in the results directory whose id is that of no run of this sweep
        (written for another spec, or by a version that hashed the spec differently:
        spec.ID_NEUTRAL_DEFAULTS); the sweep keeps them and does not reuse them."""
        ids = {r.run_id for r in self.runs}
        runs_dir = self.out_dir / RUNS_DIR
        return sorted(p for p in runs_dir.glob("*.h5") if p.stem not in ids) if runs_dir.is_dir() else []


def dispatch_order(planned: list[PlannedRun], order: str) -> list[PlannedRun]:
    """``planned`` in the dispatch order ``order`` (one of :data:`ORDERS`): ``point`` keeps
    the expansion's order (replicas innermost); ``replica`` sorts by (replica, index), so
    every point gets replica r before any gets replica r + 1.  The runs, their ids and
    seeds are the same in both orders; only the order in which workers start them differs.
    ``order`` is checked by its caller (sweep.plan_sweep)."""
    if order == "replica":
        return sorted(planned, key=lambda p: (p.run.replica, p.run.index))
    return list(planned)


# ----------------------------------------------------------------------------- refinement


@dataclass
class Refinement:
    """The runs of a refined sweep that its results so far determine (organoid_cli.campaign.refine).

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
        return describe_refinement(self.levels, self.points_per_level, self.waiting, self.complete)


def describe_refinement(levels: int, points_per_level: list[int], waiting: int, complete: bool) -> str:
    """One line on a refinement's state (:meth:`Refinement.describe`; ``organoid status``
    calls it with the waiting count of the results as they are now)."""
    done = len(points_per_level) - 1
    per = ", ".join(f"level {i}: {n}" for i, n in enumerate(points_per_level))
    if complete:
        state = "complete"
    elif done >= levels:  # the finest level: nothing is planned after it
        state = f"level {done}, the last, waits for {waiting} run(s) to finish"
    else:
        state = f"level {done} waits for {waiting} run(s) to finish before level {done + 1} can be planned"
    return f"refinement to level {levels}: points {per}; {state}"


def catalog_label(row: dict | None) -> str | None:
    """The label of a run for the refinement from its catalog row (text, as from a
    --done catalog): ``"unstable"`` for an unstable run, its ``label`` otherwise, None
    when there is no row or it has no label."""
    if row is None:
        return None
    return "unstable" if row.get("status") == "unstable" else (row.get("label") or None)


def point_label(path: Path, rid: str, thresholds: dict | None = None, classify: bool = True) -> str | None:
    """The morphology label of a run for the refinement: the stored classification of a
    finished (or converged) run -- analysed and classified now, in place, if it has
    none and ``classify`` -- ``"unstable"`` for an unstable run, None when undecided."""
    state, _ = run_state(path, rid)
    if state == "unstable":
        return "unstable"
    if state not in SHAPE_STATUSES:
        return None
    from ..store import StoreError, read_summary

    label = read_summary(path).get("analysis", {}).get("classification", {}).get("label")
    if label is None and classify:
        from ..analysis.runs import AnalysisError, analyze_file, classify_file, load_thresholds

        try:
            analyze_file(path)
            label = classify_file(path, load_thresholds(overrides=[f"{k}={v}" for k, v in
                                                                   (thresholds or {}).items()]))["label"]
        except (AnalysisError, StoreError):
            return None
    return label


def refine_sweep(sweep: SweepSpec, base_dir: str | Path, out_dir: str | Path,
                 classify: bool = True, imported: dict | None = None) -> Refinement:
    """Walk the refinement levels as far as the run files in ``out_dir`` decide them.

    Level 0 is the sweep's expansion.  The cells of each slice (one combination of the
    other axes' values) start as the coarse grid squares; a level's cells are refined
    (:func:`organoid_cli.campaign.refine.next_level`) once every run at their corners has a
    decisive result, and a point's label is the most common one of its replicas (ties:
    alphabetical).  Finished runs without a label are classified on the way (with
    ``refine.thresholds``) unless ``classify`` is false; runs done in another catalog
    take their labels from their rows in ``imported`` (run id -> row of the --done
    catalogs; :func:`catalog_label`) when they have none here.  Deterministic: the same
    run files (and catalogs) give the same plan."""
    from collections import Counter

    from . import refine as rf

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
            labels[r.run_id] = (point_label(run_path(out_dir, r.run_id), r.run_id, sweep.refine.thresholds, classify)
                                or catalog_label((imported or {}).get(r.run_id)))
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
        order = axis_fields(sweep)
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


def dry_run_table(plan: Plan, jobs: int) -> str:
    """The listing printed by ``organoid sweep --dry-run``: one line per run, then totals."""
    fields = axis_fields(plan.sweep)
    header = ["#", "run_id", "state", *fields, "replica", "seed", "estimate"]
    rows = []
    for p in plan.planned:
        r = p.run
        state = (f"{p.state} (catalog)" if p.source else p.state if not p.todo or p.state == "pending"
                 else f"{p.state}->rerun")
        rows.append([str(r.index), r.run_id, state,
                     *[f"{r.point[f]:g}" if isinstance(r.point[f], float) else str(r.point[f]) for f in fields],
                     str(r.replica), str(r.seed), format_duration(p.estimate_s) if p.todo else "-"])
    widths = [max(len(h), *(len(row[i]) for row in rows)) if rows else len(h) for i, h in enumerate(header)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(header, widths))]
    lines += ["  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in rows]
    todo = plan.todo
    core_s = sum(p.estimate_s for p in todo)
    wall_s = makespan([p.estimate_s for p in todo], jobs)
    where = f"shard {plan.shard[0]}/{plan.shard[1]}: " if plan.shard else ""
    source = ("measured on this directory's finished runs" if plan.s_per_cell_step is not None
              else "default cost model")
    rate = plan.s_per_cell_step if plan.s_per_cell_step is not None else COST_S_PER_CELL_STEP
    lines.append("")
    from_catalogs = sum(bool(p.source) for p in plan.planned)
    lines.append(f"{where}{len(plan.planned)} runs of {len(plan.runs)} in the sweep: {len(plan.done)} done"
                 + (f" ({from_catalogs} in the --done catalogs)" if from_catalogs else "") + f", {len(todo)} to run")
    if plan.refinement is not None:
        lines.append(f"{plan.refinement.describe()}; later levels add runs as labels come in (not in the estimate)")
    lines.append(f"estimated cost: {core_s / 3600:.3g} core-hours ({format_duration(core_s)} on one core); about {format_duration(wall_s)} on {jobs} "
                 f"worker{'s' if jobs != 1 else ''} ({rate * 1e6:.3f} us per cell-step, {source})")
    return "\n".join(lines)


def makespan(costs: list[float], jobs: int) -> float:
    """Wall time of running ``costs`` in order on ``jobs`` workers (greedy list schedule)."""
    import heapq

    workers = [0.0] * max(1, jobs)
    for c in costs:
        heapq.heapreplace(workers, workers[0] + c)
    return max(workers) if costs else 0.0


# ----------------------------------------------------------------------------- manifest


def write_manifest(plan: "Plan", source: str | None = None) -> Path:
    """Write results/NAME/sweep.json atomically: the sweep as given and its expansion."""
    doc = {
        "format": MANIFEST_FORMAT,
        "version": full_version(),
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
    return write_text_atomically(plan.out_dir / MANIFEST, json.dumps(doc, indent=1, sort_keys=False))
