"""``organoid report RESULTS``: a campaign report as a static site that opens from file://.

Layout of REPORT (RESULTS/report/ by default)::

    index.html          the campaign: runs by status, phase diagrams, figures, paper comparison
    runs/<run_id>.html  one page per run with a file: 3D shape, traces, evidence, spec
    figures/*.png       the static figures of `organoid plot` (figures.py)
    vtk/<run_id>.vtu    the final shape of each run for ParaView (organoid_cli/export.py)
    assets/             plotly.js gzip-compressed, its loader (report/assets.py) and report.css
    report.json         what the pages were drawn from (manifest.py)

Modules: html (page frame, tables, links), assets, shape3d (the 3D view), runpage,
figures, index, paper (the paper's statements and the comparison), manifest (what
changed since the last report), build (the whole report).  The interactive parts are
plotly's (the optional extra ``report``); without plotly :func:`require_plotly` raises
ReportError with one line naming the extra.
"""
from __future__ import annotations

#: the pip extra that brings the report's dependencies
EXTRA = "report"


class ReportError(ValueError):
    """A report that cannot be written; one line saying why."""


def require_plotly() -> None:
    """ReportError (one line, naming the extra) unless plotly can be imported."""
    try:
        import plotly  # noqa: F401
        import plotly.graph_objects  # noqa: F401
    except ImportError as err:
        raise ReportError(f"organoid report needs plotly ({err}): install the '{EXTRA}' extra, "
                          f"pip install 'organoid[{EXTRA}]'") from None


def build_report(results, out=None, log=None):
    """Write (or bring up to date) the report of a results directory; see build.py."""
    from .build import build_report as build

    return build(results, out, log)


__all__ = ["EXTRA", "ReportError", "build_report", "require_plotly"]
