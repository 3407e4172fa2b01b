"""The documentation site (docs/, Sphinx).

.ci/run builds it before the tests, tutorials executed, with warnings as errors and every
cross-reference checked (`sphinx-build -W --keep-going -n`; about 2 minutes on this
project's 2-core machine), and names the built folder in CONTOUR_SITE. The tests here
then check the built pages: the tutorials ran within their budget and their outputs are
in the pages, every local link and image resolves, and a headless Chromium finds the
index's and a tutorial's figures drawn. Without CONTOUR_SITE (a plain `pytest` outside
CI) those are skipped; the fast check that every document is a page of the site always
runs.
"""

import os
import re
import shutil
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
# Each tutorial's execution at build time, and all of them together.
TUTORIAL_BUDGET = 60.0  # s
TUTORIALS_BUDGET = 240.0  # s
CHROMIUM_ARGS = ["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"]
LINK = re.compile(r'(?:href|src)="([^"#?]+)[^"]*"')
TOCTREE = re.compile(r"```\{toctree\}\n(.*?)```", re.S)
# conf.py's exclude_patterns, as folders: the generated tables (included, not pages).
NOT_PAGES = ("_build", "reference/generated", "reference/_api")


def _site() -> Path:
    site = os.environ.get("CONTOUR_SITE")
    if not site:
        if os.environ.get("CI"):
            pytest.fail("CI is set but CONTOUR_SITE is not (.ci/run builds the site)")
        pytest.skip("CONTOUR_SITE names no built site (.ci/run builds one)")
    return Path(site).resolve()


def test_every_document_under_docs_is_a_page_of_the_site():
    # A generated document (a study's .md) or a tutorial not listed in any toctree would
    # be built as an orphan: the build warns, and -W fails it. This says which, fast.
    listed = set()
    for page in DOCS.rglob("*.md"):
        for block in TOCTREE.findall(page.read_text(encoding="utf-8")):
            for entry in block.splitlines():
                if entry.strip() and not entry.startswith(":"):
                    listed.add((page.parent / entry.strip()).resolve().relative_to(DOCS))
    pages = {
        page.relative_to(DOCS).with_suffix("")
        for page in DOCS.rglob("*.md")
        if not str(page.relative_to(DOCS)).startswith(NOT_PAGES) and page.name != "index.md"
    }
    assert sorted(map(str, pages - listed)) == []


def test_the_tutorials_ran_within_their_budget_and_show_their_outputs():
    site = _site()
    page = (site / "tutorials" / "index.html").read_text()
    table = page[page.index("<table") : page.index("</table>")]  # myst-nb's nb-exec-table
    times = {}
    for row in table.split("<tr")[2:]:  # after the header row
        name = re.search(r'href="(\w+)\.html"', row).group(1)
        cells = re.findall(r"<td><p>([^<]*)</p></td>", row)
        times[name] = float(cells[2])  # Modified, Method, Run Time (s), Status
    tutorials = {p.stem for p in (DOCS / "tutorials").glob("*.md")} - {"index"}
    assert set(times) == tutorials  # each executed at this build
    slow = {name: s for name, s in times.items() if s > TUTORIAL_BUDGET}
    assert slow == {}, f"over {TUTORIAL_BUDGET:g} s: {slow}"
    assert sum(times.values()) < TUTORIALS_BUDGET, times
    for name in tutorials:
        page = (site / "tutorials" / f"{name}.html").read_text()
        assert "cell_output" in page, name  # the executed cells' outputs are in the page
        assert "What it showed" in page, name
    assert "RMS force error" in (site / "tutorials" / "reproduction.html").read_text()


def test_every_local_link_of_the_site_resolves():
    site = _site()
    missing = []
    for page in site.rglob("*.html"):
        for target in LINK.findall(page.read_text()):
            if urlparse(target).scheme or target.startswith(("//", "mailto:")):
                continue
            if not (page.parent / unquote(target)).exists():
                missing.append(f"{page.relative_to(site)}: {target}")
    assert missing == []


def _chromium() -> str:
    chromium = shutil.which("chromium")
    if chromium is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set but chromium is not installed (.ci/run installs it)")
        pytest.skip("chromium is not installed (Debian: apt-get install chromium)")
    return chromium


def test_chromium_draws_the_figures_of_the_index_and_a_tutorial():
    site = _site()
    chromium = _chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            for name in ("index.html", "tutorials/reproduction.html"):
                page.goto((site / name).as_uri())
                page.wait_for_load_state("load")
                widths = page.eval_on_selector_all(
                    "article img", "images => images.map(i => i.complete && i.naturalWidth)"
                )
                assert widths and all(width > 0 for width in widths), (name, widths)
        finally:
            browser.close()
