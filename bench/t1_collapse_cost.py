"""What a T1 costs in energy under the two collapse readings (issue 12, MODEL.md "T1 transitions").

    python bench/t1_collapse_cost.py [--alpha 1.5] [--beta 0.3] [--nc 300] [--t 20] [--junctions 60] [--seed 1]
                                     [--follow 12 --follow-seed 3]

Relaxes the initial shell at (alpha, beta) for t_pre = 5 and t (k_T1 = 0, the paper's
lumen v_lumen = 100 without rescaling), then for ``--junctions`` junctions drawn at random
(seed) measures, on copies: the energy change of the collapse (``t1.collapse: both``: the
apical and the basal pair each moved to its midpoint; ``apical``: the apical pair only)
and then of the swap of the collapsed junction (rings reconnected, positions kept), and
prints the median and largest of each.  [Gamma_l V_cell^(2/3)]

With ``--follow N``: N junctions (drawn with ``--follow-seed``) each get one active T1 by
hand under each reading, then the loop runs t = 0.5 (Euler, dt = 1e-4, passive T1s on,
no activity): printed per junction, the passive T1s that followed and the apical and
basal edge lengths of the flipped junction every 0.05 (:func:`follow_t1`).
"""
from __future__ import annotations

import argparse
import copy

import numpy as np

from organoid_cli.model.dynamics import Integrator, Mechanics, T1Rule
from organoid_cli.model.energy import tissue_energy
from organoid_cli.kernels import params as kp
from organoid_cli.kernels import rosettes as kr
from organoid_cli.kernels import t1 as kt
from organoid_cli.model.rearrange import t1 as swap
from organoid_cli.simulate import simulate
from organoid_cli.model.spec import spec_from_dict
from organoid_cli.model.tissue import Tissue

READINGS = {"apical": (0,), "both": (0, 1)}  # layers collapsed


def relaxed_tissue(alpha: float, beta: float, n_cells: int, t: float) -> Tissue:
    r = simulate(spec_from_dict({
        "model": {"n_cells": n_cells, "alpha": alpha, "beta": beta, "v_lumen": 100.0, "lumen_rescaling": False},
        "protocol": {"t_pre": 5.0, "t_max": t, "stop_when_converged": False}, "output": {"trace_dt": 1.0}}))
    return Tissue.from_csr(r.apical, r.basal, r.cell_ptr, r.cell_verts)


def collapse_costs(tissue: Tissue, alpha: float, beta: float, junctions, v_lumen: float = 100.0
                   ) -> dict[str, np.ndarray]:
    """Per reading, an (n, 2) array: energy change of the collapse, then of the swap, for
    every junction of ``junctions`` whose swap is allowed in both readings (K_cell =
    K_lumen = 100, preferred lumen ``v_lumen``)."""
    def energy(t):
        return tissue_energy(t, alpha, beta, 100.0, 100.0, v_lumen)[0]

    w0 = energy(tissue)
    nv = tissue.n_verts
    out = {name: [] for name in READINGS}
    for e in junctions:
        j, k = (int(x) for x in tissue.junctions[e, :2])
        row = {}
        for name, layers in READINGS.items():
            t = copy.deepcopy(tissue)
            for layer in layers:
                m = 0.5 * (t.pos[j + layer * nv] + t.pos[k + layer * nv])
                t.pos[j + layer * nv] = m
                t.pos[k + layer * nv] = m
            w_collapsed = energy(t)
            if swap(t, int(e)) != kt.T1_OK:
                break
            row[name] = (w_collapsed - w0, energy(t) - w_collapsed)
        if len(row) == len(READINGS):
            for name in READINGS:
                out[name].append(row[name])
    return {name: np.asarray(v).reshape(-1, 2) for name, v in out.items()}


def follow_t1(tissue: Tissue, alpha: float, beta: float, e: int, collapse: str, steps: int = 5000,
              every: int = 500, v_lumen: float = 100.0):
    """One active T1 on junction ``e`` of a copy of ``tissue`` under ``collapse`` ("both" or
    "apical"), then ``steps`` Euler steps (dt = 1e-4, passive T1s on, no activity).
    Returns (passive T1s, [(l_a, l_b) of junction e every ``every`` steps]), or None when
    the T1 is refused."""
    tis = copy.deepcopy(tissue)
    integ = Integrator(tis, Mechanics(alpha, beta, 100.0, 100.0, v_lumen=v_lumen), T1Rule(collapse=collapse),
                       dt=1e-4, seed=0)
    code = kr.start_rosette(tis.pos, tis.n_verts, tis.rings, tis.n_sides, tis.junctions, tis.n_junctions, tis.alias,
                            tis.in_rosette, integ.cell_ros, integ.ros_e, integ.ros_cells, integ.ros_t, integ.counts,
                            int(e), integ.t + integ.rule.rosette_time, kp.ROSETTE_ACTIVE, collapse == "both")
    if code != kt.T1_OK:
        return None
    tis.topology_changed()
    integ.buf = tis.buffers()
    integ.counts[kp.C_N_FACES] = integ.buf["n_faces"]
    nv = tis.n_verts
    lengths = []
    for _ in range(steps // every):
        integ.advance(every)
        j, k = (int(x) for x in tis.junctions[e, :2])
        lengths.append((float(np.linalg.norm(tis.pos[j] - tis.pos[k])),
                        float(np.linalg.norm(tis.pos[j + nv] - tis.pos[k + nv]))))
    return integ.t1_counts()["t1_passive"], lengths


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--alpha", type=float, default=1.5)
    ap.add_argument("--beta", type=float, default=0.3)
    ap.add_argument("--nc", type=int, default=300)
    ap.add_argument("--t", type=float, default=20.0)
    ap.add_argument("--junctions", type=int, default=60)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--follow", type=int, default=0)
    ap.add_argument("--follow-seed", type=int, default=3)
    args = ap.parse_args(argv)
    tis = relaxed_tissue(args.alpha, args.beta, args.nc, args.t)
    picks = np.random.default_rng(args.seed).choice(tis.n_junctions, args.junctions, replace=False)
    costs = collapse_costs(tis, args.alpha, args.beta, picks)
    nv = tis.n_verts
    la = np.linalg.norm(tis.pos[tis.junctions[picks, 0]] - tis.pos[tis.junctions[picks, 1]], axis=1)
    lb = np.linalg.norm(tis.pos[tis.junctions[picks, 0] + nv] - tis.pos[tis.junctions[picks, 1] + nv], axis=1)
    print(f"(alpha, beta) = ({args.alpha:g}, {args.beta:g}), N_c = {args.nc}, relaxed to t = {args.t:g}; "
          f"{len(costs['both'])} junctions, median l_a {np.median(la):.3f}, l_b {np.median(lb):.3f}")
    for name, c in costs.items():
        print(f"collapse {name:6s}: collapse dw median {np.median(c[:, 0]):.4f} max {c[:, 0].max():.4f}; "
              f"swap dw median {np.median(c[:, 1]):.4f} max |dw| {np.abs(c[:, 1]).max():.4f}; "
              f"total median {np.median(c.sum(axis=1)):.4f}")
    if args.follow:
        for collapse in READINGS:
            for e in np.random.default_rng(args.follow_seed).choice(tis.n_junctions, args.follow, replace=False):
                got = follow_t1(tis, args.alpha, args.beta, int(e), collapse)
                if got is None:
                    continue
                passive, lengths = got
                print(f"collapse {collapse:6s} junction {e:4d}: {passive:3d} passive T1s within t = 0.5; (l_a, l_b): "
                      + " ".join(f"({a:.3f}, {b:.3f})" for a, b in lengths))


if __name__ == "__main__":
    main()
