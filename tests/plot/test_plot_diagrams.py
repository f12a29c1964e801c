"""The diagram kinds (plot/phase.py, reduced_volume.py, energy_activity.py,
correlations.py, thickness.py, vesicle.py) on the small analysed results of
tests/plot_fixtures.py (N_c = 100; (alpha, beta) in {0.7, 1.2} x {0.5, 1.2}; k_T1^(0) = 0
once and 100 twice)."""
from __future__ import annotations

import shutil
from importlib import import_module

import numpy as np
import pytest

from organoid_cli.plot import FIGURE_MODULES, PlotError, kinds
from organoid_cli.plot.data import load_catalog
from organoid_cli.plot.plane import square_centers
from organoid_cli.plot.selection import mode_label
from organoid_cli.plot.style import MORPHOLOGY_COLORS, UNSTABLE

KINDS = kinds()
DIAGRAM_KINDS = {"phase-diagram", "reduced-volume", "energy-activity", "defect-correlations", "thickness",
                 "vesicle-plane", "cell-shape"}

# (kind, options) of every kind and mode, with the command the raw results lack
CASES = [
    ("phase-diagram", {"k_t1": 100}, "organoid classify"),
    ("reduced-volume", {}, "organoid analyze"),
    ("reduced-volume", {"mode": "histograms"}, "organoid analyze"),
    ("reduced-volume", {"mode": "mean", "k_t1": 100}, "organoid analyze"),
    ("reduced-volume", {"mode": "std", "k_t1": 100}, "organoid analyze"),
    ("energy-activity", {"alpha": 0.7, "beta": 0.5}, "organoid analyze"),
    ("defect-correlations", {"k_t1": 100, "points": "0.7,0.5;1.2,1.2"}, "organoid analyze"),
    ("thickness", {"mode": "portrait", "alpha": 0.7, "beta": 0.5, "k_t1": 0}, "organoid analyze"),
    ("thickness", {"mode": "delta-map", "k_t1": 100}, "organoid analyze"),
    ("thickness", {"mode": "collapse", "k_t1": 100}, "organoid analyze"),
    ("thickness", {"mode": "fits", "k_t1": 100}, "organoid analyze"),
    ("vesicle-plane", {}, "organoid analyze"),
    ("cell-shape", {"k_t1": 100}, "organoid analyze"),  # the values: test_plot_cell_shape.py
]
IDS = [f"{k}-{o.get('mode', 'default')}" for k, o, _ in CASES]


def check_png(path, min_side=250):
    from PIL import Image

    with Image.open(path) as im:
        assert im.format == "PNG"
        w, h = im.size
        pixels = np.asarray(im.convert("RGB"))
    assert w >= min_side and h >= min_side, (w, h)
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 20  # not blank


@pytest.fixture
def figures(monkeypatch):
    """The figures the kinds draw (captured at save, in every figure module)."""
    from organoid_cli.plot import style

    captured = []
    real_save = style.save

    def save(fig, out, *a, **kw):
        captured.append(fig)
        return real_save(fig, out, *a, **kw)

    for name in FIGURE_MODULES:
        module = import_module(f"organoid_cli.plot.{name}")
        if getattr(module, "save", None) is real_save:
            monkeypatch.setattr(module, "save", save)
    return captured


def test_kinds_registered():
    # growth: test_plot_growth.py; size-series: test_plot_size_series.py; sequence: test_plot_sequence.py
    assert set(KINDS) == DIAGRAM_KINDS | {"shape", "gallery", "movie", "growth", "size-series", "sequence"}
    for fn in KINDS.values():
        assert fn.__doc__ and fn.__doc__.strip().splitlines()[0]


@pytest.mark.parametrize("kind,options,_cmd", CASES, ids=IDS)
def test_renders_png(plot_results, tmp_path, figures, kind, options, _cmd):
    out = tmp_path / "fig.png"
    assert KINDS[kind](plot_results, out, dict(options)) == out
    check_png(out)
    check = CHECKS.get(f"{kind}-{options.get('mode', 'default')}")
    if check is not None:
        check(plot_results, figures[-1])


@pytest.mark.parametrize("kind,options,cmd", CASES, ids=IDS)
def test_raw_results_name_the_command(plot_results_raw, tmp_path, kind, options, cmd):
    out = tmp_path / "fig.png"
    with pytest.raises(PlotError, match=cmd):
        KINDS[kind](plot_results_raw, out, dict(options))
    assert not out.exists() and not list(tmp_path.iterdir())


def test_energy_without_analysis_when_nonphysical_kept(plot_results_raw, tmp_path):
    """Final energies come from the trace: only the non-physical filter needs the analysis."""
    out = KINDS["energy-activity"](plot_results_raw, tmp_path / "e.png",
                                   {"alpha": 1.2, "beta": 1.2, "include_nonphysical": "true"})
    check_png(out)


# ------------------------------------------------------------------------ options


@pytest.mark.parametrize("kind,options,message", [
    ("phase-diagram", {"k_t1": 100, "colour": "x"}, r"unknown option 'colour'; allowed: .*hatch_above"),
    ("phase-diagram", {"k_t1": 50}, r"no runs with k_t1 = 50; the data has k_t1 in \{0, 100\}"),
    ("phase-diagram", {"k_t1": "fast"}, r"k_t1='fast' is not a number"),
    ("phase-diagram", {}, r"several k_t1 values \(0, 100\).*--set k_t1="),
    ("phase-diagram", {"k_t1": 100, "thumbnails": "0.3,0.3"}, r"thumbnail \(0.3, 0.3\): no run"),
    ("phase-diagram", {"k_t1": 100, "thumbnails": "0.7"}, r"expected 'alpha,beta"),
    ("phase-diagram", {"k_t1": 100, "include_nonphysical": "maybe"}, r"must be true or false"),
    ("reduced-volume", {"mode": "violin"}, r"choose one of scatter, histograms, mean, std"),
    ("reduced-volume", {"mode": "scatter", "bins": 5}, r"mode=scatter: unknown option 'bins'"),
    ("reduced-volume", {"mode": "histograms", "bins": 0}, r"bins=0 must be an integer >= 1"),
    ("reduced-volume", {"mode": "histograms", "k_t1": 0}, r"no \(alpha, beta, k_t1\) point with at least 2 runs"),
    ("reduced-volume", {"mode": "mean"}, r"several k_t1 values"),
    ("energy-activity", {}, r"several \(alpha, beta\) points \(0.7,0.5; 0.7,1.2; 1.2,0.5; 1.2,1.2\)"),
    ("energy-activity", {"alpha": 0.7, "beta": 0.9}, r"no runs with beta = 0.9; the data has beta in \{0.5, 1.2\}"),
    ("defect-correlations", {"points": "0.7,0.5;0.1,0.1"}, r"no runs at \(alpha, beta\) = \(0.1, 0.1\)"),
    ("thickness", {"mode": "collapse", "run": "abc"}, r"mode=collapse: unknown option 'run'"),
    ("thickness", {"mode": "portrait", "k_t1": 100}, r"runs match .*--set run=RUN_ID"),
    ("thickness", {"mode": "portrait", "run": "zzzz"}, r"no finished run with id 'zzzz'"),
    ("thickness", {"mode": "collapse", "k_t1": 100, "tension_max": 1.0}, r"no shapes with alpha \+ beta < 1"),
    ("thickness", {"mode": "fits"}, r"several k_t1 values"),
])
def test_option_errors(plot_results, tmp_path, kind, options, message):
    out = tmp_path / "fig.png"
    with pytest.raises(PlotError, match=message):
        KINDS[kind](plot_results, out, options)
    assert not out.exists()


def test_bad_output_suffix(plot_results, tmp_path):
    with pytest.raises(PlotError, match="output must end in"):
        KINDS["phase-diagram"](plot_results, tmp_path / "fig.jpg", {"k_t1": 0})


# ------------------------------------------------------------------------ phase diagram


@pytest.fixture
def relabelled(plot_results, tmp_path):
    """A copy of the results with hand-set labels at k_T1^(0) = 100 (two replicas each):
    (0.7, 0.5) budded x2, (1.2, 0.5) non-physical x2, (0.7, 1.2) hybrid + stomatocyte
    (a tie: goes to stomatocyte, before hybrid in MORPHOLOGY_COLORS), (1.2, 1.2) branched x2."""
    import h5py

    from organoid_cli.plot.data import load_catalog

    res = tmp_path / "res"
    shutil.copytree(plot_results, res)
    wanted = {(0.7, 0.5): ["budded", "budded"], (1.2, 0.5): ["non-physical", "non-physical"],
              (0.7, 1.2): ["hybrid", "stomatocyte"], (1.2, 1.2): ["branched", "branched"]}
    df = load_catalog(res, include_nonphysical=True)
    df = df[df["k_t1"] == 100].sort_values("replica")
    for (a, b), labels in wanted.items():
        rows = df[np.isclose(df["alpha"], a) & np.isclose(df["beta"], b)]
        assert len(rows) == 2
        for path, label in zip(rows["path"], labels):
            with h5py.File(path, "r+") as f:
                f["analysis/classification"].attrs["label"] = label
    return res


def _phase_collections(fig):
    ax = fig.axes[0]
    return {c.get_gid()[len("phase:"):]: c for c in ax.collections if (c.get_gid() or "").startswith("phase:")}


def test_phase_colours_match_labels(relabelled, tmp_path, figures):
    from matplotlib.colors import to_rgba

    KINDS["phase-diagram"](relabelled, tmp_path / "p.png", {"k_t1": 100})
    colls = _phase_collections(figures[-1])
    expected = {"budded": [(0.7, 0.5)], "non-physical": [(1.2, 0.5)], "stomatocyte": [(0.7, 1.2)],
                "branched": [(1.2, 1.2)]}
    assert set(colls) == set(expected)
    for label, points in expected.items():
        coll = colls[label]
        face = coll.get_facecolors()
        assert np.allclose(face, to_rgba(MORPHOLOGY_COLORS[label])), label
        # compared as (alpha, beta) pairs, not column by column
        assert sorted(map(tuple, np.round(square_centers(coll), 9))) == sorted(points)
    legend = figures[-1].axes[0].get_legend()
    text = " ".join(t.get_text() for t in legend.get_texts()) + legend.get_title().get_text()
    assert "most frequent label" in text and "non-physical (1)" in text
    check_png(tmp_path / "p.png")


def test_phase_diagram_without_nonphysical(relabelled, tmp_path, figures):
    KINDS["phase-diagram"](relabelled, tmp_path / "p.png", {"k_t1": 100, "include_nonphysical": False})
    colls = _phase_collections(figures[-1])
    assert "non-physical" not in colls and set(colls) == {"budded", "stomatocyte", "branched"}


def test_phase_diagram_hatch_and_thumbnails(plot_results, tmp_path, figures):
    from matplotlib.patches import Polygon

    KINDS["phase-diagram"](plot_results, tmp_path / "a.png", {"k_t1": 0, "hatch_above": 2.0,
                                                              "thumbnails": "0.7,0.5;1.2,1.2"})
    fig = figures[-1]
    hatched = [p for p in fig.axes[0].patches if isinstance(p, Polygon) and p.get_hatch()]
    assert len(hatched) == 1 and np.allclose(hatched[0].get_xy()[[0, 2]].sum(axis=1), 2.0)
    assert len(fig.axes[1].child_axes) == 2  # the two thumbnails under the diagram
    assert [t.get_text() for t in fig.axes[0].texts] == ["1", "2"]  # their numbers on it
    check_png(tmp_path / "a.png")
    whole = [len(inset.collections[0].get_paths()) for inset in fig.axes[1].child_axes]
    KINDS["phase-diagram"](plot_results, tmp_path / "b.png", {"k_t1": 0, "thumbnails": "0.7,0.5;1.2,1.2",
                                                              "thumbnail_cut": "auto"})
    cut = [len(inset.collections[0].get_paths()) for inset in figures[-1].axes[1].child_axes]
    import matplotlib.pyplot as plt

    from organoid_cli.plot.render import draw_shape_thumbnail

    expected = []
    for cut_mode in ("none", "auto"):  # the same run, drawn alone
        f, a = plt.subplots()
        pick = load_catalog(plot_results)
        pick = pick[np.isclose(pick["alpha"], 0.7) & np.isclose(pick["beta"], 0.5) & (pick["k_t1"] == 0)]
        draw_shape_thumbnail(a, pick["path"].iloc[0], cut=cut_mode)
        expected.append(len(a.collections[0].get_paths()))
        plt.close(f)
    assert (whole[0], cut[0]) == tuple(expected) and expected[0] != expected[1]
    with pytest.raises(PlotError, match="thumbnail_cut='w'; choose one of none, x, y, z, auto"):
        KINDS["phase-diagram"](plot_results, tmp_path / "c.png", {"k_t1": 0, "thumbnails": "0.7,0.5",
                                                                  "thumbnail_cut": "w"})


def test_portrait_from_run_file_and_id(plot_results, tmp_path):
    from organoid_cli.plot.data import load_catalog

    row = load_catalog(plot_results).iloc[0]
    pdf = KINDS["thickness"](row["path"], tmp_path / "a.pdf", {})
    assert pdf.read_bytes()[:4] == b"%PDF"
    check_png(KINDS["thickness"](plot_results, tmp_path / "b.png", {"mode": "portrait", "run": row["run_id"][:8]}))
    with pytest.raises(PlotError, match="PATH is a run file"):
        KINDS["thickness"](row["path"], tmp_path / "c.png", {"run": "x"})


def test_mode_label_ties():
    assert mode_label(["budded", "spherical", "budded"]) == "budded"
    assert mode_label(["non-physical", "branched"]) == "branched"
    assert mode_label(["hybrid", "stomatocyte"]) == "stomatocyte"
    assert mode_label([None, float("nan")]) is None


# ------------------------------------------------------------------------ numbers drawn
# (run inside test_renders_png on the figure it captured)


def _catalog(results):
    from organoid_cli.plot.data import load_catalog

    return load_catalog(results)


def check_energy(results, fig):
    """The points are the mean and the error bars twice the s.d. over replicas at each k."""
    df = _catalog(results)
    df = df[np.isclose(df["alpha"], 0.7) & np.isclose(df["beta"], 0.5)]
    stats = df.groupby("k_t1")["energy"].agg(["mean", "std"]).fillna(0.0)
    ax = fig.axes[0]
    line = ax.lines[0]
    assert np.allclose(line.get_xdata(), stats.index.to_numpy())
    assert np.allclose(line.get_ydata(), stats["mean"].to_numpy())
    segments = ax.collections[0].get_segments()  # the error bars
    assert np.allclose([seg[1, 1] - seg[0, 1] for seg in segments], 2 * stats["std"].to_numpy())


def check_mean_map(results, fig):
    df = _catalog(results)
    mean = df[df["k_t1"] == 100].groupby(["alpha", "beta"])["shape_reduced_volume"].mean()
    coll = next(c for c in fig.axes[0].collections if c.get_array() is not None)
    got = {(round(a, 6), round(b, 6)): v for (a, b), v in zip(square_centers(coll), coll.get_array())}
    assert got == pytest.approx({(round(a, 6), round(b, 6)): v for (a, b), v in mean.items()})


def check_delta_map(results, fig):
    coll = next(c for c in fig.axes[0].collections if c.get_array() is not None)
    assert coll.norm.vcenter == 0.0 and coll.norm.vmin == pytest.approx(-coll.norm.vmax)
    assert len(coll.get_array()) == 4


def check_collapse(results, fig):
    """Only alpha + beta < 1.9: (0.7, 0.5), (1.2, 0.5) at k = 100, 2 replicas of 100
    cells; the rescaled points are ((lambda1 + (a - b) lambda2) c, h - n_flat(a + b))."""
    from organoid_cli.analysis.theory import flat_height, slope_line
    from organoid_cli.store import read_run

    left, right = fig.axes[:2]
    assert len(left.collections[0].get_offsets()) == 400
    df = _catalog(results)
    row = df[(df["k_t1"] == 100) & np.isclose(df["alpha"], 0.7) & np.isclose(df["beta"], 0.5)].iloc[0]
    cells = read_run(row["path"])["analysis"]["shape"]["cells"]
    x = slope_line(0.7, 0.5) * cells["curvature"]
    y = cells["height"] - flat_height(1.2)
    got = {(round(a, 9), round(b, 9)) for a, b in right.collections[0].get_offsets()}
    assert all((round(a, 9), round(b, 9)) in got for a, b in zip(x, y))
    # the text box gives the fit of the rescaled points of all 400 cells
    from organoid_cli.analysis.theory import collapse_statistics

    pts = np.asarray(right.collections[0].get_offsets())
    st = collapse_statistics(pts[:, 0], pts[:, 1])
    text = next(t.get_text() for t in right.texts if t.get_text().startswith("all"))
    assert text.startswith(f"all (400 cells): y = {st['slope']:.3f} x {st['offset']:+.3f}, "
                           f"r = {st['correlation']:.2f}, rms {st['rms']:.3f}")


def check_scatter(results, fig):
    """One theory line for N_c = 100 and every shape drawn."""
    ax = fig.axes[0]
    theory = [line for line in ax.lines if line.get_label().startswith("Eq. (2)")]
    assert len(theory) == 1 and "N_c$ = 100" in theory[0].get_label()
    assert sum(len(c.get_offsets()) for c in ax.collections) == len(_catalog(results))


def check_correlations(results, fig):
    """One panel per selected point, each with g5, g7 and their s.d. bands."""
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == 2  # the two points of option 'points'
    assert all(len(ax.lines) == 2 and len(ax.collections) == 2 for ax in visible)


def _at(df, a, b, k=None):
    """Rows of ``df`` at (alpha, beta) (and k_T1^(0) when given)."""
    sel = np.isclose(df["alpha"], a) & np.isclose(df["beta"], b)
    return df[sel & (df["k_t1"] == k)] if k is not None else df[sel]


def _title_numbers(ax):
    """The numbers after '= ' in a panel title, as floats ('alpha = 0.7, ...' -> [0.7, ...])."""
    import re

    return [float(x) for x in re.findall(r"= ([-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)", ax.get_title())]


def _line_fit(c, h):
    """(n, k) of the least-squares line h = n + k c (numpy polyfit, not the package's fit)."""
    k, n = np.polyfit(np.asarray(c, float), np.asarray(h, float), 1)
    return n, k


def check_phase(results, fig):
    """One square per (alpha, beta) point at k = 100 (non-physical runs kept, the default),
    coloured with the MORPHOLOGY_COLORS colour of the point's most frequent label over its
    replicas (ties: a physical label, then MORPHOLOGY_COLORS order), recounted here."""
    from collections import Counter

    from matplotlib.colors import to_rgba

    df = load_catalog(results, include_nonphysical=True)
    df = df[df["k_t1"] == 100]
    order = list(MORPHOLOGY_COLORS)
    expected = {}
    for (a, b), g in df.groupby(["alpha", "beta"]):
        counts = Counter(g["label"].dropna())
        top = [lab for lab, n in counts.items() if n == max(counts.values())]
        top = [lab for lab in top if lab not in ("non-physical", UNSTABLE)] or top
        expected[(round(a, 6), round(b, 6))] = min(top, key=order.index)
    got = {}
    for label, coll in _phase_collections(fig).items():
        faces = np.broadcast_to(coll.get_facecolors(), (len(coll.get_paths()), 4))
        for (a, b), face in zip(square_centers(coll), faces):
            assert (round(a, 6), round(b, 6)) not in got  # one square per point
            assert np.allclose(face, to_rgba(MORPHOLOGY_COLORS[expected[(round(a, 6), round(b, 6))]]))
            got[(round(a, 6), round(b, 6))] = label
    assert got == expected


def check_histograms(results, fig):
    """One panel per point with at least 2 runs (the four points at k = 100); in each, the
    (stacked) bar heights per bin are np.histogram of the point's v over the drawn bin
    edges, so they add up to its number of runs, and the dashed line is at the mean v."""
    df = _catalog(results)
    sizes = df.groupby(["alpha", "beta", "k_t1"]).size()
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == int((sizes >= 2).sum()) == 4
    seen = set()
    for ax in visible:
        a, b, k = _title_numbers(ax)[:3]
        v = _at(df, a, b, k)["shape_reduced_volume"].to_numpy(float)
        heights = {}  # left edge -> stacked height (the labels' bars share the bins)
        for p in ax.patches:
            heights[round(p.get_x(), 12)] = heights.get(round(p.get_x(), 12), 0.0) + p.get_height()
        lefts = sorted(heights)
        edges = np.array(lefts + [max(p.get_x() + p.get_width() for p in ax.patches)])
        edges[[0, -1]] += [-1e-12, 1e-12]  # x + width of the last bar is v.max() only to rounding
        assert np.allclose([heights[x] for x in lefts], np.histogram(v, bins=edges)[0])
        assert sum(heights.values()) == pytest.approx(len(v)) and len(v) == sizes[(a, b, k)]
        assert np.allclose(ax.lines[0].get_xdata(), v.mean())  # the dashed mean
        seen.add((a, b, k))
    assert len(seen) == 4


def check_std_map(results, fig):
    """The coloured squares at k = 100 carry the sample standard deviation (ddof = 1, as
    the code's std(ddof=1)) of shape_reduced_volume over each point's physical runs."""
    df = _catalog(results)
    df = df[df["k_t1"] == 100]
    std = {(round(a, 6), round(b, 6)): float(np.std(g["shape_reduced_volume"].to_numpy(float), ddof=1))
           for (a, b), g in df.groupby(["alpha", "beta"]) if len(g) >= 2}
    coll = next(c for c in fig.axes[0].collections if c.get_array() is not None)
    got = {(round(a, 6), round(b, 6)): v for (a, b), v in zip(square_centers(coll), coll.get_array())}
    assert len(std) == 4 and got == pytest.approx(std)


def check_portrait(results, fig):
    """One mark per cell of the run (0.7, 0.5, k = 0) at (curvature, height) of its
    /analysis/shape/cells, coloured by height, and the dashed line h = n + k c with (n, k)
    the least-squares fit recomputed here, over the range of c."""
    from organoid_cli.store import read_run

    path = _at(_catalog(results), 0.7, 0.5, 0)["path"].item()
    cells = read_run(path)["analysis"]["shape"]["cells"]
    c, h = cells["curvature"].astype(float), cells["height"].astype(float)
    ax = fig.axes[0]
    (sc,) = ax.collections
    assert len(sc.get_offsets()) == len(c) == 100
    assert np.allclose(sc.get_offsets(), np.column_stack([c, h]))
    assert np.allclose(sc.get_array(), h)
    n, k = _line_fit(c, h)
    (line,) = ax.lines
    x, y = line.get_xdata(), line.get_ydata()
    assert np.allclose([x.min(), x.max()], [c.min(), c.max()])
    assert np.allclose(y, n + k * x)


def check_fits(results, fig):
    """At k = 100: left, one point per shape at (alpha + beta, n); right, at (alpha - beta, k),
    (n, k) the least-squares fit of the run's cells recomputed here (and equal to the
    catalog's fit_n, fit_k); filled for alpha + beta < 1.9, hollow otherwise.  The theory
    lines are n = 2^(1/3)/3^(1/6) (alpha+beta)^(2/3) and k = -0.06 + 0.45 (alpha - beta)."""
    from organoid_cli.store import read_run

    df = _catalog(results)
    df = df[df["k_t1"] == 100]
    left, right = fig.axes[:2]
    for inside in (True, False):
        rows = df[((df["alpha"] + df["beta"]) < 1.9 - 1e-9) == inside]
        fits = []
        for p in rows["path"]:
            cells = read_run(p)["analysis"]["shape"]["cells"]
            fits.append(_line_fit(cells["curvature"], cells["height"]))
        fits = np.array(fits).reshape(-1, 2)
        assert np.allclose(fits, rows[["fit_n", "fit_k"]].to_numpy(float))
        s, d = (rows["alpha"] + rows["beta"]).to_numpy(), (rows["alpha"] - rows["beta"]).to_numpy()
        for ax, want in ((left, np.column_stack([s, fits[:, 0]])), (right, np.column_stack([d, fits[:, 1]]))):
            got = np.asarray(ax.collections[0 if inside else 1].get_offsets(), float)
            assert got.shape == want.shape  # the same points, as (x, y) pairs:
            assert np.allclose(got[np.lexsort(got.T[::-1])], want[np.lexsort(want.T[::-1])])
    assert sum(len(c.get_offsets()) for c in left.collections) == len(df) == 8
    n_line, k_line = left.lines[0], right.lines[0]
    assert np.allclose(n_line.get_ydata(), 2 ** (1 / 3) / 3 ** (1 / 6) * n_line.get_xdata() ** (2 / 3))
    assert np.allclose(k_line.get_ydata(), -0.06 + 0.45 * k_line.get_xdata())


def check_vesicle(results, fig):
    """One panel per k_T1^(0) (0 and 100), each with one point per physical run at that k
    at (v, c0), v = shape_reduced_volume and c0 = 2 (alpha + beta)^(1/3) (alpha - beta),
    coloured with the MORPHOLOGY_COLORS colour of the run's label."""
    from matplotlib.colors import to_rgba

    df = _catalog(results)
    panels = [ax for ax in fig.axes if ax.collections]
    assert [_title_numbers(ax)[0] for ax in panels] == [0.0, 100.0]
    for ax in panels:
        k = _title_numbers(ax)[0]
        rows = df[df["k_t1"] == k]
        c0 = 2.0 * (rows["alpha"] + rows["beta"]) ** (1.0 / 3.0) * (rows["alpha"] - rows["beta"])
        want = sorted((round(v, 9), round(c, 9), lab) for v, c, lab in zip(rows["shape_reduced_volume"], c0,
                                                                            rows["label"]))
        got = []
        for coll in ax.collections:
            xy = coll.get_offsets()
            faces = np.broadcast_to(coll.get_facecolors(), (len(xy), 4))
            for (v, c), face in zip(xy, faces):
                lab = next(lab for lab, col in MORPHOLOGY_COLORS.items() if np.allclose(face[:3], to_rgba(col)[:3]))
                got.append((round(v, 9), round(c, 9), lab))
        assert sorted(got) == want and len(want) == (4 if k == 0 else 8)


CHECKS = {"energy-activity-default": check_energy, "reduced-volume-mean": check_mean_map,
          "thickness-delta-map": check_delta_map, "thickness-collapse": check_collapse,
          "reduced-volume-default": check_scatter, "defect-correlations-default": check_correlations,
          "phase-diagram-default": check_phase, "reduced-volume-histograms": check_histograms,
          "reduced-volume-std": check_std_map, "thickness-portrait": check_portrait, "thickness-fits": check_fits,
          "vesicle-plane-default": check_vesicle}


@pytest.fixture(scope="module")
def with_unstable(tmp_path_factory):
    """Two points at k_T1 = 0: (0.7, 0.5) finished and analysed, (1.2, 0.5) stopped as
    unstable by a time step far too large for it."""
    from organoid_cli.campaign import sweep as sw
    from organoid_cli.campaign.sweepspec import SweepSpec
    from plot_fixtures import ROOT, SWEEP, analyse_results

    spec = {**SWEEP, "name": "unstable", "axes": {"model.alpha": [0.7, 1.2], "model.beta": [0.5]},
            "replicas": 1, "constraints": [],
            "set": {**SWEEP["set"], "activity.profile": "none", "activity.k_t1": 0.0},
            "overrides": [{"when": "model.alpha > 1", "set": {"protocol.dt": 0.05}}]}
    out = tmp_path_factory.mktemp("unstable") / "res"
    report = sw.run_sweep(sw.plan_sweep(SweepSpec.model_validate(spec), ROOT, out), jobs=1)
    assert [o.planned.run.point["model.alpha"] for o in report.failures] == [1.2]
    return analyse_results(out)


def test_phase_diagram_shows_unstable_runs(with_unstable, tmp_path, figures):
    import pandas as pd

    cat = pd.read_csv(with_unstable / "catalog.csv")
    assert sorted(cat["status"]) == ["finished", "unstable"]
    KINDS["phase-diagram"](with_unstable, tmp_path / "p.png", {})
    colls = _phase_collections(figures[-1])
    assert set(colls) == {UNSTABLE, cat.loc[cat["status"] == "finished", "label"].item()}
    assert np.allclose(square_centers(colls[UNSTABLE]), [[1.2, 0.5]])
    assert colls[UNSTABLE].get_hatch() == "xxx"
    legend = [t.get_text() for t in figures[-1].axes[0].get_legend().get_texts()]
    assert "unstable run (no shape) (1)" in legend
    KINDS["phase-diagram"](with_unstable, tmp_path / "q.png", {"unstable": False})
    assert set(_phase_collections(figures[-1])) == {cat.loc[cat["status"] == "finished", "label"].item()}
    with pytest.raises(PlotError, match=r"thumbnail \(1.2, 0.5\): the runs at this point stopped as unstable"):
        KINDS["phase-diagram"](with_unstable, tmp_path / "r.png", {"thumbnails": "1.2,0.5"})
    assert not (tmp_path / "r.png").exists()
