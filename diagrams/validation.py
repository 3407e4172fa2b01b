"""Physical and logical ranges of every scenario field, checked whenever a scenario loads.

`validate_scenario(scenario)` raises ScenarioError naming the first field out of range
by its path, the value given and what is allowed, e.g.

    wall.k_wall = -5.0: must be >= 0 N/m

`load_scenario` calls it once, after the file and every override are applied, so every
way in (a file, `--set`, a sweep, an ablation) is checked, and a sequence of overrides
may pass through an inconsistent state (a new plant step, then a new controller period).

What is checked, in this order:

1. Every float of the scenario is finite (NaN and ±inf refused), lists included.
2. RULES, one range per field: masses, link inertias, lengths, torque capacities > 0;
   rotor inertias, viscous and Coulomb friction, wall stiffness and damping, PID gains,
   the force reference ≥ 0; the plant step ≥ 0; elbow_sign and solid_side ±1; the
   tip, wall point and normal are (x, y) pairs; duration > 0; the simulator's accuracy,
   max step > 0 and its integration scheme one of Drake's (`GetIntegrationSchemes()`).
3. The systems' own validators, their messages re-labelled with the scenario path: the
   wall line (`ThesisLine.geometry()`: a and b not both zero; `PointNormalLine`: a
   non-zero normal), the controller (period and low-pass cut-off > 0, torque limits),
   the references (`check_reference_parameters`: speeds and times > 0, the ramps fit in
   `distance`), the fuzzy tuner (`FuzzyTunerParameters.validate`: corners small < big,
   λ ≥ 0, rule strengths ≥ 0, period > 0, forgetting factor in [0, 1], k_V's error
   input position or velocity).
4. Across fields: the start tip within the arm's reach, |l1 − l2| ≤ r ≤ l1 + l2, and on
   the free side of the wall (penetration < 0); the tuner's period equal to the
   controller's (each tuner update takes exactly one controller sample); with a discrete
   plant, the controller's period a whole multiple of its step (to 1e-9 relative), since
   a sample between plant steps reads a state up to one step old; duration (the end
   time of the run) after simulator.start_time.

What is not checked, and why: lc1 ≤ l1, lc2 ≤ l2 (a centre of mass may lie anywhere
along the link, beyond the joint or behind it); the link inertias beyond I > 0 (the URDF
writes Ixx = Iyy = Izz = I, a valid rotational inertia for any I > 0, and with masses
and I > 0, rotor inertias ≥ 0 the mass matrix of eq. 3.1.2 is positive definite for
every elbow angle); the feedforward gains k_V, k_F and the tuner's initial gains beyond
finite (the tuner itself moves them to either sign); whether the move ends before the
run does (short runs are common in tests and sweeps).

`contour catalogue-errors` feeds BAD_INPUTS through `contour run` and writes
docs/bad_inputs.md: each bad input, the message it gets, the exit code.
"""

import contextlib
import dataclasses
import io
import math
import re
import shlex
import sys
import tempfile
import traceback
from dataclasses import dataclass
from pathlib import Path

from pydrake.systems.analysis import GetIntegrationSchemes

from diagrams.scenario import (
    Scenario,
    ScenarioError,
    UrdfPlant,
    _field_types,
    _is_struct,
    load_scenario,
)
from systems.fuzzy_tuner import FuzzyTunerParameters
from systems.hybrid_controller import _check_parameters as check_controller_parameters
from systems.kinematics import inverse_kinematics
from systems.references import check_reference_parameters

ABSENT = object()  # a path through a union choice that this scenario did not make


def field_value(obj, path: str):
    """The value at `path` ("wall.line.solid_side"), or ABSENT if the path does not
    exist here (e.g. friction.Fc1 when friction is !NoFriction)."""
    for part in path.split("."):
        obj = getattr(obj, part, ABSENT)
        if obj is ABSENT:
            break
    return obj


@dataclass(frozen=True)
class Bound:
    """`path` must be > lower (strict) or >= lower, in `unit`."""

    path: str
    lower: float
    strict: bool
    unit: str
    note: str = ""

    def problem(self, value) -> str | None:
        ok = value > self.lower if self.strict else value >= self.lower
        if ok:
            return None
        sign = ">" if self.strict else ">="
        return f"must be {sign} {self.lower:g} {self.unit}".rstrip() + self.note


@dataclass(frozen=True)
class Choice:
    """`path` must be one of `options`."""

    path: str
    options: tuple
    note: str = ""

    def problem(self, value) -> str | None:
        if value in self.options:
            return None
        return f"must be one of {', '.join(map(str, self.options))}{self.note}"


@dataclass(frozen=True)
class Pair:
    """`path` must be a list of two numbers, `meaning`."""

    path: str
    meaning: str

    def problem(self, value) -> str | None:
        return None if len(value) == 2 else f"must be two numbers {self.meaning}"


def _gt(path, unit, note=""):
    return Bound(path, 0.0, True, unit, note)


def _ge(path, unit, note=""):
    return Bound(path, 0.0, False, unit, note)


RULES = [
    _gt("arm.m1", "kg"),
    _gt("arm.m2", "kg"),
    _gt("arm.I1", "kg·m²", " (link inertia about its centre of mass)"),
    _gt("arm.I2", "kg·m²", " (link inertia about its centre of mass)"),
    _ge("arm.J1", "kg·m²", " (rotor inertia; 0 = no rotor)"),
    _ge("arm.J2", "kg·m²", " (rotor inertia; 0 = no rotor)"),
    _gt("arm.l1", "m"),
    _gt("arm.l2", "m"),
    _ge("arm.B1", "N·m·s/rad"),
    _ge("arm.B2", "N·m·s/rad"),
    _gt("arm.tau1_max", "N·m"),
    _gt("arm.tau2_max", "N·m"),
    _ge("plant.time_step", "s", " (0 = continuous time)"),
    Choice("wall.line.solid_side", (1, -1), " (the side of the line the solid is on)"),
    Pair("wall.line.point", "(x, y) in m"),
    Pair("wall.line.normal", "(n_x, n_y)"),
    _ge("wall.k_wall", "N/m"),
    _ge("wall.k_b_wall", "N·s/m"),
    _ge("friction.Fc1", "N·m"),
    _ge("friction.Fc2", "N·m"),
    _gt("friction.velocity_scale", "rad/s"),
    _ge("controller.k_Pf", "N/N", " (a negative gain is positive feedback)"),
    _ge("controller.k_If", "1/s", " (a negative gain is positive feedback)"),
    _ge("controller.k_Df", "s", " (a negative gain is positive feedback)"),
    _ge("controller.k_Pv", "N·s/m", " (a negative gain is positive feedback)"),
    _ge("controller.k_Iv", "N/m", " (a negative gain is positive feedback)"),
    _ge("controller.k_Dv", "N·s²/m", " (a negative gain is positive feedback)"),
    _ge("references.normal_force", "N", " (the wall can only push)"),
    Pair("start.tip", "(x, y) in m"),
    Choice("start.elbow_sign", (1, -1), " (+1: q2 > 0, -1: q2 < 0)"),
    _gt("duration", "s"),
    Choice("simulator.integration_scheme", tuple(GetIntegrationSchemes())),
    _gt("simulator.accuracy", ""),
    _gt("simulator.max_step_size", "s"),
    _ge("simulator.target_realtime_rate", "", " (0 = as fast as possible)"),
]


def _non_finite(obj, path: str = ""):
    """(path, value) of the first float in `obj` that is NaN or ±inf, else None."""
    if _is_struct(type(obj)):
        for name in _field_types(type(obj)):
            found = _non_finite(getattr(obj, name), f"{path}.{name}" if path else name)
            if found:
                return found
    elif isinstance(obj, list | tuple):
        for i, item in enumerate(obj):
            found = _non_finite(item, f"{path}[{i}]")
            if found:
                return found
    elif isinstance(obj, float) and not math.isfinite(obj):
        return path, obj
    return None


_MUST_BE = re.compile(r"(?P<field>[\w.\[\]]+) must be (?P<allowed>.+), got (?P<value>.+)", re.S)


def _relabel(error: ValueError, path: str, own_name: str = "") -> ScenarioError:
    """A system validator's ValueError with the scenario path in front of the field.

    `own_name` is how the validator names its dataclass ("ReferenceParameters"); without
    it the message starts with the field's name. "x must be A, got V" becomes the house
    form "path.x = V: must be A".
    """
    text = str(error)
    if own_name and text.startswith(own_name):
        text = path + text[len(own_name) :]
    else:
        text = f"{path}.{text}"
    match = _MUST_BE.fullmatch(text)
    if match:
        text = f"{match['field']} = {match['value']}: must be {match['allowed']}"
    return ScenarioError(text)


def _show(obj) -> str:
    """A union choice as its YAML: `!ThesisLine {a: 0.0, b: 0.0, ...}`."""
    fields = ", ".join(f"{f.name}: {getattr(obj, f.name)!r}" for f in dataclasses.fields(obj))
    return f"!{type(obj).__name__} {{{fields}}}"


def _check_systems(scenario: Scenario) -> None:
    """The systems' own validators, re-labelled with the scenario path."""
    line = scenario.wall.line
    try:
        line.geometry()
    except ValueError as error:
        raise ScenarioError(f"wall.line = {_show(line)}: {error}") from None
    try:
        check_controller_parameters(scenario.controller)
    except ValueError as error:
        raise _relabel(error, "controller", "HybridControllerParameters") from None
    try:
        check_reference_parameters(scenario.references)
    except ValueError as error:
        raise _relabel(error, "references", "ReferenceParameters") from None
    if isinstance(scenario.feedforward, FuzzyTunerParameters):
        try:
            scenario.feedforward.validate()
        except ValueError as error:
            raise _relabel(error, "feedforward") from None


def _check_start(scenario: Scenario) -> None:
    arm, start = scenario.arm, scenario.start
    x, y = start.tip
    try:
        inverse_kinematics(x, y, arm.l1, arm.l2, start.elbow_sign)
    except ValueError as error:
        raise ScenarioError(f"start.tip = {start.tip}: {error}") from None
    depth = scenario.wall.line.geometry().penetration(x, y)
    if depth >= 0.0:
        where = f"is {100 * depth:.3g} cm inside the wall" if depth > 0 else "is on the wall"
        raise ScenarioError(
            f"start.tip = {start.tip}: {where}; the tool must start on the free side"
        )


def _check_periods(scenario: Scenario) -> None:
    """The tuner sampled with the controller (each of its updates sees exactly one new
    controller sample, FuzzyFeedforwardTuner); with a discrete plant, each sampled
    system's period a whole number of its steps."""
    tuner = scenario.feedforward
    if isinstance(tuner, FuzzyTunerParameters) and tuner.period != scenario.controller.period:
        raise ScenarioError(
            f"feedforward.period = {tuner.period!r}: must equal controller.period = "
            f"{scenario.controller.period!r} s (the tuner takes one controller sample per "
            "update)"
        )
    plant = scenario.plant
    if not (isinstance(plant, UrdfPlant) and plant.time_step > 0.0):
        return
    step, period = plant.time_step, scenario.controller.period  # the tuner's too
    steps = period / step
    if round(steps) < 1 or abs(steps - round(steps)) > 1e-9 * steps:
        raise ScenarioError(
            f"controller.period = {period!r}: must be a whole multiple of plant.time_step = "
            f"{step!r} s (the discrete plant's step; here {steps:.4g} steps)"
        )


def validate_scenario(scenario: Scenario) -> None:
    """Raise ScenarioError naming the first field of `scenario` outside its range."""
    found = _non_finite(scenario)
    if found:
        path, value = found
        raise ScenarioError(f"{path} = {value!r}: must be a finite number")
    for rule in RULES:
        value = field_value(scenario, rule.path)
        if value is ABSENT:
            continue
        problem = rule.problem(value)
        if problem:
            raise ScenarioError(f"{rule.path} = {value!r}: {problem}")
    _check_systems(scenario)
    _check_start(scenario)
    _check_periods(scenario)
    if not scenario.duration > scenario.simulator.start_time:
        raise ScenarioError(
            f"duration = {scenario.duration!r}: must be > simulator.start_time = "
            f"{scenario.simulator.start_time!r} s (the run ends at t = duration)"
        )


# --- The catalogue: bad inputs tried through `contour run`, written to docs/. -----------


@dataclass(frozen=True)
class BadInput:
    """One bad input to `contour run` and a substring its message must contain.

    kind "set": `--set` overrides on `scenario`; "yaml": the text of a scenario file;
    "file": a path given as the scenario; "name": a scenario name.
    """

    description: str
    kind: str
    value: str | tuple[str, ...]
    expected: str
    scenario: str = "thesis_ch3"


def _set(description, overrides, expected, scenario="thesis_ch3"):
    overrides = (overrides,) if isinstance(overrides, str) else tuple(overrides)
    return BadInput(description, "set", overrides, expected, scenario)


def _yaml(description, text, expected):
    return BadInput(description, "yaml", text, expected)


_CH4 = "thesis_ch4"
_DISCRETE = "plant=!UrdfPlant {time_step: 0.001}"

BAD_INPUTS = [
    # The arm (Table 3.1.1).
    _set("massless link 1", "arm.m1=0", "arm.m1 = 0.0: must be > 0 kg"),
    _set("negative mass", "arm.m2=-3.25", "arm.m2 = -3.25: must be > 0 kg"),
    _set("zero link inertia", "arm.I1=0", "arm.I1 = 0.0: must be > 0 kg·m²"),
    _set("negative link inertia", "arm.I2=-0.04", "arm.I2 = -0.04: must be > 0 kg·m²"),
    _set("negative rotor inertia", "arm.J2=-0.019", "arm.J2 = -0.019: must be >= 0 kg·m²"),
    _set("zero-length link", "arm.l1=0", "arm.l1 = 0.0: must be > 0 m"),
    _set("negative length", "arm.l2=-0.28", "arm.l2 = -0.28: must be > 0 m"),
    _set("negative viscous friction", "arm.B1=-3", "arm.B1 = -3.0: must be >= 0 N·m·s/rad"),
    _set("zero torque capacity", "arm.tau1_max=0", "arm.tau1_max = 0.0: must be > 0 N·m"),
    _set("negative torque capacity", "arm.tau2_max=-40", "arm.tau2_max = -40.0: must be > 0"),
    _set("NaN mass", "arm.m1=.nan", "arm.m1 = nan: must be a finite number"),
    _set("infinite centre of mass", "arm.lc2=.inf", "arm.lc2 = inf: must be a finite number"),
    # The plant.
    _set(
        "negative plant step",
        "plant=!UrdfPlant {time_step: -0.001}",
        "plant.time_step = -0.001: must be >= 0 s",
    ),
    _set(
        "controller period not a whole number of plant steps",
        "plant=!UrdfPlant {time_step: 0.0015}",
        "controller.period = 0.002: must be a whole multiple of plant.time_step = 0.0015 s",
    ),
    _set(
        "a plant step option on the analytic plant",
        "plant=!AnalyticPlant {time_step: 0.001}",
        "plant.time_step: unknown key",
    ),
    # The wall (Table 3.2.3).
    _set("negative wall stiffness", "wall.k_wall=-5", "wall.k_wall = -5.0: must be >= 0 N/m"),
    _set(
        "negative wall damping",
        "wall.k_b_wall=-200",
        "wall.k_b_wall = -200.0: must be >= 0 N·s/m",
    ),
    _set(
        "degenerate thesis line, a = b = 0",
        "wall.line=!ThesisLine {a: 0, b: 0}",
        "a and b must not both be zero",
    ),
    _set(
        "solid on neither side",
        "wall.line.solid_side=0",
        "wall.line.solid_side = 0: must be one of 1, -1",
    ),
    _set(
        "zero wall normal",
        "wall.line=!PointNormalLine {normal: [0, 0]}",
        "must be finite and non-zero",
    ),
    _set(
        "wall point with one coordinate",
        "wall.line=!PointNormalLine {point: [0.5]}",
        "wall.line.point = [0.5]: must be two numbers",
    ),
    _set("NaN wall stiffness", "wall.k_wall=.nan", "wall.k_wall = nan: must be a finite number"),
    # Friction.
    _set("negative Coulomb friction", "friction.Fc1=-2", "friction.Fc1 = -2.0: must be >= 0 N·m"),
    _set(
        "zero friction smoothing scale",
        "friction.velocity_scale=0",
        "friction.velocity_scale = 0.0: must be > 0 rad/s",
    ),
    # The controller (Table 3.2.2).
    _set(
        "zero control period",
        "controller.period=0",
        "controller.period = 0.0: must be finite and > 0 s",
    ),
    _set("negative force gain", "controller.k_Pf=-2", "controller.k_Pf = -2.0: must be >= 0"),
    _set(
        "negative derivative cut-off",
        "controller.derivative.cutoff=-5",
        "controller.derivative.cutoff = -5.0: must be finite and > 0 Hz",
    ),
    _set(
        "a zero torque limit",
        "controller.torque_limits=[200, 0]",
        "controller.torque_limits = [200.0, 0.0]: must be None",
    ),
    _set(
        "one torque limit for two joints",
        "controller.torque_limits=[200]",
        "controller.torque_limits = [200.0]: must be None",
    ),
    # The references (section 3.2).
    _set(
        "zero cruise speed",
        "references.cruise_speed=0",
        "references.cruise_speed = 0.0: must be finite and > 0",
    ),
    _set(
        "negative ramp time",
        "references.accel_time=-1",
        "references.accel_time = -1.0: must be finite and > 0",
    ),
    _set(
        "ramps longer than the move",
        ["references.accel_time=6", "references.decel_time=6"],
        "more than distance = 0.05 m",
    ),
    _set(
        "a force reference that pulls",
        "references.normal_force=-10",
        "references.normal_force = -10.0: must be >= 0 N",
    ),
    _set(
        "zero distance",
        "references.distance=0",
        "references.distance = 0.0: must be finite and > 0",
    ),
    # The fuzzy tuner (chapter 4).
    _set(
        "Γ corners with small > big",
        "feedforward.gamma_corners.small=300",
        "feedforward.gamma_corners: small (300.0) must be < big (200.0)",
        _CH4,
    ),
    _set(
        "force-error corners equal",
        "feedforward.force_error_corners={small: 1, big: 1}",
        "feedforward.force_error_corners: small (1.0) must be < big (1.0)",
        _CH4,
    ),
    _set(
        "negative learning rate λ",
        "feedforward.learning_rate=-1e-4",
        "feedforward.learning_rate = -0.0001: must be finite and >= 0",
        _CH4,
    ),
    _set(
        "negative rule strength",
        "feedforward.rules.dK_BS=-10",
        "feedforward.rules.dK_BS = -10.0: must be finite and >= 0",
        _CH4,
    ),
    _set(
        "zero tuner period",
        "feedforward.period=0",
        "feedforward.period = 0.0: must be finite and > 0 s",
        _CH4,
    ),
    _set(
        "tuner period not the controller's",
        "feedforward.period=0.004",
        "feedforward.period = 0.004: must equal controller.period = 0.002 s",
        _CH4,
    ),
    _set(
        "unknown error input for k_V",
        "feedforward.velocity_gain_error=speed",
        "feedforward.velocity_gain_error = 'speed': must be one of position, velocity",
        _CH4,
    ),
    _set(
        "forgetting factor above 1",
        "feedforward.chattering=!ForgettingChattering {factor: 1.5}",
        "feedforward.chattering.factor = 1.5: must be in [0, 1]",
        _CH4,
    ),
    _set(
        "one initial gain",
        "feedforward.initial_gains=[1]",
        "feedforward.initial_gains = [1.0]: must be two finite numbers",
        _CH4,
    ),
    _set(
        "a tuner field on constant gains",
        "feedforward.learning_rate=0.1",
        "feedforward.learning_rate: unknown key; feedforward has: k_V, k_F",
    ),
    # The start pose.
    _set(
        "start inside the wall",
        "start.tip=[0.52, 0.35]",
        "start.tip = [0.52, 0.35]: is 2 cm inside the wall; the tool must start on the free",
    ),
    _set("start on the wall", "start.tip=[0.5, 0.35]", "start.tip = [0.5, 0.35]: is on the wall"),
    _set(
        "start beyond the arm's reach",
        "start.tip=[0.9, 0.35]",
        "the arm reaches only 0.1200 m to 0.6800 m",
    ),
    _set(
        "start inside the arm's inner radius",
        "start.tip=[0.05, 0.0]",
        "the arm reaches only 0.1200 m to 0.6800 m",
    ),
    _set("elbow sign 0", "start.elbow_sign=0", "start.elbow_sign = 0: must be one of 1, -1"),
    _set("tip with one coordinate", "start.tip=[0.47]", "start.tip = [0.47]: must be two numbers"),
    # Duration and the simulator.
    _set("zero duration", "duration=0", "duration = 0.0: must be > 0 s"),
    _set("negative duration", "duration=-1", "duration = -1.0: must be > 0 s"),
    _set(
        "simulator starting after the end",
        "simulator.start_time=12",
        "duration = 10.0: must be > simulator.start_time = 12.0 s",
    ),
    _set("zero accuracy", "simulator.accuracy=0", "simulator.accuracy = 0.0: must be > 0"),
    _set(
        "negative max step",
        "simulator.max_step_size=-0.1",
        "simulator.max_step_size = -0.1: must be > 0 s",
    ),
    _set(
        "unknown integration scheme",
        "simulator.integration_scheme=rk9",
        "simulator.integration_scheme = 'rk9': must be one of bogacki_shampine3",
    ),
    _set(
        "negative real-time rate",
        "simulator.target_realtime_rate=-1",
        "simulator.target_realtime_rate = -1.0: must be >= 0",
    ),
    # The YAML itself.
    _yaml("unknown key, with its path", "wall: {k_wal: 1e5}", "wall.k_wal: unknown key"),
    _yaml("unknown top-level key", "walls: {}", "walls: unknown key; the scenario has: arm"),
    _yaml("wrong type", "wall: {k_wall: stiff}", "wall.k_wall: expected float, got 'stiff'"),
    _yaml("a number for a list", "start: {tip: 0.47}", "start.tip: expected a list, got 0.47"),
    _yaml("a float for an int", "start: {elbow_sign: 0.5}", "start.elbow_sign: expected int"),
    _yaml(
        "malformed YAML",
        "wall: [1, 2\n  k: 3",
        "scenario.yaml: malformed YAML at line 2, column 4",
    ),
    _yaml("bad union tag", "feedforward: !Fuzzy {}", "feedforward: unknown choice !Fuzzy"),
    _yaml("a tag on a number", "feedforward: !ConstantGains 3", "malformed YAML at line 1"),
    _yaml("a key given twice", "wall: {k_wall: 1, k_wall: 2}", "duplicate key 'k_wall'"),
    _yaml("not a mapping", "- 1\n- 2", "the scenario: expected a mapping of Scenario fields"),
    _yaml("infinite stiffness", "wall: {k_wall: .inf}", "wall.k_wall = inf: must be a finite"),
    BadInput(
        "missing file",
        "file",
        "no/such/scenario.yaml",
        "scenario file 'no/such/scenario.yaml' does not exist",
    ),
    BadInput(
        "unknown scenario name",
        "name",
        "thesis_ch9",
        "unknown scenario 'thesis_ch9'; known: thesis_ch3, thesis_ch4",
    ),
    _set("override without =", "wall.k_wall", "override 'wall.k_wall': expected key.path=value"),
    _set("override of an unknown key", "wall.k_walll=3", "wall.k_walll: unknown key"),
    _set("override, bad union tag", "feedforward=!Constant {k_V: 1}", "unknown choice !Constant"),
    _set("override, malformed value", "wall.k_wall=[1", "malformed YAML"),
    _set("override, wrong type", "duration=long", "duration: expected float, got 'long'"),
]


@dataclass
class Outcome:
    """What `contour run` did with one bad input."""

    bad: BadInput
    exit_code: int | None  # None: not run (it loaded cleanly) or raised instead of returning
    message: str  # what it printed on stderr

    @property
    def clear(self) -> bool:
        """One line "error: ...", containing the expected text, exit code 2, no traceback."""
        from diagrams.outputs import EXIT_BAD_INPUT

        text = self.message.strip()
        return (
            self.exit_code == EXIT_BAD_INPUT
            and text.startswith("error: ")
            and "\n" not in text
            and "Traceback" not in text
            and self.bad.expected in text
        )


def _run_arguments(bad: BadInput, folder: Path) -> tuple[str, list[str]]:
    """(scenario argument, overrides) of `contour run` for `bad`."""
    if bad.kind == "set":
        return bad.scenario, list(bad.value)
    if bad.kind == "yaml":
        path = folder / "scenario.yaml"
        path.write_text(bad.value)
        return str(path), []
    if bad.kind in ("file", "name"):
        return bad.value, []
    raise ValueError(f"BadInput.kind must be set, yaml, file or name, got {bad.kind!r}")


def try_bad_input(bad: BadInput) -> Outcome:
    """Runs `contour run` on `bad` and records its exit code and stderr.

    The loader is tried first: an input that loads cleanly is reported as accepted,
    not simulated. Paths inside the temporary folder are shown relative to it.
    """
    from diagrams.cli import main

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        scenario, overrides = _run_arguments(bad, folder)
        try:
            load_scenario(scenario, overrides)
        except ScenarioError:
            pass
        except Exception:  # what the catalogue is there to find
            return Outcome(bad, None, traceback.format_exc())
        else:
            return Outcome(bad, None, "accepted: the input loaded without an error")
        argv = ["run", scenario, *(f"--set={o}" for o in overrides)]
        argv += ["--no-figures", "--out", str(folder / "out")]
        stdout, stderr = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                code = main(argv)
        except SystemExit as exit_:  # argparse refusing the arguments
            code = exit_.code
        except Exception:
            return Outcome(bad, None, stderr.getvalue() + traceback.format_exc())
        return Outcome(bad, code, stderr.getvalue().replace(f"{folder}/", ""))


def _shown_input(bad: BadInput) -> str:
    if bad.kind == "set":
        sets = " ".join(f"--set {shlex.quote(o)}" for o in bad.value)
        return f"`contour run {bad.scenario} {sets}`"
    if bad.kind == "yaml":
        text = bad.value.replace("\n", r"\n")
        return f"`contour run scenario.yaml`, the file `{text}`"
    return f"`contour run {bad.value}`"


def _cell(text: str) -> str:
    return text.replace("|", r"\|")


def render_catalogue(outcomes: list[Outcome]) -> str:
    """docs/bad_inputs.md: a row per bad input with the message it got."""
    clear = sum(o.clear for o in outcomes)
    lines = [
        "# Bad inputs and the messages they get",
        "",
        "Generated by `contour catalogue-errors` from `BAD_INPUTS` in",
        "`diagrams/validation.py`; do not edit by hand. Each input is given to `contour run`;",
        "the message is what it printed on stderr, the exit code what it returned (2 = bad",
        "input). In YAML files `\\n` marks a line break. What is checked and why is in the",
        "docstring of `diagrams/validation.py`.",
        "",
        f"{len(outcomes)} bad inputs tried, {clear} gave the clear error (one line",
        "`error: ...` naming the field, exit code 2, no traceback).",
        "",
        "| # | what is wrong | input | message | exit code |",
        "|---|---|---|---|---|",
    ]
    for i, o in enumerate(outcomes, 1):
        message = " ".join(o.message.split())
        lines.append(
            f"| {i} | {_cell(o.bad.description)} | {_cell(_shown_input(o.bad))} "
            f"| `{_cell(message)}` | {'–' if o.exit_code is None else o.exit_code} |"
        )
    return "\n".join(lines) + "\n"


def main(out: str = "docs") -> int:
    """`contour catalogue-errors`: try every bad input, write out/bad_inputs.md."""
    outcomes = [try_bad_input(bad) for bad in BAD_INPUTS]
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "bad_inputs.md").write_text(render_catalogue(outcomes))
    unclear = [o for o in outcomes if not o.clear]
    for o in unclear:
        print(f"not clear: {o.bad.description}: {o.message.strip()}", file=sys.stderr)
    print(f"{len(outcomes)} bad inputs tried, {len(outcomes) - len(unclear)} gave the clear error")
    print(f"  wrote {out_dir / 'bad_inputs.md'}")
    return 1 if unclear else 0
