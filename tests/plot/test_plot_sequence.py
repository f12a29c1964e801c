"""Kind ``sequence`` (Supp. Fig. 7): renders of a run's snapshots and the classifier's
counts of every snapshot, on the small analysed results of tests/plot_fixtures.py
(snapshots at t = 0, 0.5, 1 after the pre-relaxation)."""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli.analysis.runs import snapshot_labels
from organoid_cli.plot import PlotError, kinds
from organoid_cli.plot.data import load_catalog
from organoid_cli.plot.sequence import MAX_FRAMES, pick_snapshots
from organoid_cli.store import read_run

PLOT = kinds()["sequence"]


def test_pick_snapshots_nearest_once_or_spread_over_the_main_phase():
    times = [-5.0, 0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 350.0, 400.0]
    assert pick_snapshots(times, [0, 240, 260, 1000]) == [1, 6, 9]  # 260 -> 250 again: once
    assert pick_snapshots(times, None, n_default=4) == [1, 4, 6, 9]  # 0, 150, 250, 400 of the 9 main-phase ones
    assert pick_snapshots(times[:3], None) == [1, 2]
    assert pick_snapshots([-1.0, -0.5], None) == [0, 1]  # no main phase: all


@pytest.fixture
def drawn(monkeypatch):
    from organoid_cli.plot import sequence

    figs = []
    monkeypatch.setattr(sequence, "save", lambda fig, out: figs.append(fig) or out)
    return figs


def test_panels_show_the_labels_and_counts_of_the_snapshots(plot_results, tmp_path, drawn):
    df = load_catalog(plot_results)
    active = df[(df["k_t1"] == 100)].iloc[0]
    PLOT(plot_results, tmp_path / "s.png", {"run": active["run_id"][:10], "times": "0,1"})
    fig = drawn[-1]
    run = read_run(active["path"])
    labels = snapshot_labels(run)
    chosen = pick_snapshots([s["t"] for s in run["snapshots"]], [0.0, 1.0])
    renders = [ax for ax in fig.axes if getattr(ax, "name", "") == "3d"]
    assert len(renders) == len(chosen) == 2
    for ax, i in zip(renders, chosen):
        row = labels[i]
        assert ax.get_title().startswith(f"$t$ = {row['t']:g}\n{row['label']}, {row['n_branches']} branch")
    counts = next(ax for ax in fig.axes if getattr(ax, "name", "") != "3d" and ax.get_legend() is not None)
    lines = {line.get_label(): line for line in counts.lines if not line.get_label().startswith("_")}
    for key, name in (("n_branches", "branches"), ("n_buds", "buds"), ("n_invaginations", "invaginations")):
        assert np.array_equal(lines[name].get_xdata(), [row["t"] for row in labels])
        assert np.array_equal(lines[name].get_ydata(), [row[key] for row in labels])
    assert len(fig.axes) == 4  # 2 renders, the counts and the activity axis of a run with T1 activity
    passive = df[(df["k_t1"] == 0)].iloc[0]
    PLOT(plot_results, tmp_path / "p.png", {"run": passive["run_id"][:10]})
    assert len(drawn[-1].axes) == len(pick_snapshots([s["t"] for s in read_run(passive["path"])["snapshots"]],
                                                     None)) + 1  # no activity axis without activity


@pytest.mark.parametrize("options, message", [
    ({"times": "0,x"}, r"times='0,x': expected comma-separated numbers"),
    ({"times": ",".join(["1"] * (MAX_FRAMES + 1))}, rf"names {MAX_FRAMES + 1} times; at most {MAX_FRAMES}"),
    ({}, r"holds \d+ runs: choose one with --set run=RUN_ID_PREFIX"),
    ({"run": "zzzz"}, r"no run matches run=zzzz"),
])
def test_option_errors_are_one_line(plot_results, tmp_path, options, message):
    with pytest.raises(PlotError, match=message) as err:
        PLOT(plot_results, tmp_path / "s.png", options)
    assert "\n" not in str(err.value) and not (tmp_path / "s.png").exists()
