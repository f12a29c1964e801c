"""Issue 12's "the start" hypothesis with a smooth deformation instead of per-vertex noise.

    python bench/perturbed_start.py EPS LMIN LMAX SEED -- SPEC -o OUT.h5 [--set KEY=VALUE ...]
    python bench/perturbed_start.py --bumps HEIGHT WIDTH COUNT -- SPEC -o OUT.h5 [--set KEY=VALUE ...]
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

The ``--bumps`` form (issue 39, "localized buds on the initial topology") instead pushes
COUNT localized outward bumps into the shell, centred on the first COUNT five-fold cells
(by cell index; a Thomson shell has 12): apical vertex j and basal vertex j are both
translated along the radial direction of their midpoint by d_j - mean(d), with
d_j = sum_b HEIGHT exp(-s_jb^2 / (2 w^2)), s_jb the great-circle distance on the
midplane sphere from bump b's centre and w = WIDTH / 2 times the mean cell spacing
sqrt(4 pi R^2 / N_c), R the midplane radius. HEIGHT is in V_cell^(1/3) (about one cell
height at 0.5-1), WIDTH the bump's full width in cell spacings (2-3 cells); removing the
mean displacement keeps the enclosed volumes to first order (the bumps go out, the rest
of the shell a little in), and the shell keeps its thickness and topology.

The last form prints, for the first snapshot (when stored) and the final shape of each
run file, the distribution of the junction length l = (l_apical + l_basal)/2 (what the
passive T1 threshold dl tests), the census of cells by number of sides, and the
percentiles of the apical and basal edge lengths with the counts below 0.05 and 0.01.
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


def radial_frame(tissue) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centre, midplane vertices relative to it (V, 3), their unit directions (V, 3)) of
    the shell: the midplane vertex j is (a_j + b_j)/2, the centre their mean."""
    n = tissue.n_verts
    mid = 0.5 * (tissue.pos[:n] + tissue.pos[n:])
    centre = mid.mean(axis=0)
    rel = mid - centre
    return centre, rel, rel / np.linalg.norm(rel, axis=1)[:, None]


def deform(tissue, eps: float, lmin: int, lmax: int, seed: int) -> None:
    """Scale apical and basal vertex j about the shell centre by 1 + eps f(n_j), in place."""
    n = tissue.n_verts
    centre, _, directions = radial_frame(tissue)
    scale = 1.0 + eps * smooth_radial_field(directions, lmin, lmax, seed)
    for rows in (slice(0, n), slice(n, 2 * n)):
        tissue.pos[rows] = centre + (tissue.pos[rows] - centre) * scale[:, None]


def bump_field(directions: np.ndarray, centres: np.ndarray, radius: float, height: float,
               width: float) -> np.ndarray:
    """Outward displacement sum_b height exp(-s^2 / (2 width^2)) at unit vectors ``directions``
    (V, 3) for bump centres ``centres`` (B, 3, unit), s the great-circle distance on the
    sphere of ``radius`` [V_cell^(1/3)]; ``width`` in the same length unit."""
    cosang = np.clip(directions @ centres.T, -1.0, 1.0)
    s = radius * np.arccos(cosang)
    return height * np.exp(-0.5 * (s / width) ** 2).sum(axis=1)


def push_bumps(tissue, height: float, width_cells: float, count: int) -> np.ndarray:
    """Translate apical and basal vertex j along its radial direction by :func:`bump_field`
    on the first ``count`` five-fold cells (sigma = width_cells / 2 cell spacings) minus
    its mean over the vertices, in place; returns the indices of the cells bumped."""
    n = tissue.n_verts
    _, rel, directions = radial_frame(tissue)
    radius = float(np.linalg.norm(rel, axis=1).mean())
    fivefold = np.flatnonzero(tissue.n_sides == 5)[:count]
    if fivefold.size < count:
        raise ValueError(f"--bumps: the shell has {fivefold.size} five-fold cells, not {count}")
    cell_dirs = np.array([rel[tissue.rings[c, :5]].mean(axis=0) for c in fivefold])
    cell_dirs /= np.linalg.norm(cell_dirs, axis=1)[:, None]
    spacing = np.sqrt(4.0 * np.pi * radius ** 2 / tissue.n_cells)
    dz = bump_field(directions, cell_dirs, radius, height, 0.5 * width_cells * spacing)
    dz -= dz.mean()
    for rows in (slice(0, n), slice(n, 2 * n)):
        tissue.pos[rows] += dz[:, None] * directions
    return fivefold


def junction_report(path: str) -> None:
    from organoid_cli.model.geometry import polygon_counts
    from organoid_cli.model.rearrange import junction_lengths
    from organoid_cli.model.tissue import Tissue

    with h5py.File(path, "r") as f:
        for key in [k for k in ("snapshots/0000", "final") if k in f]:
            g = f[key]
            t = Tissue.from_csr(g["apical"][()], g["basal"][()], g["cell_ptr"][()], g["cell_verts"][()])
            length = junction_lengths(t)  # l = (l_apical + l_basal)/2, what t1.length "mean" tests
            q = np.percentile(length, [0, 1, 5, 50])
            counts = polygon_counts(t.n_sides)
            sides = [counts[f"n{n}"] for n in range(4, 9)]
            print(f"{path} {key}: {length.size} junctions, l min {q[0]:.3f}, 1 % {q[1]:.3f}, 5 % {q[2]:.3f}, "
                  f"median {q[3]:.3f}; {(length < 0.15).sum()} below 0.15, {(length < 0.3).sum()} below 0.3; "
                  f"cells with 4..8 sides {sides}")
            n = t.n_verts
            j, k = t.junctions[:, 0], t.junctions[:, 1]
            for layer, rows in (("apical", 0), ("basal", n)):
                edge = np.linalg.norm(t.pos[j + rows] - t.pos[k + rows], axis=1)
                p5, p50, p95 = np.percentile(edge, [5, 50, 95])
                print(f"  {layer} edges: 5 % {p5:.3f}, median {p50:.3f}, 95 % {p95:.3f}; "
                      f"{(edge < 0.05).sum()} below 0.05, {(edge < 0.01).sum()} below 0.01")


def main(argv: list[str]) -> None:
    if argv and argv[0] == "--junctions":
        for path in argv[1:]:
            junction_report(path)
        return
    run_args = argv[argv.index("--") + 1:]
    if argv[0] == "--bumps":
        height, width, count = float(argv[1]), float(argv[2]), int(argv[3])

        def change(tissue):
            push_bumps(tissue, height, width, count)
    else:
        eps, lmin, lmax, seed = float(argv[0]), int(argv[1]), int(argv[2]), int(argv[3])

        def change(tissue):
            deform(tissue, eps, lmin, lmax, seed)

    import organoid_cli.simulate as simulate

    plain = simulate.initial_tissue

    def deformed(spec):
        tissue, flips = plain(spec)
        change(tissue)
        return tissue, flips

    simulate.initial_tissue = deformed
    from organoid_cli.cli.app import app

    sys.argv = ["organoid", "run", *run_args]
    app()


if __name__ == "__main__":
    main(sys.argv[1:])
