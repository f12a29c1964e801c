"""Kind ``energy-activity``: the final energy against the initial active T1 rate
k_T1^(0) at one (alpha, beta) point, mean and s.d. over replicas, one series per
activity profile (Fig. 2b)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .data import PlotError, require
from .options import Options
from .selection import catalog_rows, need_physical_check, select, with_keys
from .style import E_UNIT, KT1, NC, OKABE_ITO, RATE_UNIT, SYMBOLS, check_output, fmt, n_runs, new_figure, save

ENERGY_OPTIONS = ("alpha", "beta", "n_cells", "dt", "include_nonphysical")


def plot_energy_activity(path: Path, out: Path, options: dict) -> Path:
    """Final energy against k_T1^(0), mean +- s.d. over replicas (Fig. 2b)."""
    what = "energy-activity"
    opts = Options(what, options, ENERGY_OPTIONS)
    out = check_output(out)
    df = catalog_rows(path, opts, what)
    require(df, ["energy"], what)
    need_physical_check(df, opts, what)
    df = select(df, opts, what, keys=("alpha", "beta", "n_cells"), single=("n_cells",))
    df = with_keys(df)
    points = sorted(set(zip(df["_a"], df["_b"])))
    if len(points) > 1:
        listing = "; ".join(f"{fmt(a)},{fmt(b)}" for a, b in points[:12]) + ("; ..." if len(points) > 12 else "")
        raise PlotError(f"{what}: the data has several (alpha, beta) points ({listing}); "
                        f"choose one with --set alpha=A --set beta=B")
    df = df[np.isfinite(df["energy"].astype(float))]
    if df.empty:
        raise PlotError(f"{what}: no final energies in the selection")
    a, b = points[0]
    profiles = sorted({str(p) for p, k in zip(df["profile"], df["_k"]) if k > 0 and isinstance(p, str)}) or ["none"]
    fig, ax = new_figure(5.2, 3.8, layout="constrained")
    colors = [OKABE_ITO["blue"], OKABE_ITO["vermillion"], OKABE_ITO["green"], OKABE_ITO["purple"]]
    nmin, nmax = 10 ** 9, 0
    for i, prof in enumerate(profiles):
        rows = df[(df["_k"] == 0) | (df["profile"] == prof)]
        ks, mean, sd = [], [], []
        for k, g in rows.groupby("_k", sort=True):
            e = g["energy"].astype(float).to_numpy()
            ks.append(k)
            mean.append(e.mean())
            sd.append(e.std(ddof=1) if len(e) > 1 else 0.0)
            nmin, nmax = min(nmin, len(e)), max(nmax, len(e))
        label = f"{prof} profile" if len(profiles) > 1 else "mean ± s.d."
        ax.errorbar(ks, mean, yerr=sd, marker="o", markersize=5, capsize=3, linewidth=1.2,
                    color=colors[i % len(colors)], label=label)
    ax.set_xlabel(f"{SYMBOLS['k_t1']} {RATE_UNIT}")
    ax.set_ylabel(f"{SYMBOLS['energy']} {E_UNIT}")
    ax.set_title(rf"$\alpha$ = {fmt(a)}, $\beta$ = {fmt(b)}, {NC} = {int(df['_n'].iloc[0])}" + "\n"
                 f"mean ± s.d. over {n_runs(nmin, nmax)} per {KT1}")
    ax.legend(loc="best", frameon=False)
    ax.margins(x=0.06)
    return save(fig, out)


KINDS = {"energy-activity": plot_energy_activity}
