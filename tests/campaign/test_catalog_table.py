"""organoid catalog table (campaign/summary.py): grouped statistics of hand-made catalogs
checked against numbers worked out here, the filters, the Markdown and CSV forms, and
the refusals (one line, exit 2, nothing written)."""
from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest

from organoid_cli.campaign.combine import CatalogError
from organoid_cli.campaign.summary import group_table, markdown_table, parse_where, select_rows
from conftest import invoke_cli as invoke

HEADER = "run_id,status,k_t1,alpha,energy,shape_reduced_volume,label,nonphysical,final_digest,wall_s"
ROWS = (
    "a0,finished,0,0.7,911.25,0.645,stomatocyte,False,d0,1800",
    "a1,finished,50,0.7,910.0,0.64,hybrid,False,d1,600",
    "a2,finished,50,0.7,912.0,0.66,hybrid,False,d2,600",
    "a3,finished,50.0,0.7,915.0,0.65,hybrid,False,d3,600",
    "a4,finished,200,0.7,913.0,0.58,branched,False,d4,720",
    "a5,finished,200,0.7,999.0,0.50,non-physical,True,d5,720",
    "a6,unstable,200,0.7,,,,,,360",
    "a7,pending,200,0.7,,,,,,",
    "a8,finished,200,0.7,913.0,0.58,branched,False,d4,700",   # a4 made again under another id
    "a9,finished,250,1.1,917.0,0.57,,False,d9,900",           # not classified
    "b0,finished,250,1.1,930.0,0.55,,,e0,900",                # not analysed: not kept
)


def catalog(tmp_path, rows=ROWS, header=HEADER):
    path = tmp_path / "cat.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


def test_the_statistics_of_each_group_are_those_worked_out_by_hand(tmp_path):
    df = pd.read_csv(catalog(tmp_path))
    t = group_table(df, ["k_t1"], ["energy", "shape_reduced_volume"]).set_index("k_t1")
    assert list(t.index) == [0, 50, 200, 250]
    # 50: three runs ("50" and "50.0" are one key), every shape physical
    r = t.loc[50]
    assert (r.runs, r.unstable, r.shapes, r.kept) == (3, 0, 3, 3)
    assert r.energy_mean == pytest.approx((910 + 912 + 915) / 3, abs=1e-12)
    assert r.energy_sd == pytest.approx(np.std([910, 912, 915], ddof=1), abs=1e-12)
    assert (r.energy_min, r.energy_max, r.energy_n) == (910, 915, 3)
    assert r.labels == "3 hybrid" and r.core_h == pytest.approx(0.5)
    # 200: a4 counted once (a8 has its digest), the unstable run a run without a shape,
    # the pending one not a run, the non-physical shape a shape but not kept
    r = t.loc[200]
    assert (r.runs, r.unstable, r.shapes, r.kept) == (3, 1, 2, 1)
    assert r.energy_mean == 913.0 and np.isnan(r.energy_sd) and r.energy_n == 1
    assert r.labels == "1 branched, 1 non-physical"
    assert r.core_h == pytest.approx((720 + 720 + 360) / 3600)
    r = t.loc[250]
    assert (r.shapes, r.kept, r.energy_mean, r.labels) == (2, 1, 917.0, "2 unclassified")


def test_include_nonphysical_keeps_the_touching_shapes_in_the_statistics(tmp_path):
    df = pd.read_csv(catalog(tmp_path))
    r = group_table(df, ["k_t1"], ["energy"], include_nonphysical=True).set_index("k_t1").loc[200]
    assert r.kept == 2
    assert group_table(df, ["k_t1"], [], include_nonphysical=True).set_index("k_t1").loc[250].kept == 2
    assert r.energy_mean == pytest.approx((913 + 999) / 2) and r.energy_sd == pytest.approx(np.std([913, 999], ddof=1))


def test_two_group_columns_and_where_filters(tmp_path):
    df = pd.read_csv(catalog(tmp_path))
    t = group_table(df, ["alpha", "k_t1"], ["energy"])
    assert [tuple(x) for x in t[["alpha", "k_t1"]].to_numpy()] == [(0.7, 0), (0.7, 50), (0.7, 200), (1.1, 250)]
    assert list(select_rows(df, parse_where(["k_t1=200"]))["run_id"]) == ["a4", "a5", "a6", "a7", "a8"]
    assert list(select_rows(df, parse_where(["k_t1=5e1", "label=hybrid"]))["run_id"]) == ["a1", "a2", "a3"]
    assert select_rows(df, parse_where(["label=budded"])).empty


def test_the_markdown_form(tmp_path):
    df = pd.read_csv(catalog(tmp_path))
    t = group_table(df, ["k_t1"], ["energy"])
    lines = markdown_table(t, ["k_t1"], ["energy"], decimals=2).splitlines()
    assert lines[0] == ("| k_t1 | runs | unstable | shapes | kept | energy (mean +- s.d.) | energy (range) "
                        "| labels | core-h |")
    sd = np.std([910, 912, 915], ddof=1)
    assert lines[3] == f"| 50 | 3 | 0 | 3 | 3 | 912.33 +- {sd:.2f} | 910.00 ... 915.00 | 3 hybrid | 0.50 |"
    assert lines[4] == "| 200 | 3 | 1 | 2 | 1 | 913.00 | 913.00 ... 913.00 | 1 branched, 1 non-physical | 0.50 |"


def test_the_cli_prints_markdown_writes_csv_and_both_agree_with_the_library(tmp_path):
    path = catalog(tmp_path)
    result = invoke("catalog", "table", path, "--by", "k_t1", "--value", "energy,shape_reduced_volume")
    assert result.exit_code == 0, result.output
    expected = markdown_table(group_table(pd.read_csv(path), ["k_t1"], ["energy", "shape_reduced_volume"]),
                              ["k_t1"], ["energy", "shape_reduced_volume"])
    assert result.stdout == expected + "\n"
    out = tmp_path / "t.csv"
    result = invoke("catalog", "table", path, "--by", "k_t1", "--value", "energy", "--where", "alpha=0.7",
                    "--format", "csv", "-o", out)
    assert result.exit_code == 0 and f"wrote {out} (3 groups)" in result.stdout
    got = pd.read_csv(out)
    assert list(got["k_t1"]) == [0, 50, 200]
    assert got.loc[1, "energy_mean"] == pytest.approx((910 + 912 + 915) / 3, rel=1e-9)


def test_a_results_directory_is_read_through_its_catalog(plot_results, tmp_path):
    result = invoke("catalog", "table", plot_results, "--by", "alpha,beta", "--value", "energy")
    assert result.exit_code == 0, result.output
    rows = [line for line in result.stdout.splitlines()[2:]]
    from organoid_cli.campaign.catalog import build_results_catalog

    df = build_results_catalog(plot_results)
    assert len(rows) == len(df.drop_duplicates(["alpha", "beta"]))
    assert sum(int(r.split("|")[3]) for r in rows) == int(df["status"].isin(["finished", "converged", "unstable"]).sum())


@pytest.mark.parametrize("args, message", [
    (["--by", "k_t"], "--by 'k_t': no such catalog column (did you mean k_t1"),
    (["--by", "k_t1", "--value", "label"], "--value 'label': not a numeric column"),
    (["--by", "k_t1", "--where", "k_t1"], "--where 'k_t1': expected COLUMN=VALUE"),
    (["--by", "k_t1", "--where", "nothing=1"], "--where 'nothing': no such catalog column"),
    (["--by", "k_t1", "--where", "k_t1=7"], "no run with a final status in the selection"),
    (["--by", "k_t1", "--format", "xml"], "xml"),
])
def test_bad_options_are_one_line_and_exit_2_with_nothing_written(tmp_path, args, message):
    out = tmp_path / "t.md"
    result = invoke("catalog", "table", catalog(tmp_path), *args, "-o", out)
    assert result.exit_code == 2, result.output
    assert message in (result.stderr if hasattr(result, "stderr") else result.output)
    assert not out.exists()


def test_files_that_are_not_catalogs_are_refused_in_one_line(tmp_path):
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n")
    result = invoke("catalog", "table", bad, "--by", "a")
    assert result.exit_code == 2 and "not a catalog CSV (no column run_id)" in result.output
    result = invoke("catalog", "table", tmp_path, "--by", "a")
    assert result.exit_code == 2 and "neither a catalog CSV nor a results directory" in result.output
    with pytest.raises(CatalogError, match="at least one --by"):
        group_table(pd.read_csv(io.StringIO(HEADER + "\n" + ROWS[0])), [], [])
