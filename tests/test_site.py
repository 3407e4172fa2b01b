"""The documentation site (docs/, Sphinx): it builds with warnings as errors and every
cross-reference checked (-W -n), its tutorials execute within their budget, every local
link and image of the built pages exists, and a headless Chromium finds the index's and
a tutorial's figures drawn."""

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

ROOT = Path(__file__).resolve().parents[1]
# The whole build, the tutorials' execution included (about 40 s on this project's
# 2-core machine under load); past this the tutorials have grown too slow.
BUILD_BUDGET = 240.0  # s
CHROMIUM_ARGS = ["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"]
LINK = re.compile(r'(?:href|src)="([^"#?]+)[^"]*"')


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    pytest.importorskip("sphinx")
    out = tmp_path_factory.mktemp("site")
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-n", "-q", "-b", "html"]
    start = time.perf_counter()
    built = subprocess.run(
        [*command, str(ROOT / "docs"), str(out)], capture_output=True, text=True, timeout=600
    )
    elapsed = time.perf_counter() - start
    assert built.returncode == 0, built.stderr[-4000:]
    return out, elapsed


def test_the_site_builds_its_tutorials_within_the_budget(site):
    out, elapsed = site
    assert elapsed < BUILD_BUDGET, f"the site took {elapsed:.0f} s"
    page = (out / "tutorials" / "reproduction.html").read_text()
    assert "RMS force error" in page  # the executed cell's output is in the page
    assert page.count("<img") >= 2  # and its figures


def test_every_local_link_of_the_site_resolves(site):
    out, _ = site
    missing = []
    for page in out.rglob("*.html"):
        for target in LINK.findall(page.read_text()):
            if urlparse(target).scheme or target.startswith(("//", "mailto:")):
                continue
            if not (page.parent / unquote(target)).exists():
                missing.append(f"{page.relative_to(out)}: {target}")
    assert missing == []


def _chromium() -> str:
    chromium = shutil.which("chromium")
    if chromium is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set but chromium is not installed (.ci/run installs it)")
        pytest.skip("chromium is not installed (Debian: apt-get install chromium)")
    return chromium


def test_chromium_draws_the_figures_of_the_index_and_a_tutorial(site):
    out, _ = site
    chromium = _chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            for name in ("index.html", "tutorials/reproduction.html"):
                page.goto((out / name).as_uri())
                page.wait_for_load_state("load")
                widths = page.eval_on_selector_all(
                    "article img", "images => images.map(i => i.complete && i.naturalWidth)"
                )
                assert widths and all(width > 0 for width in widths), (name, widths)
        finally:
            browser.close()
