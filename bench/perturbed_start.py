"""Issue 12's "the start" hypothesis with a smooth deformation instead of per-vertex noise.

    python bench/perturbed_start.py EPS LMIN LMAX SEED -- SPEC -o OUT.h5 [--set KEY=VALUE ...]
    python bench/perturbed_start.py --junctions RUN.h5 [RUN.h5 ...]

The first form runs ``organoid run SPEC -o OUT.h5 ...`` with the initial shell deformed
radially before the pre-relaxation: apical vertex j and basal vertex j are both moved
along the direction of their midpoint from the shell centre by the factor
1 + EPS f(n_j), f a random sum of Legendre polynomials P_l(n . u) with l = LMIN..LMAX
(two random axes u and two N(0, 1) weights per l, numpy PCG64 seeded by SEED), scaled so
that max |f| = 1. EPS = 0.3 moves the shell's surface by up to 30 % of its radius, a
deformation of the whole shell rather than of single vertices (``initial.position_noise``
is that one). This is an experiment, not a spec option: the run file records the spec
without the deformation (docs/validation/t1_rules.md, second round, says which runs
used it).

The second form prints, for the first snapshot and the final shape of each run file, the
distribution of the junction length l = (l_apical + l_basal)/2 (what the passive T1
threshold dl tests) and the census of cells by number of sides.
"""
from __future__ import annotations

import sys

import h5py
import numpy as np
from scipy.special import eval_legendre


def smooth_radial_field(directions: np.ndarray, lmin: int, lmax: int, seed: int) -> np.ndarray:
    """f(n) = sum_l sum_{2 axes} w P_l(n . u), scaled to max |f| = 1, at unit vectors (V, 3)."""
    rng = np.random.Generator(np.random.PCG64(seed))
    f = np.zeros(directions.shape[0])
    for degree in range(lmin, lmax + 1):
        for _ in range(2):
            axis = rng.standard_normal(3)
            axis /= np.linalg.norm(axis)
            f += rng.standard_normal() * eval_legendre(degree, directions @ axis)
    return f / np.abs(f).max()


def deform(tissue, eps: float, lmin: int, lmax: int, seed: int) -> None:
    """Scale apical and basal vertex j about the shell centre by 1 + eps f(n_j), in place."""
    n = tissue.n_verts
    mid = 0.5 * (tissue.pos[:n] + tissue.pos[n:])
    centre = mid.mean(axis=0)
    directions = (mid - centre) / np.linalg.norm(mid - centre, axis=1)[:, None]
    scale = 1.0 + eps * smooth_radial_field(directions, lmin, lmax, seed)
    for rows in (slice(0, n), slice(n, 2 * n)):
        tissue.pos[rows] = centre + (tissue.pos[rows] - centre) * scale[:, None]


def junction_report(path: str) -> None:
    from organoid_cli.model.geometry import polygon_counts
    from organoid_cli.model.rearrange import junction_lengths
    from organoid_cli.model.tissue import Tissue

    with h5py.File(path, "r") as f:
        for key in ("snapshots/0000", "final"):
            g = f[key]
            t = Tissue.from_csr(g["apical"][()], g["basal"][()], g["cell_ptr"][()], g["cell_verts"][()])
            length = junction_lengths(t)  # l = (l_apical + l_basal)/2, what t1.length "mean" tests
            q = np.percentile(length, [0, 1, 5, 50])
            counts = polygon_counts(t.n_sides)
            sides = [counts[f"n{n}"] for n in range(4, 9)]
            print(f"{path} {key}: {length.size} junctions, l min {q[0]:.3f}, 1 % {q[1]:.3f}, 5 % {q[2]:.3f}, "
                  f"median {q[3]:.3f}; {(length < 0.15).sum()} below 0.15, {(length < 0.3).sum()} below 0.3; "
                  f"cells with 4..8 sides {sides}")


def main(argv: list[str]) -> None:
    if argv and argv[0] == "--junctions":
        for path in argv[1:]:
            junction_report(path)
        return
    eps, lmin, lmax, seed = float(argv[0]), int(argv[1]), int(argv[2]), int(argv[3])
    run_args = argv[argv.index("--") + 1:]

    import organoid_cli.simulate as simulate

    plain = simulate.initial_tissue

    def deformed(spec):
        tissue, flips = plain(spec)
        deform(tissue, eps, lmin, lmax, seed)
        return tissue, flips

    simulate.initial_tissue = deformed
    from organoid_cli.cli.app import app

    sys.argv = ["organoid", "run", *run_args]
    app()


if __name__ == "__main__":
    main(sys.argv[1:])
