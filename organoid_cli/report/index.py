"""The index page of a report: REPORT/index.html.

Sections: the campaign (name, the sweep spec as given, where the results are), the runs
(counts by status, done and pending, core-hours spent), the phase diagram of every
(k_T1^(0), N_c) slice as an interactive plotly chart whose points open their run page
(and as the static figure of `organoid plot phase-diagram`), the other figures
(figures.py), the comparison with the paper (paper.py) and the table of all runs.
"""
from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

from . import paper
from .figures import Figure
from .html import esc, figure_div, image, key_values, link, number, page, pre_json, rel, table
from .runpage import comparison_table, page_path, swatch

INDEX = "index.html"
#: what a point of the interactive diagram shows when none of its runs has a label
PENDING, UNCLASSIFIED, FAILED = "pending", "not classified", "failed"
EXTRA_COLORS = {PENDING: "#FFFFFF", UNCLASSIFIED: "#000000", FAILED: "#B3261E"}
#: opens a point's run page when it is clicked (the link is the point's customdata)
CLICK_SCRIPT = ("var gd = document.getElementById('{plot_id}');"
                "gd.on('plotly_click', function (ev) {{ var u = ev.points[0].customdata;"
                " if (u) {{ window.location.href = u; }} }});")


def _color(label: str) -> str:
    from ..plot.style import label_color

    return EXTRA_COLORS.get(label, label_color(label))


def slices_of(df) -> list[tuple[float, int]]:
    """The (k_T1^(0), N_c) slices of a catalog (pending runs included), sorted."""
    pairs = set()
    for k, n in zip(df["k_t1"], df["n_cells"]):
        try:
            pairs.add((round(float(k), 6), int(n)))
        except (TypeError, ValueError):
            continue
    return sorted(pairs)


def point_summary(rows: list[dict], has_page: set[str]) -> dict[str, Any]:
    """One (alpha, beta) point of a slice: its label (most frequent; else unstable,
    pending, failed or not classified), the runs, and the run page the point opens."""
    from ..plot.selection import mode_label

    labelled = [r for r in rows if isinstance(r.get("label"), str) and r.get("status") in ("finished", "converged")]
    label = mode_label(r["label"] for r in labelled)
    if label is None:
        statuses = {r.get("status") for r in rows}
        label = ("unstable" if "unstable" in statuses else UNCLASSIFIED if statuses & {"finished", "converged"}
                 else PENDING if "pending" in statuses else FAILED)
    pick = [r for r in rows if r.get("label") == label and r["run_id"] in has_page]
    pick = pick or [r for r in rows if r["run_id"] in has_page]
    done = sum(r.get("status") != "pending" for r in rows)
    return {"label": label, "runs": rows, "done": done, "open": pick[0]["run_id"] if pick else None}


def phase_chart(rows: list[dict], has_page: set[str], index_path: Path, report_dir: Path, title: str):
    """The interactive phase diagram of one slice (plotly) and its points table rows."""
    import plotly.graph_objects as go

    from ..plot.style import label_key

    points: dict[tuple[float, float], list[dict]] = {}
    for r in rows:
        points.setdefault((round(float(r["alpha"]), 6), round(float(r["beta"]), 6)), []).append(r)
    summaries = {ab: point_summary(rs, has_page) for ab, rs in sorted(points.items())}
    n_axis = max(len({a for a, _ in points}), len({b for _, b in points}), 1)
    size = max(9, min(38, int(420 / n_axis)))
    fig = go.Figure()
    for lab in sorted({s["label"] for s in summaries.values()}, key=label_key):
        sel = [(ab, s) for ab, s in summaries.items() if s["label"] == lab]
        links = [rel(page_path(report_dir, s["open"]), index_path) if s["open"] else "" for _, s in sel]
        hover = [f"\u03b1 = {a:g}, \u03b2 = {b:g}<br>{lab}<br>{s['done']} of {len(s['runs'])} run(s) done"
                 + ("<br>click: open the run page" if s["open"] else "") for (a, b), s in sel]
        fig.add_trace(go.Scatter(
            x=[a for (a, _), _ in sel], y=[b for (_, b), _ in sel], mode="markers", name=f"{lab} ({len(sel)})",
            customdata=links, hovertext=hover, hoverinfo="text",
            marker=dict(symbol="square", size=size, color=_color(lab), line=dict(color="#777777", width=1))))
    fig.update_layout(title=dict(text=title, x=0.01, font=dict(size=13)), height=520, width=640,
                      xaxis=dict(title="apical tension \u03b1", zeroline=False, constrain="domain"),
                      yaxis=dict(title="basal tension \u03b2", zeroline=False, scaleanchor="x", scaleratio=1),
                      legend=dict(title="label (points)"), margin=dict(l=60, r=10, t=40, b=50),
                      plot_bgcolor="#FAFAFA")
    table_rows = []
    for (a, b), s in summaries.items():
        runs = ", ".join(link(rel(page_path(report_dir, r["run_id"]), index_path), r["run_id"][:8])
                         if r["run_id"] in has_page else f'<span class="pending">{esc(r["run_id"][:8])} '
                                                         f'({esc(r.get("status"))})</span>' for r in s["runs"])
        table_rows.append([esc(f"{a:g}"), esc(f"{b:g}"), swatch(_color(s["label"])) + esc(s["label"]),
                           esc(f"{s['done']} / {len(s['runs'])}"), runs])
    return fig, table_rows


def _figure_html(figs: list[Figure], index_path: Path) -> str:
    parts = []
    for f in figs:
        if f.path is None:
            parts.append(f'<figure><figcaption><b>{esc(f.title)}</b>: not drawn: {esc(f.note)}</figcaption></figure>')
        else:
            parts.append(f"<figure>{image(rel(f.path, index_path), f.title, 560)}<figcaption><b>{esc(f.title)}"
                         f"</b>. {esc(f.caption)}</figcaption></figure>")
    return '<div class="figures">' + "".join(parts) + "</div>"


def _campaign_html(results: Path, manifest: dict | None, index_path: Path) -> str:
    from ..campaign.results_dir import CATALOG

    pairs = [("results", esc(f"{results.resolve().name} ({rel(results, index_path)}/ from this page)"))]
    if manifest:
        pairs.insert(0, ("sweep", esc(manifest.get("name", ""))))
        if manifest.get("source"):
            pairs.append(("sweep file", esc(manifest["source"])))
        if manifest.get("refinement"):
            pairs.append(("refinement", esc(manifest["refinement"].get("text", ""))))
    if (results / CATALOG).is_file():
        pairs.append(("catalog", link(rel(results / CATALOG, index_path), CATALOG)))
    body = key_values(pairs, raw=True)
    if manifest and manifest.get("sweep"):
        body += "<details><summary>Sweep spec</summary>" + pre_json(manifest["sweep"]) + "</details>"
    return body


def _runs_html(df) -> str:
    counts = Counter(df["status"])
    done = sum(n for s, n in counts.items() if s != "pending")
    wall = float(df["wall_s"].fillna(0).astype(float).sum()) if "wall_s" in df else 0.0
    parts = [f"<p>{done} of {len(df)} runs done"
             + (f', <span class="pending">{counts["pending"]} pending</span> (the sweep is not finished: '
                "rerun <code>organoid report</code> later to add them)" if counts.get("pending") else "")
             + f"; {wall / 3600:.3f} core-hours spent (sum of the runs' wall times).</p>",
             table(["status", "runs"], [[s, str(n)] for s, n in sorted(counts.items())])]
    return "".join(parts)


def _paper_html(comps: list[dict], index_path: Path, report_dir: Path, rows_of: dict) -> str:
    if not comps:
        return ('<p class="note">No run of this campaign matches a statement of the paper (organoid_cli/report/'
                "paper.py: the statements are about N_c = 300, v_lumen = 100, or the rescaled lumen, at fixed "
                "N_c; Fig. 1d needs k_T1^(0) = 200 with the linear profile).</p>")
    agree = paper.agreement(comps)
    lines = [f"<li><b>{c['agree']} of {c['compared']}</b> agree at scope <i>{esc(s)}</i>: "
             f"{esc(paper.SCOPE_TEXT[s])}</li>" for s, c in agree.items()]
    stmt_rows = []
    for st in paper.per_statement(comps):
        counts = "; ".join(f"{c['agree']}/{c['compared']} ({s})" for s, c in st["counts"].items())
        stmt_rows.append([f"{esc(st['where'])}<blockquote>{esc(st['sentence'])}</blockquote>",
                          esc(st["tolerance"]), esc(counts)])
    return ("<ul>" + "".join(lines) + "</ul>"
            + table(["statement", "tolerance", "agree / compared (scope)"], stmt_rows, raw=True)
            + "<details open><summary>Run by run</summary>"
            + comparison_table(comps, index_path, report_dir, rows_of) + "</details>")


def _all_runs_html(df, has_page: set[str], index_path: Path, report_dir: Path) -> str:
    rows = []
    for r in df.to_dict("records"):
        rid = r["run_id"]
        name = link(rel(page_path(report_dir, rid), index_path), rid) if rid in has_page else esc(rid)
        label = r.get("label") if isinstance(r.get("label"), str) else ""
        rows.append([name, esc(r.get("status")), esc(number(r.get("alpha"))), esc(number(r.get("beta"))),
                     esc(number(r.get("k_t1"))), esc(number(r.get("n_cells"))), esc(number(r.get("replica"))),
                     (swatch(_color(label)) + esc(label)) if label else "",
                     esc(number(r.get("shape_reduced_volume"), ".4f")), esc(number(r.get("final_t"))),
                     esc(number(r.get("wall_s"), ".1f"))])
    return table(["run", "status", "\u03b1", "\u03b2", "k_T1\u207d\u2070\u207e", "N_c", "replica", "label", "v",
                  "final t", "wall s"], rows, raw=True)


def write_index(results: Path, report_dir: Path, df, manifest: dict | None, has_page: set[str],
                figures: dict[str, list[Figure]], slices: list[tuple[float, int]]) -> Path:
    """Write REPORT/index.html from the catalog ``df`` (pending rows included)."""
    from .html import write_page

    index_path = report_dir / INDEX
    name = (manifest or {}).get("name") or results.resolve().name
    records = df.to_dict("records")
    body = ["<h2>Campaign</h2>", _campaign_html(results, manifest, index_path),
            "<h2>Runs</h2>", _runs_html(df), "<h2>Phase diagrams</h2>",
            '<p class="note">One chart per (k_T1\u207d\u2070\u207e, N_c) slice, in the label colours of '
            "<code>organoid plot</code>; hover a point for its runs, click it to open its run page (the table "
            "under each chart links every run).</p>"]
    for i, (k, n) in enumerate(slices):
        rows = [r for r in records if _in_slice(r, k, n)]
        fig, point_rows = phase_chart(rows, has_page, index_path, report_dir,
                                      f"k_T1\u207d\u2070\u207e = {k:g}, N_c = {n}")
        body.append(f"<h3>k_T1\u207d\u2070\u207e = {esc(f'{k:g}')}, N_c = {n}</h3>")
        body.append(figure_div(fig, f"phase{i}", post_script=CLICK_SCRIPT))
        if i < len(figures.get("phase", [])):
            body.append(_figure_html([figures["phase"][i]], index_path))
        body.append("<details><summary>Points</summary>"
                    + table(["\u03b1", "\u03b2", "label", "done", "runs"], point_rows, raw=True) + "</details>")
    for section in ("reduced volume", "vesicle plane", "thickness"):
        if figures.get(section):
            body.append(f"<h2>{esc(section.capitalize())}</h2>" + _figure_html(figures[section], index_path))
    comps = paper.compare_catalog(df[df["run_id"].isin(has_page)])
    rows_of = {r["run_id"]: r for r in records}
    body.append("<h2>Compared with the paper</h2>" + _paper_html(comps, index_path, report_dir, rows_of))
    body.append("<h2>All runs</h2>" + _all_runs_html(df, has_page, index_path, report_dir))
    text = page(f"Campaign report: {name}", "\n".join(body), index_path, report_dir / "assets")
    return write_page(index_path, text)


def _in_slice(r: dict, k: float, n: int) -> bool:
    try:
        return abs(float(r["k_t1"]) - k) < 1e-6 and int(r["n_cells"]) == n
    except (TypeError, ValueError):
        return False

