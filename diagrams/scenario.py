"""The typed scenario: every parameter of one simulation, loaded from YAML.

A scenario file holds only what differs from the defaults below, which are the thesis's
tables; `thesis_ch3.yaml` and `thesis_ch4.yaml` beside this module are the thesis's two
experiments. Loading checks the YAML against the schema first, so an unknown key or a
wrong type is reported with the field's path (`wall.k_wall`), not as an error from deep
inside the YAML reader.
"""

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.systems.analysis import SimulatorConfig

from systems.fuzzy_tuner import FuzzyTunerParameters
from systems.hybrid_controller import HybridControllerParameters
from systems.joint_friction import CoulombFrictionParameters
from systems.references import ReferenceParameters
from systems.scara_arm import ArmParameters
from systems.wall_contact import WallParameters

SCENARIO_DIR = Path(__file__).with_name("scenarios")


@dataclass
class ConstantGains:
    """Constant feedforward gains K_R = diag(k_V, k_F) (Table 3.2.1)."""

    k_V: float = 1.5
    k_F: float = 1.5


@dataclass
class NoFeedforward:
    """K_R = 0: the PID terms alone (an ablation)."""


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
    elbow_sign: int = -1  # +1: q2 > 0, −1: q2 < 0


@dataclass
class Scenario:
    """One simulation. A field typed as a union is a choice of subsystem, made in YAML
    with a tag (`feedforward: !FuzzyTunerParameters {}`); build.py dispatches on it."""

    arm: ArmParameters = field(default_factory=ArmParameters)
    plant: UrdfPlant | AnalyticPlant = field(default_factory=UrdfPlant)
    wall: WallParameters = field(default_factory=WallParameters)
    friction: CoulombFrictionParameters | NoFriction = field(
        default_factory=CoulombFrictionParameters
    )
    controller: HybridControllerParameters = field(default_factory=HybridControllerParameters)
    references: ReferenceParameters = field(default_factory=ReferenceParameters)
    feedforward: ConstantGains | FuzzyTunerParameters | NoFeedforward = field(
        default_factory=ConstantGains
    )
    start: StartPose = field(default_factory=StartPose)
    duration: float = 10.0  # s
    simulator: SimulatorConfig = field(default_factory=SimulatorConfig)


class ScenarioError(ValueError):
    """A scenario that cannot be loaded, with the offending field's path in the message."""


class _Tagged(dict):
    """A YAML mapping with its `!Tag`, kept so the schema check can see union choices."""

    def __init__(self, tag: str, mapping: dict):
        super().__init__(mapping)
        self.tag = tag


class _TagKeepingLoader(yaml.SafeLoader):
    def construct_mapping(self, node, deep=False):
        """As SafeLoader's, but a key given twice is an error, not a silent overwrite."""
        seen = set()
        for key_node, _ in node.value if isinstance(node, yaml.MappingNode) else ():
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                mark = key_node.start_mark
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_TagKeepingLoader.add_multi_constructor(
    "!", lambda loader, suffix, node: _Tagged(suffix, loader.construct_mapping(node, deep=True))
)


def _field_types(schema) -> dict[str, typing.Any]:
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    return {f.name: f.type for f in schema.__fields__}  # Drake's C++ config structs


def _is_struct(schema) -> bool:
    return dataclasses.is_dataclass(schema) or hasattr(schema, "__fields__")


def _type_name(schema) -> str:
    return getattr(schema, "__name__", str(schema))


def _is_float(value) -> bool:
    """A number, or a string such as "1e5" (YAML 1.1 reads it as text; Drake converts it)."""
    if isinstance(value, bool):
        return False
    if isinstance(value, int | float):
        return True
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return isinstance(value, str)


def _union_structs(schema) -> list:
    if typing.get_origin(schema) not in (typing.Union, types.UnionType):
        return []
    return [o for o in typing.get_args(schema) if _is_struct(o)]


def _check(value, schema, path: str) -> None:
    """Raise ScenarioError if `value` (plain YAML data) does not fit `schema`.

    An untagged mapping for a union field is read as the union's first choice, as
    Drake's loader does (apply_override tags the current choice where it matters).
    """
    where = path or "the scenario"
    structs = _union_structs(schema)
    if structs:
        tag = getattr(value, "tag", None)
        chosen = next((o for o in structs if o.__name__ == tag), None if tag else structs[0])
        if chosen is None:
            names = ", ".join(f"!{o.__name__}" for o in structs)
            raise ScenarioError(f"{where}: unknown choice !{tag}; allowed: {names}")
        return _check(value, chosen, path)
    options = typing.get_args(schema)
    if typing.get_origin(schema) in (typing.Union, types.UnionType):
        if value is None and type(None) in options:
            return
        return _check(value, next(o for o in options if o is not type(None)), path)
    if _is_struct(schema):
        if not isinstance(value, dict):
            raise ScenarioError(f"{where}: expected a mapping of {_type_name(schema)} fields")
        known = _field_types(schema)
        for key, item in value.items():
            if key not in known:
                fields = f"has: {', '.join(known)}" if known else "has no fields"
                raise ScenarioError(
                    f"{path + '.' if path else ''}{key}: unknown key; {where} {fields}"
                )
            _check(item, known[key], f"{path + '.' if path else ''}{key}")
        return
    if typing.get_origin(schema) is dict:
        if not isinstance(value, dict):
            raise ScenarioError(f"{where}: expected a mapping, got {value!r}")
        key_type, item_type = typing.get_args(schema)
        for key, item in value.items():
            _check(key, key_type, f"{where} key {key!r}")
            _check(item, item_type, f"{path}.{key}")
        return
    if typing.get_origin(schema) is list:
        if not isinstance(value, list):
            raise ScenarioError(f"{where}: expected a list, got {value!r}")
        for i, item in enumerate(value):
            _check(item, typing.get_args(schema)[0], f"{path}[{i}]")
        return
    ok = {
        float: _is_float,
        int: lambda v: isinstance(v, int) and not isinstance(v, bool),
        bool: lambda v: isinstance(v, bool),
        str: lambda v: isinstance(v, str),
    }[schema](value)
    if not ok:
        raise ScenarioError(f"{where}: expected {schema.__name__}, got {value!r}")


def _parse_yaml(text: str, source: str):
    try:
        return yaml.load(text, Loader=_TagKeepingLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(error, "problem", None) or str(error)
        raise ScenarioError(f"{source}: malformed YAML{at}: {problem}") from None


def typed_from_yaml(text: str, schema, source: str, base=None):
    """An instance of the dataclass `schema` from YAML text, on top of `base` (default:
    schema()); any error is a ScenarioError naming `source` and the field's path."""
    raw = _parse_yaml(text, source)
    if raw is None:
        raw = {}
    try:
        _check(raw, schema, "")
    except ScenarioError as error:
        raise ScenarioError(f"{source}: {error}") from None
    try:
        return yaml_load_typed(schema=schema, data=text, defaults=base or schema())
    except Exception as error:  # the schema check above catches what it can name
        raise ScenarioError(f"{source}: {error}") from None


def typed_from_file(path, schema):
    """typed_from_yaml on a file, with a clear error when it is missing."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"file {str(path)!r} does not exist")
    return typed_from_yaml(path.read_text(), schema, source=str(path))


def scenario_from_yaml(text: str, source: str = "scenario", base: Scenario | None = None):
    """Scenario from YAML text, on top of `base` (default: the thesis defaults)."""
    return typed_from_yaml(text, Scenario, source, base)


def known_scenarios() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def load_scenario(name_or_path: str, overrides: list[str] = ()) -> Scenario:
    """A named scenario (e.g. "thesis_ch3") or a YAML file, then `key.path=value` overrides."""
    path = Path(name_or_path)
    if not path.suffix:
        path = SCENARIO_DIR / f"{name_or_path}.yaml"
        if not path.is_file():
            raise ScenarioError(
                f"unknown scenario {name_or_path!r}; known: {', '.join(known_scenarios())}"
            )
    if not path.is_file():
        raise ScenarioError(f"scenario file {str(path)!r} does not exist")
    scenario = scenario_from_yaml(path.read_text(), source=str(path))
    for override in overrides:
        scenario = apply_override(scenario, override)
    from diagrams.validation import validate_scenario  # imports this module

    validate_scenario(scenario)  # once, after every override: each field in its range
    return scenario


def apply_override(scenario: Scenario, override: str) -> Scenario:
    """`wall.k_wall=2e5` or `feedforward=!ConstantGains {k_V: 1}`: one field, YAML value."""
    key, sep, value = override.partition("=")
    if not sep or not key.strip():
        raise ScenarioError(f"override {override!r}: expected key.path=value")
    # Walk down the path; where it passes through a union field (e.g. feedforward), tag
    # the mapping with the scenario's current choice, else the loader would take the
    # union's first choice.
    parts = key.strip().split(".")
    tags, obj, schema = [], scenario, Scenario
    for part in parts:
        field_schema = _field_types(schema).get(part) if _is_struct(schema) else None
        obj = getattr(obj, part, None)
        tags.append(f"!{type(obj).__name__} " if _union_structs(field_schema) else "")
        schema = type(obj) if _union_structs(field_schema) else field_schema
    text = value.strip()
    for i in reversed(range(len(parts))):
        inner = text if i == len(parts) - 1 else tags[i] + text
        text = f"{{{parts[i]}: {inner}}}"
    return scenario_from_yaml(text, source=f"override {override!r}", base=scenario)


def scenario_to_yaml(scenario: Scenario) -> str:
    """Every field, defaults filled in: what an output folder keeps to rerun the scenario."""
    return yaml_dump_typed(scenario)
