"""The house's layers, read from every module's imports with `ast`.

From the ground up: `systems` and `urdf` (the LeafSystems and the arm's model), the
diagram core (typed YAML, validation, scenario, build and simulate, metrics, outputs),
the studies (`diagrams.studies`), and the command line. A module may import its own
layer or one below, never one above; no module takes another module's private name;
and no modules import each other in a circle.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "contour_tracking"  # the installed name of the folders below (pyproject.toml)
PACKAGES = ("systems", "urdf", "diagrams")
CLI = {"diagrams.cli", "diagrams.catalogue", "diagrams.entry"}  # the catalogue runs the CLI's main


def layer(module: str) -> int:
    if module.split(".")[0] in ("systems", "urdf"):
        return 0
    if module in CLI:
        return 3
    if module.startswith("diagrams.studies"):
        return 2
    return 1  # the diagram core


LAYER_NAMES = {0: "systems", 1: "the diagram core", 2: "the studies", 3: "the CLI"}


def modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    return found


MODULES = modules()


def imports(path: Path) -> list[tuple[str, list[str]]]:
    """(imported project module, names taken from it) for every import in the file,
    function-local ones included."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found += [(alias.name, []) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [alias.name for alias in node.names]
            # `from contour_tracking.diagrams.studies import sweep` imports diagrams.studies.sweep
            module = node.module.removeprefix(f"{PACKAGE}.")
            submodules = [n for n in names if f"{module}.{n}" in MODULES]
            found += [(f"{node.module}.{n}", []) for n in submodules]
            rest = [n for n in names if n not in submodules]
            if rest:
                found.append((node.module, rest))
    found = [(m.removeprefix(f"{PACKAGE}."), names) for m, names in found]
    return [(m, names) for m, names in found if m.split(".")[0] in PACKAGES]


def test_every_package_is_read():
    assert {"systems.hybrid_controller", "diagrams.build", "diagrams.cli"} <= set(MODULES)
    assert any(m.startswith("diagrams.studies.") for m in MODULES)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_go_down_the_layers(module):
    for imported, _ in imports(MODULES[module]):
        assert layer(imported) <= layer(module), (
            f"{module} ({LAYER_NAMES[layer(module)]}) imports {imported} "
            f"({LAYER_NAMES[layer(imported)]})"
        )


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_private_name_of_another_module(module):
    for imported, names in imports(MODULES[module]):
        private = [n for n in names if n.startswith("_")]
        assert not private, f"{module} takes {private} from {imported}"


def test_no_circle_of_imports():
    graph = {m: {i for i, _ in imports(p) if i in MODULES and i != m} for m, p in MODULES.items()}
    done, path = set(), []

    def visit(module):
        if module in path:
            circle = path[path.index(module) :] + [module]
            raise AssertionError("import circle: " + " -> ".join(circle))
        if module in done:
            return
        path.append(module)
        for imported in sorted(graph[module]):
            visit(imported)
        path.pop()
        done.add(module)

    for module in sorted(graph):
        visit(module)


def test_the_checks_can_fail():
    # An upward import and a private name, written here, are caught by the same reading.
    sample = ROOT / "tests" / "_layer_sample.py"
    try:
        sample.write_text(
            "from contour_tracking.diagrams.cli import main\n"
            "from contour_tracking.diagrams.build import _first\n"
        )
        (upward, _), (_, names) = imports(sample)
        assert layer(upward) > layer("diagrams.build")
        assert names == ["_first"]
    finally:
        sample.unlink()
