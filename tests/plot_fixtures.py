"""A small results directory for the figure tests, built once per test session from
short runs (N_c = 100, rescaled lumen): a 2x2 (alpha, beta) grid at k_T1^(0) = 0 and
100 (linear profile), 2 replicas each, snapshots every 0.5, then analysed and
classified.  Use it through the ``plot_results`` (analysed) and ``plot_results_raw``
(not analysed) fixtures of conftest.py: the runs are simulated once for both."""
from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SWEEP = {
    "name": "plots",
    "base": str(ROOT / "configs" / "demo.yaml"),
    "set": {"name": "plots", "protocol.t_pre": 0.2, "protocol.t_max": 1.0, "output.trace_dt": 0.1,
            "output.snapshot_dt": 0.5, "activity.profile": "linear"},
    "axes": {"model.alpha": [0.7, 1.2], "model.beta": [0.5, 1.2], "activity.k_t1": [0.0, 100.0]},
    "replicas": 2,
    "constraints": ["activity.k_t1 > 0 or replica == 0"],
    "overrides": [{"when": "activity.k_t1 == 0", "set": {"activity.profile": "none"}}],
}


def build_results(out: Path) -> Path:
    """Run the sweep into ``out`` (12 runs of ~1 s each), not analysed."""
    from organoid_cli import sweep as sw
    from organoid_cli.sweepspec import SweepSpec

    plan = sw.plan_sweep(SweepSpec.model_validate(SWEEP), ROOT, out)
    report = sw.run_sweep(plan, jobs=1)
    assert not report.failures, report.failures
    return out


def analyse_results(out: Path) -> Path:
    """Analyse and classify every run of ``out`` in place and write its catalog."""
    from organoid_cli.analysis.runs import analyze_file, classify_file, run_files
    from organoid_cli.catalog import write_catalog

    for f in run_files(out):
        analyze_file(f)
        classify_file(f)
    write_catalog(out)
    return out
