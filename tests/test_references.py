"""ContactReferences, the trapezoidal profile and the force profiles, against
hand-computed values."""

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.scenario import (
    ScenarioError,
    load_scenario,
    scenario_from_yaml,
    scenario_to_yaml,
)
from contour_tracking.systems.references import (
    ContactReferences,
    ForceRamp,
    ForceSine,
    ForceStep,
    ReferenceParameters,
    force_trajectory,
    reference_trajectory,
    sine_interpolation_error_bound,
    tangential_trajectory,
)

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


@pytest.mark.parametrize("field", ["cruise_speed", "distance"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_values_raise(field, value):
    p = ReferenceParameters(**{field: value})
    message = rf"^ReferenceParameters\.{field} = {value}: must be > 0 "
    with pytest.raises(ValueError, match=message):
        reference_trajectory(p)
    with pytest.raises(ValueError, match=message):
        ContactReferences(params=p, start_tangential_position=0.0)


@pytest.mark.parametrize("field", ["accel_time", "decel_time"])
@pytest.mark.parametrize("value", [-1.0, -1e-12, np.nan])
def test_negative_ramp_times_raise(field, value):  # 0 s is a jump (below)
    p = ReferenceParameters(**{field: value})
    allowed = "a finite number" if np.isnan(value) else ">= 0 s"
    message = rf"^ReferenceParameters\.{field} = {value}: must be {allowed}"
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


# --- The normal-force profiles and the 0-s ramps, against closed forms -------------------


def trapezoid(t, p, s0=0.0):
    """(ref_n, ref_t, s_ref) of ReferenceParameters p with no force_profile, by hand."""
    c, ta, td, d = p.cruise_speed, p.accel_time, p.decel_time, p.distance
    tau = t - p.start_time
    cruise_end = ta + (d - c * (ta + td) / 2) / c
    move_end = cruise_end + td
    if tau < 0:
        return 0.0, 0.0, s0
    if tau < ta:
        return p.normal_force, c * tau / ta, s0 + c * tau**2 / (2 * ta)
    if tau < cruise_end:
        return p.normal_force, c, s0 + c * ta / 2 + c * (tau - ta)
    if tau < move_end:
        left = move_end - tau
        return p.normal_force, c * left / td, s0 + d - c * left**2 / (2 * td)
    return p.normal_force, 0.0, s0 + d


TRAPEZOIDS = [
    DEFAULTS,
    ReferenceParameters(normal_force=7.0, start_time=1.0),
    ReferenceParameters(
        cruise_speed=0.02, accel_time=2.0, decel_time=0.5, distance=0.1, start_time=0.5
    ),
    ReferenceParameters(accel_time=5.0, decel_time=5.0),  # triangular
    ReferenceParameters(
        normal_force=3.3, cruise_speed=0.013, accel_time=0.71, decel_time=1.3, distance=0.083
    ),
]


@pytest.mark.parametrize("p", TRAPEZOIDS)
def test_no_force_profile_is_the_constant_force_and_the_trapezoid(p):
    s0 = 0.3  # m
    trajectory = reference_trajectory(p, s0)
    system = ContactReferences(params=p, start_tangential_position=s0)
    context = system.CreateDefaultContext()
    for t in np.linspace(p.start_time - 2.0, p.start_time + 14.0, 3001):
        want = trapezoid(t, p, s0)
        np.testing.assert_allclose(trajectory.value(t)[:, 0], want, rtol=0, atol=1e-15)
        context.SetTime(t)
        np.testing.assert_allclose(_references(system, context), want, rtol=0, atol=1e-15)


def test_no_force_profile_keeps_the_one_trajectory_source():
    system = ContactReferences(params=DEFAULTS, start_tangential_position=0.0)
    assert [s.get_name() for s in system.GetSystems()] == ["trajectory"]
    with pytest.raises(ValueError, match="force_trajectory and tangential_trajectory"):
        reference_trajectory(ReferenceParameters(force_profile=ForceStep()))


def step(t, F, start, time, value):
    return 0.0 if t < start else (F if t < time else value)


def ramp(t, F, start, ramp_start, duration, value):
    if t < start:
        return 0.0
    if t < ramp_start:
        return F
    if t < ramp_start + duration:
        return F + (value - F) * (t - ramp_start) / duration
    return value


def sine(t, F, start, amplitude, frequency, sine_start):
    if t < start:
        return 0.0
    if t < sine_start:
        return F
    return F + amplitude * np.sin(2 * np.pi * frequency * (t - sine_start))


TIMES = np.linspace(-2.0, 12.0, 2801)  # s, 5 ms apart: off the sine's 2 ms knots too


@pytest.mark.parametrize(
    "start, time, value",
    [(0.5, 4.0, 15.0), (0.5, 3.0, 0.0), (2.0, 1.0, 6.0), (2.0, 2.0, 6.0)],  # s, s, N
)
def test_force_step(start, time, value):
    p = ReferenceParameters(
        normal_force=8.0, start_time=start, force_profile=ForceStep(time=time, value=value)
    )
    trajectory = force_trajectory(p)
    for t in [*TIMES, start, time, time - 1e-9]:
        assert trajectory.value(t)[0, 0] == step(t, 8.0, start, time, value), t


@pytest.mark.parametrize(
    "start, ramp_start, duration, value",
    [(0.0, 4.0, 1.0, 15.0), (0.0, 2.0, 3.0, 2.0), (3.0, 2.0, 2.0, 16.0), (5.0, 1.0, 1.0, 4.0)],
)
def test_force_ramp(start, ramp_start, duration, value):
    p = ReferenceParameters(
        start_time=start,
        force_profile=ForceRamp(start=ramp_start, duration=duration, value=value),
    )
    trajectory = force_trajectory(p)
    for t in [*TIMES, start, ramp_start, ramp_start + duration]:
        want = ramp(t, 10.0, start, ramp_start, duration, value)
        assert trajectory.value(t)[0, 0] == pytest.approx(want, abs=1e-13), t
    # Exact before and after the ramp.
    if ramp_start > start:
        assert trajectory.value(ramp_start - 1e-9)[0, 0] == 10.0
    assert trajectory.value(start - 1e-9)[0, 0] == 0.0
    assert trajectory.value(max(start, ramp_start + duration) + 1e-9)[0, 0] == value


def test_sine_bound_is_tiny_for_the_default_like_case():
    bound = 2.0 * (2 * np.pi * 1.0) ** 4 * 0.002**4 / 384  # N: A·(2πf)⁴h⁴/384
    assert sine_interpolation_error_bound(ForceSine(amplitude=2.0, frequency=1.0)) == (
        pytest.approx(bound, rel=1e-12)
    )
    assert bound < 1e-9


@pytest.mark.parametrize(
    "start, amplitude, frequency, sine_start",
    [(0.0, 2.0, 1.0, 0.0), (0.5, 3.0, 2.5, 1.3), (2.0, 10.0, 5.0, 1.0)],  # s, N, Hz, s
)
def test_force_sine_within_its_bound(start, amplitude, frequency, sine_start):
    profile = ForceSine(amplitude=amplitude, frequency=frequency, start=sine_start)
    p = ReferenceParameters(start_time=start, force_profile=profile)
    trajectory = force_trajectory(p)
    # The bound by hand, A·(2πf)⁴h⁴/384 with h = 2 ms, plus rounding.
    bound = amplitude * (2 * np.pi * frequency) ** 4 * 0.002**4 / 384 + 1e-13
    begin = max(start, sine_start)
    midpoints = begin + 0.001 + 0.002 * np.arange(5000)  # s, mid-way between knots
    errors = [
        abs(trajectory.value(t)[0, 0] - sine(t, 10.0, start, amplitude, frequency, sine_start))
        for t in [*TIMES, *midpoints]
    ]
    assert max(errors) <= bound
    # Mid-way the error comes close to the bound: knots 4 ms apart would err 16 times more.
    assert max(errors) > 0.5 * (bound - 1e-13)
    # Exact at a knot, and normal_force before the sine (0 before start_time).
    knot = begin + 0.002 * 123
    want = sine(knot, 10.0, start, amplitude, frequency, sine_start)
    assert trajectory.value(knot)[0, 0] == pytest.approx(want, abs=1e-13)
    assert trajectory.value(start - 1e-9)[0, 0] == 0.0
    if sine_start > start:
        assert trajectory.value(sine_start - 1e-9)[0, 0] == 10.0


def test_force_sine_runs_until_the_given_time_then_holds():
    p = ReferenceParameters(force_profile=ForceSine(amplitude=2.0, frequency=1.0))
    assert force_trajectory(p).end_time() == pytest.approx(60.0)  # 60 s past the start
    trajectory = force_trajectory(p, until=5.1)
    assert trajectory.end_time() == pytest.approx(5.1)
    held = 10.0 + 2.0 * np.sin(2 * np.pi * 5.1)  # N, the value at `until`
    assert trajectory.value(5.35)[0, 0] == pytest.approx(held, abs=1e-9)
    system = ContactReferences(params=p, start_tangential_position=0.0, until=5.1)
    context = system.CreateDefaultContext()
    context.SetTime(5.35)
    assert _references(system, context)[0] == pytest.approx(held, abs=1e-9)


PROFILES = [
    (ForceStep(time=4.0, value=15.0), lambda t: step(t, 10.0, 0.5, 4.0, 15.0)),
    (ForceRamp(start=4.0, duration=2.0, value=4.0), lambda t: ramp(t, 10.0, 0.5, 4.0, 2.0, 4.0)),
    (ForceSine(amplitude=2.0, frequency=1.0, start=2.0), lambda t: sine(t, 10, 0.5, 2, 1, 2)),
]


@pytest.mark.parametrize("profile, force", PROFILES, ids=["step", "ramp", "sine"])
def test_system_outputs_with_a_force_profile(profile, force):
    start = 0.3  # m
    p = ReferenceParameters(start_time=0.5, force_profile=profile)  # the move: 0.5 s to 6.5 s
    system = ContactReferences(params=p, start_tangential_position=start)
    assert system.num_input_ports() == 0 and system.num_output_ports() == 1
    assert not system.HasAnyDirectFeedthrough()
    context = system.CreateDefaultContext()
    for t in (0.0, 0.5, 1.0, 2.25, 3.5, 4.0, 4.9, 5.0, 5.75, 6.5, 9.0, 20.0):  # s
        context.SetTime(t)
        _, velocity, distance = trapezoid(t, p, start)
        np.testing.assert_allclose(
            _references(system, context), [force(t), velocity, distance], rtol=0, atol=1e-12
        )


@pytest.mark.parametrize("start", [0.0, 0.5])  # s
def test_constant_speed_when_both_ramps_are_zero(start):
    s0 = 0.2  # m
    p = ReferenceParameters(accel_time=0.0, decel_time=0.0, start_time=start)
    trajectory = reference_trajectory(p, s0)
    system = ContactReferences(params=p, start_tangential_position=s0)
    context = system.CreateDefaultContext()
    end = start + 0.05 / 0.01  # s: 5 cm at 1 cm/s
    for t in np.linspace(start, end - 1e-6, 501):
        ref_n, ref_t, s_ref = trajectory.value(t)[:, 0]
        assert ref_n == 10.0
        assert ref_t == 0.01  # exactly cruise_speed from start_time on
        assert s_ref == pytest.approx(s0 + 0.01 * (t - start), abs=1e-15)
        context.SetTime(t)
        np.testing.assert_allclose(_references(system, context), [10.0, 0.01, s_ref], atol=0)
    assert trajectory.value(start - 1e-9)[1:, 0].tolist() == [0.0, s0]
    for t in (end, end + 3.0):
        assert trajectory.value(t)[1:, 0].tolist() == [0.0, s0 + 0.05]


@pytest.mark.parametrize("accel, decel", [(0.0, 1.0), (1.0, 0.0), (0.0, 5.0)])  # s
def test_one_zero_ramp(accel, decel):
    p = ReferenceParameters(accel_time=accel, decel_time=decel)
    trajectory = reference_trajectory(p)
    tangential = tangential_trajectory(p)
    for t in np.linspace(-1.0, 9.0, 2001):
        want = trapezoid(t, p)
        np.testing.assert_allclose(trajectory.value(t)[:, 0], want, rtol=0, atol=1e-15)
        np.testing.assert_allclose(tangential.value(t)[:, 0], want[1:], rtol=0, atol=1e-15)
    assert trajectory.value(1e3)[2, 0] == 0.05
    if accel == 0.0:
        assert trajectory.value(0.0)[1, 0] == 0.01  # the jump to cruise_speed


def test_zero_ramps_still_must_fit_the_distance():
    p = ReferenceParameters(accel_time=0.0, decel_time=12.0)  # 0.01·12/2 = 0.06 m > 0.05 m
    with pytest.raises(
        ValueError, match=r"^ReferenceParameters\.distance = 0\.05: must be >= 0\.06 m"
    ):
        reference_trajectory(p)


def messages(p):
    return [str(e) for e in p.errors("references")]


@pytest.mark.parametrize(
    "profile, message",
    [
        (ForceStep(time=np.nan), "references.force_profile.time = nan: must be a finite number"),
        (
            ForceStep(value=-1.0),
            "references.force_profile.value = -1.0: must be >= 0 N (the wall can only push)",
        ),
        (ForceRamp(start=np.inf), "references.force_profile.start = inf: must be a finite number"),
        (ForceRamp(duration=0.0), "references.force_profile.duration = 0.0: must be > 0 s"),
        (ForceRamp(duration=-1.0), "references.force_profile.duration = -1.0: must be > 0 s"),
        (
            ForceRamp(value=-2.0),
            "references.force_profile.value = -2.0: must be >= 0 N (the wall can only push)",
        ),
        (ForceSine(amplitude=-1.0), "references.force_profile.amplitude = -1.0: must be >= 0 N"),
        (ForceSine(frequency=0.0), "references.force_profile.frequency = 0.0: must be > 0 Hz"),
        (
            ForceSine(frequency=np.inf),
            "references.force_profile.frequency = inf: must be a finite number",
        ),
        (ForceSine(start=np.nan), "references.force_profile.start = nan: must be a finite number"),
        (
            ForceSine(amplitude=12.0),
            "references.force_profile.amplitude = 12.0: must be <= references.normal_force = "
            "10.0 N (the wall can only push: normal_force − amplitude must be >= 0)",
        ),
    ],
)
def test_profile_errors_name_the_field(profile, message):
    p = ReferenceParameters(force_profile=profile)
    assert messages(p) == [message]
    with pytest.raises(ValueError, match=r"^ReferenceParameters\.force_profile\."):
        ContactReferences(params=p, start_tangential_position=0.0)


def test_profile_errors_beside_the_others():
    p = ReferenceParameters(cruise_speed=0.0, force_profile=ForceStep(value=-1.0))
    assert [e.path for e in p.errors("references")] == [
        "references.cruise_speed",
        "references.force_profile.value",
    ]
    # The amplitude is checked against normal_force 3 N: 3 N is allowed, 3.5 N is not.
    assert messages(ReferenceParameters(normal_force=3.0, force_profile=ForceSine(3.0))) == []
    refused = messages(ReferenceParameters(normal_force=3.0, force_profile=ForceSine(3.5)))
    assert len(refused) == 1 and "must be <= references.normal_force = 3.0 N" in refused[0]
    # A normal_force out of range is the one error, not the amplitude against it too.
    pulling = ReferenceParameters(normal_force=-1.0, force_profile=ForceSine(2.0))
    assert [e.path for e in pulling.errors("references")] == ["references.normal_force"]
    for profile in (ForceStep(), ForceRamp(), ForceSine()):
        assert messages(ReferenceParameters(force_profile=profile)) == []


def test_profiles_load_from_tagged_yaml_and_round_trip():
    cases = {
        "!ForceStep {time: 4.0, value: 15.0}": ForceStep(time=4.0, value=15.0),
        "!ForceRamp {start: 1.0, duration: 2.0, value: 5.0}": ForceRamp(1.0, 2.0, 5.0),
        "!ForceSine {amplitude: 1.5, frequency: 2.0, start: 0.5}": ForceSine(1.5, 2.0, 0.5),
    }
    for text, profile in cases.items():
        scenario = scenario_from_yaml(f"references: {{force_profile: {text}}}")
        assert scenario.references.force_profile == profile
        again = scenario_from_yaml(scenario_to_yaml(scenario)).references.force_profile
        assert again == profile
        override = load_scenario("thesis_ch3", [f"references.force_profile={text}"])
        assert override.references.force_profile == profile
    assert load_scenario("thesis_ch3").references.force_profile is None
    with pytest.raises(ScenarioError, match=r"^references\.force_profile\.amplitude = 12\.0"):
        load_scenario("thesis_ch3", ["references.force_profile=!ForceSine {amplitude: 12.0}"])


def test_a_step_reaches_the_logged_force_reference():
    step_at = 0.02  # s
    overrides = [f"references.force_profile=!ForceStep {{time: {step_at}, value: 12.0}}"]
    logs = simulate(load_scenario("thesis_ch3", [*overrides, "duration=0.05"])).logs
    times, forces = np.asarray(logs["t"]), np.asarray(logs["F_ref"])
    assert (forces[times < step_at - 1e-9] == 10.0).all()
    assert (forces[times > step_at + 1e-9] == 12.0).all()
    assert (times < step_at - 1e-9).any() and (times > step_at + 1e-9).any()
