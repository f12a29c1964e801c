"""The ``organoid`` command line (Typer).  Thin: parse, call library functions, print.

Exit codes (docs/DESIGN.md "CLI contract"): 0 ok, 1 a run failed (the run file is still written and
records status and message), 2 bad input (one line ``organoid: error: ...`` on
stderr, nothing written).  Typer's and Click's own usage errors (a bad option value, a
missing option, an unknown command) take the same one-line form and exit 2
(cli_errors.OneLineErrors); 130 interrupted.

Commands: run, sweep, catalog, status, analyze, classify, plot, export, report, bench.
"""
from __future__ import annotations

import importlib
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from .._version import full_version
from .errors import EXIT_FAILED, EXIT_OK, KindsCommand, OneLineErrors
from .errors import check_output as _check_output
from .errors import check_results_source as _check_results_source
from .errors import check_results_target as _check_results_target
from .errors import fail as _fail
from .catalogs import catalog_app, report_reruns
from .bench import bench
from .choices import Backend, Order
from ..store import SHAPE_STATUSES


app = typer.Typer(
    name="organoid",
    cls=OneLineErrors,
    help="3D surface-tension vertex model of small organoids (Rozman, Krajnc & Ziherl).",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # Click's plain help: flags print as flags, choices as {a|b}
    context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100},
)


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"organoid {full_version()}")
        raise typer.Exit(EXIT_OK)


@app.callback()
def main(
    version: Annotated[
        Optional[bool],
        typer.Option("--version", callback=_version_callback, is_eager=True,
                     help="Print the version and exit."),
    ] = None,
) -> None:
    """3D surface-tension vertex model of small organoids (Rozman, Krajnc & Ziherl)."""


# ------------------------------------------------------------------------------- run


def _interruption(err: KeyboardInterrupt) -> tuple[str, int]:
    """(what stopped the command, exit code) of a KeyboardInterrupt: Ctrl-C (130), or
    SIGTERM raised as :class:`sweep_execute.Terminated` by ``terminate_on_sigterm`` (143)."""
    from ..campaign.execute import Terminated

    return ("terminated (SIGTERM)", 143) if isinstance(err, Terminated) else ("interrupted", 130)


@app.command(short_help="One simulation into one run file.")
def run(
    spec: Annotated[Path, typer.Argument(metavar="SPEC.yaml", help="Run spec (YAML file).", show_default=False)],
    output: Annotated[Path, typer.Option("--output", "-o", metavar="OUT.h5",
                                         help="Run file to write (HDF5, must end in .h5; its folder is created).",
                                         show_default=False)],
    overrides: Annotated[Optional[list[str]], typer.Option(
        "--set", metavar="KEY=VALUE",
        help="Override a spec field, e.g. --set model.alpha=0.9 (repeatable).")] = None,
    force: Annotated[bool, typer.Option("--force", "-f", help="Overwrite OUT.h5 if it exists.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """Run one simulation and write its final shape, traces and snapshots to OUT.h5."""
    from ..campaign.progress import RunProgress
    from ..model.spec import SpecError, load_spec, run_id
    from ..campaign.execute import terminate_on_sigterm

    _check_output(output, force)
    try:
        run_spec = load_spec(spec, list(overrides or []))
    except SpecError as err:
        raise _fail(str(err)) from None

    simulate_mod = importlib.import_module("organoid_cli.simulate")
    from ..store import RunWriter, StoreError, write_failure

    rid = run_id(run_spec)
    if not quiet:
        m = run_spec.model
        typer.echo(f"organoid: run {run_spec.name} ({rid}): Nc = {m.n_cells}, alpha = {m.alpha:g}, "
                   f"beta = {m.beta:g}, v_lumen = {m.resolved_v_lumen():.4g}, "
                   f"t = {run_spec.protocol.t_pre:g} + {run_spec.protocol.t_max:g}, dt = {run_spec.protocol.dt:g}",
                   err=True)
    try:
        output.parent.mkdir(parents=True, exist_ok=True)
        # the run file is written as the run goes (its snapshots at once), under a temporary
        # name that an interrupt or a failure removes
        with terminate_on_sigterm(), RunWriter(output, run_spec) as writer:
            with RunProgress(run_spec.name, run_spec.protocol.t_pre + run_spec.protocol.t_max,
                             enabled=not quiet) as progress:
                result = simulate_mod.simulate(run_spec, progress=progress, snapshot_sink=writer)
            path = writer.finish(result)
    except KeyboardInterrupt as err:  # Ctrl-C, or SIGTERM (kill, a batch system's time limit)
        how, code = _interruption(err)
        raise _fail(f"{how}; nothing written", code) from None
    except StoreError as err:  # the file cannot be written (a full disk, ...)
        raise _fail(str(err), EXIT_FAILED) from None
    except OSError as err:  # the output's folder cannot be made
        raise _fail(f"{output.parent}: cannot create ({err.strerror or err})", EXIT_FAILED) from None
    except Exception as err:  # the run raised (a shell its spec cannot make, ...): recorded, one line
        message = " ".join(f"{type(err).__name__}: {err}".split())[:500]
        try:
            write_failure(output, run_spec, message)
        except (OSError, StoreError):
            pass
        raise _fail(f"run failed: {message} (recorded in {output})", EXIT_FAILED) from None

    typer.echo(f"wrote {path}")
    typer.echo(result.summary())
    if result.status not in SHAPE_STATUSES:
        raise _fail(f"run {result.status}: {result.message} (recorded in {path})", EXIT_FAILED)


# ----------------------------------------------------------------------------- bench

app.command(short_help="Time the compiled step (steps/s per N_c).")(bench)


# ----------------------------------------------------------------------------- sweep


@app.command(short_help="Run a campaign; resumes, skips what is done.")
def sweep(
    sweep_file: Annotated[Path, typer.Argument(metavar="SWEEP.yaml", help="Sweep spec (YAML file).",
                                               show_default=False)],
    output: Annotated[Path, typer.Option("--output", "-o", metavar="RESULTS",
                                         help="Results directory (created; reused to resume).",
                                         show_default=False)],
    overrides: Annotated[Optional[list[str]], typer.Option(
        "--set", metavar="KEY=VALUE",
        help="Override a field of the sweep's base run spec, e.g. --set protocol.t_max=10 (repeatable; "
             "the runs and their ids change with it).")] = None,
    jobs: Annotated[Optional[int], typer.Option("--jobs", "-j", min=1, metavar="N",
                                                help="Worker processes (default: the cores of this machine).")] = None,
    backend: Annotated[Backend, typer.Option("--backend", help="Worker pool: loky (joblib, this machine) or "
                                                               "dask (a cluster).")] = Backend.loky,
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", metavar="ADDR", help="dask scheduler address (default: a LocalCluster of --jobs workers).")] = None,
    shard_text: Annotated[Optional[str], typer.Option(
        "--shard", metavar="I/N", help="Run only the I-th of N disjoint parts (job arrays; 1-based).")] = None,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="List the runs and the estimated cost; run nothing.")] = False,
    retry_failed: Annotated[bool, typer.Option("--retry-failed", help="Also rerun runs recorded as unstable.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
    done_files: Annotated[Optional[list[Path]], typer.Option(
        "--done", metavar="CATALOG.csv", help="A catalog (e.g. merged from other machines) whose runs with a final "
                                              "status count as done: not run, listed in this catalog (repeatable).")] = None,
    only: Annotated[Optional[list[str]], typer.Option(
        "--only", metavar="RUN_ID", help="Run only this run of the sweep, even if a --done catalog holds it: a rerun "
                                         "checks its row (repeatable; a unique prefix will do).")] = None,
    replicas: Annotated[Optional[int], typer.Option(
        "--replicas", min=1, metavar="N", help="Replicas per point instead of the sweep's own count: replica r keeps "
                                               "its seed and run id, so --replicas 10 now and 20 later run the "
                                               "campaign in parts.")] = None,
    order: Annotated[Order, typer.Option(
        "--order", help="Dispatch order: point (every replica of a point, point after point) or replica "
                        "(replica 0 of every point, then replica 1, ...: a campaign stopped midway holds "
                        "whole replica layers).")] = Order.point,
) -> None:
    """Run a sweep: expand the grid, skip finished runs, dispatch the rest, rebuild the catalog."""
    from ..campaign import sweep as sw
    from ..campaign.progress import SweepProgress
    from ..model.spec import SpecError
    from ..campaign.execute import check_backend, default_jobs, terminate_on_sigterm
    from ..campaign.plan import dry_run_table, format_duration
    from ..campaign.sweepspec import load_sweep, parse_shard

    backend = backend.value
    try:
        shard_of = parse_shard(shard_text) if shard_text is not None else None
        check_backend(backend, scheduler)
        spec, where = load_sweep(sweep_file, list(overrides or []), replicas)
        _check_results_target(output)
        plan = sw.plan_sweep(spec, where, output, shard_of, retry_failed, tuple(done_files or ()), tuple(only or ()),
                             order.value)
    except SpecError as err:
        raise _fail(str(err)) from None
    n_jobs = jobs or default_jobs()
    foreign = plan.foreign_files()
    if foreign and not quiet:
        typer.echo(f"organoid: note: {len(foreign)} run file(s) in {output / 'runs'} belong to no run of this "
                   f"sweep (another spec, or a version that hashes specs differently); kept, not reused", err=True)
    for state, what in (("busy", "are held open by another process: left as they are, not rerun"),
                        ("foreign", "hold another run under this run's name: kept as <name>.foreign-N, run again")):
        if any(p.state == state for p in plan.planned) and not quiet:
            typer.echo(f"organoid: note: {sum(p.state == state for p in plan.planned)} run file(s) {what}", err=True)
    if dry_run:
        typer.echo(dry_run_table(plan, n_jobs))
        return
    todo = plan.todo
    if not quiet:
        where_txt = f"shard {shard_of[0]}/{shard_of[1]}: " if shard_of else ""
        typer.echo(f"organoid: sweep {spec.name}: {where_txt}{len(plan.planned)} runs, {len(plan.done)} already "
                   f"done, {len(todo)} to run on {n_jobs} {backend} worker{'s' if n_jobs != 1 else ''}"
                   f"{' at ' + scheduler if scheduler else ''}", err=True)
        if plan.refinement is not None:
            typer.echo(f"organoid: {plan.refinement.describe()}", err=True)
    try:
        with terminate_on_sigterm():  # scancel, a time limit: record (claims, catalog), then end
            report = sw.run_sweep(plan, n_jobs, backend, scheduler, events=SweepProgress(not quiet),
                                  source=str(sweep_file))
    except KeyboardInterrupt as err:
        how, code = _interruption(err)
        raise _fail(f"{how}; finished runs are kept in {output}; rerun the same command to resume", code) from None
    counts = report.counts()
    summary = ", ".join(f"{n} {status}" for status, n in sorted(counts.items()))
    ran = sum(o.ran for o in report.outcomes)
    typer.echo(f"sweep {spec.name}: {summary} ({ran} run now, {len(plan.done)} skipped) in "
               f"{format_duration(report.wall_s)}; catalog {report.catalog}")
    if report.elsewhere:
        typer.echo(f"organoid: {len(report.elsewhere)} run(s) are claimed by a sweep on another host and left "
                   f"to it; rerun later to pick up any it does not finish", err=True)
    if report.aborted:
        raise _fail(f"sweep aborted: {report.aborted}; {len(report.not_run)} runs not run; rerun to resume",
                    EXIT_FAILED)
    differ = report_reruns(sw.reproduction_checks(report))
    if report.failures:
        typer.echo(f"organoid: {len(report.failures)} run(s) failed:", err=True)
        for o in report.failures:
            typer.echo(f"  {o.planned.source or o.planned.path}: {o.status}: {o.message}", err=True)
        raise typer.Exit(EXIT_FAILED)
    if differ:
        raise typer.Exit(EXIT_FAILED)


@catalog_app.command("build", short_help="Rebuild and print RESULTS/catalog.csv.")
def catalog(
    results: Annotated[Path, typer.Argument(metavar="RESULTS", help="Results directory.", show_default=False)],
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Only write the catalog; print its path.")] = False,
) -> None:
    """Rebuild RESULTS/catalog.csv from the run files and print it (also: organoid catalog RESULTS)."""
    from ..campaign.catalog import catalog_preview, write_catalog

    _check_results_source(results)
    path = write_catalog(results)
    if not quiet:
        import pandas as pd

        typer.echo(catalog_preview(pd.read_csv(path)))
    typer.echo(f"wrote {path}")


@app.command(short_help="Counts by status, time spent, failures.")
def status(
    results: Annotated[Path, typer.Argument(metavar="RESULTS", help="Results directory.", show_default=False)],
    slowest: Annotated[int, typer.Option("--slowest", min=0, metavar="N", help="How many of the slowest runs to list.")] = 5,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="One line: the counts by status.")] = False,
) -> None:
    """Counts by status, time spent, the slowest runs and the failures of a results directory."""
    from ..campaign.progress import status_report

    _check_results_source(results)
    typer.echo(status_report(results, slowest, brief=quiet))


# -------------------------------------------------------------------- analyze, classify


def _for_each_file(path: Path, work, jobs: Optional[int], label: str, quiet: bool) -> tuple[list, list]:
    """Apply ``work(file)`` to every run file under ``path`` (in parallel for several),
    return (results, failures); bad paths exit 2 before anything is written."""
    from ..analysis.runs import AnalysisError, run_files

    try:
        files = run_files(path)
    except AnalysisError as err:
        raise _fail(str(err)) from None
    if not files:
        raise _fail(f"{path}: no run files")

    def safe(f: Path):
        try:
            return work(f), None
        except AnalysisError as err:
            return None, str(err)

    if len(files) == 1 or (jobs or 0) == 1:
        pairs = [safe(f) for f in files]
    else:
        from joblib import Parallel, delayed

        from ..campaign.execute import default_jobs

        pairs = Parallel(n_jobs=min(jobs or default_jobs(), len(files)), backend="loky")(
            delayed(safe)(f) for f in files)
    results = [r for r, e in pairs if r is not None]
    failures = [e for r, e in pairs if e is not None]
    if not quiet:
        done = [r for r in results if not r.get("skipped")]
        skipped = [r for r in results if r.get("skipped")]
        typer.echo(f"{label} {len(done)} run file(s); skipped {len(skipped)} (not finished); "
                   f"{len(failures)} failed", err=True)
    return results, failures


def _refresh_catalog(path: Path) -> None:
    from ..campaign.catalog import write_catalog
    from ..campaign.results_dir import RUNS_DIR

    if path.is_dir() and (path / RUNS_DIR).is_dir():
        typer.echo(f"catalog {write_catalog(path)}")


def _finish(failures: list) -> None:
    if failures:
        typer.echo(f"organoid: {len(failures)} file(s) failed:", err=True)
        for line in failures:
            typer.echo(f"  {line}", err=True)
        raise typer.Exit(EXIT_FAILED)


@app.command(short_help="Observables and the self-overlap check.")
def analyze(
    path: Annotated[Path, typer.Argument(metavar="PATH", help="A run file or a results directory.",
                                         show_default=False)],
    jobs: Annotated[Optional[int], typer.Option("--jobs", "-j", min=1, metavar="N", help="Worker processes.")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Only the summary line.")] = False,
) -> None:
    """Observables and the self-overlap check of every finished run, into /analysis."""
    from ..analysis.runs import analyze_file

    results, failures = _for_each_file(path, analyze_file, jobs, "analysed", False)
    if not quiet:
        for r in results:
            if r.get("skipped"):
                typer.echo(f"{r['run_id']}  skipped: {r['skipped']}")
            else:
                flags = ", ".join(k for k in ("self_overlap", "nonphysical") if r[k]) or "clean"
                typer.echo(f"{r['run_id']}  v = {r['reduced_volume']:.4f}  delta = {r['delta']:+.3f}  {flags}")
    _refresh_catalog(path)
    _finish(failures)


@app.command(short_help="Shape labels of the analysed runs.")
def classify(
    path: Annotated[Path, typer.Argument(metavar="PATH", help="An analysed run file or results directory.",
                                         show_default=False)],
    thresholds: Annotated[Optional[Path], typer.Option(
        "--thresholds", metavar="FILE", help="YAML with threshold overrides (see analysis/classify.py).")] = None,
    overrides: Annotated[Optional[list[str]], typer.Option(
        "--set", metavar="NAME=VALUE", help="Override one threshold, e.g. --set spherical_min_v=0.97.")] = None,
    include_nonphysical: Annotated[bool, typer.Option(
        "--include-nonphysical", help="Count self-overlapping and non-physical shapes in the summary.")] = False,
    jobs: Annotated[Optional[int], typer.Option("--jobs", "-j", min=1, metavar="N", help="Worker processes.")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Only the summary.")] = False,
) -> None:
    """Label every analysed run (spherical, stomatocyte, budded, branched, hybrid, non-physical), with its features."""
    from functools import partial

    from ..analysis.classify import LABELS
    from ..analysis.runs import classify_file, load_thresholds
    from ..model.spec import SpecError

    try:
        limits = load_thresholds(thresholds, list(overrides or []))
    except SpecError as err:
        raise _fail(str(err)) from None
    results, failures = _for_each_file(path, partial(classify_file, thresholds=limits), jobs, "classified", False)
    done = [r for r in results if not r.get("skipped")]
    if not quiet:
        for r in done:
            typer.echo(f"{r['run_id']}  alpha = {r['alpha']:<5g} beta = {r['beta']:<5g} k_T1 = {r['k_t1']:<5g} "
                       f"{r['label']:<12} v = {r['reduced_volume']:.3f}  inv {r['n_invaginations']}  "
                       f"buds {r['n_buds']}  branches {r['n_branches']}  ({r['reason']})")
    counted = [r for r in done if include_nonphysical or r["label"] != "non-physical"]
    counts = {label: sum(r["label"] == label for r in counted) for label in LABELS}
    left_out = len(done) - len(counted)
    typer.echo("labels: " + ", ".join(f"{n} {label}" for label, n in counts.items() if n)
               + (f" ({left_out} non-physical left out; --include-nonphysical counts them)" if left_out else ""))
    _refresh_catalog(path)
    _finish(failures)


# ------------------------------------------------------------------------ plot, export


def _options(items: list[str]) -> dict[str, Any]:
    """--set key=value pairs of a figure, values as text (each kind parses and checks its own)."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise _fail(f"--set {item!r}: expected key=value")
        key, value = item.split("=", 1)
        out[key.strip()] = value.strip()
    return out


@app.command(cls=KindsCommand, short_help="One figure of the paper (see plot -h).")
def plot(
    kind: Annotated[str, typer.Argument(metavar="KIND", help="Figure kind, one of the kinds below ('list' prints "
                                                             "them).", show_default=False)],
    path: Annotated[Optional[Path], typer.Argument(metavar="PATH", help="A results directory, a run file, or a "
                                                                        "catalog CSV (figures that draw no shapes).",
                                                   show_default=False)] = None,
    output: Annotated[Optional[Path], typer.Option("--output", "-o", metavar="FILE",
                                                   help="Image to write (.png, .pdf, .svg; movies .gif, .mp4).",
                                                   show_default=False)] = None,
    options: Annotated[Optional[list[str]], typer.Option(
        "--set", metavar="KEY=VALUE", help="A figure option, e.g. --set k_t1=200 (repeatable).")] = None,
    include_nonphysical: Annotated[bool, typer.Option(
        "--include-nonphysical", help="Keep self-overlapping and non-physical shapes in the data.")] = False,
) -> None:
    """Draw one figure of the paper from a results directory or a run file.

    Example: organoid plot phase-diagram results/smoke -o phase.png"""
    from ..plot import PlotError, kinds

    available = kinds()
    if kind == "list":
        for name, fn in available.items():
            doc = (fn.__doc__ or "").strip().splitlines()
            typer.echo(f"{name:<20} {doc[0] if doc else ''}")
        return
    if kind not in available:
        raise _fail(f"KIND {kind!r}: choose one of {', '.join(available)} (organoid plot list)")
    if path is None or output is None:
        raise _fail(f"plot {kind} needs PATH and -o FILE, e.g. organoid plot {kind} results/NAME -o {kind}.png")
    opts = _options(list(options or []))
    if include_nonphysical:
        opts["include_nonphysical"] = True
    try:
        written = available[kind](path, output, opts)
    except PlotError as err:
        raise _fail(str(err)) from None
    typer.echo(f"wrote {written}")


@app.command(short_help="A run's shape as a VTK mesh for ParaView.")
def export(
    run_file: Annotated[Path, typer.Argument(metavar="RUN.h5", help="Run file.", show_default=False)],
    output: Annotated[Optional[Path], typer.Option("--output", "-o", metavar="OUT.vtu",
                                                   help="Mesh file for ParaView (.vtu polyhedra, or .vtk legacy "
                                                        "polygons).", show_default=False)] = None,
    vtk_out: Annotated[Optional[Path], typer.Option("--vtk", metavar="OUT.vtu", hidden=True,
                                                    help="Old name of -o.", show_default=False)] = None,
    snapshot: Annotated[Optional[int], typer.Option(
        "--snapshot", metavar="N", help="Export snapshot N (0 the first, -1 the last) instead of the final shape.")] = None,
    triangulate: Annotated[bool, typer.Option(
        "--triangulate", help="Write every face as the simulator's triangle fan around its vertex mean "
                              "(exact volumes and areas in ParaView; polygons otherwise).")] = False,
) -> None:
    """Write a run's shape as a VTK mesh with cell data (sides, height, curvature)."""
    from ..export import export_vtk
    from ..plot import PlotError

    if output is not None and vtk_out is not None and output != vtk_out:
        raise _fail("give the mesh file once: -o OUT.vtu (--vtk is its old name)")
    vtk_out = output or vtk_out
    if vtk_out is None:
        raise _fail("export needs -o OUT.vtu")
    try:
        written = export_vtk(run_file, vtk_out, snapshot=snapshot, triangulate=triangulate)
    except PlotError as err:
        raise _fail(str(err)) from None
    typer.echo(f"wrote {written}")


# ---------------------------------------------------------------------------- report


@app.command(short_help="The campaign report: a static HTML site.")
def report(
    results: Annotated[Path, typer.Argument(metavar="RESULTS", help="Results directory.", show_default=False)],
    output: Annotated[Optional[Path], typer.Option("--output", "-o", metavar="DIR",
                                                   help="Report directory (default RESULTS/report).",
                                                   show_default=False)] = None,
    open_browser: Annotated[bool, typer.Option("--open", help="Open the index page in a web browser.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress lines; the summary only.")] = False,
) -> None:
    """Write the campaign report: a static site (index, one page per run) that opens from file://."""
    from ..report import ReportError, build_report

    try:
        result = build_report(results, output, log=(lambda text: None) if quiet else
                              (lambda text: typer.echo(text, err=True)))
    except ReportError as err:
        raise _fail(str(err)) from None
    typer.echo(result.summary())
    typer.echo(f"report: {result.index.resolve()}")
    if open_browser:
        import webbrowser

        webbrowser.open(result.index.resolve().as_uri())


app.add_typer(catalog_app, name="catalog")  # organoid catalog [build] results/NAME | merge A.csv ... -o ALL.csv


if __name__ == "__main__":  # pragma: no cover
    app()
