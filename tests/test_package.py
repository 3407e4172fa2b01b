"""The project as a package: its licence, and a README that cites the thesis and links
only what the repository holds."""

import re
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
