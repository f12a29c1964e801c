"""Labels of snapshots (analysis.runs.label_shape, snapshot_labels): the same classifier
on any shape of a run, so that the last snapshot, which is the final shape, gets the
label and features that `organoid analyze` and `classify` give /final."""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli.analysis.runs import label_shape, snapshot_labels
from organoid_cli.plot.data import load_catalog
from organoid_cli.store import read_run

FEATURES = ("n_branches", "n_buds", "n_invaginations", "n_protrusions", "reduced_volume", "r_eq",
            "hull_volume_ratio", "max_prominence", "negative_curvature_fraction")


def test_the_last_snapshot_is_labelled_as_the_final_shape(plot_results):
    df = load_catalog(plot_results, include_nonphysical=True)
    assert len(df) >= 4
    for path in df["path"]:
        run = read_run(path)
        final, last = run["final"], run["snapshots"][-1]
        assert all(np.array_equal(final[k], last[k]) for k in ("apical", "basal", "cell_ptr", "cell_verts"))
        labels = snapshot_labels(run)
        assert [row["t"] for row in labels] == [s["t"] for s in run["snapshots"]]
        assert all(row["n_cells"] == len(s["cell_ptr"]) - 1 for row, s in zip(labels, run["snapshots"]))
        stored = run["analysis"]["classification"]
        assert labels[-1]["label"] == stored["label"] and labels[-1]["reason"] == stored["reason"]
        for key in FEATURES:
            assert labels[-1][key] == pytest.approx(float(stored[key]), rel=1e-12, abs=1e-12), key
        overlap = run["analysis"]["overlap"]
        assert labels[-1]["nonphysical"] == (bool(overlap["self_overlap"]) or bool(overlap["nonphysical"]))
        one = label_shape(last["apical"], last["basal"], last["cell_ptr"], last["cell_verts"])
        assert {k: v for k, v in labels[-1].items() if k not in ("t", "n_cells")} == one
