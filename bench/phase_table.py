"""The phase diagram of a results directory or a catalog CSV as a Markdown grid, for docs/validation.

    python bench/phase_table.py results/NAME|CATALOG.csv [--k-t1 K] [--level L] [--against OTHER.csv]

Rows: beta (largest first); columns: alpha; each cell the run's label (the most common
over replicas) and its reduced volume, or the status of a run without a shape
(unstable, pending); with ``--level`` only the points of that refinement level
(catalog column refine_level, a refined sweep).  A results directory's catalog is
rebuilt from its run files (campaign.catalog.build_results_catalog); a CSV, such as a
committed catalog, is read as it is.  Non-physical shapes are kept and labelled so.

With ``--against`` a catalog CSV of another campaign over the same plane (e.g. the same
diagram with another time step; columns alpha, beta, status, label,
shape_reduced_volume, energy), a second table follows: every point in both, side by
side (label and v as in the grid, the final energy, and whether the cells agree; "-"
for a point still pending in either).
"""
from __future__ import annotations

import argparse
from collections import Counter

import numpy as np

from organoid_cli.campaign.catalog import build_results_catalog

SHORT = {"spherical": "sph", "stomatocyte": "sto", "budded": "bud", "branched": "bra", "hybrid": "hyb",
         "non-physical": "n-p"}


def cell_text(rows) -> str:
    """Label (most common) and mean reduced volume of the runs of one point."""
    shaped = rows[rows["status"].isin(["finished", "converged"])]
    if len(shaped) and "label" in shaped and shaped["label"].notna().any():
        label = Counter(shaped["label"].dropna()).most_common(1)[0][0]
        v = shaped["shape_reduced_volume"].mean() if "shape_reduced_volume" in shaped else np.nan
        return f"{SHORT.get(label, label)} {v:.2f}"
    return ", ".join(sorted(set(rows["status"])))


def grid(df, k_t1: float | None = None, level: int | None = None) -> str:
    if k_t1 is not None:
        df = df[np.isclose(df["k_t1"], k_t1)]
    if level is not None:
        df = df[df["refine_level"] == level]
    alphas = sorted(df["alpha"].round(9).unique())
    betas = sorted(df["beta"].round(9).unique(), reverse=True)
    lines = ["| beta \\ alpha | " + " | ".join(f"{a:g}" for a in alphas) + " |",
             "|---|" + "---|" * len(alphas)]
    for b in betas:
        cells = []
        for a in alphas:
            rows = df[np.isclose(df["alpha"], a) & np.isclose(df["beta"], b)]
            cells.append(cell_text(rows) if len(rows) else "")
        lines.append(f"| {b:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _point_rows(df, a: float, b: float):
    return df[np.isclose(df["alpha"], a) & np.isclose(df["beta"], b)]


def _energy_text(rows) -> str:
    shaped = rows[rows["status"].isin(["finished", "converged"])]
    return f"{shaped['energy'].mean():.3f}" if len(shaped) and "energy" in shaped else ""


def against(df, other, k_t1: float | None = None, level: int | None = None) -> str:
    """The points of ``df`` (filtered as in :func:`grid`) that ``other`` has too, one row
    each: alpha, beta, cell text and energy in both, and "yes" when the cell texts
    (label and v to two decimals, or the status) are the same."""
    if k_t1 is not None:
        df = df[np.isclose(df["k_t1"], k_t1)]
    if level is not None:
        df = df[df["refine_level"] == level]
    pts = sorted({(round(a, 9), round(b, 9)) for a, b in zip(df["alpha"], df["beta"])})
    lines = ["| alpha | beta | this | E | other | E (other) | same |", "|---|---|---|---|---|---|---|"]
    for a, b in pts:
        theirs = _point_rows(other, a, b)
        if not len(theirs):
            continue
        ours = _point_rows(df, a, b)
        mine, their = cell_text(ours), cell_text(theirs)
        same = "-" if "pending" in (mine, their) else "yes" if mine == their else "no"
        lines.append(f"| {a:g} | {b:g} | {mine} | {_energy_text(ours)} | {their} | {_energy_text(theirs)} | {same} |")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    ap.add_argument("--k-t1", type=float, default=None)
    ap.add_argument("--level", type=int, default=None)
    ap.add_argument("--against", default=None, help="catalog CSV of another campaign: a side-by-side table")
    args = ap.parse_args(argv)
    from pathlib import Path

    import pandas as pd

    source = Path(args.results)
    if not source.exists():
        import sys

        print(f"phase_table.py: {source}: no such results directory or catalog CSV", file=sys.stderr)
        raise SystemExit(2)
    df = pd.read_csv(source) if source.is_file() else build_results_catalog(source)
    print(grid(df, args.k_t1, args.level))
    print()
    if args.against:
        print(against(df, pd.read_csv(args.against), args.k_t1, args.level))
        print()
    print("labels: " + ", ".join(f"{SHORT.get(k, k)} = {k}" for k in SHORT))


if __name__ == "__main__":
    main()
