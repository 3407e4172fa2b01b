"""Sphinx configuration of the documentation site (docs/). Build it from a checkout with

    .venv/bin/pip install -e ".[test,docs]"
    .venv/bin/sphinx-build -W --keep-going -n -b html docs build/site

The pages under docs/ that the commands generate (the reproduction report, the
leaderboard, the studies, the bad-input catalogue) are pages of the site as they are; the
reference's tables are generated here, at every build, by docs/generate_reference.py;
the tutorials (docs/tutorials/*.md, MyST notebooks) are executed by myst-nb.
"""

import os
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import generate_reference  # noqa: E402 (docs/, on the path above)

# The tutorials run in a temporary folder and read the checkout's files (the
# identification experiment, the committed stability map) from here; CI installs the
# package itself, not in editable mode, so they cannot find them from the package.
os.environ["CONTOUR_DOCS"] = str(HERE)

project = "contour-tracking"
author = "the contour-tracking authors"
copyright = "2013-2026, the contour-tracking authors (BSD 3-Clause)"  # noqa: A001

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinxarg.ext",
]
html_theme = "furo"
html_title = "contour-tracking"

# Sources: the site's own pages and the generated documents beside them; not the run
# folders' data, nor the tables docs/generate_reference.py writes (they are included).
exclude_patterns = [
    "_build",
    "reference/generated",
    "**/scenarios",
    "**/README.md",
]
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]  # the generated reports start at level 2 headings

# The tutorials run at every build, each within the budget tests/test_site.py checks.
nb_execution_mode = "force"
nb_execution_in_temp = True  # the tutorials write their files in a temporary folder
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_render_markdown_format = "myst"  # a cell's Markdown output may hold tables

autosummary_generate = True
autodoc_typehints = "none"
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False}

# -n (nitpicky) checks every cross-reference; Drake's, numpy's and the standard
# library's classes have no inventory here (the build is offline).
nitpick_ignore_regex = [
    (r"py:.*", r"(pydrake|numpy|np|typing|collections|pathlib)\..*"),
    (r"py:class", r"(dict|tuple|list)\[.*"),
]

# The docstrings are plain text (|x| is an absolute value, not a substitution; eq. numbers
# and symbols as the thesis writes them), so each is shown as written: its first line as
# the summary, the rest as a literal block.
_RST_SPECIAL = re.compile(r"([\\*|`_])")


def _docstring_as_written(app, what, name, obj, options, lines):
    blank = next((i for i, line in enumerate(lines) if not line.strip()), len(lines))
    summary, body = " ".join(line.strip() for line in lines[:blank]), lines[blank:]
    while body and not body[0].strip():
        body.pop(0)
    lines[:] = [_RST_SPECIAL.sub(r"\\\1", summary)] if summary else []
    if body:
        lines += ["", "::", "", *(f"    {line}" for line in body), ""]


def _generate(app):
    generate_reference.write()


def setup(app):
    # Before autosummary imports every module (systems.excitation registers a choice
    # that only its own scenario loads): the tables show what a scenario file sees.
    app.connect("builder-inited", _generate, priority=400)
    app.connect("autodoc-process-docstring", _docstring_as_written)
