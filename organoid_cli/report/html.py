"""HTML of the report pages: the page frame (one stylesheet and plotly.js from the
report's assets/, by relative links, so the pages open from file:// without a network),
escaped text, tables, links, and plotly figures as <div>s.

Every link is written relative to the page that holds it (:func:`rel`), so the report
directory can be moved or copied together with the results directory."""
from __future__ import annotations

import html
import json
import os
import re
from pathlib import Path
from typing import Any, Iterable

from .assets import CSS_NAME, FIGURE_SCRIPT_TYPE, LOADER_NAME, PLOTLY_GZ_NAME

#: plotly's modebar without the plotly logo and the "edit in the cloud" button
PLOTLY_CONFIG = {"displaylogo": False, "responsive": True}


def esc(text: Any) -> str:
    """``text`` as HTML text (quotes escaped too)."""
    return html.escape(str(text), quote=True)


def rel(target: Path, page: Path) -> str:
    """The link from page ``page`` to ``target`` (relative, forward slashes)."""
    return Path(os.path.relpath(Path(target).resolve(), Path(page).resolve().parent)).as_posix()


def link(href: str, text: Any, cls: str | None = None) -> str:
    """An <a> element."""
    c = f' class="{esc(cls)}"' if cls else ""
    return f'<a href="{esc(href)}"{c}>{esc(text)}</a>'


def number(x: Any, spec: str = ".4g") -> str:
    """A number as text (blank for None / NaN; other values as given)."""
    try:
        f = float(x)
    except (TypeError, ValueError):
        return "" if x is None else str(x)
    if f != f:
        return ""
    if float(f).is_integer() and abs(f) < 1e12 and "e" not in spec:
        return str(int(f))
    return format(f, spec)


def table(header: Iterable[str], rows: Iterable[Iterable[str]], cls: str = "data", raw: bool = False) -> str:
    """A <table>; cells are escaped unless ``raw`` (then they are HTML already)."""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c if raw else esc(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f'<table class="{esc(cls)}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def key_values(pairs: Iterable[tuple[str, Any]], raw: bool = False) -> str:
    """A two-column table of name / value."""
    rows = "".join(f"<tr><th>{esc(k)}</th><td>{v if raw else esc(v)}</td></tr>" for k, v in pairs)
    return f'<table class="kv"><tbody>{rows}</tbody></table>'


def pre_json(data: Any) -> str:
    """Data as indented JSON in a <pre>."""
    return f"<pre>{esc(json.dumps(data, indent=2, sort_keys=True, default=str))}</pre>"


def image(src: str, alt: str, width: int | None = None) -> str:
    """An <img> in a link to the full-size image."""
    w = f' width="{width}"' if width else ""
    return f'<a href="{esc(src)}"><img src="{esc(src)}" alt="{esc(alt)}"{w}></a>'


def figure_div(fig, div_id: str, post_script: str | None = None, height: int | None = None) -> str:
    """A plotly figure as a <div> and its script, of type FIGURE_SCRIPT_TYPE: the page
    frame's loader runs it once it has unpacked plotly.js (report/assets.py)."""
    if height:
        fig.update_layout(height=height)
    html_text = fig.to_html(full_html=False, include_plotlyjs=False, div_id=div_id, config=PLOTLY_CONFIG,
                            post_script=post_script)
    deferred = re.sub(r'<script(?: type="text/javascript")?>', f'<script type="{FIGURE_SCRIPT_TYPE}">', html_text)
    if f'<script type="{FIGURE_SCRIPT_TYPE}">' not in deferred:  # plotly changed its markup
        raise RuntimeError("plotly's figure HTML has no <script> to defer")
    return deferred


def page(title: str, body: str, page_path: Path, assets_dir: Path, nav: list[tuple[str, str]] | None = None,
         plotly: bool = True) -> str:
    """A whole HTML page: the title, a navigation line of (href, text), the body."""
    css = rel(assets_dir / CSS_NAME, page_path)
    script = "".join(f'<script defer src="{esc(rel(assets_dir / name, page_path))}"></script>'
                     for name in (PLOTLY_GZ_NAME, LOADER_NAME)) if plotly else ""
    links = " &middot; ".join(link(h, t) for h, t in (nav or []))
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{esc(title)}</title><link rel=\"stylesheet\" href=\"{esc(css)}\">{script}</head>"
            f"<body><nav>{links}</nav><h1>{esc(title)}</h1>\n{body}\n"
            "<footer>written by <code>organoid report</code></footer></body></html>\n")


def write_page(path: Path, text: str) -> Path:
    """Write a page atomically (temporary name, then rename)."""
    from ..campaign.results_dir import write_text_atomically

    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text_atomically(path, text)
