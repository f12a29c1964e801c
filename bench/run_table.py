"""The runs of a results directory as one Markdown table (and optionally a CSV), for
docs/validation: one row per run file with its point, activity, status, final time and
cell count, label, reduced volume, energy, T1 counts and polygon census.

    python bench/run_table.py results/NAME [--csv OUT.csv]

Reads the catalog the way ``organoid catalog`` builds it (run files in runs/, their
/analysis and /classification if ``organoid classify`` has run); the label column is
empty for unclassified runs.
"""
from __future__ import annotations

import argparse

import pandas as pd

from organoid_cli.campaign.catalog import build_results_catalog

#: (catalog column, header, format)
COLUMNS = (
    ("name", "run", "{}"), ("alpha", "alpha", "{:g}"), ("beta", "beta", "{:g}"),
    ("activity_scheme", "scheme", "{}"), ("profile", "profile", "{}"), ("k_t1", "k_T1^(0)", "{:g}"),
    ("sigma0", "sigma^(0)", "{:g}"), ("growth", "growth", "{}"), ("status", "status", "{}"),
    ("final_t", "t end", "{:.1f}"), ("final_n_cells", "N_c end", "{:.0f}"), ("label", "label", "{}"),
    ("reduced_volume", "v", "{:.4f}"), ("energy", "E", "{:.3f}"), ("t1_passive", "passive T1", "{:.0f}"),
    ("t1_active", "active T1", "{:.0f}"), ("cells_n4", "4", "{:.0f}"), ("cells_n5", "5", "{:.0f}"),
    ("cells_n6", "6", "{:.0f}"), ("cells_n7", "7", "{:.0f}"), ("cells_n8", "8", "{:.0f}"),
    ("wall_s", "wall s", "{:.0f}"),
)


def run_table(df: pd.DataFrame) -> str:
    """Markdown table of the catalog rows (COLUMNS that the catalog has)."""
    cols = [(c, h, f) for c, h, f in COLUMNS if c in df]
    lines = ["| " + " | ".join(h for _, h, _ in cols) + " |", "|" + "---|" * len(cols)]
    for _, row in df.iterrows():
        cells = [("" if pd.isna(row[c]) else f.format(row[c])) for c, _, f in cols]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    ap.add_argument("--csv", help="also write the selected catalog columns to this CSV")
    args = ap.parse_args()
    df = build_results_catalog(args.results)
    if "name" not in df:
        df["name"] = df["run_id"]
    df = df.sort_values([c for c in ("name", "alpha", "beta", "seed") if c in df])
    print(run_table(df))
    if args.csv:
        df[[c for c, _, _ in COLUMNS if c in df]].to_csv(args.csv, index=False, float_format="%.10g")


if __name__ == "__main__":
    main()
