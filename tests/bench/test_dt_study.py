"""bench/dt_study.py: the per-arm table and the verdict of the time-step study, on a
hand-made catalog (known means, spreads and labels)."""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pandas as pd
import pytest

SPEC = importlib.util.spec_from_file_location("dt_study", Path(__file__).resolve().parents[2] / "bench" / "dt_study.py")
dt_study = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(dt_study)


def _catalog():
    rows = []
    # point A: the two arms agree (same labels, means 0.01 apart, sd 0.02)
    for v, arm in [(0.60, "e"), (0.62, "e"), (0.64, "e"), (0.61, "i"), (0.63, "i"), (0.65, "i")]:
        rows.append(dict(n_cells=300, alpha=0.7, beta=0.5, integrator="euler" if arm == "e" else "lumen_implicit",
                         dt=1e-4 if arm == "e" else 5e-4, status="finished", label="branched",
                         shape_reduced_volume=v, energy=900.0 + 100 * v, t1_passive=10, t1_active=20,
                         steps=1000 if arm == "e" else 200, wall_s=10.0 if arm == "e" else 2.0))
    # point B: the labels differ (and one implicit run is unstable)
    for lab, arm, status in [("budded", "e", "finished"), ("budded", "e", "finished"), ("spherical", "i", "finished"),
                             ("spherical", "i", "finished"), (None, "i", "unstable")]:
        rows.append(dict(n_cells=300, alpha=1.1, beta=0.5, integrator="euler" if arm == "e" else "lumen_implicit",
                         dt=1e-4 if arm == "e" else 5e-4, status=status, label=lab, shape_reduced_volume=0.8,
                         energy=950.0, t1_passive=1, t1_active=2, steps=10, wall_s=1.0))
    return pd.DataFrame(rows)


def test_arm_table_statistics_and_labels():
    arms = dt_study.arm_table(_catalog())
    a = arms[(arms.alpha == 0.7) & (arms.integrator == "euler")].iloc[0]
    assert a.replicas == 3 and a.labels == "branched 3" and a.majority == "branched"
    assert a.v_mean == pytest.approx(0.62) and a.v_sd == pytest.approx(0.02)
    assert a.E_mean == pytest.approx(962.0) and a.E_sd == pytest.approx(2.0)
    b = arms[(arms.alpha == 1.1) & (arms.integrator == "lumen_implicit")].iloc[0]
    assert b.replicas == 3 and b.labels == "spherical 2; unstable 1" and b.majority == "spherical"


def test_comparison_verdicts_and_distance():
    comp = dt_study.comparison(dt_study.arm_table(_catalog()))
    a = comp[comp.alpha == 0.7].iloc[0]
    assert a.d_v == pytest.approx(0.01 / 0.02) and a.d_E == pytest.approx(1.0 / 2.0)
    assert a.verdict == "agree" and a.speedup == pytest.approx(5.0)
    b = comp[comp.alpha == 1.1].iloc[0]
    assert b.verdict == "differ"
    assert dt_study._distance(1.0, 0.0, 1.0, 0.0) == 0.0 and math.isinf(dt_study._distance(1.0, 0.0, 2.0, 0.0))
    # one arm with a single replica: the other arm's spread; neither: NaN
    assert dt_study._distance(1.0, math.nan, 1.2, 0.1) == pytest.approx(2.0)
    assert math.isnan(dt_study._distance(1.0, math.nan, 1.2, math.nan))


def test_parts_of_a_campaign_are_compared_from_their_csvs(tmp_path, capsys):
    """Two CSV parts of one campaign (disjoint seeds) give the table of the whole; a run
    in both parts is refused; a CSV without the key columns is refused."""
    cat = _catalog()
    cat["seed"] = range(len(cat))
    first, second = tmp_path / "a.csv", tmp_path / "b.csv"
    cat.iloc[:5].to_csv(first, index=False)
    cat.iloc[5:].to_csv(second, index=False)
    out = tmp_path / "arms.csv"
    dt_study.main([str(first), str(second), "-o", str(out)])
    whole = dt_study.arm_table(cat)
    parts = pd.read_csv(out)
    assert parts["replicas"].tolist() == whole["replicas"].tolist()
    assert parts["v_mean"].tolist() == pytest.approx(whole["v_mean"].tolist())
    with pytest.raises(SystemExit, match="in two inputs"):
        dt_study.main([str(first), str(first)])
    cat.drop(columns=["seed"]).to_csv(tmp_path / "noseed.csv", index=False)
    with pytest.raises(SystemExit, match="no column seed"):
        dt_study.main([str(tmp_path / "noseed.csv")])
