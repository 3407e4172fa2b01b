"""Normal-force and tangential references (thesis section 3.2, Fig. 3.2.3).

Both references start at start_time, while the tool may still be off the wall. The
tangential velocity is a trapezoid (ramp up, cruise, ramp down) whose integral covers
exactly `distance`; a ramp of 0 s is a jump to or from cruise_speed, so accel_time =
decel_time = 0 is a constant speed over the distance. The normal force reference is 0
before start_time and from then on the constant normal_force (the thesis's), or, with
`force_profile` set, a step, a ramp or a sine on top of it (ForceStep, ForceRamp,
ForceSine; a scenario picks one with a YAML tag, `force_profile: !ForceStep {time: 4.0,
value: 15.0}`).

They are Drake trajectories played by C++ TrajectorySources: every controller sample
reads them, in 0.7 µs; as a Python LeafSystem of three outputs they took 5.1 µs a sample
(measured alone), 0.02 s of a 10 s run. With force_profile None (the thesis's runs) the
three references are one PiecewisePolynomial, `reference_trajectory`, exactly as before
profiles existed. With a profile ref_n has break points of its own (the step's time, the
ramp's ends, the sine's 2 ms knots), so ContactReferences plays two trajectories,
`force_trajectory` (ref_n) and `tangential_trajectory` (ref_t, s_ref), and a C++
Multiplexer([1, 2]) joins them into the same one `references` output. Both paths build the
move from one function, `_motion`.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.polynomial import Polynomial
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Multiplexer, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    at_least,
    at_most,
    non_negative,
    positive,
    within,
)

PUSH = " (the wall can only push)"
# m: the longest move. Validation walks it at 1 mm steps against the arm's reach
# (diagrams/validation.py); 10 m is over 7 times the thesis arm's reach diameter, 1.36 m.
MAX_DISTANCE = 10.0
LONGEST_MOVE = " (a move along the contour inside the arm's reach)"
# s: the latest start, step or ramp and the longest ramp or dwell. A run is at most 250 000 samples
# (diagrams/validation.py), 2.5·10⁵ s at the longest controller period, 1 s; at 10³⁰ s
# the trajectory's knots round onto each other.
MAX_TIME = 1e6


@dataclass
class ForceStep(Checked):
    """ref_n = normal_force until `time`, then `value`."""

    time: float = 4.0  # s, absolute (the simulation's time, not from start_time)
    value: float = 15.0  # N, ref_n from `time` on

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *within(f"{path}.time", self.time, -MAX_TIME, MAX_TIME, " s"),
            *non_negative(f"{path}.value", self.value, "N", PUSH),
        ]


@dataclass
class ForceRamp(Checked):
    """ref_n = normal_force until `start`, linear to `value` over `duration`, then `value`."""

    start: float = 4.0  # s, absolute
    duration: float = 1.0  # s, the ramp's length
    value: float = 15.0  # N, ref_n from start + duration on

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *within(f"{path}.start", self.start, -MAX_TIME, MAX_TIME, " s"),
            *(
                positive(f"{path}.duration", self.duration, "s")
                or at_most(f"{path}.duration", self.duration, MAX_TIME, "s")
            ),
            *non_negative(f"{path}.value", self.value, "N", PUSH),
        ]


@dataclass
class ForceSine(Checked):
    """ref_n = normal_force + amplitude·sin(2π·frequency·(t − start)) from `start` on
    (normal_force before): an oscillation about normal_force. amplitude may not exceed
    normal_force, checked by ReferenceParameters (the wall can only push)."""

    amplitude: float = 2.0  # N, the sine's amplitude about normal_force
    frequency: float = 1.0  # Hz, the sine's frequency
    start: float = 0.0  # s, absolute

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *non_negative(f"{path}.amplitude", self.amplitude, "N"),
            *positive(f"{path}.frequency", self.frequency, "Hz"),
            *within(f"{path}.start", self.start, -MAX_TIME, MAX_TIME, " s"),
        ]


@dataclass
class ReferenceParameters(Checked):
    """Section 3.2: 10 N into the wall, 5 cm along it at 1 cm/s with 1 s ramps."""

    normal_force: float = 10.0  # N, ref_n (with a force_profile, its level before it acts)
    cruise_speed: float = 0.01  # m/s, plateau of ref_t
    # s, ramp from 0 to cruise_speed; 0: ref_t jumps to cruise_speed at start_time.
    accel_time: float = 1.0
    # s, ramp from cruise_speed back to 0; 0: ref_t drops to 0 when distance is covered
    # (with accel_time = 0 too, a constant cruise_speed over the whole distance).
    decel_time: float = 1.0
    distance: float = 0.05  # m, travelled along the wall tangent
    start_time: float = 0.0  # s, when both references begin
    # A repeated task (grinding, deburring): the move done `passes` times, back and
    # forth along the same stretch, at rest for `dwell` between passes.
    passes: int = 1  # [–] how many times the move is done
    dwell: float = 0.5  # s, at rest between passes
    # None: ref_n is normal_force from start_time on (the thesis's); else a step, a ramp
    # or a sine from normal_force, ref_n still 0 before start_time.
    force_profile: ForceStep | ForceRamp | ForceSine | None = None

    def errors(self, path: str) -> list[ParameterError]:
        errors = [
            *non_negative(f"{path}.normal_force", self.normal_force, "N", PUSH),
            *positive(f"{path}.cruise_speed", self.cruise_speed, "m/s"),
            *non_negative(f"{path}.accel_time", self.accel_time, "s"),
            *non_negative(f"{path}.decel_time", self.decel_time, "s"),
            *(
                positive(f"{path}.distance", self.distance, "m")
                or at_most(f"{path}.distance", self.distance, MAX_DISTANCE, "m", LONGEST_MOVE)
            ),
            *within(f"{path}.start_time", self.start_time, -MAX_TIME, MAX_TIME, " s"),
            *within(f"{path}.passes", self.passes, 1, 1000, " passes"),
            *(
                non_negative(f"{path}.dwell", self.dwell, "s")
                or at_most(f"{path}.dwell", self.dwell, MAX_TIME, "s")
            ),
        ]
        if not errors:  # the ramps' distance below needs every field in range
            speed, accel, decel = self.cruise_speed, self.accel_time, self.decel_time
            ramps = 0.5 * speed * (accel + decel)
            why = (
                " (what the ramps cover, cruise_speed·(accel_time + decel_time)/2 = "
                f"{speed!r}·({accel!r} + {decel!r})/2)"
            )
            errors = at_least(f"{path}.distance", self.distance, ramps, "m", why)
        return errors + self._profile_errors(f"{path}.force_profile", f"{path}.normal_force")

    def _profile_errors(self, path: str, base_path: str) -> list[ParameterError]:
        profile = self.force_profile
        if profile is None:
            return []
        errors = profile.errors(path)
        if (
            isinstance(profile, ForceSine)
            and not errors
            and 0.0 <= self.normal_force < math.inf  # else its own error says so
            and profile.amplitude > self.normal_force
        ):
            # ref_n = normal_force − amplitude at the sine's troughs: it would pull.
            allowed = f"<= {base_path} = {self.normal_force!r}"
            note = " (the wall can only push: normal_force − amplitude must be >= 0)"
            errors.append(
                ParameterError(f"{path}.amplitude", profile.amplitude, allowed, "N", note)
            )
        return errors


def _phases(p: ReferenceParameters) -> tuple[float, float]:
    """(cruise_end, move_end) [s], measured from start_time."""
    p.validate()
    ramp_distance = 0.5 * p.cruise_speed * (p.accel_time + p.decel_time)
    cruise_end = p.accel_time + (p.distance - ramp_distance) / p.cruise_speed
    return cruise_end, cruise_end + p.decel_time


REST_SHOWN = 1.0  # s of rest the trajectory holds before start_time and after the move
SINE_KNOT_SPACING = 0.002  # s, between the sine's cubic Hermite knots (the control period)
SINE_HORIZON = 60.0  # s past the sine's start that it runs when `until` is not given


def _motion(
    params: ReferenceParameters, start_tangential_position: float
) -> tuple[list[float], list[tuple[float, float, float]]]:
    """The move's breaks [s] and, for each segment between them, (v, a, s): ref_t = v + a·τ
    and s_ref = s + v·τ + a·τ²/2 exactly (τ the time into the segment). The first segment
    is the rest before start_time, the last the rest after the move (v = a = 0, s at the
    end of the distance). A phase of 0 s (a 0-s ramp, or the cruise of a triangular
    profile) is skipped, its change of speed made at once: ref_t jumps.
    """
    cruise_end, _ = _phases(params)
    c = params.cruise_speed
    phases = [(REST_SHOWN, 0.0)]  # (duration [s], change of ref_t over it [m/s])
    for i in range(params.passes):  # pass i goes forward for even i, back for odd
        c = params.cruise_speed if i % 2 == 0 else -params.cruise_speed
        if i > 0:
            phases.append((params.dwell, 0.0))  # at rest between passes
        phases += [
            (params.accel_time, c),  # 0 s long: ref_t jumps to cruise_speed
            (cruise_end - params.accel_time, 0.0),  # 0 s long for a triangular profile
            (params.decel_time, -c),  # 0 s long: ref_t drops to 0 (the rest segment's)
        ]
    t, v, s = params.start_time - REST_SHOWN, 0.0, float(start_tangential_position)
    breaks, segments = [t], []
    for duration, change in phases:
        if duration <= 0.0:
            v += change
            continue
        a = change / duration
        segments.append((v, a, s))
        t, s, v = t + duration, s + v * duration + 0.5 * a * duration**2, v + a * duration
        breaks.append(t)
    # At rest after the move, exactly at the end of the distance (back at the start
    # after an even number of passes).
    end = params.distance if params.passes % 2 == 1 else 0.0
    segments.append((0.0, 0.0, float(start_tangential_position) + end))
    breaks.append(t + REST_SHOWN)
    return breaks, segments


def _tangential_rows(motion: list[tuple[float, float, float]]) -> list[list[list[Polynomial]]]:
    """(ref_t, s_ref) of each segment of _motion: the rest after the move constants."""
    rows = [[[Polynomial([v, a])], [Polynomial([s, v, a / 2])]] for v, a, s in motion[:-1]]
    v, _, s = motion[-1]
    return [*rows, [[Polynomial([v])], [Polynomial([s])]]]


def reference_trajectory(
    params: ReferenceParameters, start_tangential_position: float = 0.0
) -> PiecewisePolynomial:
    """(ref_n [N], ref_t [m/s], s_ref [m]) as one piecewise polynomial of time, for
    force_profile None (with a profile, see force_trajectory and tangential_trajectory).

    Each phase of the move has a constant acceleration a from its start speed v and
    position s, so in it ref_t = v + a·τ and s_ref = s + v·τ + a·τ²/2 exactly (τ the
    time into the phase); ref_n is 0 before start_time and normal_force from it on.
    s_ref starts at start_tangential_position. Before the first break and after the last
    Drake holds the end values (it clamps the time), so a rest phase on each side is
    enough for all time.
    """
    if params.force_profile is not None:
        raise ValueError(
            f"reference_trajectory: force_profile = {params.force_profile!r} has break "
            "points of its own; use force_trajectory and tangential_trajectory"
        )
    breaks, motion = _motion(params, start_tangential_position)
    F = params.normal_force
    segments = [
        np.array([[Polynomial([0.0 if i == 0 else F])], *rows])  # 0 in the rest before
        for i, rows in enumerate(_tangential_rows(motion))
    ]
    return PiecewisePolynomial(segments, breaks)


def tangential_trajectory(
    params: ReferenceParameters, start_tangential_position: float = 0.0
) -> PiecewisePolynomial:
    """(ref_t [m/s], s_ref [m]) as one piecewise polynomial of time: the last two rows
    of reference_trajectory, whatever force_profile is."""
    breaks, motion = _motion(params, start_tangential_position)
    return PiecewisePolynomial([np.array(rows) for rows in _tangential_rows(motion)], breaks)


def _constant(value: float) -> np.ndarray:
    return np.array([[Polynomial([value])]])


def _linear_pieces(profile: ForceStep | ForceRamp, F: float) -> list[tuple[float, float, float]]:
    """(from [s], ref_n there [N], slope [N/s]) of each piece, the first from −∞."""
    if isinstance(profile, ForceStep):
        return [(-math.inf, F, 0.0), (profile.time, profile.value, 0.0)]
    slope = (profile.value - F) / profile.duration
    end = profile.start + profile.duration
    return [(-math.inf, F, 0.0), (profile.start, F, slope), (end, profile.value, 0.0)]


def sine_interpolation_error_bound(profile: ForceSine, spacing: float = SINE_KNOT_SPACING):
    """|ref_n − the exact sine| [N] at most, between the knots of force_trajectory.

    A cubic Hermite interpolant of f on knots h apart errs by at most
    h⁴/384·max|f⁗| (the remainder f⁗(ξ)/4!·(t − a)²(t − b)², largest mid-way), and
    f⁗ of A·sin(ωt) is at most A·ω⁴, ω = 2π·frequency: the bound is A·(2πf)⁴h⁴/384.
    For 2 N at 1 Hz on 2 ms knots it is 2·(2π)⁴·(0.002)⁴/384 = 1.3e-10 N (1.3e-6 N at
    10 Hz, 8.1e-4 N at 50 Hz: it grows as frequency⁴); at the knots the values are exact
    (rounding aside).
    """
    omega = 2.0 * math.pi * profile.frequency
    return profile.amplitude * omega**4 * spacing**4 / 384.0


def force_trajectory(params: ReferenceParameters, until: float | None = None):
    """ref_n [N] as a 1-row piecewise polynomial of time: 0 before start_time, then
    normal_force, or the force_profile from it.

    Step and ramp are exact (pieces of order 0 and 1). The sine is not a polynomial: it
    is a cubic Hermite interpolant (PiecewisePolynomial.CubicHermite) of the exact values
    and derivatives on knots at most SINE_KNOT_SPACING = 2 ms apart from the sine's start
    (or start_time, if later) to `until` [s], by default SINE_HORIZON = 60 s past that
    start (30 000 knots, built in ~30 ms); its error is sine_interpolation_error_bound
    (1.3e-10 N for 2 N at 1 Hz). After the last break Drake holds the last value (it
    clamps the time), so pass `until` >= the run's end for a sine.
    """
    params.validate()
    profile, F, start = params.force_profile, params.normal_force, params.start_time
    breaks, segments = [start - REST_SHOWN], [_constant(0.0)]
    if not isinstance(profile, ForceSine):
        pieces = [(-math.inf, F, 0.0)] if profile is None else _linear_pieces(profile, F)
        # The piece in force at start_time, from start_time, then the pieces after it.
        now = max(k for k, (begin, _, _) in enumerate(pieces) if begin <= start)
        begin, value, slope = pieces[now]
        current = (start, value + slope * (start - begin) if slope else value, slope)
        for begin, value, slope in [current, *pieces[now + 1 :]]:
            if begin <= breaks[-1]:  # a ramp too short to move the time: the later piece
                breaks.pop()
                segments.pop()
            breaks.append(begin)
            segments.append(np.array([[Polynomial([value, slope] if slope else [value])]]))
        breaks.append(breaks[-1] + REST_SHOWN)  # the last piece is constant
        return PiecewisePolynomial(segments, breaks)
    A, omega = profile.amplitude, 2.0 * math.pi * profile.frequency
    begin = max(profile.start, start)
    if profile.start > start:  # normal_force until the sine starts
        breaks.append(start)
        segments.append(_constant(F))
    end = begin + SINE_HORIZON if until is None else float(until)
    if not math.isfinite(end):
        raise ValueError(f"force_trajectory: until = {until!r}: must be a finite number")
    span = max(end - begin, SINE_KNOT_SPACING)  # at least one knot interval
    knots = np.linspace(begin, begin + span, math.ceil(span / SINE_KNOT_SPACING - 1e-9) + 1)
    phase = omega * (knots - profile.start)
    values, slopes = F + A * np.sin(phase), A * omega * np.cos(phase)
    sine = PiecewisePolynomial.CubicHermite(knots, values.reshape(1, -1), slopes.reshape(1, -1))
    trajectory = PiecewisePolynomial(segments, [*breaks, begin])
    trajectory.ConcatenateInTime(sine)
    return trajectory


class ContactReferences(Diagram):
    """Time-only references for the hybrid controller (thesis section 3.2).

    .. pydrake_system::
        name: ContactReferences
        output_ports:
        - references

    references is (ref_n [N], ref_t [m/s], s_ref [m]): the normal force reference (0
    before start_time), the tangential velocity reference, and start_tangential_position
    plus the distance reference, a coordinate along the wall tangent t (the value of t·p
    at the tool tip p). With force_profile None it is a TrajectorySource of
    `reference_trajectory`; with a profile, TrajectorySources of `force_trajectory`
    (`until` passed on: where a sine's knots end) and `tangential_trajectory` joined by a
    Multiplexer([1, 2]). Either way it depends on time only and has no direct feedthrough.
    """

    def __init__(
        self,
        *,
        params: ReferenceParameters,
        start_tangential_position: float,
        until: float | None = None,
    ):
        super().__init__()
        builder = DiagramBuilder()
        if params.force_profile is None:  # the thesis's: one trajectory, as it always was
            source = builder.AddNamedSystem(
                "trajectory",
                TrajectorySource(reference_trajectory(params, start_tangential_position)),
            )
            builder.ExportOutput(source.get_output_port(), "references")
        else:
            force = builder.AddNamedSystem(
                "force", TrajectorySource(force_trajectory(params, until))
            )
            motion = builder.AddNamedSystem(
                "motion",
                TrajectorySource(tangential_trajectory(params, start_tangential_position)),
            )
            mux = builder.AddNamedSystem("multiplexer", Multiplexer([1, 2]))
            builder.Connect(force.get_output_port(), mux.get_input_port(0))
            builder.Connect(motion.get_output_port(), mux.get_input_port(1))
            builder.ExportOutput(mux.get_output_port(0), "references")
        builder.BuildInto(self)


def pass_windows(params: ReferenceParameters) -> list[tuple[float, float]]:
    """Each pass's cruise at constant speed, (start, end) [s]: pass i's ramps excluded,
    so that an error per pass compares like with like (docs/model.md §16.5)."""
    cruise_end, move_end = _phases(params)
    period = move_end + params.dwell
    return [
        (
            params.start_time + i * period + params.accel_time,
            params.start_time + i * period + cruise_end,
        )
        for i in range(params.passes)
    ]
