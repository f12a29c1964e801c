"""The cell-shape-by-sidedness table of docs/validation/suppfig9.md, from a catalog CSV.

    python bench/cell_shape_table.py docs/validation/fig2a.csv [--by k_t1]

One row per group (catalog column ``--by``) and sidedness class n = 5, 6, 7: the shapes
and their labels, the n-sided cells, and the mean +- s.d. over those cells of A_b/A_a,
|r_a . r_b|, kappa_b and kappa_a, pooled exactly from the per-shape statistics of the
catalog (analysis.shape.pooled_mean_sd, as `organoid plot cell-shape` draws them).
Physical, analysed shapes only (campaign.summary.kept_shapes); a run made twice under two ids counts
once (campaign.combine.unique_runs).
"""
from __future__ import annotations

import argparse

from organoid_cli.analysis.shape import SIDEDNESS_CLASSES, SIDEDNESS_QUANTITIES, pooled_mean_sd
from organoid_cli.campaign.combine import read_catalog_csv, unique_runs
from organoid_cli.campaign.summary import kept_shapes
from organoid_cli.store import SHAPE_STATUSES

HEADER = ("| {by} | shapes (labels) | n | cells | A_b/A_a | \\|r_a . r_b\\| | kappa_b | kappa_a |\n"
          "|---|---|---|---|---|---|---|---|")


def cell_shape_table(df, by: str = "k_t1") -> str:
    """The Markdown table of the module docstring for the catalog rows ``df``."""
    shapes = kept_shapes(unique_runs(df[df["status"].isin(SHAPE_STATUSES)]))
    lines = [HEADER.format(by=by)]
    for key, g in shapes.groupby(by, sort=True):
        labels = ", ".join(f"{n} {lab}" for lab, n in g["label"].value_counts().items())
        for n in SIDEDNESS_CLASSES:
            cells = int(g[f"n{n}"].sum())
            stats = [pooled_mean_sd(g[f"n{n}"].astype(float), g[f"{q}_n{n}_mean"].astype(float),
                                    g[f"{q}_n{n}_sd"].astype(float))[:2] for q in SIDEDNESS_QUANTITIES]
            lines.append(f"| {key:g} | {len(g)} ({labels}) | {n} | {cells} | "
                         + " | ".join(f"{m:.2f} +- {s:.2f}" for m, s in stats) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("catalog", help="a catalog CSV with the cell-shape columns (analysis version 2)")
    parser.add_argument("--by", default="k_t1", help="catalog column of the groups (default k_t1)")
    args = parser.parse_args()
    print(cell_shape_table(read_catalog_csv(args.catalog), args.by))


if __name__ == "__main__":
    main()
