"""The typed scenario: every parameter of one simulation, loaded from YAML.

A scenario file holds only what differs from the defaults below, which are the thesis's
tables; `thesis_ch3.yaml` and `thesis_ch4.yaml` beside this module are the thesis's two
experiments. Loading checks the YAML against the schema first, so an unknown key or a
wrong type is reported with the field's path (`wall.k_wall`), not as an error from deep
inside the YAML reader.
"""

from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed
from pydrake.systems.analysis import SimulatorConfig

from contour_tracking.diagrams import plugins
from contour_tracking.diagrams.typed_yaml import (
    MAX_YAML_DEPTH,
    ScenarioError,
    field_types,
    is_struct,
    read_text,
    typed_from_yaml,
    union_structs,
)
from contour_tracking.diagrams.validation import validate_scenario
from contour_tracking.systems.choices import APPROACH, CONTROLLERS, FEEDFORWARD
from contour_tracking.systems.feedforward import ConstantGains, NoFeedforward  # noqa: F401 (the scenario's)
from contour_tracking.systems.force_sensor import ForceSensorParameters
from contour_tracking.systems.guarded_approach import NoApproach
from contour_tracking.systems.hybrid_controller import HybridControllerParameters
from contour_tracking.systems.joint_friction import CoulombFrictionParameters
from contour_tracking.systems.loop import LoopParameters
from contour_tracking.systems.planar_arm import UrdfArm
from contour_tracking.systems.references import ReferenceParameters
from contour_tracking.systems.scara_arm import ArmParameters
from contour_tracking.systems.wall_contact import WallParameters

SCENARIO_DIR = Path(__file__).with_name("scenarios")
# The integrator's default accuracy (error-controlled RK3, Drake's default scheme). At
# Drake's 1e-4 the stiff tanh of the joints' Coulomb friction at rest leaves jitter in the
# state that the controller differences: Γ of τ over the window came out up to 6x its
# converged value. The cheapest setting measured at which every reported number of every
# shipped case holds to its tolerance (diagrams/accuracy.py) against a run at 1e-8:
# 3e-7, for 1.5x the derivative evaluations of 1e-4 (1e-6: 1.3x, but Γ of τ 8 % off on
# the inclined line; 1e-7: 1.9x; Radau3 and a 0.5 ms step limit cost more and still
# fail). docs/convergence.md has every number at every accuracy.
DEFAULT_ACCURACY = 3e-7


@dataclass
class UrdfPlant:
    """The arm as a MultibodyPlant parsed from the URDF (systems/scara_arm.py)."""

    time_step: float = 0.0  # s; 0 = continuous time, > 0 = discrete with this step


@dataclass
class AnalyticPlant:
    """The arm as eq. 3.1.1 integrated directly (systems/analytic_arm.py), continuous."""


@dataclass
class NoFriction:
    """No Coulomb friction (the viscous B1, B2 stay in the plant)."""


@dataclass
class StartPose:
    """Where the tool tip starts, at rest (the thesis: "at a distance from the wall").

    The defaults are the calibration study's choice (docs/calibration.md)."""

    tip: list[float] = field(default_factory=lambda: [0.47, 0.35])  # m, world (x, y)
    elbow_sign: int = -1  # [–] +1: q2 > 0, −1: q2 < 0


@dataclass
class Scenario:
    """One simulation. A field typed as a union is a choice of subsystem, made in YAML
    with a tag (`feedforward: !FuzzyTunerParameters {}`); build.py dispatches on it.
    `controller`, `feedforward` and `wall.contour` take any choice of their registry
    (systems/choices.py, systems/contour.py), user plug-ins' included (`plugins`)."""

    # The thesis SCARA (its Table 3.1.1) or any planar arm from a URDF (docs/model.md §17).
    arm: ArmParameters | UrdfArm = field(default_factory=ArmParameters)
    # How the arm's dynamics are integrated: Drake's MultibodyPlant or eq. 3.1.1 directly.
    plant: UrdfPlant | AnalyticPlant = field(default_factory=UrdfPlant)
    # The wall: its line or contour, stiffness, damping and friction (Table 3.2.3).
    wall: WallParameters = field(default_factory=WallParameters)
    # The joints' Coulomb friction (docs/calibration.md chose its levels).
    friction: CoulombFrictionParameters | NoFriction = field(
        default_factory=CoulombFrictionParameters
    )
    # The force controller (the thesis's hybrid one, a baseline, or a plug-in's); its
    # `period` is the loop's sample period, which the tuner, sensor and logger share.
    controller: CONTROLLERS.union() = field(default_factory=HybridControllerParameters)
    # The normal force and tangential motion references (systems/references.py).
    references: ReferenceParameters = field(default_factory=ReferenceParameters)
    # The feedforward gains' source: constant, the fuzzy tuner, or a peer of it.
    feedforward: FEEDFORWARD.union() = field(default_factory=ConstantGains)
    # How the tool reaches the wall: no approach phase (the thesis's) or a guarded one
    # wrapped around the controller (systems/guarded_approach.py, docs/model.md §18).
    approach: APPROACH.union() = field(default_factory=NoApproach)
    # Where the tool tip starts, at rest.
    start: StartPose = field(default_factory=StartPose)
    # The force sensor between the wall and the controller (ideal by default).
    sensor: ForceSensorParameters = field(default_factory=ForceSensorParameters)
    # The loop around the controller: delay, actuator, encoders, velocity estimate,
    # sensor rate (systems/loop.py); ideal by default.
    loop: LoopParameters = field(default_factory=LoopParameters)
    duration: float = 10.0  # s, simulated time
    # Drake's integrator settings: its error-controlled RK3 at DEFAULT_ACCURACY, not
    # Drake's 1e-4 (docs/convergence.md).
    simulator: SimulatorConfig = field(
        default_factory=lambda: SimulatorConfig(accuracy=DEFAULT_ACCURACY)
    )
    # Modules (or .py files) that register choices (diagrams/plugins.py), loaded before
    # the rest of the file is read.
    plugins: list[str] = field(default_factory=list)  # [–] module names or .py paths


CONTROLLERS.bind(Scenario, "controller")
FEEDFORWARD.bind(Scenario, "feedforward")
APPROACH.bind(Scenario, "approach")


def scenario_from_yaml(text: str, source: str = "scenario", base: Scenario | None = None):
    """Scenario from YAML text, on top of `base` (default: the thesis defaults); the
    installed plug-ins and those the text lists under `plugins` are loaded first."""
    return typed_from_yaml(text, Scenario, source, base, before=load_listed_plugins)


def load_listed_plugins(raw: dict) -> None:
    """Loads the installed plug-ins, then those of a parsed file's `plugins` list."""
    plugins.load_installed()
    listed = raw.get("plugins") or []
    if not isinstance(listed, list):
        raise ScenarioError(f"plugins: expected a list of modules, got {listed!r}")
    plugins.load(listed)


def known_scenarios() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def load_scenario(name_or_path: str, overrides: list[str] = ()) -> Scenario:
    """A named scenario (e.g. "thesis_ch3") or a YAML file, then `key.path=value` overrides."""
    path = Path(name_or_path)
    if path.is_dir():
        raise ScenarioError(f"scenario {str(path)!r} is a folder, not a YAML file")
    if not path.suffix:
        path = SCENARIO_DIR / f"{name_or_path}.yaml"
        if not path.is_file():
            raise ScenarioError(
                f"unknown scenario {name_or_path!r}; known: {', '.join(known_scenarios())}"
            )
    if not path.is_file():
        raise ScenarioError(f"scenario file {str(path)!r} does not exist")
    scenario = scenario_from_yaml(read_text(path), source=str(path))
    for override in overrides:
        scenario = apply_override(scenario, override)
    # What this process loaded (the file's, --plugin's), so scenario.yaml rebuilds it.
    scenario.plugins = list(dict.fromkeys([*scenario.plugins, *plugins.loaded()]))
    validate_scenario(scenario)  # once, after every override: each field in its range
    return scenario


def apply_override(scenario: Scenario, override: str) -> Scenario:
    """`wall.k_wall=2e5` or `feedforward=!ConstantGains {k_V: 1}`: one field, YAML value."""
    key, sep, value = override.partition("=")
    if not sep or not key.strip():
        raise ScenarioError(f"override {_quoted(override)}: expected key.path=value")
    if not all(part.strip() for part in key.split(".")):
        raise ScenarioError(
            f"override {_quoted(override)}: {key.strip()!r} has an empty field name; expected "
            "key.path=value"
        )
    # Walk down the path; where it passes through a union field (e.g. feedforward), tag
    # the mapping with the scenario's current choice, else the loader would take the
    # union's first choice.
    parts = key.strip().split(".")
    tags, obj, schema = [], scenario, Scenario
    for part in parts:
        field_schema = field_types(schema).get(part) if is_struct(schema) else None
        obj = getattr(obj, part, None)
        tags.append(f"!{type(obj).__name__} " if union_structs(field_schema) else "")
        schema = type(obj) if union_structs(field_schema) else field_schema
    # The value is read alone first, so that its errors are told in its own words; the
    # document is block style, the value indented on lines of its own under its key, so
    # nothing in it (a comma, a brace, a tag) reaches the keys around it.
    text = value.strip()
    problem = _value_problem(text)
    if problem is not None:
        raise ScenarioError(
            f"override {_quoted(override)}: value {_quoted(text)} is not valid YAML for "
            f"{key.strip()} ({problem})"
        )
    lines = [
        f"{'  ' * i}{part}: {tags[i] if i < len(parts) - 1 else ''}".rstrip()
        for i, part in enumerate(parts)
    ]
    lines += [f"{'  ' * len(parts)}{line}" for line in text.splitlines()]
    document = "\n".join(lines) + "\n"
    return scenario_from_yaml(document, source=f"override {_quoted(override)}", base=scenario)


def _value_problem(text: str) -> str | None:
    """What is wrong with an override's value as YAML on its own, None if nothing: a
    syntax error at its place in the value, or a `!Choice` tag on something other than
    a mapping (a tag picks a union's struct, which takes one: `!ConstantGains {}`)."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)  # the tree; no tag constructed
    except RecursionError:  # as a file's: typed_yaml's bound
        return f"nested deeper than {MAX_YAML_DEPTH} levels"
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        problem = (getattr(error, "problem", None) or str(error)).replace(
            "'<stream end>'", "the end of the value"
        )
        if mark is None:
            return problem
        if mark.line:
            return f"{problem} at line {mark.line + 1}, column {mark.column + 1}"
        return f"{problem} at column {mark.column + 1}"
    nodes = [] if node is None else [node]
    while nodes:
        node = nodes.pop(0)
        if node.tag.startswith("!") and not isinstance(node, yaml.MappingNode):
            at = f" at column {node.start_mark.column + 1}" if node.start_mark.column else ""
            return (
                f"the tag {node.tag}{at} must be followed by a mapping of its fields, e.g. "
                f"{node.tag} {{}}"
            )
        if isinstance(node, yaml.MappingNode):
            nodes += [item for pair in node.value for item in pair]
        elif isinstance(node, yaml.SequenceNode):
            nodes += node.value
    return None


def _quoted(override: str) -> str:
    """The override as an error message quotes it: in full up to 80 characters."""
    if len(override) <= 80:
        return repr(override)
    return repr(f"{override[:60]}… ({len(override)} characters)")


def scenario_to_yaml(scenario: Scenario) -> str:
    """Every field, defaults filled in: what an output folder keeps to rerun the scenario."""
    return yaml_dump_typed(scenario)
