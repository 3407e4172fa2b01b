"""The repository's own model document, docs/model.md, and the citations of it.

Code, tests, scenarios and documents cite docs/model.md ("docs/model.md §8") or the
thesis ("thesis eq. (3.2.3)"), never a document the repository does not hold: not the
model's former source (named by OUTSIDE_NAME below), nor a path outside the checkout.
Every section cited exists in docs/model.md, and every "§N" is a section of it.
"""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "docs" / "model.md"
# The files whose text is source or documentation (data, images and logs are not read).
TEXT_SUFFIXES = {".py", ".md", ".yaml", ".yml", ".toml", ".txt", ".cfg", ".ini", ".ipynb"}
TEXT_NAMES = {"run", "LICENSE", ".gitignore"}  # .ci/run and friends: no suffix
SKIPPED_DIRS = {
    ".git",
    ".venv",
    "out",
    "build",
    "__pycache__",
    ".pytest_cache",
    ".ruff_cache",
    ".hypothesis",
}

# The model's former source, a file the repository never held. As a quoted literal in a
# test (the checks that it is gone, this one included) it is a name, not a citation.
OUTSIDE_NAME = "SPEC"
OUTSIDE = (
    (re.compile(rf"\b{OUTSIDE_NAME}\b"), "cites a document outside the repository"),
    (re.compile(r"\bspec\.md\b", re.I), "cites a specification file"),
    (re.compile(r"\bseed/|\bshared/|\bthesis\.md\b"), "cites the source material's folder"),
    (re.compile(r"(?<![\w.])/(?:work|home|Users|root|mnt)/"), "cites a machine's path"),
    (re.compile(r"(?<![\w./])~/"), "cites a home-directory path"),
)
CLIMB = re.compile(r"(?<![\w.])(?:\.\./)+[\w.-]*")  # ../x, ../../shared/...
# "docs/model.md §3", "docs/model.md §3.2", "docs/model.md §7, §15".
CITATION = re.compile(r"model\.md((?:\s*(?:,|;|and|or)?\s*§\s*\d+(?:\.\d+)*)+)")
SECTION = re.compile(r"§\s*(\d+(?:\.\d+)*)")
HEADING = re.compile(r"^#{2,6}\s+(\d+(?:\.\d+)*)\.?\s", re.M)


def _files() -> list[Path]:
    """The checkout's source and documentation files: git's tracked and new ones, or
    every file outside SKIPPED_DIRS when git cannot tell (an unpacked sdist)."""
    try:
        listed = subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split("\0")
        paths = [ROOT / name for name in listed if name]
    except (OSError, subprocess.CalledProcessError):
        paths = [
            p
            for p in ROOT.rglob("*")
            if not any(
                part in SKIPPED_DIRS or part.endswith(".egg-info")
                for part in p.relative_to(ROOT).parts
            )
        ]
    return sorted(
        p for p in paths if p.is_file() and (p.suffix in TEXT_SUFFIXES or p.name in TEXT_NAMES)
    )


# This file is left out: it holds what the checks look for, as examples.
FILES = [p for p in _files() if p != Path(__file__).resolve()]


def _text(path: Path) -> str:
    return path.read_text(encoding="utf-8", errors="replace")


def _where(path: Path, text: str, index: int) -> str:
    line = text.count("\n", 0, index) + 1
    content = text.splitlines()[line - 1].strip()
    return f"{path.relative_to(ROOT)}:{line}: {content[:100]}"


def outside_citations(path: Path, text: str) -> list[str]:
    """Where `text` (the file `path`) cites something the repository does not hold."""
    found = []
    in_tests = path.parent == ROOT / "tests"
    for pattern, why in OUTSIDE:
        for match in pattern.finditer(text):
            start, end = match.span()
            quoted = start > 0 and text[start - 1] in "\"'" and text[end : end + 1] in "\"'"
            if in_tests and quoted and match.group() == OUTSIDE_NAME:
                continue
            found.append(f"{_where(path, text, start)} ({why})")
    root = ROOT.resolve()
    for match in CLIMB.finditer(text):
        target = (path.parent / match.group()).resolve()
        if not target.is_relative_to(root):
            found.append(f"{_where(path, text, match.start())} (climbs out of the repository)")
    return found


def model_sections() -> set[str]:
    return set(HEADING.findall(_text(MODEL)))


def bad_section_citations(path: Path, text: str, sections: set[str]) -> list[str]:
    """Where `text` cites a section of docs/model.md that it lacks, or a "§N" of no
    document (in docs/model.md itself every "§N" is one of its own sections)."""
    found, cited = [], set()
    for match in CITATION.finditer(text):
        for section in SECTION.finditer(match.group(1)):
            cited.add(match.start(1) + section.start())
            if section.group(1) not in sections:
                where = _where(path, text, match.start())
                found.append(f"{where} (docs/model.md has no §{section.group(1)})")
    for section in SECTION.finditer(text):
        if path == MODEL:
            if section.group(1) not in sections:
                found.append(f"{_where(path, text, section.start())} (no §{section.group(1)})")
        elif section.start() not in cited:
            where = _where(path, text, section.start())
            found.append(f"{where} (§{section.group(1)} of which document? docs/model.md §N)")
    return found


def test_the_model_document_has_numbered_sections():
    sections = model_sections()
    top = sorted(int(s) for s in sections if "." not in s)
    assert top == list(range(1, len(top) + 1)), top  # numbered 1, 2, 3, … without gaps
    assert len(top) >= 10
    # A subsection's number starts with its section's.
    assert all(s.split(".")[0] in sections for s in sections)


def test_the_checks_see_the_repository():
    names = {str(p.relative_to(ROOT)) for p in FILES}
    assert {"README.md", "docs/model.md", "systems/hybrid_controller.py"} <= names
    assert "diagrams/scenarios/thesis_ch3.yaml" in names


def test_nothing_cites_a_document_outside_the_repository():
    found = [line for path in FILES for line in outside_citations(path, _text(path))]
    assert found == [], "\n".join(found)


def test_every_cited_section_of_the_model_exists():
    sections = model_sections()
    found = [line for path in FILES for line in bad_section_citations(path, _text(path), sections)]
    assert found == [], "\n".join(found)


def test_the_code_cites_the_model_document():
    cited = [p for p in FILES if p != MODEL and CITATION.search(_text(p))]
    assert len(cited) >= 10, [str(p.relative_to(ROOT)) for p in cited]


# The checks themselves, on text written to fail them.
@pytest.mark.parametrize(
    "line",
    [
        f"# The normal force ({OUTSIDE_NAME} §8).",
        f'"""Table 3.2.2 gains ({OUTSIDE_NAME} section 3)."""',
        "# see ../shared/model.md",
        "# the source: /work/shared/notes.md",
        "# the thesis text is in seed/thesis.md",
        "# as spec.md says",
    ],
)
def test_an_outside_citation_is_found(line):
    assert outside_citations(ROOT / "systems" / "example.py", line + "\n")


@pytest.mark.parametrize(
    "line",
    [
        "# the thesis's wall (thesis eq. (3.2.14)); docs/model.md §5",
        "# a path-traversal test input: '../x'",
        "# SPECIAL, INCIDENTAL",
    ],
)
def test_an_inside_citation_is_not_found(line):
    assert outside_citations(ROOT / "tests" / "example.py", line + "\n") == []


def test_a_missing_section_or_an_orphan_section_sign_is_found():
    sections = {"3", "3.1", "8"}
    path = ROOT / "systems" / "example.py"
    assert bad_section_citations(path, "# docs/model.md §3.1, §8\n", sections) == []
    assert bad_section_citations(path, "# docs/model.md §9\n", sections)
    assert bad_section_citations(path, "# docs/model.md §3, §4.2\n", sections)
    assert bad_section_citations(path, "# the friction law (§8)\n", sections)
