"""The files every report page shares, in REPORT/assets/: plotly.js (copied once from the
installed plotly package, so the pages need no network) and the stylesheet."""
from __future__ import annotations

from pathlib import Path

ASSETS_DIR = "assets"
PLOTLY_NAME = "plotly.min.js"
CSS_NAME = "report.css"

CSS = """\
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 1.2em auto; max-width: 72em;
       padding: 0 1em; color: #1b1b1b; line-height: 1.4; }
nav { font-size: 0.9em; margin-bottom: 0.6em; }
h1 { font-size: 1.5em; margin: 0.2em 0 0.6em; }
h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ddd; }
h3 { font-size: 1.05em; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.88em; }
th, td { border: 1px solid #d8d8d8; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
table.data thead th { background: #f1f1f1; }
table.kv th { background: #f7f7f7; font-weight: 600; }
td.agree, span.agree { color: #006b3c; font-weight: 600; }
td.disagree, span.disagree { color: #b3261e; font-weight: 600; }
span.swatch { display: inline-block; width: 0.9em; height: 0.9em; border: 1px solid #777;
              vertical-align: middle; margin-right: 0.3em; }
.pending { color: #777; }
.figures { display: flex; flex-wrap: wrap; gap: 1em; }
.figures figure { margin: 0; }
figcaption { font-size: 0.85em; color: #444; max-width: 36em; }
img { max-width: 100%; border: 1px solid #eee; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.8em; max-height: 30em; }
blockquote { margin: 0.3em 0 0.3em 1em; color: #444; font-style: italic; }
.note { color: #555; font-size: 0.9em; }
footer { margin-top: 3em; font-size: 0.8em; color: #888; }
"""


def plotly_source() -> Path:
    """The minified plotly.js that ships with the installed plotly package."""
    import plotly

    path = Path(plotly.__file__).parent / "package_data" / PLOTLY_NAME
    if not path.is_file():  # pragma: no cover - every plotly wheel has it
        raise FileNotFoundError(f"{path}: plotly.js not found in the plotly package")
    return path


def write_assets(report_dir: Path) -> Path:
    """Write REPORT/assets/ (plotly.js only when missing or of another size); return it."""
    from ..campaign.results_dir import copy_file_atomically, write_text_atomically

    assets = report_dir / ASSETS_DIR
    assets.mkdir(parents=True, exist_ok=True)
    src = plotly_source()
    dst = assets / PLOTLY_NAME
    if not dst.is_file() or dst.stat().st_size != src.stat().st_size:
        copy_file_atomically(src, dst)
    css = assets / CSS_NAME
    if not css.is_file() or css.read_text() != CSS:
        write_text_atomically(css, CSS)
    return assets
