"""Physical and logical ranges of every scenario field, checked whenever a scenario loads.

`validate_scenario(scenario)` raises ScenarioError listing every field out of range
(`errors`, each a systems.parameter_checks.ParameterError: its path, the value given,
what is allowed and the unit); its message is the first, e.g.

    wall.k_wall = -5.0: must be >= 0 N/m

followed, when there are more, by "(and 2 more: ...)" on the same line. `load_scenario`
calls it once, after the file and every override are applied, so every way in (a file,
`--set`, a sweep, an ablation) is checked, and a sequence of overrides may pass through
an inconsistent state (a new plant step, then a new controller period).

It walks the scenario's fields (dataclasses, the union choices made, lists):

1. A system's parameters dataclass reports its own errors (`errors(path)`, the checks
   its system's constructor runs too, so both say the same): masses, link inertias,
   lengths, torque capacities > 0 and rotor inertias, viscous friction ≥ 0
   (ArmParameters); the wall line (ThesisLine: a and b not both zero, solid_side ±1;
   PointNormalLine: an (x, y) point and a non-zero normal), stiffness and damping ≥ 0
   (WallParameters); Coulomb friction ≥ 0, its smoothing scale > 0; the PID gains ≥ 0, the
   period and the low-pass cut-off > 0, torque limits None or two values > 0
   (HybridControllerParameters); the force reference ≥ 0, the speed > 0, ramp times ≥ 0
   (0: a jump to the speed) and the ramps within `distance`, a force profile's values ≥ 0,
   durations and frequencies > 0, a sine's amplitude ≤ normal_force (ReferenceParameters);
   the tuner's corners small < big, λ and rule strengths ≥ 0, forgetting
   factor in [0, 1], two initial gains, k_V's error input position or velocity
   (FuzzyTunerParameters). Each refuses NaN and ±inf.
2. The fields that are no system's, here: the plant step ≥ 0, the start tip an (x, y)
   pair, elbow_sign ±1, duration > 0; Drake's SimulatorConfig: accuracy and max step
   > 0, target real-time rate ≥ 0, the integration scheme one of Drake's
   (`GetIntegrationSchemes()`). Any other number (the constant gains k_V, k_F, ...)
   must be finite.
3. Across fields, each once the fields it reads are in range: the start tip within the
   arm's reach, |l1 − l2| ≤ r ≤ l1 + l2, within START_DISTANCE of the wall, and on the
   free side of the wall or contour; the move along the contour inside the reach too
   (penetration < 0); feedforward gains only for a controller that takes them; with a
   discrete plant, the controller's period a whole
   multiple of its step (to 1e-9 relative), since a sample between plant steps reads a
   state up to one step old; duration (the end time of the run) after
   simulator.start_time.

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

import math
from functools import partial

from pydrake.systems.analysis import GetIntegrationSchemes

from contour_tracking.diagrams.typed_yaml import ScenarioError, field_types, is_struct
from contour_tracking.systems.choices import CONTROLLERS
from contour_tracking.systems.feedforward import NoFeedforward
from contour_tracking.systems.kinematics import inverse_kinematics
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    at_least,
    finite,
    non_negative,
    one_of,
    pair,
    positive,
)

# Values that are valid but would make a run take hours with no output: refused. A run's
# cost is its integrator steps and controller updates (~20 µs each in Python).
MIN_MAX_STEP = 1e-5  # s: a 10 s run of at least 10⁶ steps (the thesis runs take ~6·10³)
MIN_ACCURACY = 1e-10  # the tight reference runs use 1e-7 (diagrams/accuracy.py)
MIN_REALTIME_RATE = 0.1  # a rate below it: a 10 s run paced to over 100 s of wall time
MIN_CONTROLLER_PERIOD = 1e-4  # s: 10⁵ Python updates a simulated second (the thesis: 500)


def _simulator_errors(path: str, config) -> list[ParameterError]:
    """Drake's SimulatorConfig, a C++ struct with no checks of its own."""
    schemes = tuple(GetIntegrationSchemes())
    realtime = f" (0 = as fast as possible; a rate below {MIN_REALTIME_RATE:g} crawls)"
    rate = config.target_realtime_rate
    pacing = (
        []
        if rate == 0.0
        else at_least(f"{path}.target_realtime_rate", rate, MIN_REALTIME_RATE, note=realtime)
    )
    return [
        *one_of(f"{path}.integration_scheme", config.integration_scheme, schemes),
        *at_least(
            f"{path}.max_step_size",
            config.max_step_size,
            MIN_MAX_STEP,
            "s",
            " (a smaller cap makes a run take hours)",
        ),
        *at_least(f"{path}.accuracy", config.accuracy, MIN_ACCURACY, note=" (finer never ends)"),
        *finite(f"{path}.start_time", config.start_time),
        *(non_negative(f"{path}.target_realtime_rate", rate, note=realtime) or pacing),
    ]


def _controller_period_errors(scenario) -> list[ParameterError]:
    """A sampling period the Python controller can keep up with (any controller)."""
    period = scenario.controller.period
    note = " (each sample is a Python update; a shorter period makes a run take hours)"
    return at_least("controller.period", period, MIN_CONTROLLER_PERIOD, "s", note)


# The fields that are not a system's parameters (diagrams/scenario.py's own and Drake's
# SimulatorConfig), by path: (path, value) -> errors.
_SCENARIO_FIELDS = {
    "plant.time_step": partial(non_negative, unit="s", note=" (0 = continuous time)"),
    "start.tip": partial(pair, meaning="(x, y) in m"),
    "start.elbow_sign": partial(one_of, options=(1, -1), note=" (+1: q2 > 0, -1: q2 < 0)"),
    "duration": partial(positive, unit="s"),
    "simulator": _simulator_errors,
}


def _field_errors(obj, path: str) -> list[ParameterError]:
    """Every field at or under `path` outside its range: a system's parameters by their
    own checks, the scenario's fields by _SCENARIO_FIELDS, any other number finite."""
    if path in _SCENARIO_FIELDS:
        return _SCENARIO_FIELDS[path](path, obj)
    if isinstance(obj, Checked):
        return obj.errors(path)
    if is_struct(type(obj)):
        return [
            error
            for name in field_types(type(obj))
            for error in _field_errors(getattr(obj, name), f"{path}.{name}" if path else name)
        ]
    if isinstance(obj, list | tuple):
        return [e for i, item in enumerate(obj) for e in _field_errors(item, f"{path}[{i}]")]
    return finite(path, obj) if isinstance(obj, float) else []


START_DISTANCE = 0.1  # m, how far off the wall a run may start (the thesis's: 3 cm)


def _start_errors(scenario) -> list[ParameterError]:
    arm, start = scenario.arm, scenario.start
    x, y = start.tip
    try:
        inverse_kinematics(x, y, arm.l1, arm.l2, start.elbow_sign)
    except ValueError:  # out of reach
        reach = f"within the arm's reach, {abs(arm.l1 - arm.l2):.4f} m to {arm.l1 + arm.l2:.4f} m"
        note = f" from the base (it is {math.hypot(x, y):.4f} m)"
        return [ParameterError("start.tip", start.tip, reach, note=note)]
    depth = scenario.wall.geometry().frame(x, y).penetration
    if depth >= 0.0:
        where = f" (it is {100 * depth:.3g} cm inside)" if depth > 0 else " (it is on the wall)"
        return [ParameterError("start.tip", start.tip, "on the free side of the wall", note=where)]
    if -depth > START_DISTANCE:
        allowed = f"within {START_DISTANCE:g} m of the wall"
        note = f" (it is {-depth:.3g} m away; the tool approaches along the wall's normal)"
        return [ParameterError("start.tip", start.tip, allowed, note=note)]
    return []


def _travel_errors(scenario) -> list[ParameterError]:
    """The move stays inside the arm's reach: the contour from the start's s over
    references.distance, checked at 1 mm steps (a disc far out meets the reach limit
    after part of its arc)."""
    arm, surface = scenario.arm, scenario.wall.geometry()
    inner, outer = abs(arm.l1 - arm.l2), arm.l1 + arm.l2
    start = surface.frame(*scenario.start.tip).s
    distance = scenario.references.distance
    for step in range(int(distance / 1e-3) + 1):
        x, y = surface.point_at(start + min(step * 1e-3, distance))
        if not inner <= math.hypot(x, y) <= outer:
            allowed = "a move that stays inside the arm's reach"
            note = (
                f" ({inner:.2f} m to {outer:.2f} m from the base; the contour leaves it "
                f"{step * 1e-3:.3f} m into the move, at ({x:.3f}, {y:.3f}) m)"
            )
            return [ParameterError("references.distance", distance, allowed, note=note)]
    return []


def _feedforward_errors(scenario) -> list[ParameterError]:
    """Feedforward gains (constant or tuned) only for a controller that takes them
    (its registry entry's uses_feedforward: the hybrid controller's K_R·R, eq. 3.2.3)."""
    controller, feedforward = scenario.controller, scenario.feedforward
    if (
        isinstance(feedforward, NoFeedforward)
        or CONTROLLERS.for_parameters(controller).uses_feedforward
    ):
        return []
    takers = ", ".join(f"!{c.tag}" for c in CONTROLLERS if c.uses_feedforward)
    allowed = f"!NoFeedforward {{}} (only {takers} take feedforward gains)"
    note = f" with controller !{type(controller).__name__}"
    return [ParameterError("feedforward", f"!{type(feedforward).__name__}", allowed, note=note)]


def _plant_step_errors(scenario) -> list[ParameterError]:
    """With a discrete plant, the controller's period (the tuner's too) a whole number
    of its steps."""
    step, period = getattr(scenario.plant, "time_step", 0.0), scenario.controller.period
    if not step > 0.0:  # a continuous plant: no steps
        return []
    steps = period / step
    if round(steps) >= 1 and abs(steps - round(steps)) <= 1e-9 * steps:
        return []
    allowed = f"a whole multiple of plant.time_step = {step!r}"
    note = f" (the discrete plant's step; here {steps:.4g} steps)"
    return [ParameterError("controller.period", period, allowed, "s", note)]


def _duration_errors(scenario) -> list[ParameterError]:
    start = scenario.simulator.start_time
    if scenario.duration > start:
        return []
    allowed, note = f"> simulator.start_time = {start!r}", " (the run ends at t = duration)"
    return [ParameterError("duration", scenario.duration, allowed, "s", note)]


# Checks across fields, each with the fields it reads: it runs only when they are in range.
_ACROSS = [
    (("arm.l1", "arm.l2", "start", "wall.line", "wall.contour"), _start_errors),
    (
        ("arm.l1", "arm.l2", "start", "wall.line", "wall.contour", "references"),
        _travel_errors,
    ),
    (("feedforward", "controller"), _feedforward_errors),
    (("controller.period",), _controller_period_errors),
    (("controller.period", "plant.time_step"), _plant_step_errors),
    (("duration", "simulator.start_time"), _duration_errors),
    (("loop", "controller.period"), lambda s: s.loop.period_errors("loop", s.controller.period)),
]


def _under(path: str, field: str) -> bool:
    return path == field or path.startswith((f"{field}.", f"{field}["))


def validate_scenario(scenario) -> None:
    """Raise ScenarioError with every field of `scenario` outside its range (`errors`),
    its message the first of them and how many more."""
    errors = _field_errors(scenario, "")
    for reads, check in _ACROSS:
        if not any(_under(error.path, field) for error in errors for field in reads):
            errors += check(scenario)
    if errors:
        first, *more = map(str, errors)
        also = f" (and {len(more)} more: {'; '.join(more)})" if more else ""
        raise ScenarioError(first + also, errors)
