"""organoid analyze / classify on run files and results directories: what is stored,
what the catalog gets, skipped and failing files, thresholds from the command line."""
import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest

from organoid_cli.campaign import sweep as sw
from organoid_cli.analysis.classify import LABELS
from organoid_cli.analysis.runs import analyze_file, classify_file, physical_only, AnalysisError
from organoid_cli.analysis.shape import observe
from organoid_cli.campaign.sweepspec import SweepSpec
from organoid_cli.store import read_run, write_analysis

ROOT = Path(__file__).resolve().parents[2]
ORGANOID = [sys.executable, "-m", "organoid_cli.cli"]

SWEEP = {
    "name": "an",
    "base": str(ROOT / "configs" / "examples" / "demo.yaml"),
    "set": {"protocol.integrator": "euler", "activity.profile": "none", "activity.k_t1": 0.0, "protocol.t_pre": 0.2, "protocol.t_max": 0.6, "output.snapshot_dt": None, "output.trace_dt": 0.2},
    "axes": {"model.alpha": [0.7, 1.2], "protocol.dt": [1e-4, 0.02]},  # dt = 0.02: unstable at once
}


def cli(*args):
    return subprocess.run([*ORGANOID, *map(str, args)], capture_output=True, text=True, timeout=300, cwd=ROOT)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("analysis") / "res"
    plan = sw.plan_sweep(SweepSpec.model_validate(SWEEP), ROOT, out)
    report = sw.run_sweep(plan, jobs=1)
    assert sorted(o.status for o in report.outcomes) == ["finished", "finished", "unstable", "unstable"]
    return out


def finished_files(out):
    return [p for p in sorted((out / "runs").glob("*.h5")) if read_run(p)["status"] == "finished"]


def test_analyze_stores_observables_overlap_and_catalog_columns(results):
    unstable = [p for p in sorted((results / "runs").glob("*.h5")) if p not in finished_files(results)]
    before = {p: p.stat().st_mtime_ns for p in unstable}
    res = cli("analyze", results)
    assert res.returncode == 0, res.stderr
    assert "analysed 2 run file(s); skipped 2 (not finished); 0 failed" in res.stderr
    for path in finished_files(results):
        run = read_run(path)
        shape, overlap = run["analysis"]["shape"], run["analysis"]["overlap"]
        fresh = observe(run["final"]["apical"], run["final"]["basal"], run["final"]["cell_ptr"],
                        run["final"]["cell_verts"])
        assert shape["reduced_volume"] == pytest.approx(run["trace"]["reduced_volume"][-1], rel=1e-12)
        assert shape["midplane_area"] == fresh["scalars"]["midplane_area"]
        assert np.array_equal(shape["cells"]["curvature"], fresh["cells"]["curvature"])
        assert np.array_equal(shape["correlations"]["g5"], fresh["correlations"]["g5"])
        assert shape["energy"] == pytest.approx(run["trace"]["energy"][-1], rel=1e-9)
        assert shape["e_lateral"] == pytest.approx(run["trace"]["e_lateral"][-1], rel=1e-9)
        assert overlap["self_overlap"] in (0, 1, False, True) and not overlap["self_overlap"]
        assert shape["topological_charge"] == 12
    assert {p: p.stat().st_mtime_ns for p in unstable} == before  # skipped files untouched
    cat = pd.read_csv(results / "catalog.csv")
    done = cat[cat["status"] == "finished"]
    assert done["midplane_area"].notna().all() and done["delta"].notna().all()
    assert (done["self_overlap"] == False).all()  # noqa: E712 - CSV booleans
    assert np.allclose(done["shape_reduced_volume"], done["reduced_volume"], rtol=1e-9)
    assert cat.loc[cat["status"] == "unstable", "midplane_area"].isna().all()


@pytest.mark.slow
def test_classify_labels_every_analysed_run_and_thresholds_move_the_labels(results):
    assert cli("analyze", results, "-q").returncode == 0
    res = cli("classify", results)
    assert res.returncode == 0, res.stderr
    cat = pd.read_csv(results / "catalog.csv")
    labels = cat.loc[cat["status"] == "finished", "label"]
    assert set(labels) <= set(LABELS) and len(labels) == 2
    # t = 0.8 from the perfect shell: still nearly spherical
    assert list(labels) == ["spherical", "spherical"]
    f = finished_files(results)[0]
    section = read_run(f)["analysis"]["classification"]
    assert section["label"] == "spherical" and json.loads(section["thresholds"])["spherical_min_v"] == 0.95
    v = read_run(f)["analysis"]["shape"]["reduced_volume"]
    res = cli("classify", f, "--set", f"spherical_min_v={min(1.0, v + 1e-4)}")
    assert res.returncode == 0 and "hybrid" in res.stdout
    assert read_run(f)["analysis"]["classification"]["label"] == "hybrid"
    assert "shape" in read_run(f)["analysis"]  # other sections kept
    assert "1 hybrid" in cli("classify", f, "--set", f"spherical_min_v={min(1.0, v + 1e-4)}", "-q").stdout


def test_bad_thresholds_are_exit_2_and_touch_nothing(results, tmp_path):
    stamps = {p: p.stat().st_mtime_ns for p in (results / "runs").glob("*.h5")}
    for args, message in ((["--set", "spherical_min_v=7"], "thresholds: spherical_min_v"),
                          (["--set", "nonsense=1"], "thresholds: nonsense"),
                          (["--thresholds", tmp_path / "missing.yaml"], "no such thresholds file")):
        res = cli("classify", results, *args)
        assert res.returncode == 2 and res.stderr.startswith("organoid: error: ") and message in res.stderr
        assert len(res.stderr.strip().splitlines()) == 1
    res = cli("analyze", tmp_path / "nothing")
    assert res.returncode == 2 and "no such run file or results directory" in res.stderr
    assert {p: p.stat().st_mtime_ns for p in (results / "runs").glob("*.h5")} == stamps


def test_classify_needs_the_analysis_first(tmp_path, results):
    src = finished_files(results)[0]
    copy = tmp_path / "copy.h5"
    copy.write_bytes(src.read_bytes())
    with h5py.File(copy, "r+") as f:
        del f["analysis"]
    with pytest.raises(AnalysisError, match="not analysed yet"):
        classify_file(copy)
    res = cli("classify", copy)
    assert res.returncode == 1 and "not analysed yet; run `organoid analyze` on it first" in res.stderr
    assert analyze_file(copy)["skipped"] == ""
    assert classify_file(copy)["label"] in LABELS


def test_write_analysis_replaces_only_the_given_sections(tmp_path, results):
    src = finished_files(results)[0]
    path = tmp_path / "w.h5"
    path.write_bytes(src.read_bytes())
    write_analysis(path, {"extra": {"x": 1.5, "flag": True, "arr": np.arange(3), "sub": {"s": "text"}}})
    a = read_run(path)["analysis"]
    assert a["extra"]["x"] == 1.5 and a["extra"]["flag"] is True and list(a["extra"]["arr"]) == [0, 1, 2]
    assert a["extra"]["sub"]["s"] == "text" and "shape" in a
    write_analysis(path, {"extra": {"y": 2}})
    assert read_run(path)["analysis"]["extra"] == {"y": 2}
    assert not list(tmp_path.glob(".*"))  # no temporary left behind


def test_physical_only_drops_overlapping_and_nonphysical_rows():
    df = pd.DataFrame({"label": ["spherical", "non-physical", "budded", None],
                       "self_overlap": [False, False, True, None], "nonphysical": [False, True, False, None]})
    assert list(physical_only(df).index) == [0, 3]
    assert len(physical_only(df, include_nonphysical=True)) == 4
