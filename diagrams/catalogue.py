"""The catalogue of bad inputs: each tried through the CLI, written to docs/.

`contour catalogue-errors` feeds BAD_INPUTS through the CLI's entry point (passed in, so
this module stands beside the CLI rather than importing it): scenarios and overrides
through `contour run`, study files, a results table and a Dask address through `contour
sweep` and `contour ablate`. It writes docs/bad_inputs.md: each bad input, the message
it gets, the exit code. What is checked and why is in the docstring of
diagrams/validation.py.
"""

import contextlib
import io
import shlex
import sys
import tempfile
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from contour_tracking.diagrams import identification as idf
from contour_tracking.diagrams.outputs import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    KeptSoFar,
    atomic_write_text,
)
from contour_tracking.diagrams.scenario import ScenarioError, load_scenario
from contour_tracking.diagrams.studies.ablation import load_plan
from contour_tracking.diagrams.studies.benchmark import load_suite
from contour_tracking.diagrams.studies.results_table import RESULTS, read_results
from contour_tracking.diagrams.studies.runner import check_scheduler
from contour_tracking.diagrams.studies.sweep import load_sweep
from contour_tracking.diagrams.studies.tuning import check_budget
from contour_tracking.urdf import PLANAR_3LINK_URDF


@dataclass(frozen=True)
class BadInput:
    """One bad input to the CLI and a substring its message must contain.

    To `contour run`: kind "set", `--set` overrides on `scenario`; "yaml", the text (or
    bytes) of a scenario file; "file", a path given as the scenario; "name", a scenario
    name; "urdf", an edit (old, new: the first `old` replaced) of the shipped 3-link
    arm's URDF, written as arm.urdf and given to `scenario` as arm.path. To `contour
    sweep` and `contour ablate`: "sweep" and "ablate", the text (or bytes) of the study's
    file; "table", the bytes of OUT/results.csv, and "scheduler",
    a `--scheduler` address, each with the sweep STUDY. To `contour benchmark`:
    "benchmark", the text of the suite file; to `contour tune`: "tune", its --budget. To
    `contour identify log.csv --scenario thesis_ch3` with `arguments`: "identify", (the
    log's text,) or (the log's text, the --columns map's text).
    """

    description: str
    kind: str
    value: str | bytes | tuple[str, ...]
    expected: str
    scenario: str = "thesis_ch3"
    arguments: tuple[str, ...] = ("--fit", "B1")  # identify's, after --scenario


def _set(description, overrides, expected, scenario="thesis_ch3"):
    overrides = (overrides,) if isinstance(overrides, str) else tuple(overrides)
    return BadInput(description, "set", overrides, expected, scenario)


def _yaml(description, text, expected):
    return BadInput(description, "yaml", text, expected)


def _sweep(description, text, expected):
    return BadInput(description, "sweep", text, expected)


def _ablate(description, text, expected):
    return BadInput(description, "ablate", text, expected)


def _suite(description, text, expected):
    return BadInput(description, "benchmark", text, expected)


def _log(description, text, expected, columns=None):
    return BadInput(
        description, "identify", (text,) if columns is None else (text, columns), expected
    )


def _fit(description, arguments, expected):
    """`contour identify` of a good log (_LONG) with bad --fit or --output-error."""
    return BadInput(description, "identify", (_LONG,), expected, arguments=tuple(arguments))


# The project's log.csv header (diagrams/export.py), as `contour identify` reads it.
_HEAD = (
    "t [s],q1 [rad],q2 [rad],tau.base [N·m],tau.elbow [N·m],F_measured.x [N],F_measured.y [N]\n"
)
_ROW = "0,0,0,0,0,0,0\n"
_LONG = _HEAD + "".join(f"{0.002 * k:g},0,0,0,0,0,0\n" for k in range(100))  # 0.2 s
_MAP = "- {name: t, column: time, unit: h}\n- {name: q1, column: enc, unit: rad}\n"


def _urdf(description, old, new, expected):
    return BadInput(description, "urdf", (old, new), expected, "planar3_line")


# The sweep of the "table" and "scheduler" rows: fine itself, one short run.
STUDY = "scenario: thesis_ch3\ngrid: {duration: [0.01]}\n"
_GRID = "grid: {duration: [1]}\n"
_NOT_PLAIN = "is not a plain name (letters, digits, '.', '_', '-')"
_CASE = "differ only in case (one folder on a case-insensitive filesystem"
_NOT_DASK = "not a Dask scheduler address; expected tcp://HOST:PORT"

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
    # A URDF arm (docs/model.md §17): the URDF's edit on planar3_line, or the fields.
    _urdf(
        "a revolute axis out of the arm's plane (not a planar arm)",
        '<axis xyz="0 0 1"/>',
        '<axis xyz="1 0 0"/>',
        "arm.path = 'arm.urdf': must be a planar serial arm (joint 'joint1': a revolute axis "
        "must be ±z, got [1.0, 0.0, 0.0])",
    ),
    _urdf(
        "a prismatic joint along z (not a planar arm)",
        '<joint name="joint3" type="continuous">',
        '<joint name="joint3" type="prismatic">',
        "joint 'joint3': a prismatic axis must lie in x-y, got [0.0, 0.0, 1.0]",
    ),
    _urdf(
        "a joint without an effort limit",
        '<limit effort="50.0"/>',
        "",
        "joint 'joint2' has no effort limit (add <limit effort=...>; the motor would be "
        "unbounded)",
    ),
    _urdf(
        "a link of negative mass",
        '<mass value="3.5"/>',
        '<mass value="-3.5"/>',
        "link 'link2': mass -3.5 kg, must be > 0 (Drake refuses it)",
    ),
    _urdf(
        "a link inertia that is not physical",
        '<inertia ixx="0.025"',
        '<inertia ixx="-1"',
        "link 'link2': inertia's principal moments [-1.0, 0.025, 0.025] kg·m², must be >= 0",
    ),
    _urdf(
        "a URDF that does not parse",
        "</robot>",
        "",
        "arm.path = 'arm.urdf': must be a planar serial arm (the file does not parse as XML",
    ),
    _set(
        "a missing URDF file",
        "arm.path=no_such_arm.urdf",
        "arm.path = 'no_such_arm.urdf': must be a planar serial arm (no such file",
        "planar3_line",
    ),
    _set(
        "a missing tool frame",
        "arm.tool_frame=wrist",
        "arm.tool_frame = 'wrist': must be a frame of planar_3link.urdf",
        "planar3_line",
    ),
    _set(
        "a posture of the wrong length",
        "arm.posture=[0.2, -1.2]",
        "arm.posture = [0.2, -1.2]: must be 3 numbers, one per joint, or []",
        "planar3_line",
    ),
    _set(
        "Coulomb joint friction on a URDF arm",
        "friction=!CoulombFrictionParameters {}",
        "friction = '!CoulombFrictionParameters': must be !NoFriction {} with arm !UrdfArm",
        "planar3_line",
    ),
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
        "wall.line.b = 0.0: must be non-zero when wall.line.a = 0.0",
    ),
    _set(
        "solid on neither side",
        "wall.line.solid_side=0",
        "wall.line.solid_side = 0: must be one of 1, -1",
    ),
    _set(
        "zero wall normal",
        "wall.line=!PointNormalLine {normal: [0, 0]}",
        "wall.line.normal = [0.0, 0.0]: must be a non-zero vector",
    ),
    _set(
        "wall point with one coordinate",
        "wall.line=!PointNormalLine {point: [0.5]}",
        "wall.line.point = [0.5]: must be two finite numbers",
    ),
    _set("NaN wall stiffness", "wall.k_wall=.nan", "wall.k_wall = nan: must be a finite number"),
    # The contact law and the guarded approach (docs/model.md §18).
    _set(
        "an unknown contact law",
        "wall.law=!Foo {}",
        "wall.law: unknown choice !Foo; allowed: !SpringDamper, !HuntCrossley",
    ),
    _set(
        "a Hunt–Crossley exponent out of range",
        "wall.law=!HuntCrossley {exponent: 0}",
        "wall.law.exponent = 0.0: must be in [1, 3]",
    ),
    _set(
        "negative Hunt–Crossley damping",
        "wall.law=!HuntCrossley {damping: -1}",
        "wall.law.damping = -1.0: must be >= 0 s/m",
    ),
    _set(
        "an unknown approach",
        "approach=!Foo {}",
        "approach: unknown choice !Foo; allowed: !NoApproach, !GuardedApproach",
    ),
    _set(
        "a zero approach speed",
        "approach=!GuardedApproach {speed: 0}",
        "approach.speed = 0.0: must be > 0 m/s",
    ),
    _set(
        "a negative handover ramp",
        "approach=!GuardedApproach {ramp_time: -1}",
        "approach.ramp_time = -1.0: must be > 0 s",
    ),
    _set(
        "a misspelt approach field",
        "approach=!GuardedApproach {sped: 1}",
        "approach.sped: unknown key; approach has: speed, contact_force",
    ),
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
        "controller.period = 0.0: must be > 0 s",
    ),
    _set("negative force gain", "controller.k_Pf=-2", "controller.k_Pf = -2.0: must be >= 0"),
    _set(
        "negative derivative cut-off",
        "controller.derivative.cutoff=-5",
        "controller.derivative.cutoff = -5.0: must be > 0 Hz",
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
        "references.cruise_speed = 0.0: must be > 0 m/s",
    ),
    _set(
        "feedforward gains with a baseline controller",
        "controller=!ImpedanceControllerParameters {}",
        "feedforward = '!ConstantGains': must be !NoFeedforward {}",
    ),
    _set(
        "a known-contour law with an estimated frame",
        [
            "controller=!AdmittanceControllerParameters {frame: !EstimatedFrame {}}",
            "feedforward=!NoFeedforward {}",
        ],
        "controller.frame = '!EstimatedFrame': must be !KnownFrame (admittance control needs",
    ),
    _set(
        "negative ramp time",
        "references.accel_time=-1",
        "references.accel_time = -1.0: must be >= 0 s",
    ),
    _set(
        "ramps longer than the move",
        ["references.accel_time=6", "references.decel_time=6"],
        "references.distance = 0.05: must be >= 0.06 m (what the ramps cover",
    ),
    _set(
        "a force reference that pulls",
        "references.normal_force=-10",
        "references.normal_force = -10.0: must be >= 0 N",
    ),
    _set(
        "zero distance",
        "references.distance=0",
        "references.distance = 0.0: must be > 0 m",
    ),
    # The fuzzy tuner (chapter 4).
    _set(
        "Γ corners with small > big",
        "feedforward.gamma_corners.small=300",
        "feedforward.gamma_corners.small = 300.0: must be < feedforward.gamma_corners.big = 200.0",
        _CH4,
    ),
    _set(
        "force-error corners equal",
        "feedforward.force_error_corners={small: 1, big: 1}",
        "feedforward.force_error_corners.small = 1.0: must be < feedforward.force_error",
        _CH4,
    ),
    _set(
        "negative learning rate λ",
        "feedforward.learning_rate=-1e-4",
        "feedforward.learning_rate = -0.0001: must be >= 0",
        _CH4,
    ),
    _set(
        "negative rule strength",
        "feedforward.rules.dK_BS=-10",
        "feedforward.rules.dK_BS = -10.0: must be >= 0",
        _CH4,
    ),
    _set(
        "a tuner period (an older file's)",
        "feedforward.period=0.004",
        "feedforward.period: the sample period is given once, as controller.period",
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
    # The loop around the controller (docs/model.md §21).
    _set(
        "negative computation delay",
        "loop.delay_samples=-1",
        "loop.delay_samples = -1: must be in [0, 100] samples",
    ),
    _set("too few encoder counts", "loop.encoder_counts=2", "loop.encoder_counts = 2: must be 0"),
    _set(
        "velocity cut-off above the Nyquist frequency",
        "loop.velocity_cutoff=400",
        "loop.velocity_cutoff = 400.0: must be <= 1/(2·controller.period) = 250 Hz",
    ),
    _set(
        "force sensor period not a whole number of controller periods",
        "loop.force_sensor_period=0.003",
        "loop.force_sensor_period = 0.003: must be 0 or a whole multiple of controller.period",
    ),
    # The start pose.
    _set(
        "start inside the wall",
        "start.tip=[0.52, 0.35]",
        "start.tip = [0.52, 0.35]: must be on the free side of the wall (it is 2 cm inside)",
    ),
    _set(
        "start on the wall",
        "start.tip=[0.5, 0.35]",
        "start.tip = [0.5, 0.35]: must be on the free side of the wall (it is on the wall)",
    ),
    _set(
        "start beyond the arm's reach",
        "start.tip=[0.9, 0.35]",
        "must be within the arm's reach, 0.1200 m to 0.6800 m from the base",
    ),
    _set(
        "start inside the arm's inner radius",
        "start.tip=[0.05, 0.0]",
        "must be within the arm's reach, 0.1200 m to 0.6800 m from the base",
    ),
    _set("elbow sign 0", "start.elbow_sign=0", "start.elbow_sign = 0: must be one of 1, -1"),
    _set(
        "tip with one coordinate",
        "start.tip=[0.47]",
        "start.tip = [0.47]: must be two finite numbers",
    ),
    # Duration and the simulator.
    _set("zero duration", "duration=0", "duration = 0.0: must be > 0 s"),
    _set("negative duration", "duration=-1", "duration = -1.0: must be > 0 s"),
    _set(
        "simulator starting after the end",
        "simulator.start_time=12",
        "simulator.start_time = 12.0: must be 0 s",
    ),
    _set("simulator starting late", "simulator.start_time=5", "simulator.start_time = 5.0"),
    _set("simulator starting early", "simulator.start_time=-5", "simulator.start_time = -5.0"),
    _set("zero accuracy", "simulator.accuracy=0", "simulator.accuracy = 0.0: must be >= 1e-10"),
    _set(
        "negative max step",
        "simulator.max_step_size=-0.1",
        "simulator.max_step_size = -0.1: must be >= 1e-05 s",
    ),
    # Accepted once, but a run that makes no progress for hours.
    _set(
        "a controller period of 0.1 µs",
        "controller.period=1e-7",
        "controller.period = 1e-07: must be >= 0.0001 s",
    ),
    _set(
        "a max step of 1 ns",
        "simulator.max_step_size=1e-9",
        "simulator.max_step_size = 1e-09: must be >= 1e-05 s",
    ),
    _set(
        "an absurd real-time rate",
        "simulator.target_realtime_rate=1e-9",
        "simulator.target_realtime_rate = 1e-09: must be >= 0.1",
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
    # Accepted once, and validation itself never ended (it walks the move at 1 mm steps and
    # integrates a graph wall's s from its origin) or a traceback: astronomical values.
    _set(
        "a move of 10³⁰ m",
        "references.distance=1e30",
        "references.distance = 1e+30: must be <= 10 m",
    ),
    _set(
        "a sine wall offset 10³⁰ m",
        "wall.contour.offset=1e30",
        "wall.contour.offset = 1e+30: must be in [-2, 2] m",
        "sine_wall",
    ),
    _set(
        "a sine wall offset −10³⁰ m",
        "wall.contour.offset=-1e30",
        "wall.contour.offset = -1e+30: must be in [-2, 2] m",
        "sine_wall",
    ),
    _set(
        "a graph wall's origin 10³⁰ m away",
        "wall.contour.origin=[0.5, 1e30]",
        "wall.contour.origin = [0.5, 1e+30]: must be two numbers in [-2, 2] m",
        "sine_wall",
    ),
    _set(
        "a polynomial wall whose s at the start is −5.6·10²⁷ m",
        "wall.contour=!PolynomialWall {coefficients: [0, 0, 1e30]}",
        "start.tip = [0.47, 0.35]: must be within 10 m along the contour of its s = 0",
    ),
    _set(
        "a controller period of 10³⁰ s",
        "controller.period=1e30",
        "controller.period = 1e+30: must be <= 1 s",
    ),
    _set(
        "a force sensor period of 10³⁰⁸ s",
        "loop.force_sensor_period=1e308",
        "loop.force_sensor_period = 1e+308: must be <= 1 s",
    ),
    _set(
        "references starting at 10³⁰ s",
        "references.start_time=1e30",
        "references.start_time = 1e+30: must be in [-1e+06, 1e+06] s",
    ),
    _set(
        "a dwell of 10³⁰ s",
        "references.dwell=1e30",
        "references.dwell = 1e+30: must be <= 1000000 s",
    ),
    _set(
        "a force step at 10³⁰ s",
        "references.force_profile=!ForceStep {time: 1e30}",
        "references.force_profile.time = 1e+30: must be in [-1e+06, 1e+06] s",
    ),
    # Accepted once, and a run that crawls: a contour or contact too stiff for the step.
    _set(
        "a sine wall of 1 µm wavelength",
        "wall.contour.wavelength=1e-6",
        "wall.contour.wavelength = 1e-06: must be >= 0.001 m",
        "sine_wall",
    ),
    _set(
        "a sine wall sharper than the tool's travel per sample",
        ("wall.contour.amplitude=0.05", "wall.contour.wavelength=0.01"),
        "wall.contour.wavelength = 0.01: must be >= 0.0140496",
        "sine_wall",
    ),
    _set(
        "a polynomial wall of 1e12 curvature",
        "wall.contour=!PolynomialWall {coefficients: [0, 0, 1e12], origin: [0.5, 0.35]}",
        "must be a radius of curvature >= 0.0001 m near the move",
    ),
    _set(
        "contact friction μ = 1e6",
        "wall.friction_coefficient=1e6",
        "wall.friction_coefficient = 1000000.0: must be <= 10.9",
        "circle_convex",
    ),
    _set(
        "a wall damper of 1e12 N·s/m",
        "wall.k_b_wall=1e12",
        "wall.k_b_wall = 1000000000000.0: must be <= 1.09e+05 N·s/m",
    ),
    _set("a wall spring of 1e12 N/m", "wall.k_wall=1e12", "wall.k_wall = 1000000000000.0"),
    _set(
        "a joint damper of 1e9",
        "arm.B2=1e9",
        "arm.B2 = 1000000000.0: must be <= 8.33e+03 N·m·s/rad",
    ),
    # Physical extremes that reached Drake, or a division by zero.
    _set("a link of 1e300 kg", "arm.m1=1e300", "arm.m1 = 1e+300: must be <= 10000 kg"),
    _set(
        "a centre of mass 1e300 m out", "arm.lc1=1e300", "arm.lc1 = 1e+300: must be in [-10, 10]"
    ),
    _set("a link 1e300 m long", "arm.l2=1e300", "arm.l2 = 1e+300: must be <= 10 m"),
    _set(
        "a negative noise seed", "sensor.seed=-1", "sensor.seed = -1: must be in [0, 4294967295]"
    ),
    _set(
        "a start at the disc's centre",
        "start.tip=[0.6, 0.3]",
        "start.tip = [0.6, 0.3]: must be away from the circle's centre",
        "circle_convex",
    ),
    _set(
        "a start at the hole's centre",
        "start.tip=[0.4, 0.3]",
        "start.tip = [0.4, 0.3]: must be away from the circle's centre",
        "circle_concave",
    ),
    _set(
        "a 1e7 s run with a force sine (37 GiB of knots)",
        ("duration=1e7", "references.force_profile=!ForceSine {}"),
        "duration = 10000000.0: must be <= 500 s",
    ),
    # Accepted once, and a result wrong without a word.
    _set(
        "a 1 GHz force sine, sampled at 2 ms",
        "references.force_profile=!ForceSine {frequency: 1e9}",
        "references.force_profile.frequency = 1000000000.0: must be < 250 Hz",
    ),
    _set(
        "a circle's start angle of 1e300 rad",
        "wall.contour.start_angle=1e300",
        "wall.contour.start_angle = 1e+300: must be in [-6.28319, 6.28319] rad",
        "circle_convex",
    ),
    _set(
        "a circle's s = 0 half a turn from the start (e_s jumps by 2πR)",
        "wall.contour.start_angle=0",
        "wall.contour.start_angle = 0.0: must be an angle the move runs -1.57 rad to 2.75 rad",
        "circle_convex",
    ),
    _set(
        "a self-crossing polyline",
        "wall.contour.points=[[0.5, 0.3], [0.5, 0.7], [0.6, 0.5], [0.4, 0.5]]",
        "wall.contour.points[3] = [0.4, 0.5]: must be a segment that does not cross segment 0",
        "corner_fillet",
    ),
    # The YAML itself.
    _yaml("unknown key, with its path", "wall: {k_wal: 1e5}", "wall.k_wal: unknown key"),
    # Odd but valid YAML, and hostile files: each refused before the typed loader.
    _yaml("a key that is a list", "? [1, 2]\n: 3\n", "a key must be a plain name"),
    _yaml("a key that is a mapping", "? {a: 1}\n: 3\n", "a key must be a plain name"),
    _yaml("a merge key", "x: &b {k_wall: 2e5}\nwall:\n  <<: *b\n", "are not supported"),
    _yaml(
        "an alias bomb (billion laughs)",
        "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n",
        "YAML aliases (*name) are not supported",
    ),
    _yaml("deep nesting", "wall: " + "[" * 100 + "]" * 100, "nested deeper than 32 levels"),
    _yaml("a 5000-digit integer", "duration: 1" + "0" * 5000, "a number of more than 4300"),
    _yaml("an empty file", "", "empty: no YAML mapping of Scenario fields"),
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
        "unknown scenario 'thesis_ch9'; known: circle_concave, circle_concave_estimated, ",
    ),
    _set("override without =", "wall.k_wall", "override 'wall.k_wall': expected key.path=value"),
    _set("override of an unknown key", "wall.k_walll=3", "wall.k_walll: unknown key"),
    _set("override, bad union tag", "feedforward=!Constant {k_V: 1}", "unknown choice !Constant"),
    _set(
        "override, malformed value",
        "wall.k_wall=[1",
        "override 'wall.k_wall=[1': value '[1' is not valid YAML for wall.k_wall (expected",
    ),
    _set(
        "override, a choice's tag without its fields",
        "feedforward=!Constant",
        "value '!Constant' is not valid YAML for feedforward (the tag !Constant must be",
    ),
    _set("override, wrong type", "duration=long", "duration: expected float, got 'long'"),
    _set(
        "override nested 5000 brackets deep",
        "wall.k_wall=" + "[" * 5000 + "]" * 5000,
        "is not valid YAML for wall.k_wall (nested deeper than 32 levels)",
    ),
    _set(
        "override with an empty field name",
        "wall.=1",
        "override 'wall.=1': 'wall.' has an empty field name; expected key.path=value",
    ),
    _yaml(
        "a NUL byte",
        "duration: 5\x00\n",
        "malformed YAML at line 1, column 12: the character #x0000, which YAML does not allow",
    ),
    _yaml(
        "a duration as minutes:seconds (YAML 1.1 reads 90)",
        "duration: 1:30",
        "'1:30' reads as the base-60 number 90 in YAML 1.1",
    ),
    _yaml(
        "a tag on a field that is no choice",
        "wall: !Bogus {k_wall: 1}",
        "wall: unexpected tag !Bogus; wall is a mapping of WallParameters fields, without a tag",
    ),
    BadInput("a folder as the scenario", "file", ".", "scenario '.' is a folder, not a YAML file"),
    # Files and arguments the studies read, through `contour sweep` and `contour ablate`.
    _yaml(
        "non-UTF-8 bytes in a scenario file",
        b"duration: 5  # r\xe9glage\n",
        "scenario.yaml: not UTF-8 text (byte 0xe9 at offset 16)",
    ),
    _sweep(
        "non-UTF-8 bytes in a sweep file",
        b"scenario: thesis_ch3  # caf\xe9\n" + _GRID.encode(),
        "sweep.yaml: not UTF-8 text (byte 0xe9 at offset 27)",
    ),
    _sweep("an empty sweep file", "", "sweep.yaml: empty: no YAML mapping of Sweep fields"),
    _sweep(
        "a sweep key that is a list",
        "scenario: thesis_ch3\n? [1, 2]\n: 3\n" + _GRID,
        "sweep.yaml: a key must be a plain name, not a list or a mapping at line 2",
    ),
    _sweep(
        "a sweep variant that climbs out of --out",
        "scenario: thesis_ch3\nvariants: {'../x': []}\n" + _GRID,
        f"sweep.yaml: variants: '../x' {_NOT_PLAIN}",
    ),
    _sweep(
        "a sweep variant with an absolute name",
        "scenario: thesis_ch3\nvariants: {/tmp/x: []}\n" + _GRID,
        f"sweep.yaml: variants: '/tmp/x' {_NOT_PLAIN}",
    ),
    _sweep(
        "two sweep variants that differ only in case",
        "scenario: thesis_ch3\nvariants: {Stiff: [], stiff: []}\n" + _GRID,
        f"sweep.yaml: variants: 'Stiff' and 'stiff' {_CASE}",
    ),
    _sweep(
        "a sweep controller that no controller file nor the registry has",
        "scenario: thesis_ch3\ncontrollers: [hybird]\n" + _GRID,
        "sweep.yaml: controllers: unknown hybird; known:",
    ),
    _sweep(
        "a sweep slice naming a field the grid does not sweep",
        "scenario: thesis_ch3\nslices: [[wall.k_b_wall]]\n" + _GRID,
        "sweep.yaml: slices[0]: ['wall.k_b_wall']: not fields of `grid`",
    ),
    _ablate(
        "an ablation variant that climbs out of --out",
        "scenario: thesis_ch3\nvariants: {'../x': []}\n",
        f"ablation.yaml: variants: '../x' {_NOT_PLAIN}",
    ),
    _ablate(
        "an ablation variant with an absolute name",
        "scenario: thesis_ch3\nvariants: {/tmp/x: []}\n",
        f"ablation.yaml: variants: '/tmp/x' {_NOT_PLAIN}",
    ),
    _ablate(
        "two ablation variants that differ only in case",
        "scenario: thesis_ch3\nvariants: {Stiff: [], stiff: []}\n",
        f"ablation.yaml: variants: 'Stiff' and 'stiff' {_CASE}",
    ),
    _ablate(
        "an ablation variant named as a folder the study writes itself",
        "scenario: thesis_ch3\nvariants: {scenarios: []}\n",
        "ablation.yaml: variants: 'scenarios' would share a path with the study's own "
        "scenarios in its output folder (each base scenario with every field); rename it",
    ),
    BadInput(
        "non-UTF-8 bytes in a results table's header",
        "table",
        b"run_id,variant,dur\xe9e,status,message\n",
        "out/results.csv: line 1, the header, is not UTF-8 text",
    ),
    BadInput(
        "a Dask address that is not a URL",
        "scheduler",
        "not a url",
        f"--scheduler 'not a url': {_NOT_DASK}",
    ),
    BadInput(
        "a Dask address without a port",
        "scheduler",
        "tcp://127.0.0.1",
        f"--scheduler 'tcp://127.0.0.1': {_NOT_DASK}",
    ),
    # Counted before anything is allocated, and checked before anything runs.
    _suite(
        "a benchmark suite of 4·10⁹ runs",
        "cases: {line: {scenario: thesis_ch3}}\ncontrollers: [hybrid_fuzzy]\nvariations:\n"
        + "".join(f"  v{i}: {{{', '.join(f'o{j}: []' for j in range(40))}}}\n" for i in range(6)),
        "suite.yaml: 4096000000 runs (1 cases × 40 × 40 × 40 × 40 × 40 × 40 × 1 controllers × "
        "1 seeds); "
        "a study holds at most 100000",
    ),
    BadInput(
        "a tuning budget of 10⁹ runs a controller",
        "tune",
        "1000000000",
        "--budget = 1000000000: 8000000000 runs (1000000000 × 8 tuned entries); a study holds",
    ),
    _suite(
        "a misspelt override in a benchmark case",
        "cases: {line: {scenario: thesis_ch3, overrides: ['wall.k_wal=3']}}\n"
        "controllers: [hybrid_fuzzy]\n",
        "suite.yaml: cases.line: override 'wall.k_wal=3': wall.k_wal: unknown key",
    ),
    _suite(
        "a misspelt override in a benchmark variation",
        "cases: {line: {scenario: thesis_ch3}}\ncontrollers: [hybrid_fuzzy]\n"
        "variations: {force: {sine: ['references.force_profil=!ForceSine {}']}}\n",
        "suite.yaml: variations.force.sine (on case line): override",
    ),
    _suite(
        "an unknown scenario in a benchmark case",
        "cases: {line: {scenario: thesis_ch9}}\ncontrollers: [hybrid_fuzzy]\n",
        "suite.yaml: cases.line: unknown scenario 'thesis_ch9'",
    ),
    # A measured log to `contour identify` (docs/model.md §20.1).
    _log(
        "a log without a column",
        _HEAD.replace(",q2 [rad]", "") + "0,0,0,0,0,0\n",
        "log.csv: no column 'q2 [rad]' (signal q2)",
    ),
    _log(
        "a log's column in a unit it does not know",
        "time,enc\n0,0\n",
        "log.csv: column 'time': unit 'h' is not known for t; known: s, ms",
        _MAP,
    ),
    _log(
        "a log whose time goes back",
        _HEAD + _ROW + "0.002,0,0,0,0,0,0\n0.001,0,0,0,0,0,0\n",
        "log.csv: column 't [s]', row 3: time 0.001 s does not increase (row 2: 0.002 s)",
    ),
    _log(
        "a NaN in a log",
        _HEAD + _ROW + "0.002,nan,0,0,0,0,0\n",
        "log.csv: column 'q1 [rad]', row 2: nan (NaN or infinite)",
    ),
    _log(
        "a log too short for the fit",
        _HEAD + _ROW + "0.002,0,0,0,0,0,0\n",
        "log.csv: 2 rows; the fit needs at least 63",
    ),
    # Its output-error options (docs/model.md §20.5).
    _fit(
        "an output-error field with an open-ended range and no bounds",
        ["--fit", "v_s"],
        "--fit v_s: output error needs bounds, and friction.velocity_scale must be > 0 rad/s",
    ),
    _fit(
        "output-error bounds outside the field's range",
        ["--fit", "v_s=0:1e-2"],
        "--fit v_s=0:0.01: 0 is outside; friction.velocity_scale must be > 0 rad/s",
    ),
    _fit(
        "output-error bounds that are not two numbers",
        ["--fit", "v_s=1e-3"],
        "--fit 'v_s=1e-3': bounds must be LO:HI, two numbers",
    ),
    _fit(
        "output-error bounds with LO above HI",
        ["--fit", "tau_s=1e-2:1e-3"],
        "--fit 'tau_s=1e-2:1e-3': bounds must be finite with LO < HI",
    ),
    _fit(
        "bounds on an equation-error parameter",
        ["--fit", "B1=0:1"],
        "--fit 'B1=0:1': bounds are for output error (v_s, tau_s, n_hc, k_hc, alpha_hc)",
    ),
    _fit(
        "a Hunt–Crossley field on a spring-damper wall",
        ["--fit", "n_hc"],
        "--fit n_hc: the scenario's wall.law is !SpringDamper, which has no exponent",
    ),
    _fit(
        "an unknown output-error form",
        ["--fit", "v_s=1e-4:1e-2", "--output-error", "half"],
        "--output-error 'half': must be one of open, closed",
    ),
]


@dataclass
class Outcome:
    """What the CLI did with one bad input."""

    bad: BadInput
    exit_code: int | None  # None: not run (it loaded cleanly) or raised instead of returning
    message: str  # what it printed on stderr

    @property
    def clear(self) -> bool:
        """One line "error: ...", containing the expected text, exit code 2, no traceback."""
        text = self.message.strip()
        return (
            self.exit_code == EXIT_BAD_INPUT
            and text.startswith("error: ")
            and "\n" not in text
            and "Traceback" not in text
            and self.bad.expected in text
        )


RUN_KINDS = ("set", "yaml", "file", "name", "urdf")
KINDS = (*RUN_KINDS, "sweep", "ablate", "table", "scheduler", "benchmark", "tune", "identify")


def _write(path: Path, content: str | bytes) -> str:
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return str(path)


def _run_arguments(bad: BadInput, folder: Path) -> tuple[str, list[str]]:
    """(scenario argument, overrides) of `contour run` for `bad`."""
    if bad.kind == "set":
        return bad.scenario, list(bad.value)
    if bad.kind == "yaml":
        return _write(folder / "scenario.yaml", bad.value), []
    if bad.kind == "urdf":
        old, new = bad.value
        urdf = _write(folder / "arm.urdf", PLANAR_3LINK_URDF.read_text().replace(old, new, 1))
        return bad.scenario, [f"arm.path={urdf}"]
    return bad.value, []  # "file", "name"


def _command(bad: BadInput, folder: Path) -> tuple[list[str], Callable[[], object]]:
    """(argv, check) for `bad`, its files written in `folder`: the CLI's arguments, and
    a call that loads what the command would (the scenario, the study's file, the table,
    the address) and must refuse it with a ScenarioError before anything runs."""
    if bad.kind not in KINDS:
        raise ValueError(f"BadInput.kind must be one of {', '.join(KINDS)}, got {bad.kind!r}")
    out = str(folder / "out")
    if bad.kind in RUN_KINDS:
        scenario, overrides = _run_arguments(bad, folder)
        argv = ["run", scenario, *(f"--set={o}" for o in overrides), "--no-figures"]
        return [*argv, "--out", out], lambda: load_scenario(scenario, overrides)
    if bad.kind == "ablate":
        plan = _write(folder / "ablation.yaml", bad.value)
        return ["ablate", plan, "--out", out], lambda: load_plan(plan)
    if bad.kind == "benchmark":
        suite = _write(folder / "suite.yaml", bad.value)
        return ["benchmark", suite, "--out", out], lambda: load_suite(suite)
    if bad.kind == "tune":
        return ["tune", "--budget", bad.value, "--out", out], lambda: check_budget(int(bad.value))
    if bad.kind == "identify":
        return _identify_command(bad, folder, out)
    sweep = _write(folder / "sweep.yaml", bad.value if bad.kind == "sweep" else STUDY)
    argv = ["sweep", sweep, "--workers", "1", "--out", out]
    if bad.kind == "sweep":
        return argv, lambda: load_sweep(sweep)
    if bad.kind == "scheduler":
        return [*argv, f"--scheduler={bad.value}"], lambda: check_scheduler(bad.value)
    table = Path(out) / RESULTS  # "table"
    table.parent.mkdir()
    table.write_bytes(bad.value)
    return argv, lambda: read_results(table, warn=False)


def _identify_command(bad: BadInput, folder: Path, out: str):
    """`contour identify` of the log (and column map) of `bad`; the check reads the log
    and forms the fit of B1 on thesis_ch3, as the command does."""
    log = _write(folder / "log.csv", bad.value[0])
    argv = ["identify", log, "--scenario", "thesis_ch3", *bad.arguments, "--out", out]
    columns = _write(folder / "columns.yaml", bad.value[1]) if len(bad.value) > 1 else None
    maps = idf.read_column_map(columns) if columns else None
    given = dict(zip(bad.arguments[::2], bad.arguments[1::2], strict=True))

    def check():
        scenario = load_scenario("thesis_ch3")
        fit = idf.checked_fit(scenario, given["--fit"], given.get("--output-error", "open"))
        idf.regressions(idf.read_measured_log(log, maps), scenario, fit)

    return [*argv, *(["--columns", columns] if columns else [])], check


def try_bad_input(bad: BadInput, main) -> Outcome:
    """Gives `bad` to its command through `main` (the CLI's entry point, argv → exit
    code) and records its exit code and stderr.

    What the command would load is loaded first (_command): an input that loads cleanly
    is reported as accepted, and nothing is run. Paths inside the temporary folder are
    shown relative to it.
    """
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        argv, check = _command(bad, folder)
        try:
            check()
        except (ScenarioError, idf.LogError):
            pass
        except Exception:  # what the catalogue is there to find
            return Outcome(bad, None, traceback.format_exc())
        else:
            return Outcome(bad, None, "accepted: the input loaded without an error")
        stdout, stderr = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                code = main(argv)
        except SystemExit as exit_:  # argparse refusing the arguments
            code = exit_.code
        except Exception:
            return Outcome(bad, None, stderr.getvalue() + traceback.format_exc())
        if code == EXIT_INTERRUPTED:  # Ctrl-C or SIGTERM, which `main` took as the user's
            raise KeyboardInterrupt
        return Outcome(bad, code, stderr.getvalue().replace(f"{folder}/", ""))


def _shown_text(value: str | bytes) -> str:
    """A file's contents on one line: `\\n` for a line break, a byte that is not UTF-8
    as `\\xe9`, a hostile file's bulk cut short."""
    text = value.decode("utf-8", "backslashreplace") if isinstance(value, bytes) else value
    text = text.replace("\n", r"\n")
    if len(text) > 80:  # not worth a page of the table
        text = f"{text[:60]}… ({len(value)} characters)"
    return text


def _shown_input(bad: BadInput) -> str:
    if bad.kind == "set":
        sets = " ".join(f"--set {shlex.quote(o)}" for o in bad.value)
        return f"`contour run {bad.scenario} {sets}`"
    if bad.kind == "yaml":
        return f"`contour run scenario.yaml`, the file `{_shown_text(bad.value)}`"
    if bad.kind == "urdf":
        old, new = bad.value
        edit = f"`{old}` → `{new}`" if new else f"`{old}` removed"
        return (
            f"`contour run {bad.scenario} --set arm.path=arm.urdf`, arm.urdf the shipped "
            f"urdf/{PLANAR_3LINK_URDF.name} with its first {edit}"
        )
    if bad.kind == "sweep":
        return f"`contour sweep sweep.yaml`, the file `{_shown_text(bad.value)}`"
    if bad.kind == "ablate":
        return f"`contour ablate ablation.yaml`, the file `{_shown_text(bad.value)}`"
    if bad.kind == "table":
        return (
            f"`contour sweep sweep.yaml --out out`, `out/{RESULTS}` holding "
            f"`{_shown_text(bad.value)}`"
        )
    if bad.kind == "scheduler":
        return f"`contour sweep sweep.yaml --scheduler {shlex.quote(bad.value)}`"
    if bad.kind == "benchmark":
        return f"`contour benchmark suite.yaml`, the file `{_shown_text(bad.value)}`"
    if bad.kind == "tune":
        return f"`contour tune --budget {bad.value}`"
    if bad.kind == "identify":
        command = f"`contour identify log.csv --scenario thesis_ch3 {shlex.join(bad.arguments)}"
        if len(bad.value) > 1:
            log, columns = (_shown_text(v) for v in bad.value)
            return f"{command} --columns columns.yaml`, the files `{log}` and `{columns}`"
        if bad.value[0] == _LONG:
            return f"{command}`, log.csv a good log (its header, 100 rows of zeros 2 ms apart)"
        return f"{command}`, the file `{_shown_text(bad.value[0])}`"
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
        "`diagrams/catalogue.py`; do not edit by hand. Each input is given to the command",
        "shown (`contour run`, `sweep`, `ablate`, `benchmark`, `tune`, `identify`) through",
        "the CLI's entry point; the message is what it printed on stderr, the exit code what",
        "it returned (2 = bad input). In files `\\n` marks a line break and `\\xe9` a byte",
        "that is not UTF-8. A sweep.yaml whose text is not shown is a valid sweep:",
        f"`{_shown_text(STUDY)}`. What is checked and why is in the",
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


def main(run, out: str = "docs") -> int:
    """`contour catalogue-errors`: try every bad input through `run` (the CLI's main),
    write out/bad_inputs.md; interrupted, it writes nothing."""
    out_dir = Path(out)
    with KeptSoFar([out_dir / "bad_inputs.md"]) as kept:
        outcomes = [try_bad_input(bad, run) for bad in BAD_INPUTS]
        kept.done(atomic_write_text(out_dir / "bad_inputs.md", render_catalogue(outcomes)))
    unclear = [o for o in outcomes if not o.clear]
    for o in unclear:
        print(f"not clear: {o.bad.description}: {o.message.strip()}", file=sys.stderr)
    print(f"{len(outcomes)} bad inputs tried, {len(outcomes) - len(unclear)} gave the clear error")
    print(f"  wrote {out_dir / 'bad_inputs.md'}")
    return 1 if unclear else 0
