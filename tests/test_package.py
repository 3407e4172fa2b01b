"""The project as a package: its licence, and a README that cites the thesis and links
only what the repository holds."""

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_the_licence_is_bsd_3_clause_as_drakes():
    assert (ROOT / "LICENSE").read_text().startswith("BSD 3-Clause License\n")
    pyproject = (ROOT / "pyproject.toml").read_text()  # tomllib is Python 3.11+
    assert 'license = "BSD-3-Clause"' in pyproject


def test_the_readme_cites_the_thesis_in_full():
    for part in (
        "Beste Bahçeci",
        "Robotic Contour Tracking with Adaptive Feedforward Control",
        "Fuzzy Online Tuning",
        "M.Sc. thesis",
        "Sabancı University",
        "August 2013",
    ):
        assert part in " ".join(README.split()), part


def test_the_readme_links_only_files_in_the_repository():
    assert "SPEC" not in README  # the model's source is not in the repository
    links = re.findall(r"\]\(([^)#]+)\)", README)
    assert links, "the README links its docs"
    missing = [link for link in links if "://" not in link and not (ROOT / link).exists()]
    assert missing == []


def test_the_wheel_installs_one_top_level_package(tmp_path):
    # The repository's systems/, diagrams/ and urdf/ install as contour_tracking.*, so
    # no top-level name clashes with PyPI's `systems` or `diagrams` packages.
    # Built from a copy: setuptools leaves a build/ folder beside the sources.
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    for name in ("contour_tracking", "systems", "diagrams", "urdf"):
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
    wheels = tmp_path / "wheels"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(source)],
        check=True,
        capture_output=True,
    )
    (wheel,) = wheels.glob("contour_tracking-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    top = {name.split("/")[0] for name in names if ".dist-info/" not in name}
    assert top == {"contour_tracking"}
    assert "contour_tracking/urdf/scara_arm.urdf" in names
    assert "contour_tracking/diagrams/scenarios/thesis_ch3.yaml" in names
