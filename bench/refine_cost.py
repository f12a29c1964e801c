"""How many runs does a refined Fig. 1e need, against the full grid at the same resolution?

    python bench/refine_cost.py

Counts the runs of ``refine:`` (organoid_cli.campaign.refine.simulate_plan) when the labels are
the k_T1 = 0 domains as the paper's Results state them (spherical alpha + beta > 1.9;
budded alpha > 1 and beta < 0.6; stomatocyte 0.9 < alpha + beta < 1.9 and alpha < 1;
non-physical alpha + beta < 0.9; anything else "other"), on the fig1e box
(0.1 ... 2.5 in both, alpha + beta <= 2.6).  An estimate: real labels have noisier
boundaries (hybrids, replicas that disagree), which refine more cells.
"""
from __future__ import annotations

from organoid_cli.campaign.refine import RefineGrid, simulate_plan

TOP = 2.6 + 1e-9


def paper_k0_label(v: dict) -> str | None:
    a, b = v["model.alpha"], v["model.beta"]
    if a + b > TOP:
        return None  # outside the fig1e constraint: no run
    if a > 1.0 and b < 0.6:
        return "budded"
    if a + b > 1.9:
        return "spherical"
    if a + b < 0.9:
        return "nonphysical"
    if a < 1.0:
        return "stomatocyte"
    return "other"


def count(step: float, resolution: float) -> tuple[int, list[int]]:
    import math

    n = int(round((2.5 - 0.1) / step)) + 1
    levels = int(round(math.log2(step / resolution)))
    grid = RefineGrid(("model.alpha", "model.beta"), (0.1, 0.1), (step, step), (n, n), levels)
    per_level = [sum(paper_k0_label(grid.values(p)) is not None for p in lev) for lev in simulate_plan(grid, paper_k0_label)]
    return sum(per_level), per_level


def full(resolution: float) -> int:
    n = int(round((2.5 - 0.1) / resolution)) + 1
    vals = [0.1 + i * resolution for i in range(n)]
    return sum(a + b <= TOP for a in vals for b in vals)


if __name__ == "__main__":
    print("| coarse step | levels | resolution | runs per level | refined runs | full grid runs |")
    print("|---|---|---|---|---|---|")
    for step, res in [(0.1, 0.05), (0.2, 0.05), (0.4, 0.05), (0.2, 0.1), (0.4, 0.1)]:
        total, per = count(step, res)
        import math
        print(f"| {step:g} | {int(round(math.log2(step / res)))} | {res:g} | {' + '.join(map(str, per))} | {total} | {full(res)} |")
