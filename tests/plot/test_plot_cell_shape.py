"""Kind ``cell-shape`` (Supp. Fig. 9): drawn from the catalog columns of the cell shape by
sidedness; the points and error bars are the statistics of all the n-sided cells of a
point's shapes, recomputed here from the run files' per-cell arrays."""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli.analysis.shape import SIDEDNESS_CLASSES, SIDEDNESS_QUANTITIES
from organoid_cli.plot import PlotError, kinds
from organoid_cli.plot.cell_shape import PANELS, RANDOM_ALIGNMENT
from organoid_cli.plot.data import load_catalog
from organoid_cli.store import read_run

PLOT = kinds()["cell-shape"]


def _cells_of(path):
    cells = read_run(path)["analysis"]["shape"]["cells"]
    return {
        "n": cells["n_sides"],
        "area_ratio": cells["basal_area"] / cells["apical_area"],
        "axis_alignment": np.abs(np.sum(cells["apical_long_axis"] * cells["basal_long_axis"], axis=1)),
        "kappa_basal": cells["basal_anisometry"],
        "kappa_apical": cells["apical_anisometry"],
    }


def test_points_are_the_statistics_of_all_cells_of_a_point(plot_results, tmp_path, monkeypatch):
    from organoid_cli.plot import cell_shape

    drawn = []
    monkeypatch.setattr(cell_shape, "save", lambda fig, out: drawn.append(fig) or out)
    PLOT(plot_results, tmp_path / "fig.png", {"k_t1": 100, "points": "0.7,0.5"})
    fig = drawn[0]
    df = load_catalog(plot_results)
    rows = df[np.isclose(df["alpha"], 0.7) & np.isclose(df["beta"], 0.5) & (df["k_t1"] == 100)]
    assert len(rows) == 2  # two replicas, pooled
    per_run = [_cells_of(p) for p in rows["path"]]
    for ax, (q, _) in zip(fig.axes[:4], PANELS):
        container = ax.containers[0]  # the errorbar of the one series
        x, y = container.lines[0].get_data()
        want_mean, want_sd = [], []
        for n in SIDEDNESS_CLASSES:
            values = np.concatenate([c[q][c["n"] == n] for c in per_run])
            want_mean.append(values.mean() if values.size else np.nan)
            want_sd.append(values.std() if values.size else np.nan)
        assert np.allclose(x, SIDEDNESS_CLASSES)
        np.testing.assert_allclose(y, want_mean, rtol=1e-9, equal_nan=True)
        tops = [seg[1, 1] - seg[0, 1] for seg in container.lines[2][0].get_segments()]
        finite = np.isfinite(want_sd)
        np.testing.assert_allclose(np.asarray(tops), 2 * np.asarray(want_sd)[finite], rtol=1e-9)
    assert any(np.allclose(line.get_ydata(), RANDOM_ALIGNMENT) for line in fig.axes[1].lines)
    n_cells = sum(int(sum(np.isin(c["n"], SIDEDNESS_CLASSES))) for c in per_run)
    assert f"2 shapes, {n_cells} five- to seven-sided cells" in " ".join(t.get_text() for t in fig.legends[0].texts)


HEADER = ["run_id", "status", "n_cells", "alpha", "beta", "k_t1", "label", "nonphysical",
          *[f"n{n}" for n in SIDEDNESS_CLASSES],
          *[f"{q}_n{n}_{s}" for q in SIDEDNESS_QUANTITIES for n in SIDEDNESS_CLASSES for s in ("mean", "sd")]]


def _row(rid, a, b, counts, mean, sd):
    values = [rid, "finished", 300, a, b, 200, "branched", False, *counts]
    values += [v for _ in SIDEDNESS_QUANTITIES for _n in SIDEDNESS_CLASSES for v in (mean, sd)]
    return ",".join(str(v) for v in values)


def test_draws_from_a_catalog_csv_and_refuses_rows_of_an_older_analysis(tmp_path):
    good = tmp_path / "cat.csv"
    good.write_text("\n".join([",".join(HEADER), _row("r0", 0.7, 0.5, (30, 240, 30), 1.5, 0.2),
                               _row("r1", 0.7, 0.5, (40, 220, 40), 2.5, 0.1)]) + "\n")
    assert PLOT(good, tmp_path / "fig.png", {}).stat().st_size > 1000
    stale = tmp_path / "stale.csv"
    stale.write_text("\n".join([",".join(HEADER), _row("r0", 0.7, 0.5, (30, 240, 30), 1.5, 0.2),
                                _row("r1", 0.7, 0.5, (40, 220, 40), "", "")]) + "\n")
    with pytest.raises(PlotError, match=r"analysed by an older version: run `organoid analyze`"):
        PLOT(stale, tmp_path / "stale.png", {})
    many = tmp_path / "many.csv"
    many.write_text("\n".join([",".join(HEADER)] + [_row(f"r{i}", 0.1 * (i + 1), 0.5, (30, 240, 30), 1.5, 0.2)
                                                     for i in range(7)]) + "\n")
    with pytest.raises(PlotError, match=r"7 \(alpha, beta, k_t1\) points; select at most 6"):
        PLOT(many, tmp_path / "many.png", {})
    assert not (tmp_path / "stale.png").exists() and not (tmp_path / "many.png").exists()
