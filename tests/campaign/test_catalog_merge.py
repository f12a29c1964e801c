"""organoid catalog merge (campaign/combine.py): the merge rules on hand-made catalogs,
its refusals (one line, exit 2, nothing written) and the ``catalog`` group's old form."""
from __future__ import annotations

import pandas as pd
import pytest

from organoid_cli.campaign.combine import CatalogError, load_done, merge_tables, read_catalog_text, same_value
from conftest import invoke_cli as invoke

HEADER = "run_id,status,message,index,replica,alpha,beta,energy,reduced_volume,label,wall_s,created,file"


def write(tmp_path, name, *rows, header=HEADER):
    path = tmp_path / name
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


def merged(tmp_path, *paths):
    out = tmp_path / "all.csv"
    result = invoke("catalog", "merge", *paths, "-o", out)
    return result, out


@pytest.fixture
def shards(tmp_path):
    """Two shard catalogs of one 4-run sweep: each has its own runs finished and the
    other's pending (as a results directory's catalog lists its whole manifest)."""
    a = write(tmp_path, "a.csv",
              "r0,finished,,0,0,0.7,0.5,312.4597051,0.9912,,1.5,2026-12-24T07:00:00,runs/r0.h5",
              "r1,pending,,1,0,0.7,1.2,,,,,,",
              "r2,finished,,2,0,1.2,0.5,322.6647191,0.9874,,1.4,2026-12-24T07:00:02,runs/r2.h5",
              "r3,pending,,3,0,1.2,1.2,,,,,,")
    b = write(tmp_path, "b.csv",
              "r0,pending,,0,0,0.7,0.5,,,,,,",
              "r1,finished,,1,0,0.7,1.2,389.6849071,0.9931,spherical,1.6,2026-12-24T08:00:00,runs/r1.h5",
              "r2,pending,,2,0,1.2,0.5,,,,,,",
              "r3,unstable,unstable at t = 0.3,3,0,1.2,1.2,399.8885311,0.9702,,0.9,2026-12-24T08:00:01,runs/r3.h5")
    return a, b


def test_shards_merge_into_one_row_per_run_with_the_results_and_their_sources(tmp_path, shards):
    result, out = merged(tmp_path, *shards)
    assert result.exit_code == 0, result.output
    assert "merged 2 catalog(s), 8 rows, into 4 runs" in result.output
    df = pd.read_csv(out, dtype=str, keep_default_na=False)
    assert list(df["run_id"]) == ["r0", "r1", "r2", "r3"]
    assert list(df["status"]) == ["finished", "finished", "finished", "unstable"]
    assert list(df["energy"]) == ["312.4597051", "389.6849071", "322.6647191", "399.8885311"]  # the text, unchanged
    assert list(df["source"]) == [str(shards[0]), str(shards[1]), str(shards[0]), str(shards[1])]
    assert list(df["label"]) == ["", "spherical", "", ""]


def test_identical_copies_collapse_and_empty_cells_are_filled_from_the_other_copy(tmp_path, shards):
    a, _ = shards
    # r0 again, from another machine: other wall time, date and version; analysed there (label); '312.4597051'
    # written as another text of the same number would still agree
    c = write(tmp_path, "c.csv",
              "r0,finished,,0,0,0.7,0.50,312.4597051,0.9912,spherical,9.9,2026-12-25T01:00:00,runs/r0.h5")
    result, out = merged(tmp_path, a, c, a)
    assert result.exit_code == 0, result.output
    df = pd.read_csv(out, dtype=str, keep_default_na=False)
    r0 = df[df["run_id"] == "r0"].iloc[0]
    assert len(df) == 4 and r0["label"] == "spherical"
    assert r0["wall_s"] == "1.5" and r0["beta"] == "0.5" and r0["source"] == str(a)  # the first input's copy


def test_two_final_rows_that_disagree_are_refused_naming_run_and_column_and_nothing_is_written(tmp_path, shards):
    a, b = shards
    c = write(tmp_path, "c.csv", "r2,finished,,2,0,1.2,0.5,322.6647192,0.9874,,1.4,x,runs/r2.h5")
    result, out = merged(tmp_path, a, b, c)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines() if hasattr(result, "stderr") else result.output.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("organoid: error: run r2: column energy is 322.6647191 in ") and str(c) in lines[0]
    assert not out.exists()
    d = write(tmp_path, "d.csv", "r3,finished,,3,0,1.2,1.2,399.8885311,0.9702,,0.9,x,runs/r3.h5")
    with pytest.raises(CatalogError, match="run r3: column status is unstable"):
        merge_tables([(str(p), *read_catalog_text(p)) for p in (b, d)])


def test_columns_missing_in_one_input_are_filled_empty(tmp_path, shards):
    a, _ = shards
    e = write(tmp_path, "e.csv", "r9,finished,,,,2.0,0.1,1.5,0.95,7", header="run_id,status,message,index,replica,"
                                                                          "alpha,beta,energy,final_n4,n4")
    result, out = merged(tmp_path, a, e)
    assert result.exit_code == 0, result.output
    df = pd.read_csv(out, dtype=str, keep_default_na=False)
    assert list(df.columns[:13]) == HEADER.split(",") and {"final_n4", "n4", "source"} <= set(df.columns)
    assert list(df["run_id"]) == ["r0", "r1", "r2", "r3", "r9"]  # by index, then run id; no index last
    assert df.loc[df["run_id"] == "r0", "n4"].item() == "" and df.loc[df["run_id"] == "r9", "label"].item() == ""
    result2, out2 = merged(tmp_path, a, e)
    assert out2.read_text() == out.read_text()  # deterministic


@pytest.mark.parametrize("content, needle", [
    (b"", "empty file, not a catalog CSV"),
    (b"alpha,beta\n0.1,0.2\n", "not a catalog CSV (no column run_id)"),
    (b"run_id,alpha\nr0,0.2\n", "not a catalog CSV (no column status)"),
    (b"run_id,status\nr0,done\n", "line 2: status 'done' is not a run status"),
    (b"run_id,status\n,finished\n", "line 2: empty run_id"),
    (b"\x89HDF\r\n\x1a\n\x00\x00\xff\xfe\x00\x01", "not a readable catalog CSV"),
])
def test_a_malformed_catalog_is_one_line_exit_2(tmp_path, shards, content, needle):
    bad = tmp_path / "bad.csv"
    bad.write_bytes(content)
    result, out = merged(tmp_path, shards[0], bad)
    assert result.exit_code == 2
    text = result.stderr if hasattr(result, "stderr") else result.output
    assert len(text.strip().splitlines()) == 1 and needle in text and str(bad) in text
    assert not out.exists()
    missing = invoke("catalog", "merge", tmp_path / "nope.csv", "-o", tmp_path / "x.csv")
    assert missing.exit_code == 2 and not (tmp_path / "x.csv").exists()
    not_csv = invoke("catalog", "merge", shards[0], "-o", tmp_path / "x.txt")
    assert not_csv.exit_code == 2 and not (tmp_path / "x.txt").exists()


def test_same_value_compares_numbers_as_numbers():
    assert same_value("100", "100.0") and same_value("nan", "NaN") and same_value("a", "a")
    assert not same_value("0.1", "0.10000001") and not same_value("spherical", "budded")


def test_load_done_keeps_the_final_rows_only(tmp_path, shards):
    columns, rows = load_done(shards)
    assert sorted(rows) == ["r0", "r1", "r2", "r3"] and rows["r3"]["status"] == "unstable"
    columns, rows = load_done([shards[0]])
    assert sorted(rows) == ["r0", "r2"] and "source" in columns


def test_catalog_keeps_its_old_form(tmp_path):
    result = invoke("catalog", tmp_path / "nowhere")
    assert result.exit_code == 2 and "no such results directory" in (
        result.stderr if hasattr(result, "stderr") else result.output)
    build = invoke("catalog", "build", tmp_path / "nowhere")
    assert build.exit_code == 2
    help_text = invoke("catalog", "--help").output
    assert "merge" in help_text and "build" in help_text and "organoid catalog RESULTS" in help_text


def test_a_disagreement_names_the_input_each_value_came_from(tmp_path, shards):
    a, b = shards
    c = write(tmp_path, "c.csv", "r1,finished,,1,0,0.7,1.2,389.6849071,0.9931,budded,1.6,x,runs/r1.h5")
    with pytest.raises(CatalogError) as err:  # r1: pending in a, final in b, final in c
        merge_tables([(str(p), *read_catalog_text(p)) for p in (a, b, c)])
    assert str(err.value) == f"run r1: column label is spherical in {b} but budded in {c}; refusing to merge"
