"""Open the report in real headless Chromium (playwright, the Debian /usr/bin/chromium) over file://.

Checks: the gate table has one row per gate of each latest run, every <img> decoded, every plot is on the
page, no console errors, and no request other than file://.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the shared fixture module beside this file
from test_report_data import SUPERSEDED_KEY, UNSTABLE_KEY, built_site

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists():
        pytest.skip("/usr/bin/chromium is missing (apt-get install chromium); the report browser test needs it")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (python package) not installed")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    return built_site(tmp_path_factory)


def _open(browser, path: Path):
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    requests, console_errors = [], []
    page.on("request", lambda r: requests.append(r.url))
    page.on("console", lambda m: console_errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: console_errors.append(str(e)))
    page.on("requestfailed", lambda r: console_errors.append(f"request failed: {r.url}"))
    page.goto(path.resolve().as_uri(), wait_until="load")
    page.wait_for_load_state("networkidle")
    return page, requests, console_errors


def _images(page):
    return page.evaluate("""() => Array.from(document.images).map(i => (
        {src: i.getAttribute('src'), complete: i.complete, w: i.naturalWidth, h: i.naturalHeight}))""")


def _expected_gate_rows(df, case=None):
    """(run_key, metric) per gate of the latest run of each (case, solver, settings, resolution)."""
    d = df.assign(_ts=df["timestamp"].map(lambda s: s), _i=range(len(df)))
    d = d.sort_values(["_ts", "_i"]).groupby(["case", "solver", "settings", "resolution"], as_index=False).tail(1)
    if case:
        d = d[d.case == case]
    out = []
    for _, r in d.iterrows():
        gates = json.loads(r["gates_json"]) or [{"metric": "—"}]
        out += [(r["run_key"], g["metric"]) for g in gates]
    return sorted(out)


def test_index_in_chromium(browser, site):
    page, requests, errors = _open(browser, site["index"])
    try:
        assert page.title() == "sph-validate report"
        rows = page.eval_on_selector_all(
            "#gate-table tbody tr",
            "rs => rs.map(r => [r.dataset.runKey, r.cells[5].innerText.trim(), r.dataset.result])")
        got = sorted((k, m) for k, m, _ in rows)
        assert got == _expected_gate_rows(site["df"])
        assert SUPERSEDED_KEY not in {k for k, _, _ in rows}
        results = {(k, m): res for k, m, res in rows}
        assert results[(UNSTABLE_KEY, "front_rms_shifted")] == "unstable"
        assert {"pass", "fail", "na", "unstable"} == set(results.values())
        # counts shown match the rows
        n_pass = int(page.inner_text(".counts .n-pass"))
        n_na = int(page.inner_text(".counts .n-na"))
        assert n_pass == sum(1 for r in results.values() if r == "pass")
        assert n_na == sum(1 for r in results.values() if r == "na")
        # badges are coloured: pass green, fail red
        green = page.eval_on_selector(".badge.pass", "e => getComputedStyle(e).color")
        red = page.eval_on_selector(".badge.fail", "e => getComputedStyle(e).color")
        assert green == "rgb(30, 126, 52)" and red == "rgb(179, 38, 30)"
        # the unstable run is listed with its status
        assert page.eval_on_selector(f'#not-ok-table tr[data-run-key="{UNSTABLE_KEY}"]',
                                     "r => r.dataset.status") == "unstable"
        # cheapest passing setting and links to every case page
        links = page.eval_on_selector_all("#case-table a", "as => as.map(a => a.getAttribute('href'))")
        assert sorted(links) == ["dam_break_2d.html", "droplet_3d.html", "poiseuille_2d.html"]
        assert "resolution 20" in page.inner_text('#case-table tr[data-case="dam_break_2d"] td.cheapest')
        for img in _images(page):
            assert img["complete"] and img["w"] > 0, img
        assert page.locator("#versions-table").count() == 1
    finally:
        page.close()
    assert not errors, errors
    assert requests and all(u.startswith("file://") for u in requests), requests


@pytest.mark.parametrize("case, n_plots, n_surfaces", [("dam_break_2d", 6, 0), ("droplet_3d", 4, 3)])
def test_case_page_in_chromium(browser, site, case, n_plots, n_surfaces):
    page, requests, errors = _open(browser, site["out"] / f"{case}.html")
    try:
        imgs = _images(page)
        assert imgs, "no images"
        for img in imgs:
            assert img["complete"] and img["w"] > 0 and img["h"] > 0, img
        plots = page.eval_on_selector_all("figure.plot img", "is => is.map(i => i.getAttribute('src'))")
        manifest = json.loads((site["out"] / "figures.json").read_text())
        expected = sorted(k for k in manifest if k.startswith(f"img/{case}/") and "/surface_" not in k)
        assert sorted(plots) == expected and len(plots) == n_plots
        assert page.locator("figure.surface img").count() == n_surfaces
        if case == "dam_break_2d":
            for name in ("front.png", "height.png", "speed_vs_error.png", "convergence_front_rms_shifted.png"):
                assert f"img/{case}/{name}" in plots
            assert page.locator("#surface-note").inner_text().startswith("No free-surface meshes")
        # gate table of this case: its latest runs' gates only
        rows = page.eval_on_selector_all(
            "#gate-table tbody tr", "rs => rs.map(r => [r.dataset.runKey, r.cells[4].innerText.trim()])")
        assert sorted(map(tuple, rows)) == _expected_gate_rows(site["df"], case)
        assert page.locator("#scene-table tbody tr").count() > 5
        assert page.locator("#groups-table tbody tr").count() >= 2
        assert page.locator("#orders-table tbody tr").count() >= 1
        # no value cell of a non-ok run carries a number
        for status in ("unstable", "failed"):
            cells = page.eval_on_selector_all(f'#runs-table tr[data-status="{status}"] td.num',
                                              "cs => cs.map(c => c.innerText.trim())")
            # resolution, (h, H), n and steps are run facts; wall/compile and metrics are hidden
            assert all(c == "—" for c in cells[4:]), cells
    finally:
        page.close()
    assert not errors, errors
    assert requests and all(u.startswith("file://") for u in requests), requests


@pytest.mark.parametrize("name", ["index.html", "dam_break_2d.html", "droplet_3d.html"])
def test_pages_fit_a_phone_width_window(browser, site, name):
    """At 375 px (a phone) nothing but the wide tables' own scrolling boxes is wider than the window: the case
    links of the header had no break between them (the page was 1535 px wide at every window width with the
    13 cases), and the figure grid's and the scene/groups columns' minimum widths (576, 420 px) were wider than
    a phone."""
    page = site["out"] / name
    p = browser.new_page(viewport={"width": 375, "height": 800})
    try:
        p.goto(page.resolve().as_uri(), wait_until="load")
        # the fixture has 3 cases; the real report has 13: five times the header's case links
        p.evaluate("() => { const n = document.querySelector('header.top nav'); n.innerHTML = n.innerHTML.repeat(5); }")
        wide = p.evaluate("""() => Array.from(document.querySelectorAll('body *')).filter(e =>
            e.getBoundingClientRect().right > window.innerWidth + 1 && !e.closest('.table-wrap')).map(e =>
            e.tagName + '.' + e.className + ' ' + Math.round(e.getBoundingClientRect().right))""")
        assert wide == [], wide
        assert p.evaluate("document.documentElement.scrollWidth") <= 375
        assert p.evaluate("() => Array.from(document.images).every(i => i.clientWidth <= window.innerWidth)")
    finally:
        p.close()
