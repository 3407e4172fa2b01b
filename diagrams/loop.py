"""The loop's systems in the closed loop (systems/loop.py, docs/model.md §21): between the
arm and the controller's `arm_state` (the measured state), between the controller's
torque command and the arm's actuation (delay, actuator), after the force sensor (its
rate). An ideal part adds nothing: its input port is returned as it is.
"""

import numpy as np

from contour_tracking.systems.loop import (
    Actuator,
    MeasuredState,
    computation_delay,
    sensor_hold,
)
from contour_tracking.systems.planar_arm import motor_limits


def add_measured_state(builder, scenario, state, q0):
    """The state the controller reads: `state` itself, or a MeasuredState's output."""
    loop = scenario.loop
    if not loop.measures_state:
        return state
    measured = builder.AddNamedSystem(
        "measured_state", MeasuredState(params=loop, period=scenario.controller.period, q0=q0)
    )
    builder.Connect(state, measured.get_input_port())
    return measured.get_output_port()


def add_sensor_rate(builder, scenario, reading):
    """The sensor's reading as the controller gets it: held between the sensor's samples
    when loop.force_sensor_period is set."""
    if scenario.loop.force_sensor_period == 0.0:
        return reading
    hold = builder.AddNamedSystem("sensor_rate", sensor_hold(scenario.loop.force_sensor_period))
    builder.Connect(reading, hold.get_input_port())
    return hold.get_output_port()


def add_actuation(builder, scenario, command, feeds_through: bool):
    """The torque the motors receive from the controller's `command`: (port, lag) of the
    applied torque for the log (LoggedSignal: a delay's held output shows sample k − 1
    at t_k, the actuator's continuous state the present), or (command, None) when ideal."""
    loop = scenario.loop
    if not loop.shapes_torque:
        return command, None
    port, lag = command, None
    if loop.delay_samples > 0:
        delay = builder.AddNamedSystem(
            "computation_delay",
            computation_delay(scenario.controller.period, loop.delay_samples, feeds_through),
        )
        builder.Connect(port, delay.get_input_port())
        port, lag = delay.get_output_port(), 1
    if loop.actuator_bandwidth > 0.0:
        actuator = builder.AddNamedSystem(
            "actuator",
            Actuator(bandwidth=loop.actuator_bandwidth, limits=motor_limits(scenario.arm)),
        )
        builder.Connect(port, actuator.get_input_port())
        port, lag = actuator.get_output_port(), 0
    return port, lag


def measured_logs(column: dict, logs: dict) -> None:
    """The log's measured q and q̇ beside the true ones (when the state is measured)."""
    if "measured_state" in column:
        logs["q_measured"] = column["measured_state"][:2].T
        logs["qdot"] = column["arm_state"][2:].T
        logs["qdot_measured"] = column["measured_state"][2:].T


def velocity_estimate_error(logs: dict) -> list[float] | None:
    """Per joint, the RMS of q̇_measured − q̇ over the whole log [rad/s]; None when the
    controller reads the exact q̇."""
    if "qdot_measured" not in logs or not logs["t"].size:
        return None
    error = logs["qdot_measured"] - logs["qdot"]
    return np.sqrt(np.mean(error**2, axis=0)).tolist()
