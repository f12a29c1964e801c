"""bench/phase_table.py: the Markdown phase grid of docs/validation, on a hand-made catalog."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pandas as pd

SPEC = importlib.util.spec_from_file_location("phase_table",
                                              Path(__file__).resolve().parents[2] / "bench" / "phase_table.py")
phase_table = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(phase_table)


def test_grid_rows_beta_down_columns_alpha_cells_label_and_mean_v():
    """(0.5, 0.5): two replicas, labels budded, budded, spherical -> the most common, mean v
    of the shaped runs; (0.5, 1.0) unstable (no shape: its status); (1.0, 0.5) pending;
    (1.0, 1.0) absent (empty cell); beta = 1.0 is the first row."""
    rows = [dict(alpha=0.5, beta=0.5, status="finished", label="budded", shape_reduced_volume=0.80, k_t1=0.0),
            dict(alpha=0.5, beta=0.5, status="converged", label="budded", shape_reduced_volume=0.90, k_t1=0.0),
            dict(alpha=0.5, beta=0.5, status="finished", label="spherical", shape_reduced_volume=0.97, k_t1=0.0),
            dict(alpha=0.5, beta=1.0, status="unstable", label=None, shape_reduced_volume=None, k_t1=0.0),
            dict(alpha=1.0, beta=0.5, status="pending", label=None, shape_reduced_volume=None, k_t1=0.0),
            dict(alpha=1.0, beta=0.5, status="finished", label="stomatocyte", shape_reduced_volume=0.7, k_t1=200.0)]
    text = phase_table.grid(pd.DataFrame(rows), k_t1=0.0).splitlines()
    assert text[0] == "| beta \\ alpha | 0.5 | 1 |"
    assert text[2] == "| 1 | unstable |  |"
    assert text[3] == "| 0.5 | bud 0.89 | pending |"
    assert len(text) == 4


def test_grid_of_one_refinement_level():
    """--level keeps the points of that refinement level only."""
    rows = [dict(alpha=0.5, beta=0.5, status="finished", label="budded", shape_reduced_volume=0.8, k_t1=0.0,
                 refine_level=0),
            dict(alpha=0.6, beta=0.5, status="pending", label=None, shape_reduced_volume=None, k_t1=0.0,
                 refine_level=1)]
    assert phase_table.grid(pd.DataFrame(rows), level=0).splitlines()[0] == "| beta \\ alpha | 0.5 |"
    assert phase_table.grid(pd.DataFrame(rows), level=1).splitlines()[2] == "| 0.5 | pending |"


def test_against_lists_the_shared_points_side_by_side():
    """--against: only the points both catalogs have, each with its cell text and mean
    energy of the shaped runs, and whether the cells agree (label and v to 2 decimals, or
    the status)."""
    ours = pd.DataFrame([dict(alpha=0.5, beta=0.5, status="finished", label="budded", shape_reduced_volume=0.801,
                              energy=900.0, k_t1=0.0),
                         dict(alpha=0.5, beta=0.9, status="unstable", label=None, shape_reduced_volume=None,
                              energy=None, k_t1=0.0),
                         dict(alpha=0.9, beta=0.5, status="converged", label="spherical", shape_reduced_volume=0.95,
                              energy=950.5, k_t1=0.0),
                         dict(alpha=0.9, beta=0.9, status="pending", label=None, shape_reduced_volume=None,
                              energy=None, k_t1=0.0)])
    theirs = pd.DataFrame([dict(alpha=0.5, beta=0.5, status="converged", label="budded", shape_reduced_volume=0.799,
                                energy=900.25),
                           dict(alpha=0.5, beta=0.9, status="finished", label="stomatocyte",
                                shape_reduced_volume=0.7, energy=910.0),
                           dict(alpha=0.9, beta=0.9, status="finished", label="spherical",
                                shape_reduced_volume=0.99, energy=990.0)])
    text = phase_table.against(ours, theirs).splitlines()
    assert text[0] == "| alpha | beta | this | E | other | E (other) | same |"
    assert text[2] == "| 0.5 | 0.5 | bud 0.80 | 900.000 | bud 0.80 | 900.250 | yes |"
    assert text[3] == "| 0.5 | 0.9 | unstable |  | sto 0.70 | 910.000 | no |"
    assert text[4] == "| 0.9 | 0.9 | pending |  | sph 0.99 | 990.000 | - |"  # nothing to compare yet
    assert len(text) == 5  # (0.9, 0.5) is not in the other catalog


def test_main_reads_a_catalog_csv_and_refuses_a_missing_path(tmp_path, capsys):
    """A committed catalog draws the same grid as its results directory would; a path
    that is neither is one line and exit 2."""
    import pytest

    rows = [dict(alpha=0.5, beta=0.5, status="finished", label="branched", shape_reduced_volume=0.51, k_t1=200.0,
                 refine_level=0),
            dict(alpha=0.7, beta=0.5, status="pending", label=None, shape_reduced_volume=None, k_t1=200.0,
                 refine_level=0)]
    path = tmp_path / "cat.csv"
    pd.DataFrame(rows).to_csv(path, index=False)
    phase_table.main([str(path), "--level", "0"])
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "| beta \\ alpha | 0.5 | 0.7 |" and out[2] == "| 0.5 | bra 0.51 | pending |"
    with pytest.raises(SystemExit) as exit_info:
        phase_table.main([str(tmp_path / "missing")])
    assert exit_info.value.code == 2
    assert capsys.readouterr().err.strip() == f"phase_table.py: {tmp_path / 'missing'}: no such results directory or catalog CSV"
