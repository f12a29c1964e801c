"""Is a larger time step indistinguishable from the paper's?  The table of issue 11, lever 2.

    organoid sweep configs/studies/dt_study_nc100.yaml -o results/dt_study_nc100
    organoid analyze results/dt_study_nc100 && organoid classify results/dt_study_nc100
    (the same for nc300), then
    python bench/dt_study.py results/dt_study_nc100 results/dt_study_nc300 [-o table.csv]

A campaign run in parts on several machines is compared from its catalogs: any argument
that is a CSV file (a catalog, or a runs table such as docs/validation/dt_study_nc300_runs.csv,
with the columns n_cells, alpha, beta, integrator, dt, status, label, energy, the reduced
volume, t1_passive, t1_active, steps, wall_s and seed) is read as rows instead of a
results directory; rows with the same (n_cells, alpha, beta, integrator, dt, seed) from
two inputs are refused.

For every (N_c, alpha, beta) and time-step arm (integrator, dt) of the analysed,
classified campaigns: the replicas, their labels, the mean and standard deviation
(ddof = 1) of the reduced volume v of the final shape and of its energy E, the mean
T1 counts, steps and wall time.  Then, per point, the two arms side by side: the
difference of the means in units of the replica spread, d = |mean_1 - mean_2| /
sqrt((sd_1^2 + sd_2^2) / 2), and the verdict "agree" when the majority labels are the
same and d <= 1 for both v and E (the means differ by less than one replica standard
deviation), otherwise "differ".  Unstable runs count as a label of their own.
"""
from __future__ import annotations

import argparse
import math
from collections import Counter

import pandas as pd

from organoid_cli.campaign.catalog import build_results_catalog

KEYS = ["n_cells", "alpha", "beta"]
ARM = ["integrator", "dt"]


def read_rows(path: str) -> pd.DataFrame:
    """The runs of one input: a results directory's catalog, or a CSV file of runs."""
    if str(path).endswith(".csv"):
        cat = pd.read_csv(path)
        missing = [c for c in KEYS + ARM + ["seed", "status", "energy"] if c not in cat]
        if missing:
            raise SystemExit(f"dt_study: {path}: no column {missing[0]}")
        return cat
    return build_results_catalog(path)


def _label(row) -> str:
    if row["status"] not in ("finished", "converged"):
        return str(row["status"])
    lab = row.get("label")
    return str(lab) if isinstance(lab, str) else "unlabelled"


def arm_table(cat: pd.DataFrame) -> pd.DataFrame:
    """One row per (N_c, alpha, beta, integrator, dt): replicas, labels, v and E statistics."""
    cat = cat[cat["status"] != "pending"].copy()
    cat["final_label"] = cat.apply(_label, axis=1)
    vcol = "shape_reduced_volume" if "shape_reduced_volume" in cat else "reduced_volume"
    rows = []
    for key, g in cat.groupby(KEYS + ARM, sort=True):
        ok = g[g["status"].isin(["finished", "converged"])]
        labels = Counter(g["final_label"])
        rows.append(dict(zip(KEYS + ARM, key), replicas=len(g),
                         labels="; ".join(f"{k} {n}" for k, n in labels.most_common()),
                         majority=labels.most_common(1)[0][0],
                         v_mean=ok[vcol].mean(), v_sd=ok[vcol].std(ddof=1),
                         E_mean=ok["energy"].mean(), E_sd=ok["energy"].std(ddof=1),
                         t1_passive=ok["t1_passive"].mean(), t1_active=ok["t1_active"].mean(),
                         steps=g["steps"].mean(), wall_s=g["wall_s"].mean()))
    return pd.DataFrame(rows)


def _distance(m1, s1, m2, s2) -> float:
    """|m1 - m2| over the pooled standard deviation sqrt(mean of the variances that exist);
    NaN when neither arm has two replicas."""
    variances = [s * s for s in (s1, s2) if s == s]  # s == s: not NaN
    if not variances:
        return math.nan
    pooled = math.sqrt(sum(variances) / len(variances))
    if not (pooled > 0):
        return 0.0 if m1 == m2 else math.inf
    return abs(m1 - m2) / pooled


def comparison(arms: pd.DataFrame, reference=("euler", 1e-4)) -> pd.DataFrame:
    """Each non-reference arm against the reference arm at the same point."""
    out = []
    for key, g in arms.groupby(KEYS, sort=True):
        ref = g[(g["integrator"] == reference[0]) & (g["dt"] == reference[1])]
        if ref.empty:
            continue
        r = ref.iloc[0]
        for _, a in g.drop(ref.index).iterrows():
            dv = _distance(a["v_mean"], a["v_sd"], r["v_mean"], r["v_sd"])
            de = _distance(a["E_mean"], a["E_sd"], r["E_mean"], r["E_sd"])
            same = a["majority"] == r["majority"]
            out.append(dict(zip(KEYS, key), arm=f"{a['integrator']} {a['dt']:g}",
                            replicas=f"{a['replicas']} vs {r['replicas']}",
                            labels=f"{a['labels']} | {r['labels']}", d_v=dv, d_E=de,
                            speedup=r["wall_s"] / a["wall_s"] if a["wall_s"] > 0 else math.nan,
                            verdict=("too few replicas" if dv != dv or de != de else
                                     "agree" if same and dv <= 1.0 and de <= 1.0 else "differ")))
    return pd.DataFrame(out)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", help="analysed and classified results directories, or catalog CSVs")
    ap.add_argument("-o", "--output", help="write the per-arm table as CSV (and the comparison beside it)")
    args = ap.parse_args(argv)
    cat = pd.concat([read_rows(d) for d in args.results], ignore_index=True)
    dup = cat[cat["status"] != "pending"].duplicated(KEYS + ARM + ["seed"], keep=False)
    if dup.any():
        first = cat[cat["status"] != "pending"][dup].iloc[0]
        raise SystemExit(f"dt_study: the run {dict(first[KEYS + ARM + ['seed']])} is in two inputs")
    arms = arm_table(cat)
    comp = comparison(arms)
    with pd.option_context("display.width", 250, "display.max_columns", 30, "display.max_colwidth", 60):
        print(arms.to_string(index=False, float_format=lambda x: f"{x:.6g}"))
        print()
        print(comp.to_string(index=False, float_format=lambda x: f"{x:.3g}"))
    if args.output:
        arms.to_csv(args.output, index=False)
        comp.to_csv(args.output.replace(".csv", "") + "_comparison.csv", index=False)


if __name__ == "__main__":
    main()
