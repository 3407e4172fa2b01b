"""The loop's models against their closed forms (docs/model.md §21)."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    AffineSystem,
    ConstantVectorSource,
    Integrator,
    LogVectorOutput,
    Multiplexer,
    ZeroOrderHold,
)

from contour_tracking.systems.loop import (
    Actuator,
    LoopParameters,
    MeasuredState,
    computation_delay,
    filter_coefficient,
    sensor_hold,
)
from contour_tracking.systems.parameter_checks import ParameterError

T = 0.002  # s, the thesis's controller period


def held_sample_index(builder):
    """A held command like a controller's: over [t_k, t_{k+1}) it shows k (−1 before
    t_0's update), updated every T."""
    no_input = np.zeros((1, 0))
    return builder.AddSystem(AffineSystem([[1.0]], no_input, [1.0], [[1.0]], no_input, [-1.0], T))


def ramp(builder, slopes):
    """(slopes · t) from integrators of constants: continuous, no feedthrough."""
    rate = builder.AddSystem(ConstantVectorSource(np.asarray(slopes, dtype=float)))
    clock = builder.AddSystem(Integrator(len(slopes)))
    builder.Connect(rate.get_output_port(), clock.get_input_port())
    return clock


@pytest.mark.parametrize("d", [1, 2, 3])
def test_a_held_command_appears_exactly_d_samples_later(d):
    builder = DiagramBuilder()
    command = held_sample_index(builder)
    both = builder.AddSystem(Multiplexer([1, 1]))  # the delay takes the 2 torques
    builder.Connect(command.get_output_port(), both.get_input_port(0))
    builder.Connect(command.get_output_port(), both.get_input_port(1))
    delay = builder.AddSystem(computation_delay(T, d, feeds_through=False))
    builder.Connect(both.get_output_port(), delay.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = delay.GetMyContextFromRoot(simulator.get_context())
    for k in range(12):
        simulator.AdvanceTo((k + 0.5) * T)  # inside [t_k, t_k+1)
        applied = delay.get_output_port().Eval(context)
        expected = k - d if k >= d else (-1.0 if k == d - 1 else 0.0)  # the initial −1
        np.testing.assert_array_equal(applied, [expected, expected])


def test_a_fed_through_command_appears_exactly_d_samples_later():
    d = 2
    builder = DiagramBuilder()
    clock = ramp(builder, [1.0, 1.0])  # the command at t is t: it feeds through
    delay = builder.AddSystem(computation_delay(T, d, feeds_through=True))
    builder.Connect(clock.get_output_port(), delay.get_input_port())
    simulator = Simulator(builder.Build())
    context = delay.GetMyContextFromRoot(simulator.get_context())
    for k in range(d, 10):
        simulator.AdvanceTo((k + 0.5) * T)
        np.testing.assert_allclose(delay.get_output_port().Eval(context), (k - d) * T, atol=1e-12)


@pytest.mark.parametrize("bandwidth", [20.0, 200.0])
def test_the_actuator_step_reaches_63_percent_at_one_over_two_pi_fc(bandwidth):
    builder = DiagramBuilder()
    step = builder.AddSystem(ConstantVectorSource([10.0, -5.0]))
    actuator = builder.AddSystem(Actuator(bandwidth=bandwidth, limits=(200.0, 40.0)))
    builder.Connect(step.get_output_port(), actuator.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    tau_c = 1.0 / (2.0 * math.pi * bandwidth)
    simulator.AdvanceTo(tau_c)
    context = actuator.GetMyContextFromRoot(simulator.get_context())
    applied = actuator.get_output_port().Eval(context)
    np.testing.assert_allclose(applied, (1.0 - math.exp(-1.0)) * np.array([10.0, -5.0]), rtol=1e-6)


def test_the_actuator_follows_the_clamped_command():
    builder = DiagramBuilder()
    step = builder.AddSystem(ConstantVectorSource([500.0, -90.0]))
    actuator = builder.AddSystem(Actuator(bandwidth=50.0, limits=(200.0, 40.0)))
    builder.Connect(step.get_output_port(), actuator.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(1.0)  # 314 time constants: settled
    context = actuator.GetMyContextFromRoot(simulator.get_context())
    np.testing.assert_allclose(actuator.get_output_port().Eval(context), [200.0, -40.0])


@pytest.mark.parametrize("counts", [2**12, 2**14, 1000])
def test_quantised_angles_are_multiples_of_two_pi_over_n(counts):
    params = LoopParameters(encoder_counts=counts)
    measured = MeasuredState(params=params, period=T, q0=[0.0, 0.0])
    context = measured.CreateDefaultContext()
    step = 2.0 * math.pi / counts
    rng = np.random.default_rng(0)
    for q in rng.uniform(-4.0, 4.0, size=(200, 2)):
        state = [*q, 0.3, -0.7]
        measured.get_input_port().FixValue(context, state)
        out = measured.get_output_port().Eval(context)
        counts_read = out[:2] / step
        np.testing.assert_allclose(counts_read, np.round(counts_read), atol=1e-6)
        assert np.all(np.abs(out[:2] - q) <= step / 2 + 1e-12)
        np.testing.assert_array_equal(out[2:], [0.3, -0.7])  # the exact q̇ passes


def velocity_estimate_log(slopes, counts, cutoff, accelerating=False, q0=(0.3, -1.2)):
    """The MeasuredState's output sampled at the controller's instants (what the
    controller reads) for q = q0 + slope·t, or q0 + slope·t²/2 when accelerating."""
    builder = DiagramBuilder()
    if accelerating:
        speed = ramp(builder, slopes)
        angle = builder.AddSystem(Integrator(2))
        builder.Connect(speed.get_output_port(), angle.get_input_port())
    else:
        speed = builder.AddSystem(ConstantVectorSource(np.asarray(slopes, dtype=float)))
        angle = ramp(builder, slopes)
    state = builder.AddSystem(Multiplexer([2, 2]))
    builder.Connect(angle.get_output_port(), state.get_input_port(0))
    builder.Connect(speed.get_output_port(), state.get_input_port(1))
    params = LoopParameters(encoder_counts=counts, velocity_cutoff=cutoff)
    measured = builder.AddSystem(MeasuredState(params=params, period=T, q0=q0))
    builder.Connect(state.get_output_port(), measured.get_input_port())
    sampled = builder.AddSystem(ZeroOrderHold(T, 4))  # reads at t_k, as a controller
    builder.Connect(measured.get_output_port(), sampled.get_input_port())
    logger = LogVectorOutput(sampled.get_output_port(), builder, T)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    angle.set_integral_value(angle.GetMyMutableContextFromRoot(context), np.asarray(q0))
    simulator.AdvanceTo(0.4)
    data = logger.FindLog(context).data()
    # The publish at t_{k+1} shows what the hold took at t_k: row k = sample k.
    return data[:, 1:]


def test_the_velocity_estimate_of_a_ramp_converges_with_the_filters_lag():
    speeds, cutoff = np.array([0.5, -1.5]), 30.0
    estimate = velocity_estimate_log(speeds, counts=0, cutoff=cutoff)[2:]
    a = filter_coefficient(cutoff, T)
    k = np.arange(estimate.shape[1])
    # Sample 0 differences q_0 − q0 = 0; from sample 1 on the difference is the speed,
    # and the low-pass approaches it as 1 − (1 − α)^k.
    expected = speeds[:, None] * np.where(k >= 1, 1.0 - (1.0 - a) ** k, 0.0)
    np.testing.assert_allclose(estimate, expected, atol=1e-9)
    np.testing.assert_allclose(estimate[:, -1], speeds, rtol=1e-6)  # 0.4 s ≫ 1/(2π f_v)


def test_the_velocity_estimate_of_an_accelerating_arm_lags_by_half_a_sample_and_the_filter():
    accelerations, cutoff = np.array([2.0, -3.0]), 50.0
    estimate = velocity_estimate_log(accelerations, counts=0, cutoff=cutoff, accelerating=True)
    a = filter_coefficient(cutoff, T)
    t = np.arange(estimate.shape[1]) * T
    lag = T / 2 + T * (1.0 - a) / a  # the backward difference's, then the low-pass's
    np.testing.assert_allclose(
        estimate[2:, -1], accelerations * (t[-1] - lag), rtol=1e-6
    )  # steady state
    np.testing.assert_allclose(estimate[:2, -1], accelerations * t[-1] ** 2 / 2 + [0.3, -1.2])


def test_the_velocity_estimate_of_quantised_angles_converges_to_the_speed():
    speeds, counts = np.array([0.5, -1.5]), 2**14
    estimate = velocity_estimate_log(speeds, counts=counts, cutoff=20.0)
    step = 2.0 * math.pi / counts
    q = estimate[:2]
    np.testing.assert_allclose(q / step, np.round(q / step), atol=1e-6)
    # The counts' differences average to the speed; the low-pass leaves a ripple of at
    # most one count per sample times α.
    a = filter_coefficient(20.0, T)
    np.testing.assert_allclose(estimate[2:, -50:].mean(axis=1), speeds, rtol=0.02)
    assert np.all(np.abs(estimate[2:, -50:] - speeds[:, None]) <= a * step / T + 1e-9)


def test_a_slow_sensor_is_read_at_its_latest_sample_before_the_controllers_instant():
    M = 3
    builder = DiagramBuilder()
    clock = ramp(builder, [1.0, 2.0])  # the force at t: (t, 2t)
    hold = builder.AddSystem(sensor_hold(M * T))
    builder.Connect(clock.get_output_port(), hold.get_input_port())
    sampled = builder.AddSystem(ZeroOrderHold(T, 2))  # the controller's reading at t_k
    builder.Connect(hold.get_output_port(), sampled.get_input_port())
    logger = LogVectorOutput(sampled.get_output_port(), builder, T)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(40 * T)
    read = logger.FindLog(simulator.get_context()).data()[:, 1:]  # row k = sample k
    k = np.arange(1, read.shape[1])
    expected = M * T * ((k - 1) // M)
    np.testing.assert_allclose(read[0, 1:], expected, atol=1e-12)
    np.testing.assert_allclose(read[1, 1:], 2 * expected, atol=1e-12)
    assert read[0, 0] == 0.0


@pytest.mark.parametrize(
    "field, value, words",
    [
        ("delay_samples", -1, "loop.delay_samples = -1: must be in [0, 100] samples"),
        ("actuator_bandwidth", -5.0, "loop.actuator_bandwidth = -5.0: must be in [0, 10000]"),
        ("encoder_counts", 2, "loop.encoder_counts = 2: must be 0 (exact) or in [4, 2^32]"),
        ("velocity_cutoff", float("nan"), "loop.velocity_cutoff = nan: must be a finite"),
        ("force_sensor_period", -0.1, "loop.force_sensor_period = -0.1: must be >= 0 s"),
    ],
)
def test_each_field_out_of_range_is_named(field, value, words):
    errors = LoopParameters(**{field: value}).errors("loop")
    assert len(errors) == 1 and isinstance(errors[0], ParameterError)
    assert str(errors[0]).startswith(words)


def test_the_cutoff_and_the_sensor_period_are_checked_against_the_controller_period():
    errors = LoopParameters(velocity_cutoff=300.0, force_sensor_period=0.005).period_errors(
        "loop", T
    )
    assert [str(e).split(":")[0] for e in errors] == [
        "loop.velocity_cutoff = 300.0",
        "loop.force_sensor_period = 0.005",
    ]
    assert "250" in str(errors[0]) and "whole multiple" in str(errors[1])
    assert (
        LoopParameters(velocity_cutoff=250.0, force_sensor_period=0.006).period_errors("loop", T)
        == []
    )
