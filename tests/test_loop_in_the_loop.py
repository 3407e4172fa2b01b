"""The loop's systems in the closed loop (diagrams/loop.py): none when ideal, the
controller's arm_state is the measured state whichever controller, the delay and the
measured state in the logs, the velocity-estimate metric."""

import numpy as np
import pytest

from contour_tracking.diagrams.build import build_diagram, simulate, start_positions
from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.systems.choices import CONTROLLERS
from contour_tracking.systems.loop import quantised

LOOP_SYSTEMS = {"measured_state", "sensor_rate", "computation_delay", "actuator"}


def names(built):
    return {system.get_name() for system in built.diagram.GetSystems()}


def test_the_ideal_loop_adds_no_system():
    assert not names(build_diagram(load_scenario("thesis_ch4"))) & LOOP_SYSTEMS


@pytest.mark.parametrize(
    "override, system",
    [
        ("loop.encoder_counts=4096", "measured_state"),
        ("loop.velocity_cutoff=50", "measured_state"),
        ("loop.force_sensor_period=0.004", "sensor_rate"),
        ("loop.delay_samples=2", "computation_delay"),
        ("loop.actuator_bandwidth=50", "actuator"),
    ],
)
def test_each_imperfection_adds_its_system(override, system):
    assert names(build_diagram(load_scenario("thesis_ch3", [override]))) & LOOP_SYSTEMS == {system}


@pytest.mark.parametrize("choice", [c.tag for c in CONTROLLERS])
def test_every_controller_reads_the_measured_state(choice):
    scenario = load_scenario(
        "thesis_ch3",
        [
            f"controller=!{choice} {{}}",
            "feedforward=!NoFeedforward {}",
            "loop.encoder_counts=4096",
            "loop.velocity_cutoff=50",
        ],
    )
    built = build_diagram(scenario)
    context = built.diagram.CreateDefaultContext()
    plant = built.diagram.GetSubsystemByName("arm")
    q = np.array(start_positions(scenario)) + 1e-3  # off the start: a q̇ estimate ≠ 0
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q)
    controller = built.diagram.GetSubsystemByName("controller")
    read = controller.GetInputPort("arm_state").Eval(controller.GetMyContextFromRoot(context))
    np.testing.assert_array_equal(read[:2], quantised(q, 4096))
    assert np.all(read[2:] != 0.0)  # the backward difference of the 1 mrad jump


@pytest.fixture(scope="module")
def measured_run():
    overrides = [
        "duration=0.6",
        "loop.delay_samples=2",
        "loop.encoder_counts=16384",
        "loop.velocity_cutoff=100",
    ]
    return simulate(load_scenario("thesis_ch3", overrides)).logs


def test_the_motors_apply_the_command_d_samples_later(measured_run):
    logs, d = measured_run, 2
    limits = [200.0, 40.0]
    clamped = np.clip(logs["tau_cmd"][:-d], np.negative(limits), limits)
    np.testing.assert_array_equal(logs["tau"][d:], clamped)
    np.testing.assert_array_equal(logs["tau"][:d], 0.0)


def test_the_log_holds_the_measured_state_beside_the_true_one(measured_run):
    logs = measured_run
    np.testing.assert_array_equal(logs["q_measured"], quantised(logs["q"], 16384))
    assert logs["qdot"].shape == logs["qdot_measured"].shape == logs["q"].shape
    metrics = compute_metrics(logs)
    error = np.sqrt(np.mean((logs["qdot_measured"] - logs["qdot"]) ** 2, axis=0))
    np.testing.assert_allclose(metrics["velocity_estimate_error_rms"], error)
    assert 0.0 < min(metrics["velocity_estimate_error_rms"])


def test_the_exact_state_has_no_velocity_metric():
    logs = simulate(load_scenario("thesis_ch3", ["duration=0.05"])).logs
    assert "qdot_measured" not in logs
    assert "velocity_estimate_error_rms" not in compute_metrics(logs)
