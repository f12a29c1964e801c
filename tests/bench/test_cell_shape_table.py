"""bench/cell_shape_table.py: the Supp. Fig. 9 table, pooled over shapes as the figure
pools them (checked against the cells of two hand-made shapes), and the table of
docs/validation/suppfig9.md is what the script makes from the committed catalog."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd

from organoid_cli.analysis.shape import SIDEDNESS_CLASSES, SIDEDNESS_QUANTITIES

ROOT = Path(__file__).resolve().parents[2]
SPEC = importlib.util.spec_from_file_location("cell_shape_table", ROOT / "bench" / "cell_shape_table.py")
cell_shape_table = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(cell_shape_table)


def test_the_pooled_statistics_are_those_of_the_union_of_the_cells():
    rng = np.random.default_rng(3)
    cells = {shape: {n: rng.normal(2.0 + n / 10 + shape, 0.3 + shape / 5, size=4 + 3 * n + shape)
                     for n in SIDEDNESS_CLASSES} for shape in (0, 1)}
    rows = []
    for shape, by_class in cells.items():
        row = dict(run_id=f"r{shape}", status="finished", k_t1=200.0, label="branched", nonphysical=False,
                   final_digest=f"d{shape}")
        for n, x in by_class.items():
            row[f"n{n}"] = len(x)
            for q in SIDEDNESS_QUANTITIES:  # the same cells for every quantity: enough for the pooling
                row[f"{q}_n{n}_mean"], row[f"{q}_n{n}_sd"] = x.mean(), x.std()
        rows.append(row)
    rows.append(dict(rows[0], run_id="copy"))  # a run made twice under two ids counts once
    lines = cell_shape_table.cell_shape_table(pd.DataFrame(rows)).splitlines()
    assert len(lines) == 2 + len(SIDEDNESS_CLASSES)
    for line, n in zip(lines[2:], SIDEDNESS_CLASSES):
        union = np.concatenate([cells[0][n], cells[1][n]])
        assert line.startswith(f"| 200 | 2 (2 branched) | {n} | {len(union)} | ")
        assert line.endswith(" | ".join([f"{union.mean():.2f} +- {union.std():.2f}"] * 4) + " |")


def test_the_suppfig9_page_table_is_what_the_script_makes_from_the_committed_catalog():
    table = cell_shape_table.cell_shape_table(pd.read_csv(ROOT / "docs" / "validation" / "fig2a.csv"))
    assert table in (ROOT / "docs" / "validation" / "suppfig9.md").read_text(), table
