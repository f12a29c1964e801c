"""Campaigns that span machines (docs/DESIGN.md): two shards of a small sweep run in
separate results directories (separate processes, as on two machines), merged with
``organoid catalog merge``, resumed in a third directory with ``--done``: nothing runs
twice and the third catalog lists every run; a row rerun with ``--only`` in a fresh
process reproduces bit for bit; figures drawn from the merged CSV.

The sweep: N_c = 100 (demo.yaml), active T1s at k_T1^(0) = 100 (so the runs draw random
numbers), t = 0.2 + 0.6: four runs of about a second each.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
ORGANOID = [sys.executable, "-m", "organoid_cli.cli"]

SWEEP = {
    "name": "span",
    "base": str(ROOT / "configs" / "examples" / "demo.yaml"),
    "set": {"protocol.t_pre": 0.2, "protocol.t_max": 0.6, "output.snapshot_dt": None, "output.trace_dt": 0.2,
            "activity.profile": "linear", "activity.k_t1": 100.0},
    "axes": {"model.alpha": [0.7, 1.2], "model.beta": [0.5, 1.2]},
}


def cli(*args, timeout=600):
    return subprocess.run([*ORGANOID, *map(str, args)], capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def text_rows(path) -> dict[str, dict[str, str]]:
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    return {row["run_id"]: row for row in df.to_dict("records")}


def h5_ids(out) -> list[str]:
    return sorted(p.stem for p in (Path(out) / "runs").glob("*.h5"))


@pytest.fixture(scope="module")
def shards(tmp_path_factory):
    """Shards 1/2 and 2/2 run by two processes into two directories, analysed and
    classified there, merged into all.csv."""
    import yaml

    from organoid_cli.analysis.runs import analyze_file, classify_file, run_files
    from organoid_cli.campaign.catalog import write_catalog

    tmp = tmp_path_factory.mktemp("span")
    spec = tmp / "span.yaml"
    spec.write_text(yaml.safe_dump(SWEEP))
    dirs = []
    for i in (1, 2):
        out = tmp / f"machine{i}"
        done = cli("sweep", spec, "-o", out, "--shard", f"{i}/2", "-j", "1", "-q")
        assert done.returncode == 0, done.stderr
        for f in run_files(out):
            analyze_file(f)
            classify_file(f)
        write_catalog(out)
        dirs.append(out)
    merged = tmp / "all.csv"
    result = cli("catalog", "merge", dirs[0] / "catalog.csv", dirs[1] / "catalog.csv", "-o", merged)
    assert result.returncode == 0, result.stderr
    assert "merged 2 catalog(s), 8 rows, into 4 runs" in result.stdout
    return {"tmp": tmp, "spec": spec, "dirs": dirs, "merged": merged}


def test_the_shards_ran_disjoint_runs_and_the_merge_has_every_result(shards):
    ids = [h5_ids(d) for d in shards["dirs"]]
    assert len(ids[0]) == len(ids[1]) == 2 and not set(ids[0]) & set(ids[1])
    rows = text_rows(shards["merged"])
    assert sorted(rows) == sorted(ids[0] + ids[1])
    for rid, row in rows.items():
        where = 0 if rid in ids[0] else 1
        here = text_rows(shards["dirs"][where] / "catalog.csv")[rid]
        assert row["status"] == "finished" and row["source"] == str(shards["dirs"][where] / "catalog.csv")
        for col in ("energy", "reduced_volume", "final_digest", "label", "fit_n", "fit_k", "g5", "g7", "cells_n5"):
            assert row[col] == here[col] != "", col
        assert len(row["g5"].split(";")) == 31 and len(row["final_digest"]) == 16


def test_resume_with_done_runs_nothing_and_lists_every_run(shards):
    out = shards["tmp"] / "machine3"
    dry = cli("sweep", shards["spec"], "-o", out, "--done", shards["merged"], "--dry-run")
    assert dry.returncode == 0, dry.stderr
    assert dry.stdout.count("finished (catalog)") == 4 and "4 done (4 in the --done catalogs), 0 to run" in dry.stdout
    assert not out.exists()  # a dry run writes nothing
    result = cli("sweep", shards["spec"], "-o", out, "--done", shards["merged"], "-q")
    assert result.returncode == 0, result.stderr
    assert "(0 run now, 4 skipped)" in result.stdout
    assert h5_ids(out) == []  # nothing ran twice: the only run files are the shards' four
    rows, merged = text_rows(out / "catalog.csv"), text_rows(shards["merged"])
    assert sorted(rows) == sorted(merged) and all(r["status"] == "finished" for r in rows.values())
    for rid, row in rows.items():
        assert row["source"] == merged[rid]["source"] and row["file"] == ""
        for col in ("energy", "reduced_volume", "final_digest", "label", "g5", "t1_active"):
            assert row[col] == merged[rid][col], col
    # the directory remembers its --done catalogs (imported.csv): a later resume needs no flag
    again = cli("sweep", shards["spec"], "-o", out, "-q")
    assert again.returncode == 0 and "(0 run now, 4 skipped)" in again.stdout and h5_ids(out) == []
    rebuilt = cli("catalog", out, "-q")
    assert rebuilt.returncode == 0 and sorted(text_rows(out / "catalog.csv")) == sorted(merged)


def test_done_with_one_shard_runs_exactly_the_other(shards):
    out = shards["tmp"] / "machine4"
    first = shards["dirs"][0] / "catalog.csv"
    result = cli("sweep", shards["spec"], "-o", out, "--done", first, "-q", "-j", "1")
    assert result.returncode == 0, result.stderr
    assert "(2 run now, 2 skipped)" in result.stdout
    assert h5_ids(out) == h5_ids(shards["dirs"][1])
    rows = text_rows(out / "catalog.csv")
    assert len(rows) == 4 and {r["source"] for r in rows.values()} == {"", str(first)}


def test_a_row_rerun_with_only_reproduces_bit_for_bit(shards):
    from organoid_cli.store import read_run

    machine1 = shards["dirs"][0]
    rid = h5_ids(machine1)[0]
    out = shards["tmp"] / "check"
    result = cli("sweep", shards["spec"], "-o", out, "--done", shards["merged"], "--only", rid[:8], "-q", "-j", "1")
    assert result.returncode == 0, result.stderr
    assert f"run {rid} reproduces its row of {machine1 / 'catalog.csv'}:" in result.stdout
    assert h5_ids(out) == [rid]
    mine, theirs = text_rows(out / "catalog.csv")[rid], text_rows(shards["merged"])[rid]
    assert mine["source"] == "" and mine["file"] == f"runs/{rid}.h5"
    for col in ("energy", "reduced_volume", "final_digest", "t1_active", "t1_passive", "cells_n5", "steps", "final_t"):
        assert mine[col] == theirs[col] != "", col
    a, b = read_run(out / "runs" / f"{rid}.h5"), read_run(machine1 / "runs" / f"{rid}.h5")
    for key in ("apical", "basal", "cell_ptr", "cell_verts"):
        assert a["final"][key].dtype == b["final"][key].dtype and np.array_equal(a["final"][key], b["final"][key])
    assert set(a["trace"]) == set(b["trace"])
    for name in a["trace"]:
        assert np.array_equal(a["trace"][name], b["trace"][name], equal_nan=True), name
    assert int(b["trace"]["t1_active"][-1]) > 0  # the check covers the random active T1s


def test_a_rerun_that_differs_from_its_row_is_named_and_exits_1(shards):
    rid = h5_ids(shards["dirs"][1])[0]
    df = pd.read_csv(shards["merged"], dtype=str, keep_default_na=False)
    df.loc[df["run_id"] == rid, "energy"] = "123.456"
    tampered = shards["tmp"] / "tampered.csv"
    df.to_csv(tampered, index=False)
    result = cli("sweep", shards["spec"], "-o", shards["tmp"] / "check2", "--done", tampered, "--only", rid, "-q",
                 "-j", "1")
    assert result.returncode == 1
    assert f"organoid: run {rid} does not reproduce its row of" in result.stderr
    assert "1 of" in result.stderr and "first energy (" in result.stderr and "123.456 there" in result.stderr


@pytest.mark.parametrize("content, needle", [
    ("alpha,beta\n1,2\n", "not a catalog CSV (no column run_id)"),
    ("run_id,status\nabc,finito\n", "status 'finito' is not a run status"),
    (None, "no such catalog file"),
])
def test_bad_done_or_only_is_one_line_exit_2_and_creates_nothing(shards, content, needle):
    bad = shards["tmp"] / "bad_done.csv"
    bad.unlink(missing_ok=True)
    if content is not None:
        bad.write_text(content)
    out = shards["tmp"] / "never"
    result = cli("sweep", shards["spec"], "-o", out, "--done", bad)
    assert result.returncode == 2 and needle in result.stderr and len(result.stderr.strip().splitlines()) == 1
    unknown = cli("sweep", shards["spec"], "-o", out, "--only", "0000nope")
    assert unknown.returncode == 2 and "--only 0000nope: no run of this sweep has this id (4 runs)" in unknown.stderr
    both = cli("sweep", shards["spec"], "-o", out, "--only", "a", "--shard", "1/2")
    assert both.returncode == 2 and "--only and --shard" in both.stderr
    assert not out.exists()


def test_figures_from_the_merged_catalog_match_the_results_directories(shards, tmp_path):
    from organoid_cli.plot import PlotError, kinds
    from organoid_cli.plot.data import load_catalog

    csv = load_catalog(shards["merged"], include_nonphysical=True)
    dirs = pd.concat([load_catalog(d, include_nonphysical=True) for d in shards["dirs"]])
    cols = ["label", "shape_reduced_volume", "energy", "fit_n", "fit_k", "g5", "g7", "n5", "n7"]
    a = csv.set_index("run_id").sort_index()[cols]
    b = dirs.set_index("run_id").sort_index()[cols]
    for col in cols:
        if not pd.api.types.is_numeric_dtype(a[col]):
            assert list(a[col]) == list(b[col]), col
        else:
            assert np.allclose(a[col].astype(float), b[col].astype(float), rtol=1e-9, atol=0), col
    assert csv["path"].isna().all()
    made = {}
    for kind, opts in (("phase-diagram", {}), ("defect-correlations", {"include_nonphysical": "true"}),
                       ("reduced-volume", {"include_nonphysical": "true"}),
                       ("thickness", {"mode": "fits", "include_nonphysical": "true"})):
        made[kind] = kinds()[kind](shards["merged"], tmp_path / f"{kind}.png", opts)
        assert made[kind].stat().st_size > 1000
    for kind, opts in (("shape", {}), ("gallery", {}), ("thickness", {"mode": "collapse"}),
                       ("phase-diagram", {"thumbnails": "0.7,0.5"})):
        with pytest.raises(PlotError, match="draws from the run files"):
            kinds()[kind](shards["merged"], tmp_path / "x.png", opts)
        assert not (tmp_path / "x.png").exists()
