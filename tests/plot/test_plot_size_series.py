"""organoid plot size-series CATALOG.csv (Supp. Fig. 3): the morphology and v of
(alpha, beta) pairs at several cell numbers, from a hand-made catalog."""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli.plot import PlotError, kinds
from organoid_cli.plot.size_series import size_table

HEADER = "run_id,status,index,n_cells,alpha,beta,k_t1,dt,energy,shape_reduced_volume,label,self_overlap,nonphysical"


@pytest.fixture
def series(tmp_path):
    """(0.7, 0.5) at N_c = 100 (branched, branched, budded) and 300 (branched, an
    unstable run, a self-overlapping branched shape); (1.2, 1.2) spherical at both."""
    rows = [
        "a0,finished,0,100,0.7,0.5,200,0.0001,300,0.60,branched,False,False",
        "a1,finished,1,100,0.7,0.5,200,0.0001,301,0.62,branched,False,False",
        "a2,finished,2,100,0.7,0.5,200,0.0001,302,0.70,budded,False,False",
        "a3,finished,3,300,0.7,0.5,200,0.0001,900,0.59,branched,False,False",
        "a4,unstable,4,300,0.7,0.5,200,0.0001,,,,,",
        "a5,finished,5,300,0.7,0.5,200,0.0001,905,0.50,branched,True,False",
        "s0,finished,6,100,1.2,1.2,200,0.0001,400,0.99,spherical,False,False",
        "s1,finished,7,300,1.2,1.2,200,0.0001,950,0.994,spherical,False,False",
    ]
    path = tmp_path / "suppfig3.csv"
    path.write_text("\n".join([HEADER, *rows]) + "\n")
    return path


def _table(path, include_nonphysical=False):
    from organoid_cli.plot.data import load_catalog
    from organoid_cli.plot.selection import with_keys

    df = with_keys(load_catalog(path, include_nonphysical=True, statuses=("finished", "unstable")))
    df.loc[df["status"] == "unstable", "label"] = "unstable"
    return {(r["alpha"], r["beta"], r["n_cells"]): r for r in size_table(df, include_nonphysical)}


def test_each_point_has_its_most_frequent_label_and_the_mean_v_of_its_physical_runs(series):
    t = _table(series)
    a100, a300 = t[(0.7, 0.5, 100)], t[(0.7, 0.5, 300)]
    assert (a100["label"], a100["with_label"], a100["runs"]) == ("branched", 2, 3)
    np.testing.assert_allclose([a100["v_mean"], a100["v_sd"]], [0.64, np.std([0.6, 0.62, 0.7], ddof=1)])
    # N_c = 300: branched twice (one of them self-overlapping), unstable once; v of the physical one alone
    assert (a300["label"], a300["with_label"], a300["runs"], a300["v_runs"]) == ("branched", 2, 3, 1)
    assert a300["v_mean"] == pytest.approx(0.59) and np.isnan(a300["v_sd"])
    kept = _table(series, include_nonphysical=True)[(0.7, 0.5, 300)]
    assert kept["v_runs"] == 2 and kept["v_mean"] == pytest.approx(0.545)
    assert t[(1.2, 1.2, 300)]["label"] == "spherical" and t[(1.2, 1.2, 300)]["v_mean"] == pytest.approx(0.994)


def test_the_figure_draws_one_square_per_point_and_one_line_per_pair(series, tmp_path, monkeypatch):
    import organoid_cli.plot.size_series as size_series

    figures = []
    monkeypatch.setattr(size_series, "save", lambda fig, out: figures.append(fig) or out)
    kinds()["size-series"](series, tmp_path / "fig.png", {})
    top, bottom = figures[0].axes
    assert sorted(t.get_text() for t in top.texts) == ["1/1", "1/1", "2/3", "2/3"]
    assert [t.get_text() for t in top.get_yticklabels()] == ["(1.2, 1.2)", "(0.7, 0.5)"]
    lines = {c.get_label(): np.round(np.asarray(c.lines[0].get_ydata(), float), 9).tolist() for c in bottom.containers}
    assert lines == {"(1.2, 1.2): spherical": [0.99, 0.994], "(0.7, 0.5): branched": [0.64, 0.59]}
    out = kinds()["size-series"](series, tmp_path / "fig.png", {"points": "0.7,0.5"})
    assert out == tmp_path / "fig.png"
    assert [t.get_text() for t in figures[1].axes[0].get_yticklabels()] == ["(0.7, 0.5)"]


def test_one_cell_number_or_an_unknown_option_is_one_plot_error(series, tmp_path):
    one = tmp_path / "one.csv"
    one.write_text("\n".join(line for line in series.read_text().splitlines() if ",100," not in line) + "\n")
    with pytest.raises(PlotError, match=r"one cell number \(300\); the figure needs runs at several N_c"):
        kinds()["size-series"](one, tmp_path / "fig.png", {})
    with pytest.raises(PlotError, match="unknown option 'mode'"):
        kinds()["size-series"](series, tmp_path / "fig.png", {"mode": "x"})
    assert not (tmp_path / "fig.png").exists()
