"""organoid plot KIND CATALOG.csv: figures drawn from a catalog alone (hand-made here;
tests/campaign/test_span_machines.py draws them from a real merged catalog)."""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli.campaign.catalog import parse_profile, profile_text
from organoid_cli.plot import PlotError, kinds
from organoid_cli.plot.correlations import _profiles
from organoid_cli.plot.data import load_catalog

HEADER = ("run_id,status,index,n_cells,alpha,beta,k_t1,profile,energy,shape_reduced_volume,midplane_volume,"
          "fit_n,fit_k,delta,label,self_overlap,nonphysical,g5,g7")


def catalog(tmp_path, rows, name="cat.csv"):
    path = tmp_path / name
    path.write_text("\n".join([HEADER, *rows]) + "\n")
    return path


@pytest.fixture
def cat(tmp_path):
    g5 = profile_text([0, 0, 1.5, 2.25, 0.5])
    g7 = profile_text([0, 0.5, 1, 0, 0])
    rows = [f"r{i},finished,{i},300,{a},{b},200,linear,{600 + 10 * i},{0.9 - 0.05 * i},{1500 + i},"
            f"{1.3 + 0.01 * i},{-0.2 + 0.01 * i},{0.1 * i},{lab},False,False,{g5},{g7}"
            for i, (a, b, lab) in enumerate([(0.5, 0.5, "branched"), (0.5, 0.7, "hybrid"), (0.7, 0.5, "budded"),
                                             (0.7, 0.7, "branched")])]
    rows.append("r4,unstable,4,300,0.9,0.5,200,linear,700,,,,,,,,,,")
    rows.append("r5,finished,5,300,0.9,0.7,200,linear,650,0.7,1490,1.3,-0.1,0.2,non-physical,True,True,,")
    rows.append("r6,pending,6,300,0.9,0.9,200,linear,,,,,,,,,,,")
    return catalog(tmp_path, rows)


def test_profile_cells_round_trip_and_pad():
    text = profile_text([0.0, 1.0 / 3.0, 2.5, 0.0])
    assert text == "0;0.333333;2.5;0" and np.allclose(parse_profile(text), [0, 1 / 3, 2.5, 0], atol=1e-6)
    assert parse_profile("") is None and parse_profile(float("nan")) is None
    arr = _profiles(["0;1;2", "0;3"], "defect-correlations")
    assert arr.tolist() == [[0.0, 1.0, 2.0], [0.0, 3.0, 0.0]]
    with pytest.raises(PlotError, match="needs g5 and g7"):
        _profiles(["0;1", "0;x"], "defect-correlations")


def test_load_catalog_of_a_csv_keeps_finished_physical_rows_without_run_files(cat):
    df = load_catalog(cat)
    assert list(df["run_id"]) == ["r0", "r1", "r2", "r3"] and df["path"].isna().all()
    assert list(load_catalog(cat, include_nonphysical=True)["run_id"]) == ["r0", "r1", "r2", "r3", "r5"]
    assert list(load_catalog(cat, statuses=("finished", "unstable"))["run_id"]) == ["r0", "r1", "r2", "r3", "r4"]


@pytest.mark.parametrize("kind, opts", [
    ("phase-diagram", {}),
    ("defect-correlations", {}),
    ("reduced-volume", {}),
    ("reduced-volume", {"mode": "mean"}),
    ("thickness", {"mode": "fits"}),
    ("thickness", {"mode": "delta-map"}),
    ("energy-activity", {"alpha": "0.5", "beta": "0.5"}),
    ("vesicle-plane", {}),
])
def test_kinds_that_draw_no_shapes_draw_from_a_csv(cat, tmp_path, kind, opts):
    out = kinds()[kind](cat, tmp_path / "fig.png", opts)
    assert out.is_file() and out.stat().st_size > 1000


@pytest.mark.parametrize("kind, opts", [
    ("shape", {}), ("gallery", {}), ("movie", {}), ("sequence", {}), ("thickness", {"mode": "portrait"}),
    ("thickness", {"mode": "collapse"}), ("phase-diagram", {"thumbnails": "0.5,0.5"}),
])
def test_kinds_that_draw_shapes_say_so_in_one_line(cat, tmp_path, kind, opts):
    out = tmp_path / ("fig.gif" if kind == "movie" else "fig.png")
    with pytest.raises(PlotError, match="draws from the run files .* not from the catalog") as err:
        kinds()[kind](cat, out, opts)
    assert "\n" not in str(err.value) and not out.exists()


def test_growth_draws_from_the_v_by_n_cells_column_and_else_asks_for_the_run_files(tmp_path, monkeypatch):
    """v(N_c) profiles (index = N_c, nan below the start) of two replicas at one point: the
    curve is their mean at each count; a growing row without the column needs run files."""
    import organoid_cli.plot.growth as growth

    nan = float("nan")
    v0 = [nan] * 3 + [0.9, 0.8, 0.7]
    v1 = [nan] * 3 + [0.9, 0.6, nan, 0.5]
    header = "run_id,status,index,n_cells,alpha,beta,k_t1,growth,energy,label,v_by_n_cells"
    rows = [f"g{i},finished,{i},3,0.7,0.5,0,True,900,hybrid,{profile_text(v)}" for i, v in enumerate((v0, v1))]
    path = tmp_path / "growth.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    seen = []
    real = growth.growth_curve
    monkeypatch.setattr(growth, "growth_curve", lambda per_run: seen.append(per_run) or real(per_run))
    out = kinds()["growth"](path, tmp_path / "g.png", {})
    assert out.is_file() and out.stat().st_size > 1000
    assert seen == [[{3: 0.9, 4: 0.8, 5: 0.7}, {3: 0.9, 4: 0.6, 6: 0.5}]]
    counts, mean, sd, runs = real(seen[0])
    assert counts.tolist() == [3, 4, 5, 6] and runs.tolist() == [2, 2, 1, 1]
    np.testing.assert_allclose(mean, [0.9, 0.7, 0.7, 0.5]) and np.testing.assert_allclose(sd[:2], [0, np.std([0.8, 0.6], ddof=1)])
    old = tmp_path / "old.csv"
    old.write_text("\n".join([header.rsplit(",", 1)[0], *[r.rsplit(",", 1)[0] for r in rows]]) + "\n")
    with pytest.raises(PlotError, match="draws from the run files .* not from the catalog") as err:
        kinds()["growth"](old, tmp_path / "x.png", {})
    assert "\n" not in str(err.value) and not (tmp_path / "x.png").exists()


def test_a_run_made_twice_under_two_run_ids_is_one_row(tmp_path):
    """Two run ids with one final_digest (the same physics and seed under two run names,
    as Supp. Fig. 5's replica 0 and the Fig. 1f point) count once, whichever is listed
    first; rows without a digest are all kept."""
    path = tmp_path / "twice.csv"
    path.write_text("\n".join([
        "run_id,status,index,n_cells,alpha,beta,k_t1,energy,shape_reduced_volume,label,self_overlap,nonphysical,"
        "final_digest",
        "fig1f,finished,0,300,0.7,0.5,200,911.58,0.5916,branched,False,False,53a65c7e3f3d7a12",
        "sf5r0,finished,1,300,0.7,0.5,200,911.58,0.5916,branched,False,False,53a65c7e3f3d7a12",
        "sf5r1,finished,2,300,0.7,0.5,200,912.17,0.6018,branched,False,False,184cd2a0eae5060f",
        "nodigest1,finished,3,300,0.9,0.5,200,930.0,0.67,branched,False,False,",
        "nodigest2,finished,4,300,0.9,0.5,200,930.0,0.67,branched,False,False,",
    ]) + "\n")
    assert list(load_catalog(path)["run_id"]) == ["fig1f", "sf5r1", "nodigest1", "nodigest2"]
    out = kinds()["reduced-volume"](path, tmp_path / "v.png", {"mode": "std"})
    assert out.is_file()


def test_a_catalog_without_the_columns_or_a_bad_csv_is_one_plot_error(tmp_path):
    old = tmp_path / "old.csv"
    old.write_text("run_id,status,n_cells,alpha,beta,k_t1,label,self_overlap,nonphysical\n"
                   "r0,finished,300,0.5,0.5,200,budded,False,False\n")
    with pytest.raises(PlotError, match="needs 'g5' of the analysed runs: run `organoid analyze`"):
        kinds()["defect-correlations"](old, tmp_path / "fig.png", {})
    bad = tmp_path / "bad.csv"
    bad.write_text("alpha,beta\n1,2\n")
    with pytest.raises(PlotError, match="not a catalog CSV"):
        kinds()["phase-diagram"](bad, tmp_path / "fig.png", {})


def test_the_fits_figure_draws_our_slope_law_beside_the_papers(cat, tmp_path, monkeypatch):
    """Supp. Fig. 10b: the fitted law over the non-spherical shapes below alpha + beta =
    1.9 (r0-r3 of the catalog; the non-physical r5 is left out) is drawn and named."""
    import organoid_cli.plot.thickness as thickness
    from organoid_cli.analysis.theory import fit_slope_law

    figures = []
    monkeypatch.setattr(thickness, "save", lambda fig, out: figures.append(fig) or out)
    kinds()["thickness"](cat, tmp_path / "fig.png", {"mode": "fits"})
    texts = [t.get_text() for t in figures[0].legends[0].get_texts()]
    law = fit_slope_law([0.0, -0.2, 0.2, 0.0], [-0.2, -0.19, -0.18, -0.17])
    ours = [t for t in texts if t.startswith("ours (4 non-spherical")]
    assert len(ours) == 1 and f"{law['lambda2']:.3f}" in ours[0] and f"{law['lambda1']:.3f}" in ours[0]
    assert any(t.startswith("paper:") for t in texts)


def test_the_thickness_views_draw_one_time_step(tmp_path, monkeypatch):
    """A catalog merged from an Euler and a lumen-implicit arm: every figure asks for one
    dt (selection.one_time_step) and draws the chosen arm's shapes only."""
    header = ("run_id,status,index,n_cells,alpha,beta,k_t1,dt,energy,shape_reduced_volume,midplane_volume,fit_n,fit_k,"
              "delta,label,self_overlap,nonphysical")
    rows = [f"r{i},finished,{i},300,{a},{b},200,{dt},900,0.8,1500,1.3,{k},0.1,budded,False,False"
            for i, (a, b, dt, k) in enumerate([(0.7, 0.5, 1e-4, 0.1), (0.5, 0.7, 1e-4, -0.1),
                                               (0.9, 0.5, 1e-4, 0.2), (0.7, 0.5, 5e-4, 3.0)])]
    path = tmp_path / "arms.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    assert kinds()["phase-diagram"](path, tmp_path / "fig.png", {}).is_file()  # single runs: both arms drawn
    for kind, opts in (("thickness", {"mode": "fits"}), ("reduced-volume", {}),
                       ("energy-activity", {}), ("thickness", {"mode": "delta-map"})):
        with pytest.raises(PlotError, match=r"several dt values \(0.0001, 0.0005: .* --set dt=VALUE"):
            kinds()[kind](path, tmp_path / "fig.png", opts)
    with pytest.raises(PlotError, match=r"no runs with dt = 0.001; the data has dt in \{0.0001, 0.0005\}"):
        kinds()["thickness"](path, tmp_path / "fig.png", {"mode": "fits", "dt": "1e-3"})
    import organoid_cli.plot.thickness as thickness

    figures = []
    monkeypatch.setattr(thickness, "save", lambda fig, out: figures.append(fig) or out)
    kinds()["thickness"](path, tmp_path / "fig.png", {"mode": "fits", "dt": "1e-4"})
    assert figures[0].texts[0].get_text().endswith(", 3 shapes")  # r3, the implicit arm, left out
    slopes = np.concatenate([c.get_offsets()[:, 1] for c in figures[0].axes[1].collections])
    assert sorted(slopes) == [-0.1, 0.1, 0.2]
