"""The campaign report (organoid_cli/report/, `organoid report`), built from the session
fixture ``plot_results`` (12 short N_c = 100 runs, analysed and classified; two k_T1
slices): every link and image resolves, the pages show what they should, a rerun redraws
only what changed, a sweep still running shows its pending runs, the missing extra is
one line and exit 2, the paper's statements are judged as the table says, and the pages
work in a real browser from file:// (test_report_in_a_browser)."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

pytest.importorskip("plotly", reason="the report needs the 'report' extra (plotly)")

from typer.testing import CliRunner  # noqa: E402

from organoid_cli.cli.app import app  # noqa: E402
from organoid_cli.report import build_report  # noqa: E402
from organoid_cli.report import assets, paper  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


class _Links(HTMLParser):
    """Every href and src of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("href", "src") and value:
                self.links.append(value)


def page_links(page: Path) -> list[str]:
    """The href/src of a page plus the run-page links its plotly charts carry (customdata)."""
    parser = _Links()
    text = page.read_text()
    parser.feed(text)
    charts = re.findall(r'"((?:\.\./)?runs/[0-9a-f]+\.html)"', text)
    return parser.links + charts


def unresolved(report: Path) -> list[str]:
    """Links of every page of ``report`` that do not resolve to an existing file."""
    bad = []
    for page in sorted(report.rglob("*.html")):
        for href in page_links(page):
            url = urlparse(href)
            if url.scheme or href.startswith("#"):
                bad.append(f"{page.name}: {href} (not a local file)")
                continue
            target = (page.parent / unquote(url.path)).resolve()
            if not target.is_file():
                bad.append(f"{page.relative_to(report)}: {href}")
    return bad


def _runner() -> CliRunner:
    try:  # click < 8.2 mixes stderr into stdout unless told not to
        return CliRunner(mix_stderr=False)
    except TypeError:
        return CliRunner()


@pytest.fixture(scope="module")
def campaign(plot_results, tmp_path_factory):
    """A copy of the plot fixture results with its report in RESULTS/report (the default)."""
    results = tmp_path_factory.mktemp("report") / "res"
    shutil.copytree(plot_results, results)
    t0 = time.perf_counter()
    result = build_report(results)
    return results, result, time.perf_counter() - t0


def test_report_layout_and_every_link_resolves(campaign):
    results, result, _ = campaign
    report = results / "report"
    assert result.index == report / "index.html" and result.index_drawn
    runs = sorted(p.stem for p in (results / "runs").glob("*.h5"))
    assert sorted(result.drawn) == runs and result.pending == 0
    assert sorted(p.stem for p in (report / "runs").glob("*.html")) == runs
    assert sorted(p.stem for p in (report / "vtk").glob("*.vtu")) == runs
    packed = (report / "assets" / "plotly.min.js.gz.js").stat().st_size
    assert 1_000_000 < packed < 0.5 * assets.plotly_source().stat().st_size  # compressed, whole
    assert not (report / "assets" / "plotly.min.js").exists()
    assert unresolved(report) == []
    # every page loads plotly.js from the report's own assets, nothing from a network, and
    # its figure scripts wait for the loader; no absolute path of this machine anywhere
    for page in report.rglob("*.html"):
        text = page.read_text()
        assert "assets/plotly.min.js.gz.js" in text and "assets/plotly-loader.js" in text
        assert not re.search(r'(src|href)="(https?:)?//', text), page
        assert str(results.resolve()) not in text and str(Path.home()) + "/" not in text, page
        assert "<script>" not in text
    assert str(results.resolve()) not in (report / "report.json").read_text()


def test_index_shows_the_campaign(campaign):
    results, _, _ = campaign
    text = (results / "report" / "index.html").read_text()
    assert "Campaign report: plots" in text
    assert "12 of 12 runs done" in text and "core-hours" in text
    # one interactive diagram per (k_T1, N_c) slice, each point linking a run page
    assert 'id="phase0"' in text and 'id="phase1"' in text and 'id="phase2"' not in text
    assert "k_T1\u207d\u2070\u207e = 100, N_c = 100" in text
    assert len(set(re.findall(r'"runs/([0-9a-f]+)\.html"', text))) >= 8  # 2 slices x 4 points
    for png in ("phase_k0_n100.png", "phase_k100_n100.png", "reduced_volume.png", "vesicle_n100.png"):
        assert f'src="figures/{png}"' in text, png
    # N_c = 100 with the rescaled lumen: compared, at the scope the paper makes no claim for
    assert "Compared with the paper" in text and "scope <i>beyond</i>" in text


def test_run_page_shows_the_run(campaign):
    results, _, _ = campaign
    page = sorted((results / "report" / "runs").glob("*.html"))[0]
    text = page.read_text()
    for part in ('id="shape3d"', '"type":"mesh3d"', 'id="traces"', "Classification evidence",
                 "Resolved spec", "Provenance", "HDF5 run file", "VTK export", "Compared with the paper"):
        assert part in text, part
    for mode in ("polygon class", "height", "curvature", "features", "cutaway"):
        assert f'"label":"{mode}"' in text, mode
    assert f'href="../../runs/{page.stem}.h5"' in text


def test_rerun_redraws_only_what_changed(campaign, tmp_path):
    from organoid_cli.analysis.runs import classify_file, load_thresholds

    src, _, _ = campaign
    results = tmp_path / "res"
    shutil.copytree(src, results)
    report = results / "report"
    again = build_report(results)
    assert again.drawn == [] and again.removed == [] and not again.index_drawn
    assert len(again.kept) == 12
    before = {p: p.stat().st_mtime_ns for p in report.rglob("*") if p.is_file() and p.name != "report.json"}
    # a touched file with the same bytes is not redrawn
    run_files = sorted((results / "runs").glob("*.h5"))
    os.utime(run_files[1])
    assert build_report(results).drawn == []
    # reclassifying one run changes its file: its page and the index are redrawn, nothing else
    classify_file(run_files[0], load_thresholds(None, ["spherical_min_v=0.999"]))
    changed = build_report(results)
    assert changed.drawn == [run_files[0].stem] and changed.index_drawn
    after = {p: p.stat().st_mtime_ns for p in before}
    redrawn = {p.relative_to(report).as_posix() for p in before if after[p] != before[p]}
    assert f"runs/{run_files[0].stem}.html" in redrawn
    assert not {p for p in redrawn if p.startswith("runs/")} - {f"runs/{run_files[0].stem}.html"}
    assert not {p for p in redrawn if p.startswith("assets/")}
    assert unresolved(report) == []


def test_a_sweep_still_running_shows_pending_runs(campaign, tmp_path):
    src, _, _ = campaign
    results = tmp_path / "res"
    shutil.copytree(src, results)
    gone = sorted((results / "runs").glob("*.h5"))[-1]
    gone.unlink()  # as if that run had not finished yet: the sweep manifest still lists it
    result = build_report(results)
    assert result.pending == 1 and result.removed == [gone.stem] and result.drawn == []
    assert not (results / "report" / "runs" / f"{gone.stem}.html").exists()
    text = (results / "report" / "index.html").read_text()
    assert "11 of 12 runs done" in text and "1 pending" in text
    assert f"{gone.stem[:8]} (pending)" in text
    assert unresolved(results / "report") == []


def test_cli_report(campaign):
    results, _, _ = campaign
    res = _runner().invoke(app, ["report", str(results)])
    assert res.exit_code == 0, res.output
    assert f"report: {(results / 'report' / 'index.html').resolve()}" in res.stdout
    assert "0 run page(s) drawn" in res.stdout


def test_cli_report_refuses_a_non_results_directory(tmp_path):
    res = _runner().invoke(app, ["report", str(tmp_path)])
    assert res.exit_code == 2
    assert res.stderr.strip().splitlines() == [f"organoid: error: {tmp_path}: not a results directory "
                                               f"(no runs/ and no sweep.json)"]


def test_missing_extra_is_one_line_and_exit_2(campaign, tmp_path):
    """Without plotly (an import that fails, as on an install without the extra)."""
    results, _, _ = campaign
    fake = tmp_path / "site"
    (fake / "plotly").mkdir(parents=True)
    (fake / "plotly" / "__init__.py").write_text("raise ImportError('No module named plotly')\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(fake), str(ROOT)])}
    proc = subprocess.run([sys.executable, "-c", "from organoid_cli.cli.app import app; app()", "report",
                           str(results), "-o", str(tmp_path / "out")], capture_output=True, text=True, env=env,
                          timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("organoid: error: organoid report needs plotly")
    assert "'report' extra" in lines[0] and "pip install 'organoid[report]'" in lines[0]
    assert not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------- the paper


def _row(**kw):
    base = {"run_id": "r", "status": "finished", "n_cells": 300, "v_lumen_target": 100.0, "k_t1": 200.0,
            "profile": "linear", "growth": False, "activity_scheme": "rate"}
    return {**base, **kw}


def test_fig1d_points_are_judged_by_their_label():
    ok = paper.compare_row(_row(alpha=0.7, beta=0.5, label="branched"))
    assert [(c["key"], c["scope"], c["agrees"]) for c in ok if c["key"].startswith("fig1d")] == [
        ("fig1d-branched", "paper", True)]
    bad = paper.compare_row(_row(alpha=1.1, beta=0.5, label="branched"))
    assert [(c["key"], c["expected"], c["ours"], c["agrees"]) for c in bad if c["key"].startswith("fig1d")] == [
        ("fig1d-budded", "budded", "branched", False)]
    assert paper.compare_row(_row(alpha=0.7, beta=0.5, label="branched", profile="step")) == [
        c for c in ok if not c["key"].startswith("fig1d")]


def test_k0_domain_rules_and_their_margin():
    k0 = dict(k_t1=0.0, profile="none")
    keys = lambda row: {c["key"]: c["agrees"] for c in paper.compare_row(row) if c["key"].startswith("k0")}  # noqa
    assert keys(_row(alpha=1.2, beta=1.2, label="spherical", **k0)) == {"k0-spherical": True}
    assert keys(_row(alpha=1.5, beta=0.3, label="spherical", **k0)) == {"k0-budded": False}
    assert keys(_row(alpha=0.5, beta=1.1, label="stomatocyte", **k0)) == {"k0-stomatocyte": True}
    assert keys(_row(alpha=0.3, beta=0.3, status="unstable", label=None, **k0)) == {"k0-nonphysical": True}
    assert keys(_row(alpha=0.95, beta=0.95, label="spherical", **k0)) == {}  # alpha + beta = 1.9: borderline
    assert keys(_row(alpha=1.2, beta=1.2, label="spherical")) == {}  # k_T1 = 200: not a k_T1 = 0 rule


def test_scopes_and_quantitative_statements():
    from organoid_cli.analysis.theory import flat_height, reduced_volume_line, slope_line
    from organoid_cli.model.protocol import rescaled_lumen_volume

    assert paper.scope_of(_row()) == "paper"
    assert paper.scope_of(_row(n_cells=100, v_lumen_target=rescaled_lumen_volume(100))) == "beyond"
    assert paper.scope_of(_row(n_cells=200, v_lumen_target=rescaled_lumen_volume(200))) == "rescaled"
    assert paper.scope_of(_row(n_cells=200, v_lumen_target=100.0)) is None
    assert paper.scope_of(_row(growth=True)) is None
    v = float(reduced_volume_line(1.2, 300))
    n, k = float(flat_height(1.2)), float(slope_line(0.7, 0.5))
    row = _row(alpha=0.7, beta=0.5, label="branched", shape_reduced_volume=v + 0.04, midplane_volume=220.0,
               fit_n=1.05 * n, fit_k=k + 0.2, delta=0.1)
    got = {c["key"]: c["agrees"] for c in paper.compare_row(row)}
    assert got == {"fig1d-branched": True, "fig1g-line": True, "fig3-fits": False, "fig3-delta-sign": True}
    counts = paper.agreement(paper.compare_row(row))
    assert counts == {"paper": {"compared": 4, "agree": 3}}



# ----------------------------------------------------------------------------- a real browser

CHROMIUM_FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                  "--disable-quic", "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--window-size=1280,1000")


def _chromium() -> tuple[str, str] | None:
    """(browser, driver) of Debian's chromium and chromium-driver (.ci/run installs them)."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    """Headless Chromium driven by selenium with chromedriver (console logged)."""
    found = _chromium()
    if found is None:
        pytest.skip("no chromium + chromedriver installed (Debian packages chromium, chromium-driver; "
                    ".ci/run installs them)")
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium (test extra) is not installed")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = found[0]
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(found[1]), options=options)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()


def _open(driver, page: Path) -> list[dict]:
    """Load a page from file://, wait until plotly has drawn its charts; the console's errors."""
    from selenium.webdriver.support.ui import WebDriverWait

    driver.get_log("browser")  # drop what an earlier page logged
    driver.get(page.resolve().as_uri())
    WebDriverWait(driver, 60).until(lambda d: d.execute_script(
        "return document.readyState === 'complete' && "
        "Array.from(document.querySelectorAll('.plotly-graph-div')).every(g => g._fullLayout)"))
    time.sleep(1.0)
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def _resources_ok(driver) -> list[str]:
    """Images not loaded, and the stylesheet or plotly.js not in effect (a file:// load
    that fails is also a console error: see test_browser_check_sees_a_missing_file)."""
    return driver.execute_script("""
        const bad = [];
        for (const im of document.images) { if (!(im.complete && im.naturalWidth > 0)) bad.push(im.src); }
        if (getComputedStyle(document.body).maxWidth === 'none') bad.push('report.css not applied');
        if (typeof Plotly === 'undefined') bad.push('plotly.js not loaded');
        return bad;""")


def _drawn_fraction(png: bytes) -> tuple[float, int]:
    """(share of pixels that are not background white, distinct colours) of a screenshot."""
    import io

    import numpy as np
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    h = img.shape[0]
    body = img[int(0.2 * h):]  # below the title and the menus
    ink = np.any(body < 235, axis=2)
    return float(ink.mean()), len(np.unique(body.reshape(-1, 3), axis=0))


@pytest.mark.slow
def test_report_in_a_browser(campaign, browser, tmp_path):
    """Index and one run page from file://: no console error, every resource there, the
    3D view drawn (its screenshot is not blank), a click on a diagram point opens a page."""
    from selenium.webdriver.common.by import By

    results, _, _ = campaign
    report = results / "report"
    t0 = time.perf_counter()
    assert _open(browser, report / "index.html") == []
    assert _resources_ok(browser) == []
    assert browser.execute_script("return document.querySelectorAll('.plotly-graph-div').length") >= 2

    run_page = sorted((report / "runs").glob("*.html"))[0]
    assert _open(browser, run_page) == []
    assert _resources_ok(browser) == []
    view = browser.find_element(By.ID, "shape3d")
    assert browser.execute_script("return !!document.querySelector('#shape3d canvas')")
    png = view.screenshot_as_png
    (tmp_path / "shape3d.png").write_bytes(png)
    ink, colours = _drawn_fraction(png)
    assert ink > 0.03 and colours > 50, (ink, colours, tmp_path / "shape3d.png")
    # the colour menu restyles the mesh: another picture
    browser.find_element(By.XPATH, "//*[name()='text' and text()='height']").click()
    time.sleep(1.0)
    assert view.screenshot_as_png != png

    # clicking a point of a phase diagram opens that point's run page
    _open(browser, report / "index.html")
    point = browser.find_element(By.CSS_SELECTOR, "#phase0 .scatterlayer .point")
    from selenium.webdriver.common.action_chains import ActionChains

    ActionChains(browser).move_to_element(point).pause(0.5).click().perform()
    from selenium.webdriver.support.ui import WebDriverWait

    WebDriverWait(browser, 20).until(lambda d: "/runs/" in d.current_url)
    assert Path(unquote(urlparse(browser.current_url).path)).is_file()
    assert time.perf_counter() - t0 < 60



def test_loader_unpacks_plotly_and_then_runs_the_figures(tmp_path):
    """The browser side of the compressed plotly.js, in node (which has atob, Blob,
    DecompressionStream and Response like a browser): a stand-in plotly.js is unpacked
    and run, then the figure scripts in page order, each seeing Plotly."""
    node = shutil.which("node")
    if node is None:
        pytest.skip("no node to run the loader in")
    fake = tmp_path / "plotly.min.js"
    fake.write_text("window.Plotly = {drawn: []};" + " " * 5000)
    script = "\n".join([
        "globalThis.window = globalThis;",
        assets.compressed_plotly(fake),
        "const figures = [0, 1].map(i => ({textContent: `Plotly.drawn.push(${i})`,",
        "  replaceWith(n) { (0, eval)(n.textContent); }}));",
        "globalThis.document = {querySelectorAll: sel => sel.includes(%r) ? figures : [],"
        % assets.FIGURE_SCRIPT_TYPE,
        "  createElement: () => ({}), body: {insertBefore() { throw new Error('loader failed'); }}};",
        assets.LOADER,
        "setTimeout(() => console.log(JSON.stringify(window.Plotly.drawn)), 500);",
    ])
    (tmp_path / "t.js").write_text(script)
    out = subprocess.run([node, str(tmp_path / "t.js")], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[0,1]"


@pytest.mark.slow
def test_browser_check_sees_a_missing_file(browser, tmp_path):
    """The checks of test_report_in_a_browser catch a missing local image, script and stylesheet."""
    page = tmp_path / "broken.html"
    page.write_text('<!DOCTYPE html><html><head><link rel="stylesheet" href="gone.css">'
                    '<script src="gone.js"></script></head><body><img src="gone.png" alt="x"></body></html>')
    errors = _open(browser, page)
    assert len([e for e in errors if "ERR_FILE_NOT_FOUND" in e["message"]]) == 3, errors
    assert len(_resources_ok(browser)) == 3
