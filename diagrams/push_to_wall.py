"""The arm pushed against the wall by a constant Cartesian force: the first diagram.

A newcomer's check that the plant, wall and friction work together: from rest, a few
centimetres off the wall, a constant push toward the wall brings the tool tip onto it,
and the wall's normal force settles at the push (static balance of eq. 3.1.1).
"""

import argparse
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantValueSource,
    ConstantVectorSource,
    LogVectorOutput,
)

from contour_tracking.systems.joint_friction import CoulombFrictionParameters
from contour_tracking.systems.kinematics import inverse_kinematics, tool_tip_position
from contour_tracking.systems.scara_arm import AddScaraArm, ArmParameters
from contour_tracking.systems.wall_contact import WallContact, WallParameters

LOG_PERIOD = 0.002  # s, the thesis's sampling period


@dataclass
class PushScenario:
    push_force: float = 35.0  # N, along the wall's inward normal
    start_tip: tuple[float, float] = (0.47, 0.2)  # m, 3 cm off the thesis wall x = 0.5
    elbow_sign: int = 1  # +1: q2 > 0
    duration: float = 10.0  # s
    arm: ArmParameters = field(default_factory=ArmParameters)
    wall: WallParameters = field(default_factory=WallParameters)
    friction: CoulombFrictionParameters = field(default_factory=CoulombFrictionParameters)


def simulate_push(s: PushScenario) -> dict[str, np.ndarray]:
    """Runs the push; returns t [s], q [rad], x, y [m], F_N [N] sampled every 2 ms."""
    builder = DiagramBuilder()
    plant = AddScaraArm(builder, params=s.arm, friction=s.friction)
    wall = builder.AddNamedSystem("wall", WallContact(l1=s.arm.l1, l2=s.arm.l2, params=s.wall))
    builder.Connect(plant.get_state_output_port(), wall.GetInputPort("arm_state"))
    builder.Connect(
        wall.GetOutputPort("contact_joint_torque"), plant.GetInputPort("applied_generalized_force")
    )

    # The push: a constant world-frame force at the tool-tip point of link 2.
    nx, ny = s.wall.line.geometry().outward_normal
    push = ExternallyAppliedSpatialForce()
    push.body_index = plant.GetBodyByName("link2").index()
    push.p_BoBq_B = [s.arm.l2, 0.0, 0.0]
    push.F_Bq_W = SpatialForce(tau=[0.0, 0.0, 0.0], f=[-s.push_force * nx, -s.push_force * ny, 0])
    pusher = builder.AddNamedSystem("push", ConstantValueSource(AbstractValue.Make([push])))
    builder.Connect(pusher.get_output_port(), plant.get_applied_spatial_force_input_port())
    zero_torque = builder.AddNamedSystem("motors_off", ConstantVectorSource(np.zeros(2)))
    builder.Connect(zero_torque.get_output_port(), plant.get_actuation_input_port())

    state_log = LogVectorOutput(plant.get_state_output_port(), builder, LOG_PERIOD)
    force_log = LogVectorOutput(wall.GetOutputPort("normal_contact_force"), builder, LOG_PERIOD)
    diagram = builder.Build()

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    q0 = inverse_kinematics(*s.start_tip, s.arm.l1, s.arm.l2, s.elbow_sign)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q0)
    simulator.AdvanceTo(s.duration)

    states = state_log.FindLog(context)
    forces = force_log.FindLog(context)
    q = states.data()[:2].T
    x, y = tool_tip_position(q[:, 0], q[:, 1], s.arm.l1, s.arm.l2)
    return {
        "t": states.sample_times(),
        "q": q,
        "x": x,
        "y": y,
        "F_N": forces.data()[0],
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--push-force", type=float, default=PushScenario.push_force)
    parser.add_argument("--duration", type=float, default=PushScenario.duration)
    args = parser.parse_args(argv)
    logs = simulate_push(PushScenario(push_force=args.push_force, duration=args.duration))
    contact = np.flatnonzero(logs["F_N"] > 0)
    first = logs["t"][contact[0]] if contact.size else float("nan")
    print(
        f"first contact at t = {first:.3f} s; final F_N = {logs['F_N'][-1]:.3f} N "
        f"(push {args.push_force} N)"
    )


if __name__ == "__main__":
    main()
