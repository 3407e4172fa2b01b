"""The benchmark's leaderboard (diagrams/studies/leaderboard.py) from hand-made rows:
its HTML renders in headless Chromium and a column sorts; the figures' palette."""

import os
import shutil

import pytest

from contour_tracking.diagrams.outputs import atomic_write
from contour_tracking.diagrams.studies import benchmark, leaderboard, ranking

CHROMIUM_ARGS = ["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"]
GOOD = {"status": "ok", ranking.SETTLED: True, "lift_offs": 2, "impact_peak [N]": 100.0}


def _rows():
    errors = {"a": 0.5, "b": 2.0, "c": 1.0}
    return [
        {**GOOD, "case": "line", "controller": c, "seed": "", ranking.FORCE_ERROR: f}
        for c, f in errors.items()
    ] + [{"case": "line", "controller": "d", "seed": "", "status": "failed", "message": "no"}]


def _board():
    suite = benchmark.BenchmarkSuite(
        cases={"line": benchmark.Case("thesis_ch3")}, titles={"line": "thesis line"}
    )
    cases = benchmark.case_names(suite)
    return leaderboard.Board(
        _rows(), suite, list("abcd"), "suite.yaml", cases, benchmark.run_folder
    )


def test_the_palette_tells_every_controller_apart():
    styles = [leaderboard.style(i) for i in range(8)]
    assert len({(s["color"], s["linestyle"], s["marker"]) for s in styles}) == 8
    assert all(s["color"] in leaderboard.OKABE_ITO for s in styles)


def test_the_html_renders_and_a_column_sorts(tmp_path):
    chromium = shutil.which("chromium")
    if chromium is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set but chromium is not installed (.ci/run installs it)")
        pytest.skip("chromium is not installed (Debian: apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    for path, write in _board().outputs(tmp_path).items():
        atomic_write(path, write)
    page_file = tmp_path / "leaderboard.html"
    assert (
        "<img" in page_file.read_text() and 'src="data:image/png;base64,' in page_file.read_text()
    )
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            errors = []
            page.on("pageerror", lambda error: errors.append(str(error)))
            page.goto(page_file.as_uri())
            case = page.locator("table.sortable").nth(1)  # the case's table, after Overall
            assert page.locator("img").count() == 3  # Pareto, and line's force and e_s
            assert all(page.evaluate("[...document.images].map(i => i.naturalWidth > 0)"))

            def first_column():
                return [
                    c.split(" ")[0]
                    for c in case.locator("tbody tr td:first-child").all_inner_texts()
                ]

            assert first_column() == ["a", "c", "b", "d"]  # by the case's score
            heading = case.locator("th", has_text="F error RMS [N]")
            heading.click()
            assert first_column() == ["a", "c", "b", "d"]  # 0.5, 1, 2, failed
            heading.click()
            assert first_column() == ["d", "b", "c", "a"]
            case.locator("th", has_text="controller").click()
            assert first_column() == ["a", "b", "c", "d"]
            assert errors == []
        finally:
            browser.close()
