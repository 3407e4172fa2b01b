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
   (0: a jump to the speed) and the ramps within `distance`, `distance` at most 10 m, the
   start, dwell and a profile's times within ±10⁶ s, a force profile's values ≥ 0,
   durations and frequencies > 0, a sine's amplitude ≤ normal_force (ReferenceParameters);
   a graph wall's origin and a sine's offset within ±2 m, s being integrated from there
   (SineWall, PolynomialWall); the force sensor's period at most 1 s (LoopParameters);
   the tuner's corners small < big, λ and rule strengths ≥ 0, forgetting factor in
   [0, 1], two initial gains, k_V's error input position or velocity
   (FuzzyTunerParameters). Each refuses NaN and ±inf.
2. The fields that are no system's, here: the plant step ≥ 0, the start tip an (x, y)
   pair, elbow_sign ±1, duration > 0; Drake's SimulatorConfig: accuracy and max step
   > 0, target real-time rate ≥ 0, the integration scheme one of Drake's
   (`GetIntegrationSchemes()`). Any other number (the constant gains k_V, k_F, ...)
   must be finite.
3. Across fields, each once the fields it reads are in range: the start tip within the
   arm's reach, |l1 − l2| ≤ r ≤ l1 + l2, within START_DISTANCE of the wall, and on the
   free side of the wall or contour, its s within MAX_START_ARC of the contour's s = 0;
   the move along the contour inside the reach too (penetration < 0); the controller's
   period in [MIN_CONTROLLER_PERIOD, MAX_CONTROLLER_PERIOD]; feedforward gains only for a
   controller that takes them; with a discrete plant, the controller's period a whole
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

from contour_tracking.diagrams.stiffness import time_constants
from contour_tracking.diagrams.typed_yaml import ScenarioError, field_types, is_struct
from contour_tracking.systems.choices import CONTROLLERS, FEEDFORWARD
from contour_tracking.systems.feedforward import NoFeedforward
from contour_tracking.systems.joint_friction import CoulombFrictionParameters
from contour_tracking.systems.kinematics import inverse_kinematics
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    at_least,
    at_most,
    finite,
    non_negative,
    one_of,
    pair,
    positive,
)
from contour_tracking.systems.planar_arm import (
    UrdfArm,
    chain_inverse_kinematics,
    load_arm,
    start_pose,
)
from contour_tracking.systems.references import ForceSine

# Values that are valid but would make a run take hours with no output: refused.
MAX_TURN_PER_SAMPLE = 0.2  # rad the task frame turns in one controller sample (11°)
MAX_LOG_SAMPLES = 250_000  # a log's samples: 500 s at the thesis's 2 ms, ~60 MB A run's
# cost is its integrator steps and controller updates (~20 µs each in Python).
MIN_MAX_STEP = 1e-5  # s: a 10 s run of at least 10⁶ steps (the thesis runs take ~6·10³)
MIN_ACCURACY = 1e-10  # the tight reference runs use 1e-8 (diagrams/accuracy.py)
MIN_REALTIME_RATE = 0.1  # a rate below it: a 10 s run paced to over 100 s of wall time
MIN_CONTROLLER_PERIOD = 1e-4  # s: 10⁵ Python updates a simulated second (the thesis: 500)
MAX_CONTROLLER_PERIOD = 1.0  # s: a force loop sampled less than once a second is no loop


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
        *_start_time_errors(f"{path}.start_time", config.start_time),
        *(non_negative(f"{path}.target_realtime_rate", rate, note=realtime) or pacing),
    ]


def _start_time_errors(path: str, start_time: float) -> list[ParameterError]:
    """A run starts at t = 0: the references, the tuner and the log count from there."""
    if start_time == 0.0:
        return []
    note = " (a run starts at t = 0; references.start_time delays the move)"
    return [ParameterError(path, start_time, "0", "s", note)]


def _controller_period_errors(scenario) -> list[ParameterError]:
    """A sampling period the Python controller can keep up with, and a loop's (any
    controller)."""
    period = scenario.controller.period
    note = " (each sample is a Python update; a shorter period makes a run take hours)"
    return at_least("controller.period", period, MIN_CONTROLLER_PERIOD, "s", note) or at_most(
        "controller.period", period, MAX_CONTROLLER_PERIOD, "s", " (a force loop's sample period)"
    )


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
# m, the start's s at most: a graph wall steep between its origin and the start (x = 10³⁰·y²)
# puts s astronomically far, and inverting s(v) from there integrates panels all the way.
MAX_START_ARC = 10.0


def _start_errors(scenario) -> list[ParameterError]:
    arm, start = scenario.arm, scenario.start
    x, y = start.tip
    if isinstance(arm, UrdfArm):
        try:
            start_pose(arm, load_arm(arm).chain, start.tip, start.elbow_sign)
        except ValueError as error:
            return [
                ParameterError(
                    "start.tip", start.tip, "within the arm's reach", note=f" ({error})"
                )
            ]
        arm = None
    try:
        if arm is not None:
            inverse_kinematics(x, y, arm.l1, arm.l2, start.elbow_sign)
    except ValueError:  # out of reach
        reach = f"within the arm's reach, {abs(arm.l1 - arm.l2):.4f} m to {arm.l1 + arm.l2:.4f} m"
        note = f" from the base (it is {math.hypot(x, y):.4f} m)"
        return [ParameterError("start.tip", start.tip, reach, note=note)]
    try:
        frame = scenario.wall.geometry().frame(x, y)
    except ZeroDivisionError:  # a circle's centre: every direction is its normal
        note = " (the wall's normal is undefined there)"
        return [ParameterError("start.tip", start.tip, "away from the circle's centre", note=note)]
    depth = frame.penetration
    if depth >= 0.0:
        where = f" (it is {100 * depth:.3g} cm inside)" if depth > 0 else " (it is on the wall)"
        return [ParameterError("start.tip", start.tip, "on the free side of the wall", note=where)]
    if -depth > START_DISTANCE:
        allowed = f"within {START_DISTANCE:g} m of the wall"
        note = f" (it is {-depth:.3g} m away; the tool approaches along the wall's normal)"
        return [ParameterError("start.tip", start.tip, allowed, note=note)]
    if abs(frame.s) > MAX_START_ARC:
        allowed = f"within {MAX_START_ARC:g} m along the contour of its s = 0"
        note = f" (its s is {frame.s:.3g} m; the move's points are integrated from s = 0)"
        return [ParameterError("start.tip", start.tip, allowed, note=note)]
    return []


def _move(scenario) -> list[float]:
    """s of the contour from the start's over references.distance, at 1 mm steps."""
    start = scenario.wall.geometry().frame(*scenario.start.tip).s
    distance = scenario.references.distance
    return [start + min(step * 1e-3, distance) for step in range(int(distance / 1e-3) + 1)]


def _travel_errors(scenario) -> list[ParameterError]:
    """The move stays inside the arm's reach: the contour from the start's s over
    references.distance, checked at 1 mm steps (a disc far out meets the reach limit
    after part of its arc)."""
    arm, surface = scenario.arm, scenario.wall.geometry()
    start = surface.frame(*scenario.start.tip).s
    distance = scenario.references.distance
    if isinstance(arm, UrdfArm):  # any arm: the IK along the contour, at 5 mm steps
        chain = load_arm(arm).chain
        q = start_pose(arm, chain, scenario.start.tip, scenario.start.elbow_sign)
        for step in range(int(distance / 5e-3) + 1):
            s_k = start + min(step * 5e-3, distance)
            try:
                q = chain_inverse_kinematics(chain, surface.point_at(s_k), q)
            except ValueError as error:
                allowed = "a move that stays inside the arm's reach"
                note = f" (the contour leaves it at s = {s_k:.3f} m: {error})"
                return [ParameterError("references.distance", distance, allowed, "m", note)]
        return []
    inner, outer = abs(arm.l1 - arm.l2), arm.l1 + arm.l2
    for step, s in enumerate(_move(scenario)):
        x, y = surface.point_at(s)
        if not inner <= math.hypot(x, y) <= outer:
            allowed = "a move that stays inside the arm's reach"
            note = (
                f" ({inner:.2f} m to {outer:.2f} m from the base; the contour leaves it "
                f"{step * 1e-3:.3f} m into the move, at ({x:.3f}, {y:.3f}) m)"
            )
            return [ParameterError("references.distance", distance, allowed, note=note)]
    return []


def _feedforward_errors(scenario) -> list[ParameterError]:
    """Feedforward gains (constant or tuned) only for a controller that takes them (its
    registry entry's uses_feedforward: the hybrid controller's K_R·R, eq. 3.2.3); a
    feedforward that only adds a joint torque (adds_torque) fits any controller."""
    controller, feedforward = scenario.controller, scenario.feedforward
    if (
        isinstance(feedforward, NoFeedforward)
        or CONTROLLERS.for_parameters(controller).uses_feedforward
        or FEEDFORWARD.for_parameters(feedforward).adds_torque
    ):
        return []
    takers = ", ".join(f"!{c.tag}" for c in CONTROLLERS if c.uses_feedforward)
    torques = ", ".join(f"!{c.tag}" for c in FEEDFORWARD if c.adds_torque)
    allowed = (
        f"!NoFeedforward {{}} or a torque feedforward ({torques}); only {takers} take "
        "feedforward gains"
    )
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


def _stiffness_errors(scenario) -> list[ParameterError]:
    """Each time constant (diagrams/stiffness.py) at least the smallest step."""
    return [
        ParameterError(
            c.path,
            c.value,
            f"<= {c.limit:.3g}",
            c.unit,
            f" (its time constant, {c.formula}, is {c.tau:.2g} s, below the smallest step "
            f"{MIN_MAX_STEP:g} s: the integrator would crawl)",
        )
        for c in time_constants(scenario, MIN_MAX_STEP)
        if c.tau < MIN_MAX_STEP
    ]


def _curvature_errors(scenario) -> list[ParameterError]:
    """A contour's radius of curvature at least the tool's travel in a controller sample
    over MAX_TURN_PER_SAMPLE: the task frame, held for a sample, turns no more."""
    contour = scenario.wall.contour
    travel = scenario.references.cruise_speed * scenario.controller.period
    least = travel / MAX_TURN_PER_SAMPLE
    note = (
        f" (the tool travels cruise_speed·controller.period = {travel:.3g} m a sample; the "
        f"task frame may turn by at most {MAX_TURN_PER_SAMPLE:g} rad a sample)"
    )
    check = getattr(contour, "curvature_errors", None)  # each shape states its own
    if check is None:
        return []
    return check("wall.contour", least, note, scenario.start.tip, scenario.references.distance)


def _wrap_errors(scenario) -> list[ParameterError]:
    """A contour whose s wraps (a circle) states where the move may run (its
    wrap_errors), so that s and e_s are continuous."""
    check = getattr(scenario.wall.contour, "wrap_errors", None)
    return [] if check is None else check("wall.contour", _move(scenario))


def _log_size_errors(scenario) -> list[ParameterError]:
    """A run's memory is its log's: at most MAX_LOG_SAMPLES samples."""
    period = scenario.controller.period
    longest = MAX_LOG_SAMPLES * period
    note = (
        f" (the log holds a sample every controller.period = {period!r} s, at most "
        f"{MAX_LOG_SAMPLES}; a force sine holds a knot each)"
    )
    return at_most("duration", scenario.duration, longest, "s", note)


def _sine_rate_errors(scenario) -> list[ParameterError]:
    """A force sine below the controller's Nyquist rate, else its samples alias it."""
    profile = scenario.references.force_profile
    nyquist = 0.5 / scenario.controller.period
    if not isinstance(profile, ForceSine) or profile.frequency < nyquist:
        return []
    note = " (the controller's Nyquist rate, 1/(2·controller.period); above it the sine aliases)"
    path = "references.force_profile.frequency"
    return [ParameterError(path, profile.frequency, f"< {nyquist:g}", "Hz", note)]


def _friction_errors(scenario) -> list[ParameterError]:
    """Coulomb joint friction (docs/model.md §4) is the SCARA's; a URDF arm's joint
    friction is its URDF's damping (docs/model.md §17.7, A3)."""
    if not (
        isinstance(scenario.arm, UrdfArm)
        and isinstance(scenario.friction, CoulombFrictionParameters)
    ):
        return []
    allowed = "!NoFriction {} with arm !UrdfArm"
    note = " (a URDF arm's joint friction is its URDF's <dynamics damping>)"
    return [ParameterError("friction", f"!{type(scenario.friction).__name__}", allowed, note=note)]


# Checks across fields, each with the fields it reads: it runs only when they are in range.
_URDF_ARM = ("arm.path", "arm.tool_frame", "arm.posture")  # a UrdfArm's, for its chain
_ACROSS = [
    (("controller.period",), _controller_period_errors),  # first: the curvature reads it
    (("wall", "start", "references", "controller.period"), _curvature_errors),
    (("arm.l1", "arm.l2", *_URDF_ARM, "start", "wall.line", "wall.contour"), _start_errors),
    (
        ("arm.l1", "arm.l2", *_URDF_ARM, "start", "wall.line", "wall.contour", "references"),
        _travel_errors,
    ),
    (("feedforward", "controller"), _feedforward_errors),
    (("arm", "friction"), _friction_errors),
    (("controller.period", "plant.time_step"), _plant_step_errors),
    (("arm", "start", "wall", "friction", "references"), _stiffness_errors),
    (("wall", "start", "references", "arm"), _wrap_errors),
    (("duration", "controller.period"), _log_size_errors),
    (("references.force_profile", "controller.period"), _sine_rate_errors),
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
