"""The files every report page shares, in REPORT/assets/: plotly.js, compressed, with the
loader that unpacks it in the browser, and the stylesheet.

plotly.js is taken from the installed plotly package, so the pages need no network.  Its
4.8 MB are most of a report, and every trace type is in it: the partial bundles that
carry only the types a report draws (scatter, mesh3d) are not on PyPI, and building one
needs plotly.js's own toolchain.  So the report keeps the full bundle, gzip-compressed
(level 9, about a third of the size) and base64-encoded into a script
(``plotly.min.js.gz.js``, which sets ``window.ORGANOID_PLOTLY_GZ``); ``plotly-loader.js``
decodes it with the browser's ``DecompressionStream`` (every current browser), runs it,
and then runs the pages' figure scripts, which :func:`organoid_cli.report.html.figure_div`
writes as ``<script type="text/x-plotly-figure">`` so that they wait for plotly.  A
``fetch`` of the compressed file would be simpler but is refused on ``file://`` pages.
"""
from __future__ import annotations

import base64
import gzip
from pathlib import Path

ASSETS_DIR = "assets"
PLOTLY_NAME = "plotly.min.js"
#: the compressed plotly.js (a script defining window.ORGANOID_PLOTLY_GZ) and its loader
PLOTLY_GZ_NAME = "plotly.min.js.gz.js"
LOADER_NAME = "plotly-loader.js"
#: the type of the pages' figure scripts, run by the loader once plotly is there
FIGURE_SCRIPT_TYPE = "text/x-plotly-figure"
CSS_NAME = "report.css"

LOADER = """\
// organoid report: unpack plotly.js (gzip, base64 in plotly.min.js.gz.js), then draw the figures.
(function () {
  "use strict";
  function drawFigures() {
    document.querySelectorAll('script[type="%(type)s"]').forEach(function (old) {
      var s = document.createElement("script");
      s.textContent = old.textContent;
      old.replaceWith(s);
    });
  }
  function fail(err) {
    var p = document.createElement("p");
    p.className = "note";
    p.textContent = "The interactive figures need a browser with DecompressionStream (" + err + ").";
    document.body.insertBefore(p, document.body.firstChild);
  }
  try {
    var bin = atob(window.ORGANOID_PLOTLY_GZ), bytes = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    var stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
    new Response(stream).text().then(function (code) {
      (0, eval)(code);
      drawFigures();
    }).catch(fail);
  } catch (err) { fail(err); }
})();
""" % {"type": FIGURE_SCRIPT_TYPE}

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


def compressed_plotly(source: Path) -> str:
    """The script that carries plotly.js ``source`` gzip-compressed and base64-encoded.

    Compressed with ``mtime=0``, so the same plotly.js gives the same file."""
    packed = base64.b64encode(gzip.compress(source.read_bytes(), compresslevel=9, mtime=0)).decode("ascii")
    return (f"// plotly.js ({source.name}, {source.stat().st_size} bytes), gzip + base64; "
            f"unpacked by {LOADER_NAME}\nwindow.ORGANOID_PLOTLY_GZ = \"{packed}\";\n")


def write_assets(report_dir: Path) -> Path:
    """Write REPORT/assets/ (the compressed plotly.js only when missing or made from
    another plotly.js, which its first line names); return it."""
    from ..campaign.results_dir import write_text_atomically

    assets = report_dir / ASSETS_DIR
    assets.mkdir(parents=True, exist_ok=True)
    src = plotly_source()
    dst = assets / PLOTLY_GZ_NAME
    stamp = f"// plotly.js ({src.name}, {src.stat().st_size} bytes)"
    if not dst.is_file() or not dst.open().readline().startswith(stamp):
        write_text_atomically(dst, compressed_plotly(src))
    old = assets / PLOTLY_NAME  # the uncompressed copy of earlier versions
    if old.is_file():
        old.unlink()
    loader = assets / LOADER_NAME
    if not loader.is_file() or loader.read_text() != LOADER:
        write_text_atomically(loader, LOADER)
    css = assets / CSS_NAME
    if not css.is_file() or css.read_text() != CSS:
        write_text_atomically(css, CSS)
    return assets
