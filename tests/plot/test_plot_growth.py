"""Kind ``growth`` (plot/growth.py: reduced volume against N_c of growing runs, Fig. 4a)
and the ``movie`` of a growing run, on the tiny growing sweep of the session fixture
``growing_results`` (tests/plot_fixtures.py, GROWING: (alpha, beta) in {(1.2, 1.2),
(0.7, 0.5)} x 2 replicas, N_c = 50 (rescaled lumen 0.943), tau_d = 10, tau_g = 0.2, t_max
= 1.5 (about 7 onsets per run, so the runs reach different cell counts at different
times), trace every 0.05, snapshots every 0.5)."""
from __future__ import annotations

from importlib import import_module
from pathlib import Path

import numpy as np
import pytest
from plot_fixtures import GROWING, run_sweep

from organoid_cli.plot import PlotError, kinds
from organoid_cli.store import read_run

KINDS = kinds()


@pytest.fixture
def figures(monkeypatch):
    """The figures the growth kind draws (captured at save)."""
    module = import_module("organoid_cli.plot.growth")
    captured = []
    real_save = module.save

    def save(fig, out, *a, **kw):
        captured.append(fig)
        return real_save(fig, out, *a, **kw)

    monkeypatch.setattr(module, "save", save)
    return captured


def expected_curves(results: Path) -> dict:
    """(alpha, beta) -> {N_c: [reduced volume of each replica]}, recomputed from the run
    files: each run's last main-phase trace row at each cell count."""
    out: dict = {}
    for f in sorted((results / "runs").glob("*.h5")):
        run = read_run(f)
        m, tr = run["spec"]["model"], run["trace"]
        last = {}
        for phase, n, v in zip(tr["phase"], tr["n_cells"], tr["reduced_volume"]):
            if phase == 1:
                last[int(n)] = float(v)
        per = out.setdefault((m["alpha"], m["beta"]), {})
        for n, v in last.items():
            per.setdefault(n, []).append(v)
    return out


def test_the_runs_grow(growing_results):
    finals = [read_run(f)["trace"]["n_cells"][-1] for f in (growing_results / "runs").glob("*.h5")]
    assert len(finals) == 4 and all(n > 50 for n in finals)


def test_growth_curves_are_the_replica_means_at_each_cell_count(growing_results, tmp_path, figures):
    out = tmp_path / "g.png"
    assert KINDS["growth"](growing_results, out, {}) == out
    assert out.stat().st_size > 5000
    (fig,) = figures
    ax = fig.axes[0]
    want = expected_curves(growing_results)
    lines = ax.get_lines()
    assert len(lines) == 2
    bands = ax.collections
    assert len(bands) == 2
    seen = set()
    for line, band in zip(lines, bands):
        text = line.get_label()
        (a, b), = [p for p in want if f"$\\alpha$ = {p[0]:g}, $\\beta$ = {p[1]:g}" in text]
        seen.add((a, b))
        assert "(2 runs)" in text
        per = want[(a, b)]
        counts = sorted(per)
        np.testing.assert_array_equal(line.get_xdata(), counts)
        np.testing.assert_allclose(line.get_ydata(), [np.mean(per[n]) for n in counts], rtol=1e-12)
        assert counts[0] == 50 and counts[-1] > 50
        # the +-1 s.d. band where both replicas have the count: its vertices span mean -+ s.d.
        both = [n for n in counts if len(per[n]) == 2]
        assert both
        verts = np.concatenate([p.vertices for p in band.get_paths()])
        for n in both:
            sd = np.std(per[n], ddof=1)
            at = verts[np.isclose(verts[:, 0], n)]
            np.testing.assert_allclose([at[:, 1].min(), at[:, 1].max()],
                                       [np.mean(per[n]) - sd, np.mean(per[n]) + sd], rtol=1e-9, atol=1e-12)
    assert seen == set(want)


def test_the_catalog_carries_v_by_n_cells_and_draws_the_same_curves(growing_results, tmp_path, figures):
    """catalog.build_catalog writes each growing run's v(N_c) profile; the growth figure
    drawn from the catalog CSV alone has the curves of the one drawn from the run files."""
    from organoid_cli.campaign.catalog import GROWTH_COLUMN, build_catalog, parse_profile

    files = sorted((growing_results / "runs").glob("*.h5"))
    df = build_catalog(files, root=growing_results, named_by_id=True)
    for f, cell in zip(files, df.set_index("run_id").loc[[f.stem for f in files], GROWTH_COLUMN]):
        tr = read_run(f)["trace"]
        want = {int(n): float(v) for p, n, v in zip(tr["phase"], tr["n_cells"], tr["reduced_volume"]) if p == 1}
        profile = parse_profile(cell)
        got = {c: profile[c] for c in range(profile.size) if np.isfinite(profile[c])}
        assert set(got) == set(want) and all(abs(got[c] - want[c]) <= 1e-5 * abs(want[c]) for c in want)
    csv = tmp_path / "catalog.csv"
    df.to_csv(csv, index=False)
    KINDS["growth"](growing_results, tmp_path / "files.png", {})
    KINDS["growth"](csv, tmp_path / "csv.png", {})
    a, b = (fig.axes[0].get_lines() for fig in figures)
    assert [line.get_label() for line in a] == [line.get_label() for line in b]
    for la, lb in zip(a, b):
        np.testing.assert_array_equal(la.get_xdata(), lb.get_xdata())
        np.testing.assert_allclose(la.get_ydata(), lb.get_ydata(), rtol=1e-5)


def test_growth_selects_a_point(growing_results, tmp_path, figures):
    KINDS["growth"](growing_results, tmp_path / "one.png", {"alpha": "0.7", "beta": "0.5"})
    assert len(figures[0].axes[0].get_lines()) == 1
    with pytest.raises(PlotError, match="growth: unknown option 'bins'"):
        KINDS["growth"](growing_results, tmp_path / "x.png", {"bins": "3"})


def test_growth_refuses_results_without_growing_runs(tmp_path):
    still = {**GROWING, "name": "still", "replicas": 1,
             "set": {**GROWING["set"], "name": "still", "growth.enabled": False, "protocol.t_max": 0.2},
             "axes": {"model.alpha": [1.2]}}
    results = run_sweep(still, tmp_path / "still")
    with pytest.raises(PlotError) as err:
        KINDS["growth"](results, tmp_path / "g.png", {})
    assert str(err.value).startswith("growth: no growing runs in ") and "\n" not in str(err.value)
    assert not (tmp_path / "g.png").exists()


def test_movie_of_a_growing_run_has_one_frame_per_snapshot(growing_results, tmp_path):
    """Snapshots of different cell counts: one frame each, the canvas fixed, the frame's N_c
    in the title."""
    from PIL import Image, ImageSequence

    import organoid_cli.plot.movie as movie

    run_file = sorted((growing_results / "runs").glob("*.h5"))[0]
    snaps = read_run(run_file)["snapshots"]
    counts = [len(s["cell_ptr"]) - 1 for s in snaps]
    assert len(snaps) == 5 and counts[0] == 50 and len(set(counts)) > 1  # t = -0.1, 0, 0.5, 1, 1.5
    titles = []
    real = movie.run_title
    out = tmp_path / "m.gif"
    try:
        movie.run_title = lambda run, **kw: titles.append(kw["n_cells"]) or real(run, **kw)
        KINDS["movie"](run_file, out, {"fps": "5"})
    finally:
        movie.run_title = real
    assert titles == counts
    with Image.open(out) as im:
        frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]
    assert len(frames) == len(snaps)
    assert all(f.shape == frames[0].shape for f in frames)
    assert not np.array_equal(frames[0], frames[-1])
