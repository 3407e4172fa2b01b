"""Regenerates docs/contours/replay_screenshot.png, the site's replay picture: runs
`contour run circle_convex_estimated` into a temporary folder, opens its replay.html in
headless Chromium (Debian's /usr/bin/chromium, driven by Playwright, as
tests/test_replay.py does), seeks the recording to t = 4 s and saves a screenshot.

    .venv/bin/python docs/screenshot_replay.py
"""

import shutil
import sys
import tempfile
from pathlib import Path

from playwright.sync_api import sync_playwright

from contour_tracking.diagrams.cli import main as contour

OUT = Path(__file__).with_name("contours") / "replay_screenshot.png"
CHROMIUM_ARGS = ["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"]
SEEK_TIME = 4.0  # s


def screenshot(replay: Path, out: Path, time: float = SEEK_TIME) -> Path:
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=shutil.which("chromium"), args=CHROMIUM_ARGS
        )
        try:
            page = browser.new_page(viewport={"width": 900, "height": 600})
            page.goto(replay.as_uri())
            page.wait_for_function(
                "typeof viewer !== 'undefined' && viewer.animator"
                " && viewer.animator.actions.length > 0",
                timeout=30_000,
            )
            page.evaluate(f"viewer.animator.pause(); viewer.animator.seek({time})")
            page.evaluate(
                "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))"
            )
            page.screenshot(path=str(out))
        finally:
            browser.close()
    return out


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as folder:
        run = Path(folder) / "run"
        status = contour(["run", "circle_convex_estimated", "--out", str(run)])
        if status:
            sys.exit(status)
        print(screenshot(run / "replay.html", OUT))
