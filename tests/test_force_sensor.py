"""The force sensor (systems/force_sensor.py): ideal by default (nothing in the loop),
and each imperfection what it says: a bias added exactly, a first-order lag with its
time constant, seeded Gaussian noise with its standard deviation."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from contour_tracking.diagrams.build import build_diagram, simulate
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.systems.force_sensor import ForceSensor, ForceSensorParameters

SHORT = ["duration=1.5"]


def _logs(*overrides):
    return simulate(load_scenario("thesis_ch3", [*SHORT, *overrides])).logs


def test_the_ideal_sensor_reads_the_contact_force_and_adds_no_system():
    scenario = load_scenario("thesis_ch3", SHORT)
    names = {s.get_name() for s in build_diagram(scenario).diagram.GetSystems()}
    assert "sensor" not in names
    logs = simulate(scenario).logs
    # On the thesis wall the contact force is F_N along n = (−1, 0).
    np.testing.assert_array_equal(logs["F_measured"][:, 0], -logs["F_N"])
    assert np.all(logs["F_measured"][:, 1] == 0.0)


def test_a_bias_is_added_exactly():
    logs = _logs("sensor.bias=[0.5, -0.25]")
    np.testing.assert_allclose(logs["F_measured"][:, 0], 0.5 - logs["F_N"], atol=1e-12)
    np.testing.assert_allclose(logs["F_measured"][:, 1], -0.25, atol=1e-12)


def test_noise_is_seeded_and_has_its_standard_deviation():
    sigma = 0.5
    first = _logs(f"sensor.noise_std={sigma}", "sensor.seed=7")
    again = _logs(f"sensor.noise_std={sigma}", "sensor.seed=7")
    other = _logs(f"sensor.noise_std={sigma}", "sensor.seed=8")
    np.testing.assert_array_equal(first["F_measured"], again["F_measured"])
    assert not np.array_equal(first["F_measured"], other["F_measured"])
    noise = first["F_measured"] - np.column_stack([-first["F_N"], 0.0 * first["F_N"]])
    # 750 samples per axis: the sample σ is within 10 % of 0.5 N, the mean near 0.
    assert np.std(noise, axis=0) == pytest.approx([sigma, sigma], rel=0.1)
    assert np.all(np.abs(np.mean(noise, axis=0)) < 0.1)


def test_the_lag_is_first_order_with_its_time_constant():
    tau = 0.02  # s
    builder = DiagramBuilder()
    sensor = builder.AddSystem(
        ForceSensor(params=ForceSensorParameters(time_constant=tau), period=0.002)
    )
    step = builder.AddSystem(ConstantVectorSource([-10.0, 4.0]))
    builder.Connect(step.get_output_port(), sensor.get_input_port())
    log = LogVectorOutput(sensor.get_output_port(), builder, 0.002)
    simulator = Simulator(builder.Build())
    simulator.get_mutable_integrator().set_target_accuracy(1e-9)
    simulator.AdvanceTo(0.1)
    found = log.FindLog(simulator.get_context())
    t, y = found.sample_times(), found.data()
    expected = np.outer([-10.0, 4.0], 1.0 - np.exp(-t / tau))  # from rest
    np.testing.assert_allclose(y, expected, atol=1e-6)
    assert y[0, t.searchsorted(tau)] == pytest.approx(-10.0 * (1.0 - math.exp(-1.0)), rel=1e-3)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("noise_std", -0.1, "sensor.noise_std = -0.1: must be >= 0 N"),
        ("time_constant", -1.0, "sensor.time_constant = -1.0: must be >= 0 s"),
        ("bias", [1.0], "sensor.bias = [1.0]: must be two finite numbers"),
    ],
)
def test_bad_sensor_parameters_name_the_field(field, value, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_scenario("thesis_ch3", [f"sensor.{field}={value}"])
