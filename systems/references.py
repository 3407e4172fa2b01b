"""Normal-force and trapezoidal tangential references (thesis section 3.2, Fig. 3.2.3).

Both references start at start_time, while the tool may still be off the wall: the
normal force reference is a constant from then on, and the tangential velocity is a
trapezoid (ramp up, cruise, ramp down) whose integral covers exactly `distance`.

They are one Drake trajectory played by a C++ TrajectorySource: every controller
sample reads them, in 0.7 µs; as a Python LeafSystem of three outputs they took 5.1 µs
a sample (measured alone), 0.02 s of a 10 s run.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.polynomial import Polynomial
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from systems.parameter_checks import (
    Checked,
    ParameterError,
    at_least,
    finite,
    non_negative,
    positive,
)


@dataclass
class ReferenceParameters(Checked):
    """Section 3.2: 10 N into the wall, 5 cm along it at 1 cm/s with 1 s ramps."""

    normal_force: float = 10.0  # N, ref_n
    cruise_speed: float = 0.01  # m/s, plateau of ref_t
    accel_time: float = 1.0  # s, ramp from 0 to cruise_speed
    decel_time: float = 1.0  # s, ramp from cruise_speed back to 0
    distance: float = 0.05  # m, travelled along the wall tangent
    start_time: float = 0.0  # s, when both references begin

    def errors(self, path: str) -> list[ParameterError]:
        push = " (the wall can only push)"
        errors = [
            *non_negative(f"{path}.normal_force", self.normal_force, "N", push),
            *positive(f"{path}.cruise_speed", self.cruise_speed, "m/s"),
            *positive(f"{path}.accel_time", self.accel_time, "s"),
            *positive(f"{path}.decel_time", self.decel_time, "s"),
            *positive(f"{path}.distance", self.distance, "m"),
            *finite(f"{path}.start_time", self.start_time),
        ]
        if errors:  # the ramps' distance below needs every field in range
            return errors
        speed, accel, decel = self.cruise_speed, self.accel_time, self.decel_time
        ramps = 0.5 * speed * (accel + decel)
        why = (
            " (what the ramps cover, cruise_speed·(accel_time + decel_time)/2 = "
            f"{speed!r}·({accel!r} + {decel!r})/2)"
        )
        return at_least(f"{path}.distance", self.distance, ramps, "m", why)


def _phases(p: ReferenceParameters) -> tuple[float, float]:
    """(cruise_end, move_end) [s], measured from start_time."""
    p.validate()
    ramp_distance = 0.5 * p.cruise_speed * (p.accel_time + p.decel_time)
    cruise_end = p.accel_time + (p.distance - ramp_distance) / p.cruise_speed
    return cruise_end, cruise_end + p.decel_time


REST_SHOWN = 1.0  # s of rest the trajectory holds before start_time and after the move


def reference_trajectory(
    params: ReferenceParameters, start_tangential_position: float = 0.0
) -> PiecewisePolynomial:
    """(ref_n [N], ref_t [m/s], s_ref [m]) as one piecewise polynomial of time.

    Each phase of the move has a constant acceleration a from its start speed v and
    position s, so in it ref_t = v + a·τ and s_ref = s + v·τ + a·τ²/2 exactly (τ the
    time into the phase); ref_n is 0 before start_time and normal_force from it on.
    s_ref starts at start_tangential_position. Before the first break and after the last
    Drake holds the end values (it clamps the time), so a rest phase on each side is
    enough for all time.
    """
    cruise_end, move_end = _phases(params)
    c, F = params.cruise_speed, params.normal_force
    phases = [  # (duration [s], acceleration [m/s²], ref_n [N])
        (REST_SHOWN, 0.0, 0.0),
        (params.accel_time, c / params.accel_time, F),
        (cruise_end - params.accel_time, 0.0, F),  # 0 s long for a triangular profile
        (params.decel_time, -c / params.decel_time, F),
    ]
    t, v, s = params.start_time - REST_SHOWN, 0.0, float(start_tangential_position)
    breaks, segments = [t], []
    for duration, a, force in phases:
        if duration <= 0.0:
            continue
        segments.append(
            np.array([[Polynomial([force])], [Polynomial([v, a])], [Polynomial([s, v, a / 2])]])
        )
        t, s, v = t + duration, s + v * duration + 0.5 * a * duration**2, v + a * duration
        breaks.append(t)
    # At rest after the move, exactly at the end of the distance.
    v, s = 0.0, float(start_tangential_position) + params.distance
    segments.append(np.array([[Polynomial([F])], [Polynomial([v])], [Polynomial([s])]]))
    breaks.append(t + REST_SHOWN)
    return PiecewisePolynomial(segments, breaks)


class ContactReferences(Diagram):
    """Time-only references for the hybrid controller (thesis section 3.2).

    .. pydrake_system::
        name: ContactReferences
        output_ports:
        - references

    references is (ref_n [N], ref_t [m/s], s_ref [m]): the normal force reference (0
    before start_time), the tangential velocity reference, and start_tangential_position
    plus the distance reference, a coordinate along the wall tangent t (the value of t·p
    at the tool tip p). It is a TrajectorySource of `reference_trajectory`, so it depends
    on time only and has no direct feedthrough.
    """

    def __init__(self, *, params: ReferenceParameters, start_tangential_position: float):
        super().__init__()
        builder = DiagramBuilder()
        source = builder.AddNamedSystem(
            "trajectory",
            TrajectorySource(reference_trajectory(params, start_tangential_position)),
        )
        builder.ExportOutput(source.get_output_port(), "references")
        builder.BuildInto(self)
