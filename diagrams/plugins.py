"""Plug-ins: controllers, feedforward choices and contours from the user's own code.

A plug-in is a Python module that registers its choices when imported, with the same
lines a built-in uses (systems/choices.py):

    from contour_tracking.systems.choices import CONTROLLERS
    from contour_tracking.systems.registry import Choice

    CONTROLLERS.register(Choice("force_pi", ForcePIParameters, make_force_pi, gains={...}))

It is loaded in one of two ways:

- an installed package names the module in the entry-point group `contour_tracking.plugins`
  (`[project.entry-points."contour_tracking.plugins"] my_package = "my_package.plugin"`);
  every such module is imported the first time a scenario is read;
- code that is not installed is named with `--plugin MODULE` on any command, or a
  `plugins: [MODULE, ...]` list in a scenario or suite file: MODULE is an importable
  module name or the path of a `.py` file (imported under its file name's stem).

A scenario records the modules it loaded in its `plugins`, so its scenario.yaml rebuilds
it; a study's worker processes load them before they build (the runner passes them).
"""

import importlib
import importlib.metadata
import importlib.util
import os
import sys
from pathlib import Path

from contour_tracking.diagrams.typed_yaml import ScenarioError
from contour_tracking.systems.choices import CONTROLLERS, FEEDFORWARD
from contour_tracking.systems.contour import CONTOURS

ENTRY_POINT_GROUP = "contour_tracking.plugins"

_loaded: dict[str, str] = {}  # spec as given → module name, in loading order
_installed_done = False


def loaded() -> list[str]:
    """The plug-in specs loaded in this process (not the installed ones), in order."""
    return list(_loaded)


def module_name(spec: str) -> str:
    """The module a spec names: a file's stem, or the name itself."""
    return Path(spec).stem if spec.endswith(".py") else spec


def load(specs) -> None:
    """Imports each plug-in of `specs` once; ScenarioError names one that fails."""
    for spec in specs:
        if not isinstance(spec, str) or not spec.strip():
            raise ScenarioError(f"plugins: {spec!r}: expected a module name or a .py file")
        if spec.endswith(".py"):
            spec = str(Path(spec).resolve())  # recorded so that any folder can rebuild it
        if spec in _loaded:
            continue
        try:
            _loaded[spec] = _import(spec)
        except ScenarioError:
            raise
        except Exception as error:  # the user's code: whatever it raises, in one line
            raise ScenarioError(
                f"plugin {spec!r}: cannot be loaded ({type(error).__name__}: {error})"
            ) from None


def _import(spec: str) -> str:
    if not spec.endswith(".py"):
        if "" not in sys.path and os.getcwd() not in sys.path:
            sys.path.append(os.getcwd())  # a module beside the user, as `python -m` finds it
        importlib.import_module(spec)
        return spec
    path = Path(spec)
    if not path.is_file():
        raise ScenarioError(f"plugin {spec!r}: no such file")
    name = path.stem
    if name in sys.modules:  # already imported (a worker process, a second spec)
        return name
    module_spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[name] = module  # by name, so its classes pickle to worker processes
    try:
        module_spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return name


def load_installed() -> None:
    """Imports every installed plug-in of ENTRY_POINT_GROUP, once per process."""
    global _installed_done
    if _installed_done:
        return
    _installed_done = True
    for entry in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        try:
            entry.load()
        except Exception as error:
            raise ScenarioError(
                f"installed plugin {entry.name} ({entry.value}): cannot be loaded "
                f"({type(error).__name__}: {error})"
            ) from None


def file_plugins() -> list[Path]:
    """The loaded plug-ins given as files: what a Dask cluster's workers are sent."""
    return [Path(spec).resolve() for spec in _loaded if spec.endswith(".py")]


def choices_table() -> str:
    """The registries' choices as the README's table rows: seam field, then each choice's
    tag and registry name, built-ins first, plug-ins loaded in this process after."""
    rows = []
    for field, registry, lead in (
        ("controller", CONTROLLERS, ""),
        ("feedforward", FEEDFORWARD, ""),
        ("wall.contour", CONTOURS, "none (the line), "),
    ):
        listed = ", ".join(f"`!{c.tag} {{...}}` ({c.name})" for c in registry)
        rows.append(f"| `{field}` | {lead}{listed} |")
    return "\n".join(rows)
