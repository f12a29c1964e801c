"""``organoid bench``: the step rate of the compiled time loop (organoid_cli/bench.py does
the timing; this is its command line)."""
from __future__ import annotations

import importlib
import json
from typing import Annotated, Optional

import typer

from .choices import FaceCentre, Integrator
from .errors import fail as _fail


def bench(
    nc: Annotated[Optional[list[int]], typer.Option(
        "--nc", metavar="N", help="Cell numbers to time (repeatable; default 100, 300 and 1000).")] = None,
    steps: Annotated[int, typer.Option("--steps", min=1, metavar="N", help="Time steps per timed call.")] = 2000,
    repeats: Annotated[int, typer.Option("--repeats", min=1, metavar="N", help="Timed calls per Nc (median reported).")] = 7,
    k_t1: Annotated[float, typer.Option(
        "--k-t1", min=0.0, metavar="RATE", help="Also time with T1s on: passive T1s and a constant active rate k_T1.")] = 0.0,
    integrator: Annotated[Integrator, typer.Option(
        "--integrator", help="Time-step scheme (protocol.integrator).")] = Integrator.euler,
    dt: Annotated[float, typer.Option("--dt", min=1e-7, max=1e-2, metavar="DT", help="Time step (tau_0).")] = 1e-4,
    growth: Annotated[float, typer.Option(
        "--growth", min=0.0, metavar="TAU_D", help="Also time with growth on (growth.tau_d = TAU_D, tau_g = 1; "
                                                   "divisions included).")] = 0.0,
    ou: Annotated[float, typer.Option(
        "--ou", min=0.0, metavar="SIGMA", help="Also time the OU line-tension scheme at constant sigma = SIGMA "
                                               "(passive T1s at dl = 0.01; column 'OU sigma' = sigma/ou_dt).")] = 0.0,
    ou_dt: Annotated[float, typer.Option(
        "--ou-dt", min=1e-7, max=1.0, metavar="DT", help="Time between exact OU updates with --ou (activity.ou_dt).")] = 1e-3,
    face_centre: Annotated[FaceCentre, typer.Option(
        "--face-centre", help="Fan centre of the faces (model.face_centre; the scheme "
                              "column then reads e.g. euler+perimeter).")] = FaceCentre.vertex_mean,
    profile: Annotated[bool, typer.Option(
        "--profile", help="Instead: where the time of one step goes (Euler, no T1s): each pass timed on its own "
                          "(gather, geometry, gradient pass, row sums, update, the rest), us/step and share.")] = False,
    with_simulate: Annotated[bool, typer.Option(
        "--simulate", help="Also time the whole simulate() path first (what organoid run gets: shell, "
                           "pre-relaxation, trace and steps over the wall time), per Nc and activity, printed "
                           "under the table (JSON: key 'simulate').")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
) -> None:
    """Time the compiled time loop: steps/s and us/step per Nc (compile time apart)."""
    from ..model.protocol import check_active_rate, n_junctions
    from ..model.spec import Limits

    integrator, face_centre = integrator.value, face_centre.value
    cells = list(nc or [100, 300, 1000])
    bad = [n for n in cells if n < 22]
    if bad:
        raise _fail(f"--nc {bad[0]}: at least 22 cells (the benchmark shell uses the rescaled lumen)")
    max_cells = Limits().max_cells
    if max(cells) > max_cells:
        raise _fail(f"--nc {max(cells)}: at most {max_cells} cells (the run specs' limits.max_cells)")
    try:
        for n in cells:
            check_active_rate(k_t1, dt, n_junctions(n), "--k-t1")
    except ValueError as err:
        raise _fail(str(err)) from None
    bench_mod = importlib.import_module("organoid_cli.bench")
    if profile:
        others = [flag for flag, on in (("--k-t1", k_t1 > 0), ("--integrator", integrator != "euler"),
                                        ("--dt", dt != 1e-4), ("--growth", growth > 0), ("--ou", ou > 0),
                                        ("--face-centre", face_centre != "vertex_mean")) if on]
        if with_simulate:
            others.insert(0, "--simulate")
        if others:
            raise _fail(f"--profile: times the default step only (explicit Euler, dt = 1e-4, no T1s); "
                        f"drop {others[0]}")
        prows = bench_mod.profile_step(cells, steps, repeats=repeats)
        typer.echo(json.dumps(prows, indent=2) if as_json else bench_mod.profile_table(prows))
        return
    extra = {"growth_tau_d": growth} if growth > 0 else {}
    if ou > 0:
        extra.update(ou_sigma=ou, ou_dt=ou_dt)
    if face_centre != "vertex_mean":
        extra["face_centre"] = face_centre
    sim_rows = []
    if with_simulate:
        if extra:
            raise _fail("--simulate: times the Euler or implicit step with or without --k-t1; drop "
                        + ("--growth" if growth > 0 else "--ou" if ou > 0 else "--face-centre"))
        from ..model.warmup import ensure_warm

        ensure_warm()
        sim_rows = [bench_mod.simulate_rate(n, steps * repeats, k, integrator, dt)
                    for n in cells for k in ([0.0] + ([k_t1] if k_t1 > 0 else []))]
    rows = bench_mod.run_benchmarks(cells, steps, repeats=repeats, k_t1=k_t1, scheme=integrator, dt=dt, **extra)
    if as_json:
        typer.echo(json.dumps({"rows": rows, "simulate": sim_rows} if with_simulate else rows, indent=2))
    else:
        typer.echo(bench_mod.bench_table(rows))
        if sim_rows:
            typer.echo(bench_mod.simulate_table(sim_rows))
