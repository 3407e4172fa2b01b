"""The Meshcat replay of a run (diagrams/replay.py): the file, its scene, and a headless
Chromium that opens it, renders it and moves the arm when the recording is sought; for
the thesis SCARA and for the 3-link arm drawn from its URDF (a UrdfArm)."""

import base64
import io
import os
import re
import shutil

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.log_schema import write_log
from contour_tracking.diagrams.replay import (
    CONTOUR_PATH,
    FORCE_PATH,
    TRACE_PATH,
    VISUALIZER_PREFIX,
    replay_folder,
    write_replay,
)
from contour_tracking.diagrams.scenario import load_scenario, scenario_to_yaml
from contour_tracking.diagrams.typed_yaml import ScenarioError

MAX_BYTES = 10 * 1024 * 1024
# The runs replayed: the SCARA on the disc, and the 3-link arm (urdf/planar_3link.urdf)
# on the disc in a vertical plane; each with its links' paths (model instance/link).
ARMS = {
    "circle_convex": ["scara_arm/link1", "scara_arm/link2"],
    "planar3_disc_vertical": ["planar_3link/link1", "planar_3link/link2", "planar_3link/link3"],
}
CHROMIUM_ARGS = ["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"]


@pytest.fixture(scope="module", params=list(ARMS))
def run(request):
    scenario = load_scenario(request.param, ["duration=2"])
    result = simulate(scenario)
    assert result.complete
    return (
        scenario,
        result.logs,
        [f"/drake/{VISUALIZER_PREFIX}/{link}" for link in ARMS[request.param]],
    )


def _commands(html: str) -> list[bytes]:
    """The page's embedded Meshcat commands (msgpack, base64 in data: URLs)."""
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [base64.b64decode(blob) for blob in blobs]


def test_replay_file_holds_the_arm_contour_trace_and_force(run, tmp_path):
    scenario, logs, links = run
    path = write_replay(logs, scenario, tmp_path / "replay.html")
    assert path == tmp_path / "replay.html"
    assert 0 < path.stat().st_size < MAX_BYTES
    assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]  # no temporary left
    commands = _commands(path.read_text())
    objects = b"".join(c for c in commands if b"set_object" in c[:32])
    for name in [*links, CONTOUR_PATH, TRACE_PATH, f"{FORCE_PATH}/shaft", f"{FORCE_PATH}/head"]:
        assert name.encode() in objects, f"{name} is not an object of the replay"
    animations = [c for c in commands if b"set_animation" in c[:32]]
    assert len(animations) == 1
    for name in [*links, FORCE_PATH, f"{FORCE_PATH}/shaft", f"{FORCE_PATH}/head"]:
        assert name.encode() in animations[0], f"{name} is not animated"


@pytest.mark.parametrize(
    "present, missing", [("scenario.yaml", "log.npz"), ("log.npz", "scenario.yaml")]
)
def test_replay_folder_names_the_missing_file(run, tmp_path, present, missing):
    scenario, logs, _ = run
    if present == "log.npz":
        write_log(tmp_path / "log.npz", logs)
    else:
        (tmp_path / "scenario.yaml").write_text(scenario_to_yaml(scenario))
    with pytest.raises(ScenarioError, match=re.escape(missing)) as error:
        replay_folder(tmp_path)
    assert "\n" not in str(error.value)
    assert not (tmp_path / "replay.html").exists()


def _chromium() -> str:
    chromium = shutil.which("chromium")
    if chromium is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set but chromium is not installed (.ci/run installs it)")
        pytest.skip("chromium is not installed (Debian: apt-get install chromium)")
    return chromium


def _image(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _blue(image: np.ndarray) -> np.ndarray:
    """Pixels of link 1 (rgba 0.3 0.4 0.8, translucent over the grey background)."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (b - r > 40) & (b - g > 25)


def test_replay_renders_and_seeking_moves_the_arm(run, tmp_path):
    chromium = _chromium()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        if os.environ.get("CI"):
            raise
        pytest.skip("playwright is not installed")
    scenario, logs, _ = run
    write_log(tmp_path / "log.npz", logs)
    (tmp_path / "scenario.yaml").write_text(scenario_to_yaml(scenario))
    path = replay_folder(tmp_path)
    assert path == tmp_path / "replay.html"

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 800, "height": 600})
            errors = []
            page.on("pageerror", lambda error: errors.append(str(error)))
            page.goto(path.as_uri())
            # The recording is the last command the page runs: once the animator holds
            # its actions, the scene is in.
            page.wait_for_function(
                "typeof viewer !== 'undefined' && viewer.animator"
                " && viewer.animator.actions.length > 0",
                timeout=15_000,
            )
            duration = page.evaluate("viewer.animator.actions[0].getClip().duration")
            assert duration == pytest.approx(logs["t"][-1], abs=0.03)  # plays the whole run

            def frame_at(time: float) -> np.ndarray:
                page.evaluate(f"viewer.animator.pause(); viewer.animator.seek({time})")
                page.evaluate(
                    "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))"
                )
                return _image(page.locator("canvas").first.screenshot())

            start, later = frame_at(0.0), frame_at(1.5)
        finally:
            browser.close()
    assert errors == []

    for image in (start, later):
        # A canvas WebGL failed on is one colour; Meshcat's empty scene (its grey
        # gradient, std ≈ 37) has ~100 bluish pixels, link 1 ~13 000 (SCARA), ~9 600 (3-link).
        assert image.std() > 10.0, "the canvas is blank"
        assert _blue(image).sum() > 2000, "link 1 is not on the canvas"
    # ~1.7 % (SCARA), ~2.0 % (3-link) of the pixels differ; the force arrow alone (the arm
    # held still) makes 0.05 %.
    differ = np.any(np.abs(start - later) > 30, axis=2)
    assert differ.mean() > 0.003, f"seeking 0 → 1.5 s changed {differ.mean():.2%} of the pixels"
    # Link 1 turns by 4.5° (SCARA, q1 1.063 → 0.984 rad), 3.9° (3-link, 1.249 → 1.181):
    # its pixels move (33 %, 31 % of them), not only the arrow's.
    moved = _blue(start) ^ _blue(later)
    assert moved.sum() > 0.05 * _blue(start).sum(), "link 1 did not move between the frames"
