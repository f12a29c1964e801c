"""Analysis of run files: observables and overlap into /analysis, then labels.

Data flow: run file (/final) -> :func:`analyze_file` (sections ``shape`` and ``overlap``)
-> :func:`classify_file` (section ``classification``).  Each section is rewritten in
place atomically (store.write_analysis); the catalog of a results directory picks up
their scalar attributes as columns.

Layout::

    /analysis/shape            attrs: the scalars of shape.observe, the energy terms of
                               the final shape (energy, e_apical, ...; final_energy),
                               analysis_version
    /analysis/shape/cells/...  per-cell arrays (height, curvature, areas, n_sides,
                               anisometries, long axes, center)
    /analysis/shape/correlations/{d, g5, g7}
    /analysis/overlap          attrs: self_overlap, n_intersecting_pairs, max_crossing_depth, nonphysical,
                               n_nonphysical_cells; datasets overlap_cells,
                               nonphysical_cells, nonphysical_reason
    /analysis/classification   attrs: label, reason, thresholds (JSON), the features;
                               datasets: per-cell flags and per-protrusion values
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..store import SHAPE_STATUSES

#: Version of the analysis layout and definitions, stored with every section.
ANALYSIS_VERSION = 2  # 2: the cell shape by sidedness (shape.cell_shape_by_sidedness)


class AnalysisError(RuntimeError):
    """A run file that cannot be analysed or classified; one line naming the file."""


def run_files(path: str | Path) -> list[Path]:
    """The run files under ``path``: the file itself, ``path/runs/*.h5`` of a results
    directory, or ``path/*.h5`` of a plain directory."""
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise AnalysisError(f"{path}: no such run file or results directory")
    runs = path / "runs"
    return sorted((runs if runs.is_dir() else path).glob("*.h5"))


def _final(run: dict) -> tuple[np.ndarray, ...]:
    f = run["final"]
    return f["apical"], f["basal"], f["cell_ptr"], f["cell_verts"]


def _read_finished(path: Path) -> tuple[dict, dict | None]:
    """(run, None) for a finished run file; (run, summary row) for one to skip."""
    from ..store import StoreError, read_run

    try:
        run = read_run(path)
    except StoreError as err:
        raise AnalysisError(str(err)) from None
    if run["status"] not in SHAPE_STATUSES:
        return run, {"file": str(path), "run_id": run["run_id"], "skipped": f"status {run['status']}"}
    return run, None


def final_energy(run: dict) -> dict[str, float]:
    """The energy of the final shape of one run (read_run dict): ``energy``, its terms
    (the ENERGY_TERMS columns) and the lumen volume ``v_lumen``.

    With a fixed N_c they are recomputed from /final with the spec's preferred volumes
    (V0 = model.v0_cell for every cell, the resolved model.v_lumen), which hold for the
    whole run.  A growing run changes its preferred volumes as it goes (a growing cell's
    V0 rises from 1 to 2; with lumen rescaling v_lumen follows sum V0 after each division)
    and /final does not keep their values at the end, so its energy is that of the last
    trace row, which the run computed on this same final shape with its own preferred
    volumes.  The same holds for a run with the OU line tensions (activity.scheme ou):
    /final does not keep the tensions, so the line-tension term comes from that row too.
    (A trace from before the OU scheme has no e_line_tension column: 0 there.)
    AnalysisError when such a run's trace lacks that row."""
    from ..model.energy import ENERGY_COLUMNS, ENERGY_TERMS, tissue_energy
    from ..model.tissue import Tissue

    apical, basal, cell_ptr, cell_verts = _final(run)
    names = ("energy", *ENERGY_COLUMNS, "v_lumen")
    spec = run["spec"]
    if spec.get("growth", {}).get("enabled", False) or spec.get("activity", {}).get("scheme") == "ou":
        last = {name: col[-1] for name, col in (run.get("trace") or {}).items() if len(col)}
        last.setdefault("e_line_tension", 0.0)
        if any(name not in last for name in (*names, "n_cells")) or int(last["n_cells"]) != len(cell_ptr) - 1:
            raise AnalysisError(f"{run['path']}: a growing or OU run whose trace has no last row of the final shape "
                                f"(n_cells and the energy columns): its energy cannot be known")
        return {name: float(last[name]) for name in names}
    m = run["spec"]["model"]
    tissue = Tissue.from_csr(apical, basal, cell_ptr, cell_verts, v0_cell=m["v0_cell"],
                             face_centre=m.get("face_centre", "vertex_mean"))  # files before the option: the mean
    w, terms, _ = tissue_energy(tissue, m["alpha"], m["beta"], m["k_cell"], m["k_lumen"], m["v_lumen"])
    return {"energy": float(w), **{term.column: float(terms[term.name]) for term in ENERGY_TERMS},
            "v_lumen": float(terms["v_lumen"])}


def analyze_run(run: dict) -> dict[str, dict[str, Any]]:
    """The ``shape`` and ``overlap`` sections of one run (read_run dict), not written;
    the energy terms of ``shape`` are :func:`final_energy`."""
    from .overlap import check_shape
    from .shape import observe

    apical, basal, cell_ptr, cell_verts = _final(run)
    obs = observe(apical, basal, cell_ptr, cell_verts)
    energy = final_energy(run)
    shape = {**obs["scalars"], **energy, "analysis_version": ANALYSIS_VERSION,
             "cells": obs["cells"], "correlations": obs["correlations"]}
    overlap = {**check_shape(apical, basal, cell_ptr, cell_verts), "analysis_version": ANALYSIS_VERSION}
    return {"shape": shape, "overlap": overlap}


def analyze_file(path: str | Path) -> dict[str, Any]:
    """Analyse one run file in place.  Returns a one-row summary; runs that did not
    finish are skipped (``skipped`` gives the reason) and left untouched."""
    from ..store import write_analysis

    path = Path(path)
    run, skipped = _read_finished(path)
    if skipped:
        return skipped
    sections = analyze_run(run)
    write_analysis(path, sections)
    s, o = sections["shape"], sections["overlap"]
    return {"file": str(path), "run_id": run["run_id"], "skipped": "", "reduced_volume": s["reduced_volume"],
            "delta": s["delta"], "self_overlap": bool(o["self_overlap"]), "nonphysical": bool(o["nonphysical"])}


def _classify(cells: dict, reduced_volume: float, midplane_volume: float, nonphysical: bool,
              apical, basal, cell_ptr, cell_verts, thresholds=None) -> dict[str, Any]:
    """classify.classify_shape of one shape from its per-cell observables and geometry."""
    from .classify import THRESHOLDS, classify_shape
    from .neighbours import cell_adjacency
    from .shape import midplane

    return classify_shape(
        center=np.asarray(cells["center"]), curvature=np.asarray(cells["curvature"]),
        n_sides=np.asarray(cells["n_sides"]), adjacency=cell_adjacency(cell_ptr, cell_verts),
        reduced_volume=float(reduced_volume), midplane_volume=float(midplane_volume),
        midplane_points=midplane(apical, basal), nonphysical=bool(nonphysical),
        thresholds=thresholds or THRESHOLDS)


def classify_run(run: dict, thresholds=None) -> dict[str, Any]:
    """The ``classification`` section of one analysed run (read_run dict), not written."""
    analysis = run.get("analysis") or {}
    if "shape" not in analysis or "overlap" not in analysis:
        raise AnalysisError(f"{run['path']}: not analysed yet; run `organoid analyze` on it first")
    shape, overlap = analysis["shape"], analysis["overlap"]
    result = _classify(shape["cells"], shape["reduced_volume"], shape["midplane_volume"],
                       bool(overlap["self_overlap"]) or bool(overlap["nonphysical"]), *_final(run), thresholds)
    return {"label": result["label"], "reason": result["reason"], **result["features"],
            "thresholds": json.dumps(result["thresholds"], sort_keys=True),
            "analysis_version": ANALYSIS_VERSION, "cells": result["cells"]}


def label_shape(apical, basal, cell_ptr, cell_verts, thresholds=None) -> dict[str, Any]:
    """The label of one shape given by its arrays, as ``analyze`` then ``classify`` would
    give it (shape.observe, overlap.check_shape, classify.classify_shape), for shapes
    that are not /final: the snapshots of a run.

    Returns
    -------
    dict
        ``label``, ``reason``, the classifier's scalar features (``n_branches``,
        ``n_buds``, ``n_invaginations``, ``reduced_volume``, ...) and ``nonphysical``
        (self-overlap or non-physical cells).
    """
    from .overlap import check_shape
    from .shape import observe

    obs = observe(apical, basal, cell_ptr, cell_verts)
    overlap = check_shape(apical, basal, cell_ptr, cell_verts)
    nonphysical = bool(overlap["self_overlap"]) or bool(overlap["nonphysical"])
    result = _classify(obs["cells"], obs["scalars"]["reduced_volume"], obs["scalars"]["midplane_volume"],
                       nonphysical, apical, basal, cell_ptr, cell_verts, thresholds)
    return {"label": result["label"], "reason": result["reason"], **result["features"], "nonphysical": nonphysical}


def snapshot_labels(run: dict, thresholds=None) -> list[dict[str, Any]]:
    """:func:`label_shape` of every snapshot of a run (read_run dict), in time order,
    each with its time ``t`` [tau_0] and cell count ``n_cells``."""
    out = []
    for snap in run.get("snapshots") or []:
        arrays = (snap["apical"], snap["basal"], snap["cell_ptr"], snap["cell_verts"])
        out.append({"t": float(snap["t"]), "n_cells": len(snap["cell_ptr"]) - 1,
                    **label_shape(*arrays, thresholds=thresholds)})
    return out


def classify_file(path: str | Path, thresholds=None) -> dict[str, Any]:
    """Classify one analysed run file in place; returns label, reason and features.
    Runs that did not finish are skipped; unanalysed runs raise AnalysisError."""
    from ..store import write_analysis

    path = Path(path)
    run, skipped = _read_finished(path)
    if skipped:
        return skipped
    section = classify_run(run, thresholds)
    write_analysis(path, {"classification": section})
    return {"file": str(path), "run_id": run["run_id"], "skipped": "", "alpha": run["spec"]["model"]["alpha"],
            "beta": run["spec"]["model"]["beta"], "k_t1": run["spec"]["activity"]["k_t1"],
            **{k: v for k, v in section.items() if k not in ("cells", "thresholds")}}


def load_thresholds(path: str | Path | None = None, overrides: list[str] | None = None):
    """Thresholds from a YAML file (a mapping, or one under the key ``classify``) and
    ``key=value`` overrides; SpecError (one line) on bad input."""
    from pydantic import ValidationError

    from ..model.spec import SpecError, first_error_line, parse_value, read_yaml
    from .classify import Thresholds

    data: dict[str, Any] = {}
    if path is not None:
        loaded = read_yaml(path, "thresholds") or {}
        if not isinstance(loaded, dict):
            raise SpecError(f"{path}: expected a mapping of thresholds")
        data = dict(loaded.get("classify", loaded))
    for item in overrides or []:
        if "=" not in item:
            raise SpecError(f"--set {item!r}: expected name=value")
        key, value = item.split("=", 1)
        data[key.strip()] = parse_value(value)
    try:
        return Thresholds.model_validate(data)
    except ValidationError as err:
        raise SpecError("thresholds: " + first_error_line(err, Thresholds)) from None


def physical_only(df, include_nonphysical: bool = False):
    """Catalog rows kept in phase diagrams and statistics: by default without the
    self-overlapping shapes and those with non-physical cells (label non-physical);
    ``include_nonphysical`` keeps them all."""
    if include_nonphysical or df.empty:
        return df
    bad = df["label"].eq("non-physical") if "label" in df else False
    for col in ("self_overlap", "nonphysical"):
        if col in df:
            bad = bad | df[col].astype("boolean").fillna(False).astype(bool)
    return df[~bad] if not isinstance(bad, bool) else df
