"""Small results directories for the figure tests, built once per test session from
short runs and used through the fixtures of conftest.py (the runs are simulated once).

``SWEEP`` (fixtures ``plot_results``, analysed and classified, and ``plot_results_raw``,
not analysed): N_c = 100, rescaled lumen, a 2x2 (alpha, beta) grid at k_T1^(0) = 0 and
100 (linear profile), 2 replicas each, snapshots every 0.5.

``GROWING`` (fixture ``growing_results``, not analysed): a tiny growing sweep, (alpha,
beta) in {(1.2, 1.2), (0.7, 0.5)} x 2 replicas, N_c = 50 (rescaled lumen 0.943), tau_d =
10, tau_g = 0.2, t_max = 1.5 (about 7 onsets per run, so the runs reach different cell
counts at different times), trace every 0.05, snapshots every 0.5 (at t = -0.1, 0, 0.5,
1, 1.5: snapshots of different cell counts in one file)."""
from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SWEEP = {
    "name": "plots",
    "base": str(ROOT / "configs" / "examples" / "demo.yaml"),
    "set": {"name": "plots", "protocol.integrator": "euler", "protocol.dt": 1e-4, "protocol.t_pre": 0.2, "protocol.t_max": 1.0, "output.trace_dt": 0.1,
            "output.snapshot_dt": 0.5, "activity.profile": "linear"},
    "axes": {"model.alpha": [0.7, 1.2], "model.beta": [0.5, 1.2], "activity.k_t1": [0.0, 100.0]},
    "replicas": 2,
    "constraints": ["activity.k_t1 > 0 or replica == 0"],
    "overrides": [{"when": "activity.k_t1 == 0", "set": {"activity.profile": "none"}}],
}


GROWING = {
    "name": "growing",
    "base": str(ROOT / "configs" / "examples" / "demo.yaml"),
    "set": {"name": "growing", "model.n_cells": 50, "model.lumen_rescaling": True, "model.v_lumen": None,
            "protocol.t_pre": 0.1, "protocol.t_max": 1.5, "protocol.dt": 1e-4, "protocol.integrator": "euler",
            "activity.profile": "none", "activity.k_t1": 0.0, "activity.rescale_with_n_cells": False,
            "growth.enabled": True, "growth.tau_d": 10.0, "growth.tau_g": 0.2, "growth.target_n_cells": 80,
            "output.trace_dt": 0.05, "output.snapshot_dt": 0.5},
    "axes": {"model.alpha, model.beta": [[1.2, 1.2], [0.7, 0.5]]},
    "replicas": 2,
}


def run_sweep(data: dict, out: Path) -> Path:
    """Run the sweep of the mapping ``data`` (a sweep file's content) into ``out``
    (one process); asserts that no run failed."""
    from organoid_cli.campaign import sweep as sw
    from organoid_cli.campaign.sweepspec import SweepSpec

    report = sw.run_sweep(sw.plan_sweep(SweepSpec.model_validate(data), ROOT, out), jobs=1)
    assert not report.failures, report.failures
    return out


def build_results(out: Path) -> Path:
    """Run the sweep SWEEP into ``out`` (12 runs of ~1 s each), not analysed."""
    return run_sweep(SWEEP, out)


def build_growing(out: Path) -> Path:
    """Run the growing sweep GROWING into ``out`` (4 runs of ~1 s each), not analysed."""
    return run_sweep(GROWING, out)


def analyse_results(out: Path) -> Path:
    """Analyse and classify every run of ``out`` in place and write its catalog."""
    from organoid_cli.analysis.runs import analyze_file, classify_file, run_files
    from organoid_cli.campaign.catalog import write_catalog

    for f in run_files(out):
        analyze_file(f)
        classify_file(f)
    write_catalog(out)
    return out
