"""The controller contract: the ports a force controller offers the rest of the diagram.

Any System that keeps this contract (a LeafSystem with these ports, or, as the built-in
controllers, a LeafSystem with one stacked input and one state vector shown with these
names by systems/port_layout.py's NamedPorts) takes the hybrid controller's place (a scenario
choice, or a user's system through `build_diagram(scenario, controller=...)`); the
plant, the wall, the references, the feedforward, the logs, the metrics, the divergence
guard and the figures stay as they are. Stated here once; `check_controller` enforces
it and tests/test_controller_contract.py holds every built-in controller to it.

- Inputs: any of INPUTS, by name and size; build_diagram connects those it finds. Both
  force inputs are the force sensor's reading, as a real controller has it (its noise,
  bias and lag included): `force_measured` the 2-D vector, `normal_force_measured` its
  component along the contour's outward normal at the tool tip. The true contact force
  reaches only the logs and metrics (the log's F_N).
- Output `joint_torque_command` (2) [N·m], required: the torque to the motors (the plant
  clamps it at their capacities).
- Outputs `u_pid`, `tracking_errors`: optional; logged when present; the fuzzy tuner
  needs both, without direct feedthrough from `feedforward_gains`.
- Timing: the controller samples at the scenario's `controller.period` with offset 0
  and holds its outputs between samples (discrete state, zero-order hold), or computes
  them at each instant from its inputs (direct feedthrough). No continuous state.
"""

from dataclasses import dataclass

from contour_tracking.systems.port_layout import Layout


@dataclass(frozen=True)
class PortSpec:
    name: str
    size: int
    units: str
    meaning: str


INPUTS = (
    PortSpec("arm_state", 4, "rad, rad, rad/s, rad/s", "(q1, q2, q̇1, q̇2), the arm's state"),
    PortSpec("normal_force_measured", 1, "N", "the sensor's reading along the contour's normal"),
    PortSpec("force_measured", 2, "N", "the force sensor's reading of the contact force"),
    PortSpec(
        "references",
        3,
        "N, m/s, m",
        "(ref_n, ref_t, s_ref): force, tangential speed and position along the tangent",
    ),
    PortSpec("feedforward_gains", 2, "—", "(k_V, k_F) of the sample at this instant"),
)
TORQUE = PortSpec("joint_torque_command", 2, "N·m", "(τ1, τ2) commanded to the motors")
OPTIONAL_OUTPUTS = (
    PortSpec("u_pid", 2, "N", "(U_PID_V, U_PID_F), the PID terms of eq. 3.2.10"),
    PortSpec("tracking_errors", 3, "m/s, N, m", "(e_V, e_F, e_s) of the latest sample"),
)


def stacked_inputs(*names: str, joints: int = 2) -> Layout:
    """The contract's inputs `names`, in this order, as one stacked vector: the input
    layout of a controller wrapped in NamedPorts; arm_state has 2·joints entries."""
    sizes = {**{spec.name: spec.size for spec in INPUTS}, "arm_state": 2 * joints}
    return Layout(tuple((name, sizes[name]) for name in names))


class ControllerContractError(ValueError):
    """A controller that does not keep the contract; the message names the port."""


def _ports(system, count, get):
    ports = [get(i) for i in range(count)]
    return {port.get_name(): port for port in ports}


def check_controller(system, *, period: float, tuned: bool, joints: int = 2) -> None:
    """Raise ControllerContractError unless `system` keeps the contract above.

    period [s]: the scenario's controller period; tuned: the fuzzy tuner will read the
    controller's u_pid and tracking_errors; joints: the arm's (arm_state has 2·joints
    entries, joint_torque_command joints).
    """
    name = system.get_name() or type(system).__name__
    inputs = _ports(system, system.num_input_ports(), system.get_input_port)
    outputs = _ports(system, system.num_output_ports(), system.get_output_port)
    known = {spec.name: spec for spec in INPUTS}
    if joints != 2:
        known["arm_state"] = PortSpec("arm_state", 2 * joints, "rad, rad/s", "(q, q̇)")
    torque = PortSpec(TORQUE.name, joints, TORQUE.units, TORQUE.meaning)
    for port_name, port in inputs.items():
        spec = known.get(port_name)
        if spec is None:
            raise ControllerContractError(
                f"controller {name}: input {port_name!r} is not in the contract; allowed: "
                + ", ".join(s.name for s in INPUTS)
            )
        if port.size() != spec.size:
            raise ControllerContractError(
                f"controller {name}: input {port_name!r} has size {port.size()}, the "
                f"contract's is {spec.size} ({spec.units})"
            )
    for spec in (torque, *OPTIONAL_OUTPUTS):
        port = outputs.get(spec.name)
        if port is None and spec is torque:
            raise ControllerContractError(
                f"controller {name}: no output {TORQUE.name!r} ({TORQUE.size}, {TORQUE.units})"
            )
        if port is not None and port.size() != spec.size:
            raise ControllerContractError(
                f"controller {name}: output {spec.name!r} has size {port.size()}, the "
                f"contract's is {spec.size} ({spec.units})"
            )
    if system.num_continuous_states():
        raise ControllerContractError(
            f"controller {name}: has continuous state; a controller samples (discrete "
            "state) or feeds through"
        )
    if system.num_discrete_state_groups():
        timing = system.GetUniquePeriodicDiscreteUpdateAttribute()
        if timing is None or timing.period_sec() != period or timing.offset_sec() != 0.0:
            raise ControllerContractError(
                f"controller {name}: must update periodically every controller.period = "
                f"{period!r} s from t = 0"
            )
    if tuned:
        gains = inputs.get("feedforward_gains")
        for spec in OPTIONAL_OUTPUTS:
            port = outputs.get(spec.name)
            if port is None:
                raise ControllerContractError(
                    f"controller {name}: the fuzzy tuner needs output {spec.name!r}"
                )
            if gains is not None and system.HasDirectFeedthrough(
                gains.get_index(), port.get_index()
            ):
                raise ControllerContractError(
                    f"controller {name}: output {spec.name!r} feeds through from "
                    "feedforward_gains, a loop with the tuner"
                )


def feeds_through(system, output_name: str) -> bool:
    """Whether the output depends on some input at the same instant (else it is held
    state, showing the previous sample at a sample instant)."""
    return system.HasDirectFeedthrough(system.GetOutputPort(output_name).get_index())
