"""Normal-force and trapezoidal tangential references (thesis section 3.2, Fig. 3.2.3).

Both references start at start_time, while the tool may still be off the wall: the
normal force reference is a constant from then on, and the tangential velocity is a
trapezoid (ramp up, cruise, ramp down) whose integral covers exactly `distance`.
"""

import copy
import math
from dataclasses import dataclass

from pydrake.systems.framework import BasicVector, LeafSystem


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


def _velocity(t: float, p: ReferenceParameters, phases: tuple[float, float]) -> float:
    cruise_end, move_end = phases
    s = t - p.start_time
    if s <= 0.0 or s >= move_end:
        return 0.0
    if s < p.accel_time:
        return p.cruise_speed * s / p.accel_time
    if s <= cruise_end:
        return p.cruise_speed
    return p.cruise_speed * (move_end - s) / p.decel_time


def _distance(t: float, p: ReferenceParameters, phases: tuple[float, float]) -> float:
    cruise_end, move_end = phases
    s = t - p.start_time
    if s <= 0.0:
        return 0.0
    if s >= move_end:
        return p.distance
    if s < p.accel_time:
        return 0.5 * p.cruise_speed * s * s / p.accel_time
    if s <= cruise_end:
        return p.cruise_speed * (s - 0.5 * p.accel_time)
    remaining = move_end - s
    return p.distance - 0.5 * p.cruise_speed * remaining * remaining / p.decel_time


def tangential_velocity_reference(t: float, p: ReferenceParameters) -> float:
    """ref_t(t) [m/s]: the trapezoidal velocity profile; zero before and after the move."""
    return _velocity(t, p, _phases(p))


def tangential_distance_reference(t: float, p: ReferenceParameters) -> float:
    """∫ ref_t dt [m] from start_time to t, in closed form; `distance` after the move."""
    return _distance(t, p, _phases(p))


class ContactReferences(LeafSystem):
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
    the tool tip p). Every output depends on time only, so none has direct feedthrough.
    """

    def __init__(self, *, params: ReferenceParameters, start_tangential_position: float):
        super().__init__()
        self._phases = _phases(params)  # checks the parameters, once
        self._params = copy.deepcopy(params)  # immune to later edits of the caller's
        self._start = float(start_tangential_position)
        time_only = {self.time_ticket()}
        self.DeclareVectorOutputPort(
            "force_reference", 1, self._calc_force, prerequisites_of_calc=time_only
        )
        self.DeclareVectorOutputPort(
            "tangential_velocity_reference",
            1,
            self._calc_velocity,
            prerequisites_of_calc=time_only,
        )
        self.DeclareVectorOutputPort(
            "tangential_position_reference",
            1,
            self._calc_position,
            prerequisites_of_calc=time_only,
        )

    def _calc_force(self, context, output: BasicVector):
        started = context.get_time() >= self._params.start_time
        output.SetAtIndex(0, self._params.normal_force if started else 0.0)

    def _calc_velocity(self, context, output: BasicVector):
        output.SetAtIndex(0, _velocity(context.get_time(), self._params, self._phases))

    def _calc_position(self, context, output: BasicVector):
        distance = _distance(context.get_time(), self._params, self._phases)
        output.SetAtIndex(0, self._start + distance)
