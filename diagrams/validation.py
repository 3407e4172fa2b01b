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

`contour catalogue-errors` (diagrams/catalogue.py) feeds a catalogue of bad inputs
through `contour run` and writes docs/bad_inputs.md.
"""

import dataclasses
import math
import re
from dataclasses import dataclass

from pydrake.systems.analysis import GetIntegrationSchemes

from diagrams.typed_yaml import ScenarioError, field_types, is_struct
from systems.fuzzy_tuner import FuzzyTunerParameters
from systems.hybrid_controller import check_controller_parameters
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
    if is_struct(type(obj)):
        for name in field_types(type(obj)):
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


def _check_systems(scenario) -> None:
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


def _check_start(scenario) -> None:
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


def _check_periods(scenario) -> None:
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
    if not getattr(plant, "time_step", 0.0) > 0.0:  # a continuous plant: no steps
        return
    step, period = plant.time_step, scenario.controller.period  # the tuner's too
    steps = period / step
    if round(steps) < 1 or abs(steps - round(steps)) > 1e-9 * steps:
        raise ScenarioError(
            f"controller.period = {period!r}: must be a whole multiple of plant.time_step = "
            f"{step!r} s (the discrete plant's step; here {steps:.4g} steps)"
        )


def validate_scenario(scenario) -> None:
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
