"""ContactReferences and the trapezoidal profile, against hand-computed values."""

import numpy as np
import pytest

from systems.references import ContactReferences, ReferenceParameters, reference_trajectory

DEFAULTS = ReferenceParameters()  # 10 N, 1 cm/s cruise, 1 s ramps, 5 cm, start at 0 s


def tangential_velocity_reference(t, p):
    return reference_trajectory(p).value(t)[1, 0]


def tangential_distance_reference(t, p):
    return reference_trajectory(p).value(t)[2, 0]


@pytest.mark.parametrize(
    "t, velocity, distance",
    [
        # Ramp up: v = 0.01·t, s = 0.01·t²/2.
        (0.5, 0.005, 0.01 * 0.5**2 / 2),  # s, m/s, m
        # Cruise from 1 s to 5 s: s = 0.005 m from the ramp + 0.01·(t − 1).
        (3.0, 0.01, 0.005 + 0.01 * 2.0),
        # Ramp down from 5 s to 6 s: s = 0.05 − 0.01·(6 − t)²/2.
        (5.5, 0.005, 0.05 - 0.01 * 0.5**2 / 2),
        # At and after the end (6 s): at rest, the whole 5 cm covered.
        (6.0, 0.0, 0.05),
        (8.0, 0.0, 0.05),
        # Before the start.
        (-1.0, 0.0, 0.0),
    ],
)
def test_default_profile_by_hand(t, velocity, distance):
    assert tangential_velocity_reference(t, DEFAULTS) == pytest.approx(velocity, abs=1e-15)
    assert tangential_distance_reference(t, DEFAULTS) == pytest.approx(distance, abs=1e-15)


def test_start_time_delays_the_profile():
    p = ReferenceParameters(start_time=2.0)  # s
    assert tangential_velocity_reference(1.9, p) == 0.0
    assert tangential_distance_reference(1.9, p) == 0.0
    # 0.5 s into the ramp: v = 0.005 m/s, s = 0.01·0.5²/2 m.
    assert tangential_velocity_reference(2.5, p) == pytest.approx(0.005)
    assert tangential_distance_reference(2.5, p) == pytest.approx(0.00125)
    # The move ends 6 s after it starts.
    assert tangential_velocity_reference(8.0, p) == 0.0
    assert tangential_distance_reference(8.0, p) == pytest.approx(0.05)
    assert tangential_velocity_reference(7.9, p) > 0.0


def test_asymmetric_profile_covers_distance_and_integrates_velocity():
    # Ramps cover 0.02·2/2 = 0.02 m and 0.02·0.5/2 = 0.005 m, leaving 0.075 m of cruise
    # at 0.02 m/s = 3.75 s, so the move ends at 2 + 3.75 + 0.5 = 6.25 s after the start.
    p = ReferenceParameters(
        cruise_speed=0.02, accel_time=2.0, decel_time=0.5, distance=0.1, start_time=0.5
    )
    end = 0.5 + 6.25  # s
    assert tangential_velocity_reference(end - 1e-6, p) > 0.0
    assert tangential_velocity_reference(end, p) == 0.0
    assert tangential_distance_reference(end, p) == pytest.approx(0.1)
    # The distance reference is the integral of the velocity reference (trapezoid rule).
    trajectory = reference_trajectory(p)
    times = np.linspace(0.0, 8.0, 80001)
    velocities = np.array([trajectory.value(t)[1, 0] for t in times])
    integral = np.concatenate(([0.0], np.cumsum(0.5 * (velocities[1:] + velocities[:-1]))))
    integral *= times[1] - times[0]
    distances = np.array([trajectory.value(t)[2, 0] for t in times])
    np.testing.assert_allclose(distances, integral, atol=1e-8)


def test_total_distance_equals_parameter():
    for distance in (0.05, 0.2):  # m
        p = ReferenceParameters(distance=distance)
        assert tangential_distance_reference(1e3, p) == pytest.approx(distance)


def test_triangular_profile_is_allowed():
    # Ramps exactly cover the distance: 0.01·(5 + 5)/2 = 0.05 m, peak at 5 s.
    p = ReferenceParameters(accel_time=5.0, decel_time=5.0)
    assert tangential_velocity_reference(5.0, p) == pytest.approx(0.01)
    assert tangential_distance_reference(10.0, p) == pytest.approx(0.05)


def test_ramps_that_do_not_fit_raise():
    # 0.01·(5 + 6)/2 = 0.055 m of ramps > 0.05 m.
    p = ReferenceParameters(accel_time=5.0, decel_time=6.0)
    too_short = r"^ReferenceParameters\.distance = 0\.05: must be >= 0\.055 m"
    with pytest.raises(ValueError, match=too_short) as info:
        reference_trajectory(p)
    assert "accel_time" in str(info.value) and "decel_time" in str(info.value)
    with pytest.raises(ValueError, match="distance"):
        ContactReferences(params=p, start_tangential_position=0.0)


@pytest.mark.parametrize("field", ["cruise_speed", "accel_time", "decel_time", "distance"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_values_raise(field, value):
    p = ReferenceParameters(**{field: value})
    message = rf"^ReferenceParameters\.{field} = {value}: must be > 0 "
    with pytest.raises(ValueError, match=message):
        reference_trajectory(p)
    with pytest.raises(ValueError, match=message):
        ContactReferences(params=p, start_tangential_position=0.0)


def _references(system, context):
    return system.GetOutputPort("references").Eval(context)


def test_system_outputs_follow_time():
    start = 0.3  # m, t·p of the tool tip when the move starts
    system = ContactReferences(params=DEFAULTS, start_tangential_position=start)
    context = system.CreateDefaultContext()
    context.SetTime(3.0)  # s, cruising: 10 N, 1 cm/s, 0.005 m of ramp + 2 s of cruise
    np.testing.assert_allclose(_references(system, context), [10.0, 0.01, start + 0.025])
    # A new time must reach the output (its cache depends on time).
    context.SetTime(10.0)  # s, after the move
    np.testing.assert_allclose(_references(system, context), [10.0, 0.0, start + 0.05])
    assert _references(system, context)[1] == 0.0  # exactly at rest


def test_force_reference_starts_at_start_time():
    p = ReferenceParameters(normal_force=7.0, start_time=1.0)  # N, s
    system = ContactReferences(params=p, start_tangential_position=0.0)
    context = system.CreateDefaultContext()
    context.SetTime(0.5)
    assert _references(system, context)[0] == 0.0
    context.SetTime(1.0)
    assert _references(system, context)[0] == pytest.approx(7.0)


def test_no_inputs_and_no_direct_feedthrough():
    system = ContactReferences(params=DEFAULTS, start_tangential_position=0.0)
    assert system.num_input_ports() == 0
    assert system.num_output_ports() == 1
    assert not system.HasAnyDirectFeedthrough()
