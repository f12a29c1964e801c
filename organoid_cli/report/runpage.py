"""One page per run: REPORT/runs/<run_id>.html.

What it shows: the run's parameters, status and label; the interactive 3D view of the
final shape (shape3d.py); the traces (energy terms, reduced volume, T1 counts, cells by
number of sides) as plotly plots; the observables of /analysis/shape and the overlap
check; the classification evidence (the label's rules with our features and the
thresholds used, and every protrusion); the paper's statements about this run
(paper.py); the resolved spec and the provenance; links to the HDF5 file and to a VTK
export of the final shape (REPORT/vtk/<run_id>.vtu, organoid_cli/export.py).

A run without a final shape (a failure record, status ``error``) gets a page with its
status, message and spec only.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from . import paper
from .html import esc, figure_div, key_values, link, number, page, pre_json, rel, table, write_page
from .shape3d import FEATURE_COLORS, cell_colors, shape_figure

RUNS_PAGES = "runs"
VTK_DIR = "vtk"

#: trace panels: title -> trace columns (those present are drawn)
TRACE_PANELS = {
    "energy and its terms": ("energy", "e_apical", "e_basal", "e_lateral", "e_cell_volume", "e_lumen_volume",
                             "e_line_tension"),
    "reduced volume v": ("reduced_volume",),
    "T1 transitions (cumulative)": ("t1_passive", "t1_active", "t1_refused", "t1_active_lost", "t1_active_short",
                                    "t1_reverted"),
    "cells by number of sides": tuple(f"cells_n{n}" for n in range(3, 13)) + ("cells_n13plus",),
}


def page_path(report_dir: Path, run_id: str) -> Path:
    """Where the page of run ``run_id`` goes."""
    return report_dir / RUNS_PAGES / f"{run_id}.html"


def vtk_path(report_dir: Path, run_id: str) -> Path:
    """Where the VTK export of run ``run_id`` goes."""
    return report_dir / VTK_DIR / f"{run_id}.vtu"


def swatch(color: str) -> str:
    """A small colour square (HTML)."""
    return f'<span class="swatch" style="background:{esc(color)}"></span>'


def run_heading(run: dict) -> str:
    """'alpha = 0.7, beta = 0.5, k_T1^(0) = 200, N_c = 300' of a run ('sigma^(0) = 0.25
    (step)' in place of k_T1^(0) for the OU scheme)."""
    spec = run.get("spec", {})
    m, a = spec.get("model", {}), spec.get("activity", {})
    activity = (f"\u03c3\u207d\u2070\u207e = {number(a.get('sigma', 0))} ({a.get('profile')})"
                if a.get("scheme") == "ou" else f"k_T1\u207d\u2070\u207e = {number(a.get('k_t1', 0))}")
    return (f"\u03b1 = {number(m.get('alpha'))}, \u03b2 = {number(m.get('beta'))}, {activity}, "
            f"N_c = {number(m.get('n_cells'))}")


# ----------------------------------------------------------------------------- figures


def trace_figure(trace: dict):
    """The traces of a run as a 2 x 2 grid of plotly line plots (None without a trace)."""
    from plotly.subplots import make_subplots
    import plotly.graph_objects as go

    t = trace.get("t")
    if t is None or len(t) == 0:
        return None
    fig = make_subplots(rows=2, cols=2, subplot_titles=list(TRACE_PANELS), horizontal_spacing=0.08,
                        vertical_spacing=0.14)
    for i, (title, cols) in enumerate(TRACE_PANELS.items()):
        r, c = divmod(i, 2)
        for col in cols:
            y = trace.get(col)
            if y is None or (col.startswith("cells_n") and not any(y)):
                continue
            fig.add_trace(go.Scatter(x=t, y=y, mode="lines", name=col, legendgroup=title,
                                     legendgrouptitle_text=title if col == cols[0] else None),
                          row=r + 1, col=c + 1)
        fig.update_xaxes(title_text="t [\u03c4\u2080]", row=r + 1, col=c + 1)
    fig.update_layout(height=640, margin=dict(l=50, r=10, t=40, b=40), legend=dict(groupclick="toggleitem"))
    return fig


# ----------------------------------------------------------------------------- evidence


def evidence_rows(run: dict) -> list[list[str]]:
    """The rules of analysis/classify.py with this shape's features and the thresholds
    it was classified with: [rule, measured, threshold, holds]."""
    analysis = run.get("analysis", {})
    cls = analysis.get("classification", {})
    if not cls:
        return []
    over = analysis.get("overlap", {})
    th = json.loads(cls.get("thresholds") or "{}")
    n = len(run["final"]["cell_ptr"]) - 1
    yes = lambda b: "yes" if b else "no"  # noqa: E731
    nonphys = bool(over.get("self_overlap")) or bool(over.get("nonphysical"))
    rows = [
        ["1. non-physical: self-overlap or non-physical cells",
         f"overlapping pairs {number(over.get('n_intersecting_pairs'))}, non-physical cells "
         f"{number(over.get('n_nonphysical_cells'))}", "any", yes(nonphys)],
        ["invaginations: regions of cells with curvature below the threshold, of at least a fraction of N_c",
         f"{number(cls.get('n_invaginations'))} ({number(cls.get('invagination_cells'))} of {n} cells)",
         f"c < {number(th.get('invagination_curvature'))}, >= {number(th.get('invagination_min_cells'))} N_c",
         yes(cls.get("n_invaginations", 0) > 0)],
        ["protrusions: prominence of a maximum of r (x R_eq)",
         f"{number(cls.get('n_protrusions'))}, largest prominence {number(cls.get('max_prominence'), '.3f')}",
         f">= {number(th.get('bud_prominence'))} (>= {number(th.get('rim_prominence'))} with an invagination)",
         yes(cls.get("n_protrusions", 0) > 0)],
        ["2. spherical: no feature and v at least the threshold",
         f"v = {number(cls.get('reduced_volume'), '.4f')}", f"v >= {number(th.get('spherical_min_v'))}",
         yes(cls.get("label") == "spherical")],
        ["3. hybrid: invaginations and protrusions, more than one invagination, or no feature below the v threshold",
         f"{number(cls.get('n_invaginations'))} invagination(s), {number(cls.get('n_protrusions'))} protrusion(s)",
         "", yes(cls.get("label") == "hybrid")],
        ["4. stomatocyte: one invagination, no protrusion", f"{number(cls.get('n_invaginations'))} invagination(s)",
         "exactly 1", yes(cls.get("label") == "stomatocyte")],
        ["5. branched: branches (prominence and length / neck width)",
         f"{number(cls.get('n_branches'))} branch(es), largest aspect {number(cls.get('max_aspect'), '.3f')}",
         f"prominence >= {number(th.get('branch_prominence'))}, aspect >= {number(th.get('branch_aspect'))}; "
         f">= {number(th.get('branched_min_branches'))} branches", yes(cls.get("label") == "branched")],
        ["5. budded: protrusions, too few branches", f"{number(cls.get('n_buds'))} bud(s)", "",
         yes(cls.get("label") == "budded")],
    ]
    return rows


def protrusion_rows(run: dict) -> list[list[str]]:
    """Every protrusion of the classification: peak cell, prominence, aspect, kind."""
    cells = run.get("analysis", {}).get("classification", {}).get("cells", {})
    peaks = cells.get("protrusion_peaks")
    if peaks is None or len(peaks) == 0:
        return []
    return [[str(int(p)), number(pr, ".3f"), number(asp, ".3f"), "branch" if br else "bud"]
            for p, pr, asp, br in zip(peaks, cells["protrusion_prominence"], cells["protrusion_aspect"],
                                      cells["protrusion_is_branch"])]


def _classification_html(run: dict) -> str:
    from ..plot.style import label_color

    cls = run.get("analysis", {}).get("classification", {})
    if not cls:
        return '<p class="note">Not classified: run <code>organoid classify</code> on the results.</p>'
    parts = [f"<p>Label {swatch(label_color(cls['label']))}<b>{esc(cls['label'])}</b>: {esc(cls.get('reason', ''))}"
             f" (rules in order, the first that holds gives the label).</p>",
             table(["rule", "this shape", "threshold", "holds"], evidence_rows(run))]
    prot = protrusion_rows(run)
    if prot:
        parts.append("<h3>Protrusions</h3>" + table(["peak cell", "prominence / R_eq", "length / neck width",
                                                      "kind"], prot))
    feats = [(k, number(v, ".4g")) for k, v in cls.items()
             if k not in ("label", "reason", "thresholds", "cells", "analysis_version")]
    parts.append("<details><summary>All features and thresholds</summary>" + key_values(feats)
                 + pre_json(json.loads(cls.get("thresholds") or "{}")) + "</details>")
    return "".join(parts)


def _observables_html(run: dict) -> str:
    analysis = run.get("analysis", {})
    shape = analysis.get("shape", {})
    if not shape:
        return '<p class="note">Not analysed: run <code>organoid analyze</code> on the results.</p>'
    pairs = [(k, number(v, ".6g")) for k, v in shape.items() if not isinstance(v, dict) and k != "analysis_version"]
    over = analysis.get("overlap", {})
    pairs += [(f"overlap: {k}", number(v, ".4g")) for k, v in over.items()
              if not hasattr(v, "shape") and k != "analysis_version"]
    return key_values(pairs)


def comparison_table(comps: list[dict], page_file: Path | None = None, report_dir: Path | None = None,
                     rows_of: dict | None = None) -> str:
    """The paper's expectations beside ours (HTML table).  With ``page_file`` (the index)
    a column links each run to its page, another gives its (alpha, beta) from ``rows_of``
    (run id -> catalog row), and the statements are named, not quoted (the index quotes
    them once)."""
    rows = []
    for c in comps:
        cls = "agree" if c["agrees"] else "disagree"
        where = esc(c["where"]) if page_file is not None else \
            f"{esc(c['where'])}<blockquote>{esc(c['sentence'])}</blockquote>"
        cells = [where, esc(c["scope"]), esc(c["expected"]), esc(c["ours"]),
                 f'<span class="{cls}">{"agrees" if c["agrees"] else "differs"}</span>'
                 + (f"<br><span class=note>{esc(c['tolerance'])}</span>" if c["tolerance"] else "")]
        if page_file is not None:
            r = (rows_of or {}).get(c["run_id"], {})
            cells[:0] = [link(rel(page_path(report_dir, c["run_id"]), page_file), c["run_id"][:8]),
                         esc(f"({number(r.get('alpha'))}, {number(r.get('beta'))})")]
        rows.append(cells)
    header = ["statement of the paper", "scope", "paper", "ours", ""]
    if page_file is not None:
        header[:0] = ["run", "(\u03b1, \u03b2)"]
    return table(header, rows, raw=True)


# ----------------------------------------------------------------------------- page


def _colour_legend(run: dict) -> str:
    from ..plot.style import OTHER_SIDES_COLOR, SIDE_COLORS

    _, ranges = cell_colors(run)
    sides = " ".join(f"{swatch(c)}{n}" for n, c in SIDE_COLORS.items()) + f" {swatch(OTHER_SIDES_COLOR)}other"
    feats = " ".join(f"{swatch(c)}{k}" for k, c in FEATURE_COLORS.items())
    lo, hi = ranges["height"]
    m = ranges["curvature"][1]
    return (f'<p class="note">Drag to rotate, scroll to zoom. Colours: polygon class (sides) {sides}; '
            f"height: viridis from {lo:.3f} (dark) to {hi:.3f} (yellow) V_cell^(1/3); curvature: blue "
            f"{-m:.3f}, white 0, red {m:.3f} V_cell^(-1/3); features (classification): {feats}. "
            "Cutaway: the cells on one side of the middle principal axis removed (apical faces and cut "
            "walls shown).</p>")


def write_run_page(run: dict, row: dict, report_dir: Path, results_dir: Path, nav: list) -> Path:
    """Write the page (and the VTK export) of one run (a read_run dict and its catalog
    row); returns the page's path."""
    from ..export import export_vtk
    from ..plot.style import label_color

    rid = run["run_id"]
    out = page_path(report_dir, rid)
    out.parent.mkdir(parents=True, exist_ok=True)
    h5 = Path(run["path"])
    label = row.get("label") if isinstance(row.get("label"), str) else None
    head = [("status", esc(run["status"]) + (f": {esc(run['message'])}" if run.get("message") else "")),
            ("label", f"{swatch(label_color(label))}{esc(label)}" if label else "not classified"),
            ("parameters", esc(run_heading(run))),
            ("reduced volume v", esc(number(row.get("shape_reduced_volume") or row.get("reduced_volume"), ".4f"))),
            ("final t, N_c", esc(f"{number(row.get('final_t'))}, {number(row.get('final_n_cells'))}")),
            ("files", link(rel(h5, out), f"HDF5 run file {h5.name}"))]
    body = []
    if run.get("final") is not None:
        vtk = vtk_path(report_dir, rid)
        vtk.parent.mkdir(parents=True, exist_ok=True)
        export_vtk(h5, vtk)
        head[-1] = ("files", head[-1][1] + " &middot; " + link(rel(vtk, out), f"VTK export {vtk.name} (ParaView)"))
        body.append(key_values(head, raw=True))
        body.append("<h2>Final shape in 3D</h2>" + _colour_legend(run))
        body.append(figure_div(shape_figure(run, run_heading(run)), "shape3d"))
    else:
        body.append(key_values(head, raw=True))
        body.append('<p class="note">No final shape (the run failed before it had one).</p>')
    fig = trace_figure(run.get("trace") or {})
    if fig is not None:
        body.append("<h2>Traces</h2>" + figure_div(fig, "traces"))
    if run.get("final") is not None:
        body.append("<h2>Classification evidence</h2>" + _classification_html(run))
        body.append("<h2>Observables</h2>" + _observables_html(run))
    comps = paper.compare_row(row)
    body.append("<h2>Compared with the paper</h2>")
    body.append(comparison_table(comps) if comps else
                '<p class="note">No statement of the paper is about this run (paper.py: the statements are '
                "for N_c = 300, v_lumen = 100, or the rescaled lumen, and fixed N_c).</p>")
    body.append("<h2>Resolved spec</h2>" + pre_json(run.get("spec", {})))
    prov = [(k, run.get(k)) for k in ("run_id", "seed", "version", "created", "status", "message", "steps", "wall_s")]
    prov.append(("file", rel(h5, out)))  # relative: no absolute path of this machine
    body.append("<h2>Provenance</h2>" + key_values([(k, number(v, ".6g") if isinstance(v, float) else v)
                                                    for k, v in prov]))
    body.append("<details><summary>Rules of the simulation</summary>" + pre_json(run.get("rules", {}))
                + "</details>")
    text = page(f"Run {rid}", "\n".join(body), out, report_dir / "assets", nav=nav)
    return write_page(out, text)


def row_dict(row: Any) -> dict:
    """A catalog row (pandas Series) as a plain dict."""
    return {k: (None if _isna(v) else v) for k, v in dict(row).items()}


def _isna(v: Any) -> bool:
    import pandas as pd

    try:
        return bool(pd.isna(v))
    except (TypeError, ValueError):  # an array-like value
        return False
