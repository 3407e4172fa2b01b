"""Normal-force and trapezoidal tangential references (thesis section 3.2, Fig. 3.2.3).

Both references start at start_time, while the tool may still be off the wall: the
normal force reference is a constant from then on, and the tangential velocity is a
trapezoid (ramp up, cruise, ramp down) whose integral covers exactly `distance`.

They are Drake trajectories played by C++ TrajectorySources: every controller sample
and log sample reads them, and as a Python LeafSystem they were three Python calls per
2 ms sample (about 5 % of a thesis run, benchmarks/bench.py).
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial


@dataclass
class ReferenceParameters:
    """Section 3.2: 10 N into the wall, 5 cm along it at 1 cm/s with 1 s ramps."""

    normal_force: float = 10.0  # N, ref_n
    cruise_speed: float = 0.01  # m/s, plateau of ref_t
    accel_time: float = 1.0  # s, ramp from 0 to cruise_speed
    decel_time: float = 1.0  # s, ramp from cruise_speed back to 0
    distance: float = 0.05  # m, travelled along the wall tangent
    start_time: float = 0.0  # s, when both references begin


def check_reference_parameters(p: ReferenceParameters) -> None:
    """Raise ValueError, naming the field, unless the trapezoid is well formed."""
    for name in ("cruise_speed", "accel_time", "decel_time", "distance"):
        value = getattr(p, name)
        if not (value > 0.0 and math.isfinite(value)):
            raise ValueError(f"ReferenceParameters.{name} must be finite and > 0, got {value}")
    for name in ("normal_force", "start_time"):
        value = getattr(p, name)
        if not math.isfinite(value):
            raise ValueError(f"ReferenceParameters.{name} must be finite, got {value}")
    ramp_distance = 0.5 * p.cruise_speed * (p.accel_time + p.decel_time)
    if ramp_distance > p.distance:
        raise ValueError(
            f"ReferenceParameters: the ramps (accel_time = {p.accel_time} s, decel_time = "
            f"{p.decel_time} s at cruise_speed = {p.cruise_speed} m/s) cover "
            f"{ramp_distance} m, more than distance = {p.distance} m; they must cover "
            f"at most distance"
        )


def _phases(p: ReferenceParameters) -> tuple[float, float]:
    """(cruise_end, move_end) [s], measured from start_time."""
    check_reference_parameters(p)
    ramp_distance = 0.5 * p.cruise_speed * (p.accel_time + p.decel_time)
    cruise_end = p.accel_time + (p.distance - ramp_distance) / p.cruise_speed
    return cruise_end, cruise_end + p.decel_time


class ReferenceTrajectories(NamedTuple):
    force: PiecewisePolynomial  # ref_n [N]
    position: PiecewisePolynomial  # start_tangential_position + ∫ ref_t dt [m]
    velocity: PiecewisePolynomial  # ref_t [m/s], the derivative of `position`


def reference_trajectories(
    params: ReferenceParameters, start_tangential_position: float = 0.0
) -> ReferenceTrajectories:
    """The references as trajectories of time; before their first break and after their
    last they hold their end values (Drake clamps the time).

    The tangential position is piecewise quadratic with breaks at the start, the ends of
    the ramp up and the cruise, and the end of the move. A cubic Hermite spline through
    its values and slopes at those breaks reproduces each quadratic piece exactly (the
    tests check it against the hand-computed profile). A first piece of zero motion,
    one second long, holds the references at rest before start_time.
    """
    cruise_end, move_end = _phases(params)
    start, c = params.start_time, params.cruise_speed
    s0 = float(start_tangential_position)
    knots = [  # (time [s], position [m], speed [m/s])
        (start - 1.0, s0, 0.0),
        (start, s0, 0.0),
        (start + params.accel_time, s0 + 0.5 * c * params.accel_time, c),  # ramp up ends
        (start + cruise_end, s0 + params.distance - 0.5 * c * params.decel_time, c),
        (start + move_end, s0 + params.distance, 0.0),
    ]
    # A triangular profile has no cruise: its two middle knots coincide.
    knots = [k for i, k in enumerate(knots) if i == 0 or k[0] > knots[i - 1][0]]
    breaks, positions, speeds = zip(*knots, strict=True)
    position = PiecewisePolynomial.CubicHermite(list(breaks), [positions], [speeds])
    # ref_n: 0 before start_time, normal_force from it on (the step is taken at start_time).
    force = PiecewisePolynomial.ZeroOrderHold(
        [start - 1.0, start, start + move_end], [[0.0, params.normal_force, params.normal_force]]
    )
    return ReferenceTrajectories(force=force, position=position, velocity=position.derivative(1))


class ContactReferences(Diagram):
    """Time-only references for the hybrid controller (thesis section 3.2).

    .. pydrake_system::
        name: ContactReferences
        output_ports:
        - force_reference
        - tangential_velocity_reference
        - tangential_position_reference

    force_reference is ref_n [N] (0 before start_time); tangential_velocity_reference is
    ref_t [m/s]; tangential_position_reference is start_tangential_position plus the
    distance reference [m], a coordinate along the wall tangent t (the value of t·p at
    the tool tip p). Each output is a TrajectorySource of `reference_trajectories`, so it
    depends on time only and has no direct feedthrough.
    """

    def __init__(self, *, params: ReferenceParameters, start_tangential_position: float):
        super().__init__()
        trajectories = reference_trajectories(params, start_tangential_position)
        builder = DiagramBuilder()
        for name, trajectory in (
            ("force_reference", trajectories.force),
            ("tangential_velocity_reference", trajectories.velocity),
            ("tangential_position_reference", trajectories.position),
        ):
            source = builder.AddNamedSystem(name, TrajectorySource(trajectory))
            builder.ExportOutput(source.get_output_port(), name)
        builder.BuildInto(self)
