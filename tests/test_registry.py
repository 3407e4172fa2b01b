"""The seams' registries (systems/registry.py): one place knows each set of choices, and
a new choice is one file and one registry line, after which the Scenario, build, the
validation, `contour tune` and the benchmark all know it."""

import ast
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from contour_tracking.diagrams.plugins import choices_table
from contour_tracking.diagrams.scenario import Scenario
from contour_tracking.systems.choices import CONTROLLERS, FEEDFORWARD
from contour_tracking.systems.contour import CONTOURS
from contour_tracking.systems.port_layout import with_named_ports
from contour_tracking.systems.registry import Choice, Registry, RegistryError

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted([*(ROOT / "systems").rglob("*.py"), *(ROOT / "diagrams").rglob("*.py")])

# A new built-in as it would be written: its own file (parameters and system) ...
NEW_CONTROLLER = """
from dataclasses import dataclass

from pydrake.systems.framework import LeafSystem


@dataclass
class ZeroTorqueParameters:
    gain: float = 3.0  # N·m, nothing: a knob to tune
    period: float = 0.002  # s


class ZeroTorque(LeafSystem):
    def __init__(self, scenario):
        super().__init__()
        self.DeclareVectorInputPort("arm_state", 4)
        index = self.DeclareDiscreteState(2)
        self.DeclareStateOutputPort("joint_torque_command", index)
        self.DeclarePeriodicDiscreteUpdateEvent(
            scenario.controller.period, 0.0, lambda context, state: None
        )
"""
# ... and one line that registers it; the rest of the script checks what derives from it.
CHECK = """
import sys
sys.path.insert(0, sys.argv[1])
from contour_tracking.systems.choices import CONTROLLERS
from contour_tracking.systems.registry import Choice, around_defaults
from zero_torque import ZeroTorque, ZeroTorqueParameters
gains = around_defaults(ZeroTorqueParameters, ("gain",))
CONTROLLERS.register(Choice("zero", ZeroTorqueParameters, ZeroTorque, gains))

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.scenario import ScenarioError, load_scenario
from contour_tracking.diagrams.studies import benchmark, tuning

scenario = load_scenario(
    "thesis_ch3",
    ["controller=!ZeroTorqueParameters {}", "feedforward=!NoFeedforward {}", "duration=0.1"],
)
assert simulate(scenario).logs["tau_cmd"].max() == 0.0
(zero,) = [t for t in tuning.tunables() if t.name == "zero"]
assert zero.gains == {"controller.gain": (0.3, 30.0)}, zero.gains
assert "zero" in benchmark.registered_controllers()
try:
    load_scenario("thesis_ch3", ["controller=!Nope {}"])
except ScenarioError as error:
    assert "!ZeroTorqueParameters" in str(error), error
try:  # the validation's feedforward rule reads the entry's uses_feedforward
    load_scenario("thesis_ch3", ["controller=!ZeroTorqueParameters {}"])
except ScenarioError as error:
    assert "feedforward" in str(error), error
else:
    raise AssertionError("constant gains on a controller without the input")
print("derived")
"""


def test_a_new_controller_is_one_file_and_one_line(tmp_path):
    (tmp_path / "zero_torque.py").write_text(NEW_CONTROLLER)
    done = subprocess.run(
        [sys.executable, "-c", CHECK, str(tmp_path)], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "derived"


def _names_used(path: Path) -> set[str]:
    """The names the code of `path` uses (not its strings or docstrings)."""
    tree = ast.parse(path.read_text())
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} | {
        alias.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for alias in n.names
    }


@pytest.mark.parametrize(
    ("registry", "home"),
    [
        (CONTROLLERS, {"systems/choices.py"}),
        # wall_contact.py stages two shapes' laws for speed (frame_stages); any other
        # contour, a plug-in's included, takes the one-stage law.
        (CONTOURS, {"systems/contour.py", "systems/wall_contact.py"}),
    ],
    ids=["controllers", "contours"],
)
def test_only_the_registry_knows_the_set(registry, home):
    # A built-in's class is named in code by its own file, the registry line and, for
    # the scenario's default controller, the Scenario; nowhere else lists the set.
    default = {"HybridControllerParameters": {"diagrams/scenario.py"}}
    for choice in registry:
        own = Path(sys.modules[choice.parameters.__module__].__file__).resolve()
        users = {
            str(p.relative_to(ROOT)) for p in SOURCES if choice.tag in _names_used(p) and p != own
        }
        assert users <= {*home, *default.get(choice.tag, ())}, (choice.tag, users)


def test_a_registry_refuses_a_clash():
    registry = Registry("example", "none")
    first = registry.register(Choice("one", type(CONTROLLERS.by_name("parallel").parameters())))
    assert registry.register(first) is first  # the same entry again: a no-op
    with pytest.raises(RegistryError, match="already registered"):
        registry.register(Choice("one", CONTOURS.by_name("circle").parameters))
    with pytest.raises(RegistryError, match="tag !ParallelControllerParameters is already"):
        registry.register(Choice("two", first.parameters))
    with pytest.raises(RegistryError, match="not fields"):
        registry.register(
            Choice("three", CONTOURS.by_name("circle").parameters, gains={"x": (1, 2)})
        )
    with pytest.raises(RegistryError, match="unknown example 'four'; registered: one"):
        registry.by_name("four")


def test_every_feedforward_choice_builds_a_gain_source():
    # Output 0, as build connects it (NamedPorts shows a stacked system's slices).
    for choice in FEEDFORWARD:
        system = with_named_ports(choice.factory(Scenario(feedforward=choice.parameters())))
        assert system.get_output_port(0).size() == 2, choice.name


def test_the_site_table_is_the_registries(tmp_path):
    # The site's scenario reference and its seams page include the table the build
    # generates from the registries (choices_table), plug-ins loaded at build included.
    spec = importlib.util.spec_from_file_location("reference", ROOT / "docs/generate_reference.py")
    reference = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reference)
    written = {path.name: path for path in reference.write(tmp_path)}
    table = written["registered_choices.md"].read_text()
    assert table.splitlines()[2:] == choices_table().splitlines()
    assert "`!FuzzyTunerParameters {...}` (fuzzy)" in table
    for page in ("reference/scenario.md", "concepts/seams.md"):
        assert "generated/registered_choices.md" in (ROOT / "docs" / page).read_text(), page
